/*
 * pcl_spnerf — whole-image inference of the training-free dense CLIP methods.
 */
#include <pcl/spnerf/clip/dense_clip.h>

#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace clip
{
using Eigen::Index;

DenseClipParams
DenseClipParams::defaults (DenseMethod m)
{
  DenseClipParams p;
  p.method = m;
  if (m == DenseMethod::MaskClip || m == DenseMethod::ClearClip) {
    p.short_side = 448;
    p.window = 448;
    p.stride = 224;
    p.pamr = false;
  }
  else {
    p.short_side = 336;
    p.window = 224;
    p.stride = 112;
    p.pamr = m == DenseMethod::Naclip;
  }
  return p;
}

void
DenseClipParams::validate (const std::string& prefix) const
{
  if (short_side < 16 || short_side > 8192)
    throw InputError (prefix + "short-side", "must be in [16, 8192], got " + std::to_string (short_side));
  if (long_side < short_side)
    throw InputError (prefix + "long-side", "must be at least the short side");
  if (window < 0 || (window > 0 && window < 16))
    throw InputError (prefix + "window",
                      "must be 0 (one pass over the whole image) or at least 16, got " + std::to_string (window));
  if (window > 0 && (stride < 1 || stride > window))
    throw InputError (prefix + "stride",
                      "must be in [1, window] (" + std::to_string (window) + "), got " + std::to_string (stride));
  if (pamr && (pamr_steps < 1 || pamr_dilations.empty ()))
    throw InputError (prefix + "pamr", "needs at least one step and one dilation");
  for (int d : pamr_dilations)
    if (d < 1)
      throw InputError (prefix + "pamr", "dilations must be positive");
  if (method == DenseMethod::Naclip && !(gaussian_std > 0.f))
    throw InputError (prefix + "gaussian-std", "must be positive");
}

std::string
DenseClipParams::describe () const
{
  std::ostringstream os;
  os << denseMethodName (method) << " short_side " << short_side << " long_side " << long_side << " window " << window
     << " stride " << stride << " pamr ";
  if (pamr) {
    os << pamr_steps << "x(";
    for (std::size_t i = 0; i < pamr_dilations.size (); ++i)
      os << (i ? "," : "") << pamr_dilations[i];
    os << ")";
  }
  else
    os << "off";
  if (method == DenseMethod::Naclip)
    os << " std " << gaussian_std;
  return os.str ();
}

void
mmsegResizeSize (int width, int height, int short_side, int long_side, int& out_width, int& out_height)
{
  const double f = std::min (static_cast<double> (long_side) / std::max (width, height),
                             static_cast<double> (short_side) / std::min (width, height));
  out_width = static_cast<int> (width * f + 0.5);
  out_height = static_cast<int> (height * f + 0.5);
}

std::vector<LinearTap>
bilinearTaps (int n_in, int n_out)
{
  std::vector<LinearTap> t (n_out);
  const float scale = static_cast<float> (n_in) / static_cast<float> (n_out);
  for (int i = 0; i < n_out; ++i) {
    float src = scale * (static_cast<float> (i) + 0.5f) - 0.5f;
    if (src < 0.f)
      src = 0.f;
    LinearTap& k = t[i];
    k.i0 = std::min (static_cast<int> (src), n_in - 1);
    k.i1 = k.i0 + (k.i0 < n_in - 1 ? 1 : 0);
    k.w1 = src - static_cast<float> (k.i0);
    k.w0 = 1.f - k.w1;
  }
  return t;
}

io::ImageRGB8
resizeBilinear (const io::ImageRGB8& in, int out_width, int out_height)
{
  if (in.width <= 0 || in.height <= 0 || out_width <= 0 || out_height <= 0)
    throw InputError ("image", "cannot resize an empty image");
  const auto tx = bilinearTaps (in.width, out_width), ty = bilinearTaps (in.height, out_height);
  io::ImageRGB8 out (out_width, out_height);
  for (int y = 0; y < out_height; ++y)
    for (int x = 0; x < out_width; ++x)
      for (int c = 0; c < 3; ++c) {
        const LinearTap &a = ty[y], &b = tx[x];
        const float v = a.w0 * (b.w0 * in.at (b.i0, a.i0, c) + b.w1 * in.at (b.i1, a.i0, c)) +
                        a.w1 * (b.w0 * in.at (b.i0, a.i1, c) + b.w1 * in.at (b.i1, a.i1, c));
        out.at (x, y, c) = static_cast<std::uint8_t> (std::clamp (std::lround (v), 0l, 255l));
      }
  return out;
}

void
toMmsegCHW (const io::ImageRGB8& img, float* chw)
{
  const std::size_t n = img.pixels ();
  for (int c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < n; ++i)
      chw[c * n + i] = (static_cast<float> (img.data[i * 3 + c]) - kMmsegMean[c]) / kMmsegStd[c];
}

std::vector<std::array<int, 4>>
slideWindows (int H, int W, int window, int stride)
{
  if (window <= 0)
    return {{0, H, 0, W}};
  const int hg = std::max (H - window + stride - 1, 0) / stride + 1;
  const int wg = std::max (W - window + stride - 1, 0) / stride + 1;
  std::vector<std::array<int, 4>> out;
  for (int i = 0; i < hg; ++i)
    for (int j = 0; j < wg; ++j) {
      const int y2 = std::min (i * stride + window, H), x2 = std::min (j * stride + window, W);
      out.push_back ({std::max (y2 - window, 0), y2, std::max (x2 - window, 0), x2});
    }
  return out;
}

std::vector<float>
resizeMapBilinear (const float* in, int C, int H, int W, int oh, int ow)
{
  const auto tx = bilinearTaps (W, ow), ty = bilinearTaps (H, oh);
  std::vector<float> out (static_cast<std::size_t> (C) * oh * ow);
  for (int c = 0; c < C; ++c) {
    const float* src = in + static_cast<std::size_t> (c) * H * W;
    float* dst = out.data () + static_cast<std::size_t> (c) * oh * ow;
    for (int y = 0; y < oh; ++y) {
      const LinearTap& a = ty[y];
      const float* r0 = src + static_cast<std::size_t> (a.i0) * W;
      const float* r1 = src + static_cast<std::size_t> (a.i1) * W;
      for (int x = 0; x < ow; ++x) {
        // v0 + w1·(v1 - v0), not w0·v0 + w1·v1: equal taps give that value exactly (see the header)
        const LinearTap& b = tx[x];
        const float t0 = r0[b.i0] + b.w1 * (r0[b.i1] - r0[b.i0]);
        const float t1 = r1[b.i0] + b.w1 * (r1[b.i1] - r1[b.i0]);
        dst[static_cast<std::size_t> (y) * ow + x] = t0 + a.w1 * (t1 - t0);
      }
    }
  }
  return out;
}

void
pamr (const float* guide, float* map, int C, int H, int W, int steps, const std::vector<int>& dilations)
{
  static const int kOff[8][2] = {{-1, -1}, {-1, 0}, {-1, 1}, {0, -1}, {0, 1}, {1, -1}, {1, 0}, {1, 1}};
  const int nd = static_cast<int> (dilations.size ()), K = 8 * nd;
  const std::size_t N = static_cast<std::size_t> (H) * W;
  std::vector<int> nbr (N * K);
  std::vector<float> wts (N * K);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    std::vector<float> logit (K), vals (9 * nd);
    for (int x = 0; x < W; ++x) {
      const std::size_t p = static_cast<std::size_t> (y) * W + x;
      for (int d = 0; d < nd; ++d)
        for (int k = 0; k < 8; ++k) {
          const int yy = std::clamp (y + kOff[k][0] * dilations[d], 0, H - 1);
          const int xx = std::clamp (x + kOff[k][1] * dilations[d], 0, W - 1);
          nbr[p * K + d * 8 + k] = yy * W + xx;
        }
      std::fill (logit.begin (), logit.end (), 0.f);
      for (int c = 0; c < 3; ++c) {
        const float* g = guide + static_cast<std::size_t> (c) * N;
        // unbiased std over the 3 x 3 window (centre included) of every dilation
        int m = 0;
        for (int d = 0; d < nd; ++d) {
          vals[m++] = g[p];
          for (int k = 0; k < 8; ++k)
            vals[m++] = g[nbr[p * K + d * 8 + k]];
        }
        float mean = 0.f;
        for (int i = 0; i < m; ++i)
          mean += vals[i];
        mean /= static_cast<float> (m);
        float var = 0.f;
        for (int i = 0; i < m; ++i)
          var += (vals[i] - mean) * (vals[i] - mean);
        const float sd = std::sqrt (var / static_cast<float> (m - 1));
        const float den = 1e-8f + 0.1f * sd;
        for (int k = 0; k < K; ++k)
          logit[k] += -std::fabs (g[p] - g[nbr[p * K + k]]) / den;
      }
      float mx = -1e30f;
      for (int k = 0; k < K; ++k)
        mx = std::max (mx, logit[k] / 3.f);
      float s = 0.f;
      for (int k = 0; k < K; ++k)
        s += (wts[p * K + k] = std::exp (logit[k] / 3.f - mx));
      for (int k = 0; k < K; ++k)
        wts[p * K + k] /= s;
    }
  }
  std::vector<float> next (N * static_cast<std::size_t> (C));
  float* cur = map;
  float* nxt = next.data ();
  for (int it = 0; it < steps; ++it) {
#pragma omp parallel for schedule(static)
    for (long long p = 0; p < static_cast<long long> (N); ++p) {
      float* o = nxt + p * C;
      std::fill (o, o + C, 0.f);
      for (int k = 0; k < K; ++k) {
        const float w = wts[p * K + k];
        const float* src = cur + static_cast<std::size_t> (nbr[p * K + k]) * C;
        for (int c = 0; c < C; ++c)
          o[c] += w * src[c];
      }
    }
    std::swap (cur, nxt);
  }
  if (cur != map)
    std::copy (cur, cur + N * C, map);
}

namespace
{
/// Weights of one axis: windows starting at `starts`, each `win` wide, whose `grid` cells are
/// bilinearly resized to `up` (>= win; the first win samples are the window), averaged over the
/// overlaps of the `net` samples, then resized to `out`.
AxisWeights
axisWeights (int net, int out, int win, int up, int grid, const std::vector<int>& starts)
{
  const int nw = static_cast<int> (starts.size ());
  AxisWeights aw;
  aw.cells = nw * grid;
  Eigen::MatrixXf canvas = Eigen::MatrixXf::Zero (net, aw.cells);
  std::vector<int> count (net, 0);
  const auto up_taps = bilinearTaps (grid, up);
  for (int i = 0; i < nw; ++i)
    for (int y = 0; y < win; ++y) {
      const LinearTap& t = up_taps[y];
      canvas (starts[i] + y, i * grid + t.i0) += t.w0;
      canvas (starts[i] + y, i * grid + t.i1) += t.w1;
      ++count[starts[i] + y];
    }
  for (int y = 0; y < net; ++y)
    if (count[y] > 0)
      canvas.row (y) /= static_cast<float> (count[y]);
  const auto out_taps = bilinearTaps (net, out);
  aw.taps.resize (out);
  for (int r = 0; r < out; ++r) {
    const LinearTap& t = out_taps[r];
    const Eigen::VectorXf row = t.w0 * canvas.row (t.i0).transpose () + t.w1 * canvas.row (t.i1).transpose ();
    for (int k = 0; k < aw.cells; ++k)
      if (row[k] != 0.f)
        aw.taps[r].emplace_back (k, row[k]);
  }
  return aw;
}
} // namespace

void
DenseWindows::pixel (const MatrixRM& values, int row, int col, float* out) const
{
  const Index C = values.cols ();
  std::fill (out, out + C, 0.f);
  for (const auto& [ia, wr] : rows.taps[row])
    for (const auto& [jb, wc] : cols.taps[col]) {
      const float w = wr * wc;
      const float* v = values.data () + cellRow (ia / grid_rows, jb / grid_cols, ia % grid_rows, jb % grid_cols) * C;
      for (Index c = 0; c < C; ++c)
        out[c] += w * v[c];
    }
}

std::vector<float>
DenseWindows::map (const MatrixRM& values) const
{
  const Index C = values.cols ();
  std::vector<float> out (static_cast<std::size_t> (out_height) * out_width * C, 0.f);
#pragma omp parallel
  {
    MatrixRM acc (cols.cells, C);
#pragma omp for schedule(static)
    for (int r = 0; r < out_height; ++r) {
      acc.setZero ();
      for (const auto& [ia, wr] : rows.taps[r]) {
        const int i = ia / grid_rows, a = ia % grid_rows;
        for (int j = 0; j < window_cols; ++j)
          acc.middleRows (static_cast<Index> (j) * grid_cols, grid_cols) +=
              wr * values.middleRows (cellRow (i, j, a, 0), grid_cols);
      }
      for (int c = 0; c < out_width; ++c) {
        float* o = out.data () + (static_cast<std::size_t> (r) * out_width + c) * C;
        for (const auto& [jb, wc] : cols.taps[c]) {
          const float* v = acc.data () + static_cast<Index> (jb) * C;
          for (Index k = 0; k < C; ++k)
            o[k] += wc * v[k];
        }
      }
    }
  }
  if (params.pamr)
    pamr (guide.data (), out.data (), static_cast<int> (C), out_height, out_width, params.pamr_steps,
          params.pamr_dilations);
  return out;
}

int
denseClipWindows (int width, int height, const DenseClipParams& params)
{
  int w = 0, h = 0;
  mmsegResizeSize (width, height, params.short_side, params.long_side, w, h);
  return static_cast<int> (slideWindows (h, w, params.window, params.stride).size ());
}

DenseWindows
runDenseClip (const ClipModel& model, const io::ImageRGB8& net, int out_width, int out_height,
              const DenseClipParams& params)
{
  params.validate ();
  const int H = net.height, W = net.width, p = model.config ().vision.patch_size;
  if (H < p || W < p)
    throw InputError ("image", "the network input (" + std::to_string (W) + " x " + std::to_string (H) +
                                   ") is smaller than one patch");
  if (params.window > std::min (H, W))
    throw InputError ("window", std::to_string (params.window) + " is larger than the network input (" +
                                    std::to_string (W) + " x " + std::to_string (H) + ")");
  if (out_width < 1 || out_height < 1)
    throw InputError ("image", "empty output size");
  DenseWindows dw;
  dw.params = params;
  dw.net_width = W;
  dw.net_height = H;
  dw.out_width = out_width;
  dw.out_height = out_height;
  dw.windows = slideWindows (H, W, params.window, params.stride);
  const int wh = dw.windows[0][1] - dw.windows[0][0], ww = dw.windows[0][3] - dw.windows[0][2];
  // ClearCLIP (maskclip, clearclip) zero-pads a window to a multiple of the patch and crops the
  // upsampled logits; NACLIP and SCLIP drop the remainder (stride-16 conv) and stretch the grid.
  const bool pad = params.method == DenseMethod::MaskClip || params.method == DenseMethod::ClearClip;
  const int ph = pad ? (wh + p - 1) / p * p : wh, pw = pad ? (ww + p - 1) / p * p : ww;
  dw.grid_rows = ph / p;
  dw.grid_cols = pw / p;
  dw.window_cols = 0;
  for (const auto& w : dw.windows)
    dw.window_cols += w[0] == dw.windows[0][0];
  dw.window_rows = static_cast<int> (dw.windows.size ()) / dw.window_cols;

  std::vector<float> chw (static_cast<std::size_t> (3) * H * W);
  toMmsegCHW (net, chw.data ());
  const int n = static_cast<int> (dw.windows.size ());
  const std::size_t per = static_cast<std::size_t> (3) * ph * pw;
  std::vector<float> batch (per * n, 0.f);
  for (int t = 0; t < n; ++t) {
    const auto& w = dw.windows[t];
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < wh; ++y)
        std::copy_n (chw.data () + (static_cast<std::size_t> (c) * H + w[0] + y) * W + w[2], ww,
                     batch.data () + per * t + (static_cast<std::size_t> (c) * ph + y) * pw);
  }
  const MatrixRM tok = model.denseTokens (batch.data (), n, ph, pw, params.method, params.gaussian_std);
  batch.clear ();
  batch.shrink_to_fit ();
  const Index P = static_cast<Index> (dw.grid_rows) * dw.grid_cols, D = tok.cols ();
  dw.cells.resize (n * P, D);
  for (int t = 0; t < n; ++t)
    for (Index k = 0; k < P; ++k) {
      const auto src = tok.row (t * (P + 1) + 1 + k);
      const float nrm = src.norm ();
      dw.cells.row (t * P + k) = src * (nrm > 0.f ? 1.f / nrm : 0.f);
    }
  std::vector<int> ys, xs;
  for (int i = 0; i < dw.window_rows; ++i)
    ys.push_back (dw.windows[static_cast<std::size_t> (i) * dw.window_cols][0]);
  for (int j = 0; j < dw.window_cols; ++j)
    xs.push_back (dw.windows[j][2]);
  dw.rows = axisWeights (H, out_height, wh, ph, dw.grid_rows, ys);
  dw.cols = axisWeights (W, out_width, ww, pw, dw.grid_cols, xs);
  if (params.pamr)
    dw.guide = resizeMapBilinear (chw.data (), 3, H, W, out_height, out_width);
  return dw;
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
