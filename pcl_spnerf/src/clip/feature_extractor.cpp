/*
 * pcl_spnerf — CLIP feature extractors (dense MaskCLIP-style tiles, LERF crop pyramid).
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

ImageFeatures::ConstPtr
ClipFeatureExtractor::extract (const PosedImageSet& images, std::size_t i) const
{
  return extractImage (images.loadRGB (i));
}

DenseFeatureExtractor::DenseFeatureExtractor (std::shared_ptr<const ClipModel> model,
                                              std::string model_id, DenseExtractorParams params)
  : ClipFeatureExtractor (std::move (model), std::move (model_id), "DenseFeatureExtractor"), params_ (params)
{
  if (params_.short_side < model_->config ().vision.image_size)
    throw InputError ("short_side", "must be at least the model's image size");
  if (params_.tile_overlap < 0 || params_.tile_overlap >= model_->config ().vision.grid ())
    throw InputError ("tile_overlap", "must be in [0, grid size)");
}

std::string
DenseFeatureExtractor::identity () const
{
  std::ostringstream os;
  os << "clip features v1; extractor dense (maskclip value path)"
     << "; model " << model_id_ << " [" << model_->config ().describe () << "]; short_side "
     << params_.short_side << "; tile_overlap " << params_.tile_overlap << "; normalize "
     << params_.normalize;
  return os.str ();
}

namespace
{
/// Resized size, grid size and tile offsets (in cells) along each axis.
struct Layout
{
  int rw = 0, rh = 0, gw = 0, gh = 0;
  std::vector<int> ox, oy;
};

std::vector<int>
offsets (int cells, int tile, int overlap)
{
  if (cells <= tile)
    return {0};
  const int stride = tile - overlap;
  const int n = (cells - tile + stride - 1) / stride + 1;
  std::vector<int> o (n);
  for (int i = 0; i < n; ++i)
    o[i] = static_cast<int> (std::lround (static_cast<double> (i) * (cells - tile) / (n - 1)));
  return o;
}

Layout
layout (int w, int h, int short_side, int patch, int tile_cells, int overlap)
{
  Layout L;
  shortestSideSize (w, h, short_side, L.rw, L.rh);
  L.gw = std::max (tile_cells, L.rw / patch);
  L.gh = std::max (tile_cells, L.rh / patch);
  L.ox = offsets (L.gw, tile_cells, overlap);
  L.oy = offsets (L.gh, tile_cells, overlap);
  return L;
}
} // namespace

std::vector<float>
DenseFeatureExtractor::scales () const
{
  return {static_cast<float> (model_->config ().vision.image_size) / static_cast<float> (params_.short_side)};
}

int
DenseFeatureExtractor::forwards (int width, int height) const
{
  const auto& vc = model_->config ().vision;
  const Layout L = layout (width, height, params_.short_side, vc.patch_size, vc.grid (), params_.tile_overlap);
  return static_cast<int> (L.ox.size () * L.oy.size ());
}

std::shared_ptr<const GridImageFeatures>
DenseFeatureExtractor::extractImage (const ImageRGB8& image) const
{
  if (image.width <= 0 || image.height <= 0)
    throw InputError ("image", "empty image");
  const auto& vc = model_->config ().vision;
  const int S = vc.image_size, p = vc.patch_size, g = vc.grid ();
  const Layout L = layout (image.width, image.height, params_.short_side, p, g, params_.tile_overlap);
  const ImageRGB8 resized = resizeBicubic (image, std::max (L.rw, S), std::max (L.rh, S));
  const int ntiles = static_cast<int> (L.ox.size () * L.oy.size ());
  const std::size_t per = static_cast<std::size_t> (3) * S * S;
  std::vector<float> batch (per * ntiles);
  int t = 0;
  for (int oy : L.oy)
    for (int ox : L.ox)
    {
      ImageRGB8 tile (S, S);
      for (int y = 0; y < S; ++y)
        for (int x = 0; x < S; ++x)
          for (int c = 0; c < 3; ++c)
            tile.at (x, y, c) = resized.at (std::min (ox * p + x, resized.width - 1),
                                            std::min (oy * p + y, resized.height - 1), c);
      toNormalizedCHW (tile, batch.data () + per * t++);
    }
  const MatrixRM f = model_->densePatchFeatures (batch.data (), ntiles);
  const int dim = static_cast<int> (f.cols ());
  GridImageFeatures::Grid out;
  out.width = L.gw;
  out.height = L.gh;
  out.stride = static_cast<float> (p) * image.width / std::max (L.rw, S);
  out.stride_y = static_cast<float> (p) * image.height / std::max (L.rh, S);
  out.origin_x = 0.5f * out.stride - 0.5f;
  out.origin_y = 0.5f * out.stride_y - 0.5f;
  out.data.assign (static_cast<std::size_t> (L.gw) * L.gh * dim, 0.f);
  std::vector<int> count (static_cast<std::size_t> (L.gw) * L.gh, 0);
  t = 0;
  for (int oy : L.oy)
    for (int ox : L.ox)
    {
      for (int i = 0; i < g; ++i)
        for (int j = 0; j < g; ++j)
        {
          const int gi = oy + i, gj = ox + j;
          if (gi >= L.gh || gj >= L.gw)
            continue;
          float* dst = out.data.data () + (static_cast<std::size_t> (gi) * L.gw + gj) * dim;
          const float* src = f.data () + (static_cast<std::size_t> (t) * g * g + i * g + j) * dim;
          for (int k = 0; k < dim; ++k)
            dst[k] += src[k];
          ++count[static_cast<std::size_t> (gi) * L.gw + gj];
        }
      ++t;
    }
  for (std::size_t c = 0; c < count.size (); ++c)
  {
    float* v = out.data.data () + c * dim;
    const float inv = count[c] ? 1.f / static_cast<float> (count[c]) : 0.f;
    float nrm = 0.f;
    for (int k = 0; k < dim; ++k)
    {
      v[k] *= inv;
      nrm += v[k] * v[k];
    }
    if (params_.normalize)
    {
      const float s = 1.f / std::max (std::sqrt (nrm), 1e-12f);
      for (int k = 0; k < dim; ++k)
        v[k] *= s;
    }
  }
  std::vector<GridImageFeatures::Grid> grids;
  grids.push_back (std::move (out));
  return std::make_shared<const GridImageFeatures> (dim, scales (), std::move (grids));
}

// ---------------------------------------------------------------------------------------------
// Pyramid (LERF)
// ---------------------------------------------------------------------------------------------
std::vector<CropLevel>
cropLevels (int width, int height, int scales, float min_ratio, float max_ratio, float stride_ratio)
{
  std::vector<CropLevel> out;
  for (float r : lerfScales (scales, min_ratio, max_ratio))
  {
    CropLevel l;
    l.ratio = r;
    // LERF: stride ratio interpolated from 1 at 0.05 to stride_ratio at 0.15 and above.
    const float sr = l.ratio <= 0.05f ? 1.f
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

PyramidFeatureExtractor::PyramidFeatureExtractor (std::shared_ptr<const ClipModel> model,
                                                  std::string model_id, PyramidExtractorParams params)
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
     << "; model " << model_id_ << " [" << model_->config ().describe () << "]; scales "
     << params_.scales << "; ratios " << params_.min_ratio << ".." << params_.max_ratio
     << "; stride " << params_.stride_ratio << "; resize pillow-bicubic";
  return os.str ();
}

std::vector<float>
PyramidFeatureExtractor::scales () const
{
  return lerfScales (params_.scales, params_.min_ratio, params_.max_ratio);
}

int
PyramidFeatureExtractor::forwards (int width, int height) const
{
  int n = 0;
  for (const auto& l : pyramidLevels (width, height, params_))
    n += l.nx * l.ny;
  return n;
}

std::shared_ptr<const GridImageFeatures>
PyramidFeatureExtractor::extractImage (const ImageRGB8& image) const
{
  if (image.width <= 0 || image.height <= 0)
    throw InputError ("image", "empty image");
  const int S = model_->config ().vision.image_size;
  const int dim = model_->config ().embed_dim;
  const std::size_t per = static_cast<std::size_t> (3) * S * S;
  std::vector<float> ratios;
  std::vector<GridImageFeatures::Grid> grids;
  for (const CropLevel& l : pyramidLevels (image.width, image.height, params_))
  {
    GridImageFeatures::Grid g;
    g.width = l.nx;
    g.height = l.ny;
    g.stride = static_cast<float> (l.stride);
    g.origin_x = g.origin_y = (l.kernel - 1) / 2.f - l.padding;
    g.data.resize (static_cast<std::size_t> (l.nx) * l.ny * dim);
    const int n = l.nx * l.ny;
    std::vector<float> batch;
    for (int b0 = 0; b0 < n; b0 += params_.batch)
    {
      const int m = std::min (params_.batch, n - b0);
      batch.assign (per * m, 0.f);
#pragma omp parallel for schedule(dynamic, 1)
      for (int t = 0; t < m; ++t)
      {
        const int idx = b0 + t, cy = idx / l.nx, cx = idx % l.nx;
        const int sx = cx * l.stride - l.padding, sy = cy * l.stride - l.padding;
        ImageRGB8 crop (l.kernel, l.kernel, 0);
        for (int y = 0; y < l.kernel; ++y)
          for (int x = 0; x < l.kernel; ++x)
          {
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
  return std::make_shared<const GridImageFeatures> (dim, std::move (ratios), std::move (grids));
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
