/*
 * pcl_spnerf — CLIP feature extractors (LERF crop pyramid; the dense family is in dense_extractor.cpp).
 */
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/preprocess.h>

#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/posed_image_set.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace clip
{
ClipFeatureExtractor::ClipFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                                            const char* who)
  : model_ (std::move (model)), model_id_ (std::move (model_id))
{
  if (!model_)
    throw std::invalid_argument (std::string (who) + ": no model");
}

features::ImageFeatures::ConstPtr
ClipFeatureExtractor::extract (const io::PosedImageSet& images, std::size_t i) const
{
  return extractImage (images.loadRGB (i));
}

// ---------------------------------------------------------------------------------------------
// Pyramid (LERF)
// ---------------------------------------------------------------------------------------------
std::vector<CropLevel>
cropLevels (int width, int height, int scales, float min_ratio, float max_ratio, float stride_ratio)
{
  std::vector<CropLevel> out;
  for (float r : features::lerfScales (scales, min_ratio, max_ratio)) {
    CropLevel l;
    l.ratio = r;
    // LERF: stride ratio interpolated from 1 at 0.05 to stride_ratio at 0.15 and above.
    const float sr = l.ratio <= 0.05f   ? 1.f
                     : l.ratio >= 0.15f ? stride_ratio
                                        : 1.f + (stride_ratio - 1.f) * (l.ratio - 0.05f) / 0.1f;
    l.kernel = std::max (1, static_cast<int> (height * l.ratio));
    l.stride = std::max (1, static_cast<int> (l.kernel * sr));
    l.padding = l.kernel / 2;
    l.nx = (width + 2 * l.padding - l.kernel) / l.stride + 1;
    l.ny = (height + 2 * l.padding - l.kernel) / l.stride + 1;
    out.push_back (l);
  }
  return out;
}

namespace
{
std::vector<CropLevel>
pyramidLevels (int width, int height, const PyramidExtractorParams& p)
{
  return cropLevels (width, height, p.scales, p.min_ratio, p.max_ratio, p.stride_ratio);
}
} // namespace

PyramidFeatureExtractor::PyramidFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                                                  PyramidExtractorParams params)
  : ClipFeatureExtractor (std::move (model), std::move (model_id), "PyramidFeatureExtractor"), params_ (params)
{
  if (params_.scales < 1 || params_.scales > 64)
    throw InputError ("scales", "must be in [1, 64]");
  if (!(params_.min_ratio > 0.f) || params_.max_ratio < params_.min_ratio || params_.max_ratio > 1.f)
    throw InputError ("min_ratio/max_ratio", "need 0 < min_ratio <= max_ratio <= 1");
  if (!(params_.stride_ratio > 0.f) || params_.stride_ratio > 1.f)
    throw InputError ("stride_ratio", "must be in (0, 1]");
  if (params_.batch < 1)
    throw InputError ("batch", "must be positive");
}

std::string
PyramidFeatureExtractor::identity () const
{
  std::ostringstream os;
  os << "clip features v1; extractor pyramid (lerf)"
     << "; model " << model_id_ << " [" << model_->config ().describe () << "]; scales " << params_.scales
     << "; ratios " << params_.min_ratio << ".." << params_.max_ratio << "; stride " << params_.stride_ratio
     << "; resize pillow-bicubic";
  return os.str ();
}

std::vector<float>
PyramidFeatureExtractor::scales () const
{
  return features::lerfScales (params_.scales, params_.min_ratio, params_.max_ratio);
}

int
PyramidFeatureExtractor::forwards (int width, int height) const
{
  int n = 0;
  for (const auto& l : pyramidLevels (width, height, params_))
    n += l.nx * l.ny;
  return n;
}

std::shared_ptr<const features::GridImageFeatures>
PyramidFeatureExtractor::extractImage (const io::ImageRGB8& image) const
{
  if (image.width <= 0 || image.height <= 0)
    throw InputError ("image", "empty image");
  const int S = model_->config ().vision.image_size;
  const int dim = model_->config ().embed_dim;
  const std::size_t per = static_cast<std::size_t> (3) * S * S;
  std::vector<float> ratios;
  std::vector<features::GridImageFeatures::Grid> grids;
  for (const CropLevel& l : pyramidLevels (image.width, image.height, params_)) {
    features::GridImageFeatures::Grid g;
    g.width = l.nx;
    g.height = l.ny;
    g.stride = static_cast<float> (l.stride);
    g.origin_x = g.origin_y = (l.kernel - 1) / 2.f - l.padding;
    g.data.resize (static_cast<std::size_t> (l.nx) * l.ny * dim);
    const int n = l.nx * l.ny;
    std::vector<float> batch;
    for (int b0 = 0; b0 < n; b0 += params_.batch) {
      const int m = std::min (params_.batch, n - b0);
      batch.assign (per * m, 0.f);
#pragma omp parallel for schedule(dynamic, 1)
      for (int t = 0; t < m; ++t) {
        const int idx = b0 + t, cy = idx / l.nx, cx = idx % l.nx;
        const int sx = cx * l.stride - l.padding, sy = cy * l.stride - l.padding;
        io::ImageRGB8 crop (l.kernel, l.kernel, 0);
        for (int y = 0; y < l.kernel; ++y)
          for (int x = 0; x < l.kernel; ++x) {
            const int ix = sx + x, iy = sy + y;
            if (ix >= 0 && iy >= 0 && ix < image.width && iy < image.height)
              for (int c = 0; c < 3; ++c)
                crop.at (x, y, c) = image.at (ix, iy, c);
          }
        toNormalizedCHW (resizeBicubic (crop, S, S), batch.data () + per * t);
      }
      const MatrixRM f = normalizeRows (model_->encodeImage (batch.data (), m));
      std::copy (f.data (), f.data () + f.size (), g.data.begin () + static_cast<std::ptrdiff_t> (b0) * dim);
    }
    ratios.push_back (l.ratio);
    grids.push_back (std::move (g));
  }
  return std::make_shared<const features::GridImageFeatures> (dim, std::move (ratios), std::move (grids));
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
