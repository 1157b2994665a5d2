/*
 * pcl_spnerf — CLIP feature extractors: LERF's crop pyramid and the training-free dense CLIP
 * family (maskclip, clearclip, sclip, naclip; clip/dense_clip.h) with pooled crop scales.
 *
 * Both implement the project's single feature interface, pcl::spnerf::FeatureExtractor
 * (features/feature_extractor.h), and return GridImageFeatures of unit-length features.
 * Wrap them in a CachedFeatureExtractor (features/cached_extractor.h) to cache on disk.
 */
#pragma once

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/dense_clip.h>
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
class ClipFeatureExtractor : public features::FeatureExtractor
{
public:
  /** \brief CLIP's joint embedding dimension. */
  int dim () const override { return model_->config ().embed_dim; }
  /** \brief Features of frame i's colour image. */
  features::ImageFeatures::ConstPtr extract (const io::PosedImageSet& images, std::size_t i) const override;
  /** \brief Features of an image (unit-length cells, one grid per scale()). */
  virtual std::shared_ptr<const features::GridImageFeatures> extractImage (const io::ImageRGB8& image) const = 0;
  /** \brief Number of CLIP forwards (tiles or crops) for an image of this size. */
  virtual int forwards (int width, int height) const = 0;
  const std::shared_ptr<const ClipModel>& model () const { return model_; }
  const std::string& modelId () const { return model_id_; }

protected:
  ClipFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id, const char* who);
  std::shared_ptr<const ClipModel> model_;
  std::string model_id_;
};

/** \brief Parameters of LERF's crop pyramid. */
struct PyramidExtractorParams
{
  int scales = 7;            ///< crop sizes, evenly spaced (lerfScales) ...
  float min_ratio = 0.05f;   ///< ... from this fraction of the image height ...
  float max_ratio = 0.5f;    ///< ... to this one
  float stride_ratio = 0.5f; ///< stride / crop size for large crops (LERF: 1 at ratio 0.05, 0.5 from 0.15 on)
  int batch = 32;            ///< crops per forward batch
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
  std::shared_ptr<const features::GridImageFeatures> extractImage (const io::ImageRGB8& image) const override;
  int forwards (int width, int height) const override;
  const PyramidExtractorParams& params () const { return params_; }

private:
  PyramidExtractorParams params_;
};

/** \brief The square crops of one LERF scale (shared by the pyramid and the pooled dense
  * scales): k = max(1, int(H · ratio)) pixels at stride max(1, int(k · sr)) with sr = 1 at ratio
  * 0.05 and stride_ratio from 0.15 on (linear between), over the image padded by k/2; crop
  * (gx, gy) covers pixels [gx·stride - padding, gx·stride - padding + k) (x and y alike), its
  * centre is pixel gx·stride - padding + (k - 1)/2. */
struct CropLevel
{
  float ratio = 0.f;
  int kernel = 0, stride = 0, padding = 0, nx = 0, ny = 0;
};

/** \brief LERF's crop levels of a width x height image. */
std::vector<CropLevel>
cropLevels (int width, int height, int scales, float min_ratio, float max_ratio, float stride_ratio);

/** \brief The grid of one crop level: the average of the dense map (before PAMR) of `view`
  * over each crop's pixels inside the image, L2-normalised, computed from the window cells
  * through the separable weights (the full-resolution map is never formed). */
features::GridImageFeatures::Grid
poolDenseView (const DenseWindows& view, const CropLevel& level);

/** \brief The same pooling over a materialised H x W x C map (pixel-major), not normalised:
  * writes the box sums of channels [0, C) into `sums` (ny·nx x C, accumulated). */
void
poolMapSums (const float* hwc, int height, int width, int channels, const CropLevel& level, float* sums,
             int sums_stride);

/** \brief A dense CLIP map served exactly at any pixel without materialising it: each output
  * pixel is a fixed combination of a few window cells (DenseWindows::pixel); between pixel
  * centres the map is interpolated bilinearly. One scale. */
class DenseMapFeatures : public features::ImageFeatures
{
public:
  DenseMapFeatures (MatrixRM cells, int grid_rows, int grid_cols, int window_cols, AxisWeights rows, AxisWeights cols,
                    float scale);
  /** \brief From a dense forward (before PAMR). */
  explicit DenseMapFeatures (const DenseWindows& view, float scale);
  int dim () const override { return static_cast<int> (cells_.cols ()); }
  const std::vector<float>& scales () const override { return scales_; }
  void lookup (float u, float v, float scale_index, float* out) const override;
  /** \brief Tag "dense_map", then the cells and the per-axis weights. */
  bool serialize (BinaryWriter& out) const override;
  static std::shared_ptr<const DenseMapFeatures> deserialize (BinaryReader& in);
  int width () const { return static_cast<int> (cols_.taps.size ()); }
  int height () const { return static_cast<int> (rows_.taps.size ()); }

private:
  MatrixRM cells_;
  int grid_rows_, grid_cols_, window_cols_;
  AxisWeights rows_, cols_;
  std::vector<float> scales_;
};

/** \brief Parameters of the training-free dense CLIP extractors. */
struct DenseClipExtractorParams
{
  DenseClipParams dense = DenseClipParams::defaults (DenseMethod::Naclip); ///< method and whole-image procedure
  int scales = 7;            ///< pooled crop scales (LERF's); 0 = the dense map itself, one scale
  float min_ratio = 0.05f;   ///< smallest crop (fraction of the image height)
  float max_ratio = 0.5f;    ///< largest crop
  float stride_ratio = 0.5f; ///< crop stride / crop size (LERF)
  int pamr_stride = 4;       ///< with PAMR and scales 0: the refined map is stored at every pamr_stride-th pixel
  int pamr_chunk = 64;       ///< channels refined at a time with PAMR (memory: H·W·chunk floats x 2)

  /** \brief The pipeline's parameters for a method: the original's procedure (window, stride,
    * short side), except that PAMR is off (doc/clip.md: it needs the full-resolution D-channel
    * map and costs more than the budget of 8 forwards per 640 x 480 view). */
  static DenseClipExtractorParams defaults (DenseMethod m);
};

/** \brief The method `--features` / `--dense default` choose with real weights: the best of the
  * originals' published 2D results that fits the CPU budget (NACLIP: VOC21 64.1 mIoU, ADE20K 19.1;
  * doc/clip.md). */
constexpr DenseMethod kDefaultDenseMethod = DenseMethod::Naclip;

/** \brief A training-free dense CLIP method (maskclip, clearclip, sclip, naclip) run as its
  * original does it (clip/dense_clip.h: mmseg resize, sliding windows batched in one pass,
  * overlap averaging, PAMR), with a cheap multi-scale pyramid: scale r is the dense map
  * averaged over LERF's crop of side r·H around each crop centre (the crop a pyramid cell stands
  * for) and renormalised. Without PAMR the pooling runs on the window cells (the map is linear
  * in them); with PAMR the refined map is formed pamr_chunk channels at a time and pooled.
  * scales 0 serves the map itself: exactly (DenseMapFeatures) without PAMR, sampled every
  * pamr_stride pixels with PAMR. The input image is resized by resizeBilinear (the originals
  * use cv2's INTER_LINEAR). */
class DenseClipFeatureExtractor : public ClipFeatureExtractor
{
public:
  DenseClipFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                             DenseClipExtractorParams params = {});
  std::string name () const override { return denseMethodName (params_.dense.method); }
  std::string identity () const override;
  std::vector<float> scales () const override;
  features::ImageFeatures::ConstPtr extract (const io::PosedImageSet& images, std::size_t i) const override;
  /** \brief Pooled scales (GridImageFeatures) or, with scales 0 and no PAMR, nullptr: use
    * extractFeatures. */
  std::shared_ptr<const features::GridImageFeatures> extractImage (const io::ImageRGB8& image) const override;
  /** \brief The features of an image, whatever their representation. */
  features::ImageFeatures::ConstPtr extractFeatures (const io::ImageRGB8& image) const;
  /** \brief The dense forward of an image (resize + runDenseClip). */
  DenseWindows view (const io::ImageRGB8& image) const;
  int forwards (int width, int height) const override;
  features::ImageFeatures::ConstPtr deserialize (BinaryReader& in) const override;
  const DenseClipExtractorParams& params () const { return params_; }

private:
  DenseClipExtractorParams params_;
};

} // namespace clip
} // namespace spnerf
} // namespace pcl
