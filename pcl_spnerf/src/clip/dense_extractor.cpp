/*
 * pcl_spnerf — the training-free dense CLIP feature extractors (pooled multi-scale pyramid,
 * exact lazy maps).
 */
#include <pcl/spnerf/clip/feature_extractor.h>

#include <pcl/spnerf/common/binary_io.h>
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
using Eigen::Index;

namespace
{
/// Pixel range [a, b) of crop g of a level along an axis of n pixels (clipped to the image).
inline void
cropRange (const CropLevel& l, int g, int n, int& a, int& b)
{
  a = std::max (0, g * l.stride - l.padding);
  b = std::min (n, g * l.stride - l.padding + l.kernel);
}

/// Dense (pixels x cells) form of one axis' weights and its box averages for a level.
MatrixRM
axisBoxAverages (const AxisWeights& aw, const CropLevel& l, int ncrops)
{
  const int n = static_cast<int> (aw.taps.size ());
  MatrixRM prefix = MatrixRM::Zero (n + 1, aw.cells);
  for (int p = 0; p < n; ++p) {
    prefix.row (p + 1) = prefix.row (p);
    for (const auto& [k, w] : aw.taps[p])
      prefix (p + 1, k) += w;
  }
  MatrixRM out (ncrops, aw.cells);
  for (int g = 0; g < ncrops; ++g) {
    int a = 0, b = 0;
    cropRange (l, g, n, a, b);
    out.row (g) = (prefix.row (b) - prefix.row (a)) / static_cast<float> (std::max (1, b - a));
  }
  return out;
}

void
normalizeCells (float* data, std::size_t cells, int dim)
{
  for (std::size_t c = 0; c < cells; ++c) {
    float* v = data + c * dim;
    float n = 0.f;
    for (int k = 0; k < dim; ++k)
      n += v[k] * v[k];
    const float s = 1.f / std::max (std::sqrt (n), 1e-12f);
    for (int k = 0; k < dim; ++k)
      v[k] *= s;
  }
}

features::GridImageFeatures::Grid
levelGrid (const CropLevel& l, int dim)
{
  features::GridImageFeatures::Grid g;
  g.width = l.nx;
  g.height = l.ny;
  g.stride = static_cast<float> (l.stride);
  g.origin_x = g.origin_y = (l.kernel - 1) / 2.f - l.padding;
  g.data.assign (static_cast<std::size_t> (l.nx) * l.ny * dim, 0.f);
  return g;
}
} // namespace

features::GridImageFeatures::Grid
poolDenseView (const DenseWindows& v, const CropLevel& l)
{
  const int D = v.dim ();
  features::GridImageFeatures::Grid g = levelGrid (l, D);
  const MatrixRM RY = axisBoxAverages (v.rows, l, l.ny), RX = axisBoxAverages (v.cols, l, l.nx);
  const int gr = v.grid_rows, gc = v.grid_cols;
  MatrixRM T;
  for (int i = 0; i < v.window_rows; ++i)
    for (int j = 0; j < v.window_cols; ++j) {
      // cells of window (i, j) as (rows, cols·D)
      Eigen::Map<const MatrixRM> C (v.cells.data () + v.cellRow (i, j, 0, 0) * D, gr, static_cast<Index> (gc) * D);
      T.noalias () = RY.middleCols (static_cast<Index> (i) * gr, gr) * C;
      const auto RXj = RX.middleCols (static_cast<Index> (j) * gc, gc);
      for (int y = 0; y < l.ny; ++y) {
        Eigen::Map<const MatrixRM> Ty (T.data () + static_cast<Index> (y) * gc * D, gc, D);
        Eigen::Map<MatrixRM> G (g.data.data () + static_cast<std::size_t> (y) * l.nx * D, l.nx, D);
        G.noalias () += RXj * Ty;
      }
    }
  normalizeCells (g.data.data (), static_cast<std::size_t> (l.nx) * l.ny, D);
  return g;
}

void
poolMapSums (const float* hwc, int H, int W, int C, const CropLevel& l, float* sums, int ld)
{
  // rows first: A (ny x W x C) = sums over each crop's rows, then over its columns
  std::vector<float> A (static_cast<std::size_t> (l.ny) * W * C, 0.f);
#pragma omp parallel for schedule(static)
  for (int gy = 0; gy < l.ny; ++gy) {
    int a = 0, b = 0;
    cropRange (l, gy, H, a, b);
    float* dst = A.data () + static_cast<std::size_t> (gy) * W * C;
    for (int y = a; y < b; ++y) {
      const float* src = hwc + static_cast<std::size_t> (y) * W * C;
      for (std::size_t k = 0; k < static_cast<std::size_t> (W) * C; ++k)
        dst[k] += src[k];
    }
  }
  for (int gy = 0; gy < l.ny; ++gy) {
    int ya = 0, yb = 0;
    cropRange (l, gy, H, ya, yb);
    for (int gx = 0; gx < l.nx; ++gx) {
      int xa = 0, xb = 0;
      cropRange (l, gx, W, xa, xb);
      const float inv = 1.f / static_cast<float> (std::max (1, (yb - ya) * (xb - xa)));
      float* o = sums + (static_cast<std::size_t> (gy) * l.nx + gx) * ld;
      for (int x = xa; x < xb; ++x) {
        const float* src = A.data () + (static_cast<std::size_t> (gy) * W + x) * C;
        for (int c = 0; c < C; ++c)
          o[c] += src[c] * inv;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// DenseMapFeatures
// ---------------------------------------------------------------------------------------------
DenseMapFeatures::DenseMapFeatures (MatrixRM cells, int grid_rows, int grid_cols, int window_cols, AxisWeights rows,
                                    AxisWeights cols, float scale)
  : cells_ (std::move (cells)), grid_rows_ (grid_rows), grid_cols_ (grid_cols), window_cols_ (window_cols),
    rows_ (std::move (rows)), cols_ (std::move (cols)), scales_{scale}
{
  if (cells_.cols () < 1 || grid_rows_ < 1 || grid_cols_ < 1 || window_cols_ < 1 || rows_.taps.empty () ||
      cols_.taps.empty () || rows_.cells % grid_rows_ != 0 || cols_.cells != window_cols_ * grid_cols_ ||
      cells_.rows () != static_cast<Index> (rows_.cells) * cols_.cells)
    throw InputError ("DenseMapFeatures", "inconsistent cells and weights");
  for (const auto* aw : {&rows_, &cols_})
    for (const auto& t : aw->taps)
      for (const auto& [k, w] : t)
        if (k < 0 || k >= aw->cells || !std::isfinite (w))
          throw InputError ("DenseMapFeatures", "weight outside the cells");
}

DenseMapFeatures::DenseMapFeatures (const DenseWindows& v, float scale)
  : DenseMapFeatures (v.cells, v.grid_rows, v.grid_cols, v.window_cols, v.rows, v.cols, scale)
{
  if (v.params.pamr)
    throw std::invalid_argument ("DenseMapFeatures: the map with PAMR is not a combination of window cells");
}

void
DenseMapFeatures::lookup (float u, float v, float, float* out) const
{
  const int D = dim ();
  // bilinear between pixel centres: merged row and column weights
  auto axis = [] (const AxisWeights& aw, float t, std::vector<std::pair<int, float>>& w) {
    const int n = static_cast<int> (aw.taps.size ());
    const float x = std::clamp (t, 0.f, static_cast<float> (n - 1));
    const int x0 = std::min (static_cast<int> (x), n - 1), x1 = std::min (x0 + 1, n - 1);
    const float a = x - static_cast<float> (x0);
    w.clear ();
    for (const auto& [k, wt] : aw.taps[x0])
      w.emplace_back (k, (1.f - a) * wt);
    if (a > 0.f)
      for (const auto& [k, wt] : aw.taps[x1]) {
        auto it = std::find_if (w.begin (), w.end (), [k = k] (const auto& e) { return e.first == k; });
        if (it != w.end ())
          it->second += a * wt;
        else
          w.emplace_back (k, a * wt);
      }
  };
  thread_local std::vector<std::pair<int, float>> wr, wc;
  axis (rows_, v, wr);
  axis (cols_, u, wc);
  std::fill (out, out + D, 0.f);
  for (const auto& [ia, a] : wr)
    for (const auto& [jb, b] : wc) {
      const int i = ia / grid_rows_, ra = ia % grid_rows_, j = jb / grid_cols_, cb = jb % grid_cols_;
      const Index row = ((static_cast<Index> (i) * window_cols_ + j) * grid_rows_ + ra) * grid_cols_ + cb;
      const float w = a * b;
      const float* src = cells_.data () + row * D;
      for (int k = 0; k < D; ++k)
        out[k] += w * src[k];
    }
  float n = 0.f;
  for (int k = 0; k < D; ++k)
    n += out[k] * out[k];
  n = std::sqrt (n);
  if (n > 1e-12f)
    for (int k = 0; k < D; ++k)
      out[k] /= n;
}

namespace
{
void
putAxis (BinaryWriter& out, const AxisWeights& aw)
{
  out.put<std::int32_t> (aw.cells);
  out.put<std::uint32_t> (static_cast<std::uint32_t> (aw.taps.size ()));
  for (const auto& t : aw.taps) {
    std::vector<std::int32_t> k;
    std::vector<float> w;
    for (const auto& [a, b] : t) {
      k.push_back (a);
      w.push_back (b);
    }
    out.putVector (k);
    out.putVector (w);
  }
}

AxisWeights
getAxis (BinaryReader& in)
{
  AxisWeights aw;
  aw.cells = in.get<std::int32_t> ();
  const std::uint32_t n = in.get<std::uint32_t> ();
  if (n > (1u << 20))
    in.fail ("dense map axis too long");
  aw.taps.resize (n);
  for (auto& t : aw.taps) {
    const auto k = in.getVector<std::int32_t> (1 << 16);
    const auto w = in.getVector<float> (1 << 16);
    if (k.size () != w.size ())
      in.fail ("inconsistent dense map weights");
    for (std::size_t i = 0; i < k.size (); ++i)
      t.emplace_back (k[i], w[i]);
  }
  return aw;
}
} // namespace

bool
DenseMapFeatures::serialize (BinaryWriter& out) const
{
  out.putString ("dense_map");
  out.put<std::int32_t> (grid_rows_);
  out.put<std::int32_t> (grid_cols_);
  out.put<std::int32_t> (window_cols_);
  out.put<float> (scales_[0]);
  out.put<std::int64_t> (cells_.rows ());
  out.put<std::int64_t> (cells_.cols ());
  out.putArray (cells_.data (), static_cast<std::size_t> (cells_.size ()));
  putAxis (out, rows_);
  putAxis (out, cols_);
  return true;
}

std::shared_ptr<const DenseMapFeatures>
DenseMapFeatures::deserialize (BinaryReader& in)
{
  if (in.getString (64) != "dense_map")
    in.fail ("not dense map features");
  const int gr = in.get<std::int32_t> (), gc = in.get<std::int32_t> (), wc = in.get<std::int32_t> ();
  const float scale = in.get<float> ();
  const std::int64_t r = in.get<std::int64_t> (), c = in.get<std::int64_t> ();
  if (r < 1 || c < 1 || r > (1 << 24) || c > 65536)
    in.fail ("bad dense map size");
  const std::vector<float> data = in.getVector<float> ();
  if (data.size () != static_cast<std::size_t> (r * c))
    in.fail ("dense map size does not match its data");
  MatrixRM cells (r, c);
  std::copy (data.begin (), data.end (), cells.data ());
  AxisWeights rows = getAxis (in), cols = getAxis (in);
  try {
    return std::make_shared<const DenseMapFeatures> (std::move (cells), gr, gc, wc, std::move (rows), std::move (cols),
                                                     scale);
  }
  catch (const InputError& e) {
    in.fail (e.what ());
  }
}

// ---------------------------------------------------------------------------------------------
// DenseClipFeatureExtractor
// ---------------------------------------------------------------------------------------------
DenseClipExtractorParams
DenseClipExtractorParams::defaults (DenseMethod m)
{
  DenseClipExtractorParams p;
  p.dense = DenseClipParams::defaults (m);
  p.dense.pamr = false;
  return p;
}

DenseClipFeatureExtractor::DenseClipFeatureExtractor (std::shared_ptr<const ClipModel> model, std::string model_id,
                                                      DenseClipExtractorParams params)
  : ClipFeatureExtractor (std::move (model), std::move (model_id), "DenseClipFeatureExtractor"), params_ (params)
{
  params_.dense.validate ("config clip.");
  if (params_.scales < 0 || params_.scales > 64)
    throw InputError ("config clip.scales", "must be in [0, 64] (0 = the dense map itself)");
  if (!(params_.min_ratio > 0.f) || params_.max_ratio < params_.min_ratio || params_.max_ratio > 1.f)
    throw InputError ("config clip.min_ratio/max_ratio", "need 0 < min_ratio <= max_ratio <= 1");
  if (!(params_.stride_ratio > 0.f) || params_.stride_ratio > 1.f)
    throw InputError ("config clip.stride_ratio", "must be in (0, 1]");
  if (params_.pamr_stride < 1 || params_.pamr_chunk < 1)
    throw InputError ("config clip.pamr_stride/pamr_chunk", "must be positive");
}

std::string
DenseClipFeatureExtractor::identity () const
{
  std::ostringstream os;
  os << "clip features v2; extractor dense " << params_.dense.describe () << "; model " << model_id_ << " ["
     << model_->config ().describe () << "]; resize bilinear; ";
  if (params_.scales > 0)
    os << "pooled scales " << params_.scales << " ratios " << params_.min_ratio << ".." << params_.max_ratio
       << " stride " << params_.stride_ratio;
  else
    os << "single scale" << (params_.dense.pamr ? "; pamr_stride " + std::to_string (params_.pamr_stride) : "");
  return os.str ();
}

std::vector<float>
DenseClipFeatureExtractor::scales () const
{
  if (params_.scales > 0)
    return features::lerfScales (params_.scales, params_.min_ratio, params_.max_ratio);
  // one scale: the window as a fraction of the resized image's short side
  const int w = params_.dense.window > 0 ? params_.dense.window : params_.dense.short_side;
  return {std::min (1.f, static_cast<float> (w) / static_cast<float> (params_.dense.short_side))};
}

int
DenseClipFeatureExtractor::forwards (int width, int height) const
{
  return denseClipWindows (width, height, params_.dense);
}

DenseWindows
DenseClipFeatureExtractor::view (const io::ImageRGB8& image) const
{
  if (image.width <= 0 || image.height <= 0)
    throw InputError ("image", "empty image");
  int w = 0, h = 0;
  mmsegResizeSize (image.width, image.height, params_.dense.short_side, params_.dense.long_side, w, h);
  const io::ImageRGB8 net = (w == image.width && h == image.height) ? image : resizeBilinear (image, w, h);
  return runDenseClip (*model_, net, image.width, image.height, params_.dense);
}

features::ImageFeatures::ConstPtr
DenseClipFeatureExtractor::extractFeatures (const io::ImageRGB8& image) const
{
  const DenseWindows v = view (image);
  const int D = v.dim ();
  if (!v.params.pamr) {
    if (params_.scales == 0)
      return std::make_shared<const DenseMapFeatures> (v, scales ()[0]);
    std::vector<features::GridImageFeatures::Grid> grids;
    for (const CropLevel& l : cropLevels (image.width, image.height, params_.scales, params_.min_ratio,
                                          params_.max_ratio, params_.stride_ratio))
      grids.push_back (poolDenseView (v, l));
    return std::make_shared<const features::GridImageFeatures> (D, scales (), std::move (grids));
  }
  // PAMR: the refined map, pamr_chunk channels at a time (PAMR is per channel), pooled or sampled.
  const int H = image.height, W = image.width;
  std::vector<CropLevel> levels;
  if (params_.scales > 0)
    levels = cropLevels (W, H, params_.scales, params_.min_ratio, params_.max_ratio, params_.stride_ratio);
  else {
    CropLevel l; // every pamr_stride-th pixel, kernel 1
    l.ratio = scales ()[0];
    l.kernel = 1;
    l.stride = params_.pamr_stride;
    l.padding = 0;
    l.nx = (W - 1) / l.stride + 1;
    l.ny = (H - 1) / l.stride + 1;
    levels.push_back (l);
  }
  std::vector<features::GridImageFeatures::Grid> grids;
  for (const CropLevel& l : levels)
    grids.push_back (levelGrid (l, D));
  for (int c0 = 0; c0 < D; c0 += params_.pamr_chunk) {
    const int nc = std::min (params_.pamr_chunk, D - c0);
    const MatrixRM vals = v.cells.middleCols (c0, nc);
    const std::vector<float> m = v.map (vals);
    for (std::size_t s = 0; s < levels.size (); ++s)
      poolMapSums (m.data (), H, W, nc, levels[s], grids[s].data.data () + c0, D);
  }
  for (std::size_t s = 0; s < levels.size (); ++s)
    normalizeCells (grids[s].data.data (), static_cast<std::size_t> (levels[s].nx) * levels[s].ny, D);
  return std::make_shared<const features::GridImageFeatures> (D, scales (), std::move (grids));
}

std::shared_ptr<const features::GridImageFeatures>
DenseClipFeatureExtractor::extractImage (const io::ImageRGB8& image) const
{
  if (params_.scales == 0 && !params_.dense.pamr)
    throw std::logic_error ("DenseClipFeatureExtractor::extractImage: the single-scale map without PAMR is a "
                            "DenseMapFeatures; use extractFeatures");
  return std::static_pointer_cast<const features::GridImageFeatures> (extractFeatures (image));
}

features::ImageFeatures::ConstPtr
DenseClipFeatureExtractor::extract (const io::PosedImageSet& images, std::size_t i) const
{
  return extractFeatures (images.loadRGB (i));
}

features::ImageFeatures::ConstPtr
DenseClipFeatureExtractor::deserialize (BinaryReader& in) const
{
  if (params_.scales == 0 && !params_.dense.pamr)
    return DenseMapFeatures::deserialize (in);
  return features::GridImageFeatures::deserialize (in);
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
