/*
 * pcl_spnerf — per-image CLIP-like feature maps that supervise the language field.
 *
 * A FeatureExtractor turns one posed image into ImageFeatures: a D-dimensional feature at
 * every pixel and every crop scale. LERF's crop pyramid, the dense MaskCLIP-style mode and the
 * simulated extractor used for benchmarks all implement it. Crop scales are given as the crop
 * side in units of the image height (LERF: 7 scales from 0.05 to 0.5).
 */
#pragma once

#include <pcl/spnerf/io/posed_image_set.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief The features of one image at several crop scales. */
class ImageFeatures
{
public:
  using ConstPtr = std::shared_ptr<const ImageFeatures>;
  virtual ~ImageFeatures () = default;

  /** \brief Feature dimension D. */
  virtual int dim () const = 0;
  /** \brief Crop sizes (fraction of the image height), ascending. */
  virtual const std::vector<float>& scales () const = 0;
  /** \brief The unit-length feature at pixel (u, v) (OpenCV pixel coordinates) and a
    * continuous scale index in [0, scales()-1]: bilinear within a scale, linear across
    * scales, then normalised. \param[out] out D floats */
  virtual void lookup (float u, float v, float scale_index, float* out) const = 0;
};

/** \brief Features stored as one regular grid per scale (pyramid and dense extractors):
  * grid cell (gx, gy) of scale s holds the feature centred at pixel
  * (origin + gx * stride, origin + gy * stride). */
class GridImageFeatures : public ImageFeatures
{
public:
  struct Grid
  {
    int width = 0, height = 0;   ///< cells
    float stride = 1.f;          ///< pixels between cell centres
    float origin_x = 0.f, origin_y = 0.f; ///< pixel of cell (0, 0)
    std::vector<float> data;     ///< height × width × D
  };

  GridImageFeatures (int dim, std::vector<float> scales, std::vector<Grid> grids);
  int dim () const override { return dim_; }
  const std::vector<float>& scales () const override { return scales_; }
  void lookup (float u, float v, float scale_index, float* out) const override;
  const std::vector<Grid>& grids () const { return grids_; }

private:
  void lookupScale (int s, float u, float v, float w, float* out) const;
  int dim_;
  std::vector<float> scales_;
  std::vector<Grid> grids_;
};

/** \brief Makes ImageFeatures for the frames of a PosedImageSet. */
class FeatureExtractor
{
public:
  using Ptr = std::shared_ptr<FeatureExtractor>;
  using ConstPtr = std::shared_ptr<const FeatureExtractor>;
  virtual ~FeatureExtractor () = default;

  /** \brief Identity of the model and every parameter that changes the features; part of
    * cache keys, so a changed setting never reuses a stale cache. */
  virtual std::string identity () const = 0;
  /** \brief Feature dimension D. */
  virtual int dim () const = 0;
  /** \brief Crop scales (fraction of the image height), ascending. */
  virtual std::vector<float> scales () const = 0;
  /** \brief Features of frame i. */
  virtual ImageFeatures::ConstPtr extract (const PosedImageSet& images, std::size_t i) const = 0;
};

/** \brief LERF's default crop scales: n evenly spaced from lo to hi (fractions of the height). */
std::vector<float>
lerfScales (int n = 7, float lo = 0.05f, float hi = 0.5f);

} // namespace spnerf
} // namespace pcl
