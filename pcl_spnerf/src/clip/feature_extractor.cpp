/*
 * pcl_spnerf — CLIP feature extractors and their cache.
 */
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/preprocess.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/npy.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
std::uint64_t
fnv1a (const std::string& s)
{
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s)
  {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}
} // namespace

void
FeatureGrid::lookup (float x, float y, float* out) const
{
  const float u = std::clamp ((x - x0) / step_x, 0.f, static_cast<float> (grid_w - 1));
  const float v = std::clamp ((y - y0) / step_y, 0.f, static_cast<float> (grid_h - 1));
  const int j0 = std::min (static_cast<int> (u), grid_w - 1), i0 = std::min (static_cast<int> (v), grid_h - 1);
  const int j1 = std::min (j0 + 1, grid_w - 1), i1 = std::min (i0 + 1, grid_h - 1);
  const float fu = u - j0, fv = v - i0;
  const float w00 = (1 - fu) * (1 - fv), w01 = fu * (1 - fv), w10 = (1 - fu) * fv, w11 = fu * fv;
  const float *a = cell (i0, j0), *b = cell (i0, j1), *c = cell (i1, j0), *d = cell (i1, j1);
  for (int k = 0; k < dim; ++k)
    out[k] = w00 * a[k] + w01 * b[k] + w10 * c[k] + w11 * d[k];
}

void
ImageFeatures::lookup (float x, float y, float scale, float* out) const
{
  if (levels.empty ())
    return;
  if (levels.size () == 1 || scales.size () != levels.size ())
  {
    levels[0].lookup (x, y, out);
    return;
  }
  std::size_t i = 0;
  while (i + 2 < scales.size () && scale > scales[i + 1])
    ++i;
  const float t = std::clamp ((scale - scales[i]) / (scales[i + 1] - scales[i]), 0.f, 1.f);
  const int d = dim ();
  std::vector<float> a (d), b (d);
  levels[i].lookup (x, y, a.data ());
  levels[i + 1].lookup (x, y, b.data ());
  for (int k = 0; k < d; ++k)
    out[k] = (1 - t) * a[k] + t * b[k];
}

ImageFeatures
FeatureExtractor::extractCached (const ImageRGB8& image, const std::string& image_id,
                                 const std::string& cache_dir) const
{
  const std::string key = cacheKey ();
  char hex[17];
  std::snprintf (hex, sizeof (hex), "%016llx", static_cast<unsigned long long> (fnv1a (key + "\n" + image_id)));
  const std::string base = cache_dir + "/" + name () + "_" + hex;
  const std::string npy = base + ".npy", meta = base + ".json";
  if (isRegularFile (npy) && isRegularFile (meta))
  {
    try
    {
      const auto j = nlohmann::json::parse (readFile (meta));
      if (j.at ("version").get<int> () == kFeatureCacheVersion && j.at ("key") == key &&
          j.at ("image") == image_id)
      {
        const NpyArray a = readNpy (npy);
        ImageFeatures f;
        f.scales = j.at ("scales").get<std::vector<float>> ();
        const int dim = j.at ("dim").get<int> ();
        std::size_t cells = 0;
        for (const auto& l : j.at ("levels"))
        {
          FeatureGrid g;
          g.grid_w = l.at ("grid_w").get<int> ();
          g.grid_h = l.at ("grid_h").get<int> ();
          g.dim = dim;
          g.x0 = l.at ("x0").get<float> ();
          g.y0 = l.at ("y0").get<float> ();
          g.step_x = l.at ("step_x").get<float> ();
          g.step_y = l.at ("step_y").get<float> ();
          cells += static_cast<std::size_t> (g.grid_w) * g.grid_h;
          f.levels.push_back (std::move (g));
        }
        if (a.dtype == NpyDtype::Float32 &&
            a.shape == std::vector<std::int64_t>{static_cast<std::int64_t> (cells), dim})
        {
          const float* p = a.data<float> ();
          for (auto& g : f.levels)
          {
            const std::size_t n = static_cast<std::size_t> (g.grid_w) * g.grid_h * dim;
            g.data.assign (p, p + n);
            p += n;
          }
          return f;
        }
      }
    }
    catch (const std::exception&)
    {
      // unreadable or stale cache entry: recompute below
    }
  }
  ImageFeatures f = extract (image);
  std::vector<float> all;
  nlohmann::json levels = nlohmann::json::array ();
  for (const auto& g : f.levels)
  {
    all.insert (all.end (), g.data.begin (), g.data.end ());
    levels.push_back ({{"grid_w", g.grid_w}, {"grid_h", g.grid_h}, {"x0", g.x0}, {"y0", g.y0},
                       {"step_x", g.step_x}, {"step_y", g.step_y}});
  }
  const std::int64_t dim = f.dim ();
  writeNpy (npy, {dim ? static_cast<std::int64_t> (all.size ()) / dim : 0, dim}, all.data ());
  const nlohmann::json j = {{"version", kFeatureCacheVersion}, {"key", key}, {"image", image_id},
                            {"extractor", name ()}, {"dim", dim}, {"scales", f.scales},
                            {"levels", levels}};
  writeTextFileAtomic (meta, j.dump (1));
  return f;
}

DenseFeatureExtractor::DenseFeatureExtractor (std::shared_ptr<const ClipModel> model,
                                              std::string model_id, DenseExtractorParams params)
  : model_ (std::move (model)), model_id_ (std::move (model_id)), params_ (params)
{
  if (!model_)
    throw std::invalid_argument ("DenseFeatureExtractor: no model");
  if (params_.short_side < model_->config ().vision.image_size)
    throw InputError ("short_side", "must be at least the model's image size");
  if (params_.tile_overlap < 0 || params_.tile_overlap >= model_->config ().vision.grid ())
    throw InputError ("tile_overlap", "must be in [0, grid size)");
}

std::string
DenseFeatureExtractor::cacheKey () const
{
  std::ostringstream os;
  os << "pcl_spnerf clip features v" << kFeatureCacheVersion << "; extractor dense (maskclip value path)"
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

int
DenseFeatureExtractor::forwards (int width, int height) const
{
  const auto& vc = model_->config ().vision;
  const Layout L = layout (width, height, params_.short_side, vc.patch_size, vc.grid (), params_.tile_overlap);
  return static_cast<int> (L.ox.size () * L.oy.size ());
}

ImageFeatures
DenseFeatureExtractor::extract (const ImageRGB8& image) const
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
  FeatureGrid out;
  out.grid_w = L.gw;
  out.grid_h = L.gh;
  out.dim = static_cast<int> (f.cols ());
  out.step_x = static_cast<float> (p) * image.width / std::max (L.rw, S);
  out.step_y = static_cast<float> (p) * image.height / std::max (L.rh, S);
  out.x0 = 0.5f * out.step_x - 0.5f;
  out.y0 = 0.5f * out.step_y - 0.5f;
  out.data.assign (static_cast<std::size_t> (L.gw) * L.gh * out.dim, 0.f);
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
          float* dst = out.data.data () + (static_cast<std::size_t> (gi) * L.gw + gj) * out.dim;
          const float* src = f.data () + (static_cast<std::size_t> (t) * g * g + i * g + j) * out.dim;
          for (int k = 0; k < out.dim; ++k)
            dst[k] += src[k];
          ++count[static_cast<std::size_t> (gi) * L.gw + gj];
        }
      ++t;
    }
  for (std::size_t c = 0; c < count.size (); ++c)
  {
    float* v = out.data.data () + c * out.dim;
    const float inv = count[c] ? 1.f / static_cast<float> (count[c]) : 0.f;
    float nrm = 0.f;
    for (int k = 0; k < out.dim; ++k)
    {
      v[k] *= inv;
      nrm += v[k] * v[k];
    }
    if (params_.normalize)
    {
      const float s = 1.f / std::max (std::sqrt (nrm), 1e-12f);
      for (int k = 0; k < out.dim; ++k)
        v[k] *= s;
    }
  }
  ImageFeatures res;
  res.levels.push_back (std::move (out));
  return res;
}

// ---------------------------------------------------------------------------------------------
// Pyramid (LERF)
// ---------------------------------------------------------------------------------------------
namespace
{
struct Level
{
  float ratio = 0.f;
  int kernel = 0, stride = 0, padding = 0, nx = 0, ny = 0;
};

std::vector<Level>
pyramidLevels (int width, int height, const PyramidExtractorParams& p)
{
  std::vector<Level> out;
  for (int s = 0; s < p.scales; ++s)
  {
    Level l;
    const double r = p.scales == 1 || s == 0 ? p.min_ratio
                     : s == p.scales - 1         ? p.max_ratio
                                                 : p.min_ratio + (static_cast<double> (p.max_ratio) - p.min_ratio) * s / (p.scales - 1);
    l.ratio = static_cast<float> (r);
    // LERF: stride ratio interpolated from 1 at 0.05 to stride_ratio at 0.15 and above.
    const float sr = l.ratio <= 0.05f ? 1.f
                     : l.ratio >= 0.15f ? p.stride_ratio
                                        : 1.f + (p.stride_ratio - 1.f) * (l.ratio - 0.05f) / 0.1f;
    l.kernel = std::max (1, static_cast<int> (height * l.ratio));
    l.stride = std::max (1, static_cast<int> (l.kernel * sr));
    l.padding = l.kernel / 2;
    l.nx = (width + 2 * l.padding - l.kernel) / l.stride + 1;
    l.ny = (height + 2 * l.padding - l.kernel) / l.stride + 1;
    out.push_back (l);
  }
  return out;
}
} // namespace

PyramidFeatureExtractor::PyramidFeatureExtractor (std::shared_ptr<const ClipModel> model,
                                                  std::string model_id, PyramidExtractorParams params)
  : model_ (std::move (model)), model_id_ (std::move (model_id)), params_ (params)
{
  if (!model_)
    throw std::invalid_argument ("PyramidFeatureExtractor: no model");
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
PyramidFeatureExtractor::cacheKey () const
{
  std::ostringstream os;
  os << "pcl_spnerf clip features v" << kFeatureCacheVersion << "; extractor pyramid (lerf)"
     << "; model " << model_id_ << " [" << model_->config ().describe () << "]; scales "
     << params_.scales << "; ratios " << params_.min_ratio << ".." << params_.max_ratio
     << "; stride " << params_.stride_ratio << "; resize pillow-bicubic";
  return os.str ();
}

int
PyramidFeatureExtractor::forwards (int width, int height) const
{
  int n = 0;
  for (const auto& l : pyramidLevels (width, height, params_))
    n += l.nx * l.ny;
  return n;
}

ImageFeatures
PyramidFeatureExtractor::extract (const ImageRGB8& image) const
{
  if (image.width <= 0 || image.height <= 0)
    throw InputError ("image", "empty image");
  const int S = model_->config ().vision.image_size;
  const std::size_t per = static_cast<std::size_t> (3) * S * S;
  ImageFeatures res;
  for (const Level& l : pyramidLevels (image.width, image.height, params_))
  {
    FeatureGrid g;
    g.grid_w = l.nx;
    g.grid_h = l.ny;
    g.dim = model_->config ().embed_dim;
    g.step_x = g.step_y = static_cast<float> (l.stride);
    g.x0 = g.y0 = (l.kernel - 1) / 2.f - l.padding;
    g.data.resize (static_cast<std::size_t> (l.nx) * l.ny * g.dim);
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
      std::copy (f.data (), f.data () + f.size (), g.data.begin () + static_cast<std::ptrdiff_t> (b0) * g.dim);
    }
    res.scales.push_back (l.ratio);
    res.levels.push_back (std::move (g));
  }
  return res;
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
