/*
 * pcl_spnerf — per-image CLIP-like feature maps that supervise the language field.
 *
 * A FeatureExtractor turns one posed image into ImageFeatures: a D-dimensional unit feature at
 * every pixel and every crop scale. This is the project's single feature-extractor interface:
 * LERF's CLIP crop pyramid and the dense MaskCLIP-style CLIP mode (clip/feature_extractor.h),
 * the simulated extractor used for benchmarks (simulation/simulated_extractor.h) and the on-disk cache
 * decorator (cached_extractor.h) all implement it. Crop scales are given as the crop side in
 * units of the image height (LERF: 7 scales from 0.05 to 0.5).
 */
#pragma once

#include <pcl/spnerf/io/posed_image_set.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
class BinaryWriter;
class BinaryReader;

namespace features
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
  /** \brief Appends a binary form for the feature cache (read back by the extractor's
    * FeatureExtractor::deserialize). Returns false, writing nothing, when the type cannot be
    * stored; such features are then never cached. */
  virtual bool serialize (BinaryWriter& /*out*/) const { return false; }
};

/** \brief Features stored as one regular grid per scale (pyramid and dense extractors):
  * grid cell (gx, gy) of scale s holds the feature centred at pixel
  * (origin_x + gx * stride, origin_y + gy * stride_y()) in OpenCV pixel coordinates (pixel k
  * spans [k - 0.5, k + 0.5]). */
class GridImageFeatures : public ImageFeatures
{
public:
  struct Grid
  {
    int width = 0, height = 0;            ///< cells
    float stride = 1.f;                   ///< pixels between cell centres (along x, and along y unless stride_y is set)
    float origin_x = 0.f, origin_y = 0.f; ///< pixel of cell (0, 0)
    std::vector<float> data;              ///< height × width × D
    float stride_y = 0.f; ///< pixels between cell centres along y when > 0 (non-square cells, dense CLIP)

    float strideY () const { return stride_y > 0.f ? stride_y : stride; }
    const float* cell (int gx, int gy, int dim) const { return data.data () + (std::size_t (gy) * width + gx) * dim; }
  };

  GridImageFeatures (int dim, std::vector<float> scales, std::vector<Grid> grids);
  int dim () const override { return dim_; }
  const std::vector<float>& scales () const override { return scales_; }
  void lookup (float u, float v, float scale_index, float* out) const override;
  const std::vector<Grid>& grids () const { return grids_; }
  /** \brief Tag "grid", dim, scales, then each grid (sizes, strides, origins, data). */
  bool serialize (BinaryWriter& out) const override;
  /** \brief Reads what serialize() wrote; InputError (through the reader) when it is
    * malformed or inconsistent. */
  static std::shared_ptr<const GridImageFeatures> deserialize (BinaryReader& in);

private:
  void lookupScale (int s, float u, float v, float w, float* out) const;
  int dim_;
  std::vector<float> scales_;
  std::vector<Grid> grids_;
};

/** \brief Makes ImageFeatures for the frames of a PosedImageSet.
  *
  * Thread safety: extract() is const and every implementation must allow concurrent calls
  * (on different frames, or on the same one) from several threads; the language trainer
  * extracts frames in parallel. */
class FeatureExtractor
{
public:
  using Ptr = std::shared_ptr<FeatureExtractor>;
  using ConstPtr = std::shared_ptr<const FeatureExtractor>;
  virtual ~FeatureExtractor () = default;

  /** \brief Short name ("pyramid", "dense", "simulated"; used in cache file names and logs). */
  virtual std::string name () const { return "features"; }
  /** \brief Identity of the model and every parameter that changes the features; part of
    * cache keys, so a changed setting never reuses a stale cache. */
  virtual std::string identity () const = 0;
  /** \brief Feature dimension D. */
  virtual int dim () const = 0;
  /** \brief Crop scales (fraction of the image height), ascending. */
  virtual std::vector<float> scales () const = 0;
  /** \brief Features of frame i. */
  virtual ImageFeatures::ConstPtr extract (const io::PosedImageSet& images, std::size_t i) const = 0;

  /** \brief Identity of the inputs extract(images, i) reads, for cache keys. Default: frame
    * i's colour image, as imageIdentity() (file path, size and modification time, or a hash of
    * the pixels of an in-memory image). Extractors that read other inputs (labels) or depend
    * on the frame index override it. */
  virtual std::string frameIdentity (const io::PosedImageSet& images, std::size_t i) const;
  /** \brief Reads features written by ImageFeatures::serialize for this extractor's
    * features (cache). Default: GridImageFeatures::deserialize. */
  virtual ImageFeatures::ConstPtr deserialize (BinaryReader& in) const;
};

/** \brief Identity of an image source for cache keys: "file:<absolute path>:<bytes>:<mtime ns>"
  * for a file (InputError when it does not exist), "mem:<w>x<h>x<c>:<64-bit content hash>"
  * when `data` is given (in-memory image; the path is then ignored).
  * \param[in] path image file
  * \param[in] data in-memory pixels or nullptr
  * \param[in] bytes size of data
  * \param[in] width,height,channels image size (in-memory only) */
std::string
imageIdentity (const std::string& path, const void* data = nullptr, std::size_t bytes = 0, int width = 0,
               int height = 0, int channels = 0);

/** \brief The continuous scale index (as ImageFeatures::lookup takes it) of the crop fraction c
  * in ascending crop fractions `crops`: linear between neighbours, clamped to
  * [0, crops.size() − 1] (0 for fewer than two crops). */
float
cropIndex (const std::vector<float>& crops, float c);

/** \brief 64-bit FNV-1a hash (cache file names, content identities). */
std::uint64_t
fnv1a64 (const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ull);

/** \brief LERF's default crop scales: n evenly spaced from lo to hi (fractions of the height),
  * computed in double like numpy's linspace; the first is exactly lo and the last exactly hi. */
std::vector<float>
lerfScales (int n = 7, float lo = 0.05f, float hi = 0.5f);

/** \brief The continuous scale index (for ImageFeatures::lookup) of a crop size given as a
  * fraction of the image height: linear between neighbouring scales, clamped to
  * [0, scales.size() - 1]; 0 for a single scale.
  * \param[in] scales ascending crop sizes (ImageFeatures::scales())
  * \param[in] scale a crop size */
float
scaleIndex (const std::vector<float>& scales, float scale);

} // namespace features
} // namespace spnerf
} // namespace pcl
