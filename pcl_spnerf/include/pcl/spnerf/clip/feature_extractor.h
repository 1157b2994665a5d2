/*
 * pcl_spnerf — CLIP feature extractors (LERF crop pyramid, MaskCLIP-style dense tiles).
 *
 * Both implement the project's single feature interface, pcl::spnerf::FeatureExtractor
 * (features/feature_extractor.h), and return GridImageFeatures of unit-length features.
 * Wrap them in a CachedFeatureExtractor (features/cached_extractor.h) to cache on disk.
 */
#pragma once

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/features/feature_extractor.h>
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
/** \brief Base of the CLIP extractors: features of a colour image. extract(images, i) is
  * extractImage(images.loadRGB(i)). Thread-safe: concurrent calls share the (read-only)
  * model. */
class ClipFeatureExtractor : public FeatureExtractor
{
public:
  /** \brief CLIP's joint embedding dimension. */
  int dim () const override { return model_->config ().embed_dim; }
  /** \brief Features of frame i's colour image. */
  ImageFeatures::ConstPtr extract (const PosedImageSet& images, std::size_t i) const override;
  /** \brief Features of an image (unit-length cells, one grid per scale()). */
  virtual std::shared_ptr<const GridImageFeatures> extractImage (const ImageRGB8& image) const = 0;
  /** \brief Number of CLIP forwards (tiles or crops) for an image of this size. */
  virtual int forwards (int width, int height) const = 0;
  const std::shared_ptr<const ClipModel>& model () const { return model_; }
  const std::string& modelId () const { return model_id_; }

protected:
  ClipFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id, const char* who);
  std::shared_ptr<const ClipModel> model_;
  std::string model_id_;
};

/** \brief Parameters of the dense extractor. */
struct DenseExtractorParams
{
  int short_side = 224;  ///< the image is resized (bicubic) so that its short side is this
  int tile_overlap = 0;  ///< minimum overlap of neighbouring 224² tiles along the long side, in patches
  bool normalize = true; ///< L2-normalise each cell (else cells keep their norm; lookups are normalised anyway)
};

/** \brief MaskCLIP-style dense features: the image is resized (short side 224), covered by
  * 224 x 224 tiles along the long side, and each tile gives 14 x 14 patch features in CLIP's
  * joint space (ClipModel::densePatchFeatures); overlapping cells are averaged. One ViT forward
  * per tile (2 for a 640 x 480 image).
  *
  * It has a single scale: scales() is { image_size / short_side }, the side of one tile as a
  * fraction of the image's short side (1 by default), and lookups ignore the scale index. */
class DenseFeatureExtractor : public ClipFeatureExtractor
{
public:
  /** \param[in] model the CLIP model (kept alive by the extractor)
    * \param[in] model_id identity of the weights for cache keys (e.g. file name + size)
    * \param[in] params extractor parameters */
  DenseFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                         DenseExtractorParams params = {});
  std::string name () const override { return "dense"; }
  std::string identity () const override;
  std::vector<float> scales () const override;
  std::shared_ptr<const GridImageFeatures> extractImage (const ImageRGB8& image) const override;
  int forwards (int width, int height) const override;
  const DenseExtractorParams& params () const { return params_; }

private:
  DenseExtractorParams params_;
};

/** \brief Parameters of LERF's crop pyramid. */
struct PyramidExtractorParams
{
  int scales = 7;           ///< crop sizes, evenly spaced (lerfScales) ...
  float min_ratio = 0.05f;  ///< ... from this fraction of the image height ...
  float max_ratio = 0.5f;   ///< ... to this one
  float stride_ratio = 0.5f; ///< stride / crop size for large crops (LERF: 1 at ratio 0.05, 0.5 from 0.15 on)
  int batch = 32;           ///< crops per forward batch
};

/** \brief LERF's multi-scale crop pyramid: for each scale r of
  * scales() = lerfScales(scales, min_ratio, max_ratio), square crops of k = int(H · r) pixels at
  * stride int(k · stride) over the zero-padded image (padding k/2), each resized to 224²
  * (bicubic) and encoded by CLIP (normalised embeddings), stored as one grid per scale. */
class PyramidFeatureExtractor : public ClipFeatureExtractor
{
public:
  PyramidFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                           PyramidExtractorParams params = {});
  std::string name () const override { return "pyramid"; }
  std::string identity () const override;
  std::vector<float> scales () const override;
  std::shared_ptr<const GridImageFeatures> extractImage (const ImageRGB8& image) const override;
  int forwards (int width, int height) const override;
  const PyramidExtractorParams& params () const { return params_; }

private:
  PyramidExtractorParams params_;
};

} // namespace clip
} // namespace spnerf
} // namespace pcl
