/*
 * pcl_spnerf — per-image CLIP feature extractors (interface, MaskCLIP-style dense extractor),
 * with a versioned on-disk cache.
 */
#pragma once

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/io/image.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace clip
{
/** \brief A grid of features over an image. Cell (i, j) has its centre at pixel
  * (x0 + j·step_x, y0 + i·step_y), in pixel-index coordinates (pixel k spans [k - 0.5, k + 0.5]). */
struct FeatureGrid
{
  int grid_w = 0, grid_h = 0, dim = 0;
  float x0 = 0.f, y0 = 0.f;         ///< centre of cell (0, 0)
  float step_x = 1.f, step_y = 1.f; ///< distance between cell centres
  std::vector<float> data;          ///< (grid_h · grid_w, dim) row-major

  const float* cell (int i, int j) const { return data.data () + (static_cast<std::size_t> (i) * grid_w + j) * dim; }

  /** \brief Bilinear interpolation at pixel (x, y), clamped at the borders.
    * \param[out] out dim values */
  void lookup (float x, float y, float* out) const;
};

/** \brief The features of one image: one grid per scale. */
struct ImageFeatures
{
  std::vector<FeatureGrid> levels;
  std::vector<float> scales; ///< crop size of each level as a fraction of the image height (ascending)

  int dim () const { return levels.empty () ? 0 : levels[0].dim; }

  /** \brief Feature at pixel (x, y) and scale: bilinear within a level, linear across the two
    * levels around the scale (clamped). With one level the scale is ignored. */
  void lookup (float x, float y, float scale, float* out) const;
};

/** \brief Computes CLIP features for one image; results can be cached on disk. */
class FeatureExtractor
{
public:
  virtual ~FeatureExtractor () = default;
  /** \brief Short name ("dense", "pyramid"). */
  virtual std::string name () const = 0;
  /** \brief Everything a cached result depends on: cache version, model identity, parameters. */
  virtual std::string cacheKey () const = 0;
  /** \brief Features of an image. */
  virtual ImageFeatures extract (const ImageRGB8& image) const = 0;

  /** \brief extract() through a cache folder: the result for (cacheKey(), image_id) is read
    * back when present and consistent, else computed and written atomically.
    * \param[in] image the image
    * \param[in] image_id identity of the image (e.g. path, size and modification time)
    * \param[in] cache_dir existing folder for the cache files */
  ImageFeatures extractCached (const ImageRGB8& image, const std::string& image_id,
                             const std::string& cache_dir) const;
};

/** \brief Parameters of the dense extractor. */
struct DenseExtractorParams
{
  int short_side = 224;  ///< the image is resized (bicubic) so that its short side is this
  int tile_overlap = 0;  ///< minimum overlap of neighbouring 224² tiles along the long side, in patches
  bool normalize = true; ///< L2-normalise each cell
};

/** \brief MaskCLIP-style dense features: the image is resized (short side 224), covered by
  * 224 x 224 tiles along the long side, and each tile gives 14 x 14 patch features in CLIP's
  * joint space (ClipModel::densePatchFeatures); overlapping cells are averaged. One ViT forward
  * per tile (2 for a 640 x 480 image). */
class DenseFeatureExtractor : public FeatureExtractor
{
public:
  /** \param[in] model the CLIP model (kept alive by the extractor)
    * \param[in] model_id identity of the weights for the cache key (e.g. file name + size)
    * \param[in] params extractor parameters */
  DenseFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                         DenseExtractorParams params = {});
  std::string name () const override { return "dense"; }
  std::string cacheKey () const override;
  ImageFeatures extract (const ImageRGB8& image) const override;
  /** \brief Number of CLIP forwards for an image of this size. */
  int forwards (int width, int height) const;

private:
  std::shared_ptr<const ClipModel> model_;
  std::string model_id_;
  DenseExtractorParams params_;
};

/** \brief Parameters of LERF's crop pyramid. */
struct PyramidExtractorParams
{
  int scales = 7;           ///< crop sizes, evenly spaced ...
  float min_ratio = 0.05f;  ///< ... from this fraction of the image height ...
  float max_ratio = 0.5f;   ///< ... to this one
  float stride_ratio = 0.5f; ///< stride / crop size for large crops (LERF: 1 at ratio 0.05, 0.5 from 0.15 on)
  int batch = 32;           ///< crops per forward batch
};

/** \brief LERF's multi-scale crop pyramid: for each scale, square crops of
  * k = int(H · ratio) pixels at stride int(k · stride) over the zero-padded image (padding k/2),
  * each resized to 224² (bicubic) and encoded by CLIP (normalised embeddings), stored as one grid
  * per scale. */
class PyramidFeatureExtractor : public FeatureExtractor
{
public:
  PyramidFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                           PyramidExtractorParams params = {});
  std::string name () const override { return "pyramid"; }
  std::string cacheKey () const override;
  ImageFeatures extract (const ImageRGB8& image) const override;
  /** \brief Number of CLIP forwards (crops) for an image of this size. */
  int forwards (int width, int height) const;

private:
  std::shared_ptr<const ClipModel> model_;
  std::string model_id_;
  PyramidExtractorParams params_;
};

/** \brief Version of the feature cache format (part of every cache key). */
constexpr int kFeatureCacheVersion = 1;

} // namespace clip
} // namespace spnerf
} // namespace pcl
