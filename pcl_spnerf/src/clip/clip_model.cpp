/*
 * pcl_spnerf — OpenCLIP forward passes.
 */
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/safetensors.h>

#include <pcl/spnerf/common/error.h>

#include "../kernels/sgemm.h"

#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <exception>
#include <cmath>
#include <limits>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
using Eigen::Index;
using StridedMap = Eigen::Map<MatrixRM, 0, Eigen::OuterStride<>>;
using ConstStridedMap = Eigen::Map<const MatrixRM, 0, Eigen::OuterStride<>>;

/// True when an element-wise loop of this size is worth an OpenMP team (and we are not
/// already inside one: the batch may be split across threads by the caller).
inline bool
par (Index work)
{
#ifdef _OPENMP
  return work > 32768 && !omp_in_parallel ();
#else
  (void) work;
  return false;
#endif
}

/// Runs fn(begin, end) on contiguous sub-batches of [0, n), one per OpenMP thread. Returns
/// false (and does nothing) when that is not worthwhile; exceptions are rethrown.
template <typename Fn>
bool
splitBatch (int n, Fn&& fn)
{
#ifdef _OPENMP
  if (omp_in_parallel ())
    return false;
  const int T = std::min (omp_get_max_threads (), n);
  if (T < 2)
    return false;
  std::exception_ptr err;
#pragma omp parallel num_threads(T)
  {
    const int t = omp_get_thread_num ();
    const int nt = omp_get_num_threads ();
    const int b0 = static_cast<int> (static_cast<long> (n) * t / nt);
    const int b1 = static_cast<int> (static_cast<long> (n) * (t + 1) / nt);
    try {
      if (b1 > b0)
        fn (b0, b1);
    }
    catch (...) {
#pragma omp critical(pcl_spnerf_clip_split)
      if (!err)
        err = std::current_exception ();
    }
  }
  if (err)
    std::rethrow_exception (err);
  return true;
#else
  (void) n;
  (void) fn;
  return false;
#endif
}

/// y = LayerNorm(x) row by row (biased variance, two passes).
void
layerNorm (const float* x, float* y, Index rows, Index d, const Eigen::VectorXf& w, const Eigen::VectorXf& b, float eps,
           Index in_stride, Index out_stride)
{
#pragma omp parallel for schedule(static) if (par(rows * d))
  for (Index r = 0; r < rows; ++r) {
    const float* xr = x + r * in_stride;
    float* yr = y + r * out_stride;
    float s = 0.f;
    for (Index i = 0; i < d; ++i)
      s += xr[i];
    const float mean = s / static_cast<float> (d);
    float v = 0.f;
    for (Index i = 0; i < d; ++i) {
      const float t = xr[i] - mean;
      v += t * t;
    }
    const float rstd = 1.f / std::sqrt (v / static_cast<float> (d) + eps);
    const float* wp = w.data ();
    const float* bp = b.data ();
    for (Index i = 0; i < d; ++i)
      yr[i] = (xr[i] - mean) * rstd * wp[i] + bp[i];
  }
}

void
layerNorm (const MatrixRM& x, MatrixRM& y, const Eigen::VectorXf& w, const Eigen::VectorXf& b, float eps)
{
  y.resize (x.rows (), x.cols ());
  layerNorm (x.data (), y.data (), x.rows (), x.cols (), w, b, eps, x.cols (), y.cols ());
}

/// Adds a bias row to every row of y.
void
addBias (MatrixRM& y, const Eigen::VectorXf& b)
{
  const Index n = y.cols ();
#pragma omp parallel for schedule(static) if (par(y.size()))
  for (Index r = 0; r < y.rows (); ++r) {
    float* yr = y.data () + r * n;
    const float* bp = b.data ();
    for (Index i = 0; i < n; ++i)
      yr[i] += bp[i];
  }
}

/// y = x·rhs (or y += x·rhs), rhs a (K x N) Eigen expression with direct access. The product
/// runs in the native-ISA kernel (kernels::matmul), single-threaded: outside a parallel region
/// the output columns are split across an OpenMP team here (one barrier per GEMM) instead of
/// Eigen's own threading, whose spin-waiting collapses on a loaded machine.
template <typename Rhs>
void
gemm (const MatrixRM& x, const Rhs& rhs, MatrixRM& y, bool accumulate)
{
  const Index N = rhs.cols ();
  if (!accumulate)
    y.resize (x.rows (), N);
#ifdef _OPENMP
  if (!omp_in_parallel ()) {
    const double work = static_cast<double> (x.rows ()) * x.cols () * N;
    const int T = work > 4e6 ? omp_get_max_threads () : 1;
#pragma omp parallel num_threads(T)
    {
      const Index nt = omp_get_num_threads (), t = omp_get_thread_num ();
      const Index chunk = ((N + nt - 1) / nt + 15) / 16 * 16;
      const Index c0 = std::min (N, t * chunk), nc = std::min (chunk, N - c0);
      if (nc > 0)
        kernels::matmul (x, rhs.middleCols (c0, nc), y.middleCols (c0, nc), accumulate);
    }
    return;
  }
#endif
  kernels::matmul (x, rhs, y, accumulate);
}

/// y = x·Wᵀ + b
void
linear (const MatrixRM& x, const MatrixRM& W, const Eigen::VectorXf& b, MatrixRM& y)
{
  y.resize (x.rows (), W.rows ());
  gemm (x, W.transpose (), y, false);
  addBias (y, b);
}

/// x += y·Wᵀ + b
void
linearAccumulate (const MatrixRM& y, const MatrixRM& W, const Eigen::VectorXf& b, MatrixRM& x)
{
  gemm (y, W.transpose (), x, true);
  addBias (x, b);
}

void
activate (MatrixRM& h, Activation act)
{
  const Index rows = h.rows (), cols = h.cols ();
#pragma omp parallel for schedule(static) if (par(h.size()))
  for (Index r = 0; r < rows; ++r) {
    Eigen::Map<Eigen::ArrayXf> a (h.data () + r * cols, cols);
    switch (act) {
      case Activation::Gelu:
        a = 0.5f * a * (1.f + (a * static_cast<float> (M_SQRT1_2)).erf ());
        break;
      case Activation::QuickGelu:
        a = a / (1.f + (-1.702f * a).exp ());
        break;
      case Activation::GeluTanh: {
        const float k = std::sqrt (2.f / static_cast<float> (M_PI));
        a = 0.5f * a * (1.f + (k * (a + 0.044715f * a * a * a)).tanh ());
        break;
      }
    }
  }
}

/// Softmax of each row of the square score matrix s, in place; causal: row i over its first
/// i + 1 entries, the others set to 0.
inline void
softmaxRows (MatrixRM& s, bool causal = false)
{
  const Index L = s.cols ();
  for (Index i = 0; i < s.rows (); ++i) {
    const Index m = causal ? i + 1 : L;
    Eigen::Map<Eigen::ArrayXf> row (s.data () + i * L, m);
    const float mx = row.maxCoeff ();
    row = (row - mx).exp ();
    row /= row.sum ();
    if (m < L)
      s.row (i).tail (L - m).setZero ();
  }
}

/// Multi-head attention on qkv (n·L, 3d) into out (n·L, d), heads merged (before out_proj). For
/// each (batch, head), scores (Q, K, scale, a, s, s2) fills the L×L weights s from the head's
/// strided Q and K (scale = 1/√head_dim; a: L×head_dim scratch, s2: spare L×L scratch), then the
/// head's output is s·V. The standard attention and the dense methods' differ only in `scores`.
template <typename Scores>
void
multiHeadAttention (const MatrixRM& qkv, MatrixRM& out, int n, Index L, int d, int heads, Scores scores)
{
  const Index hd = d / heads;
  const float scale = 1.f / std::sqrt (static_cast<float> (hd));
  out.resize (static_cast<Index> (n) * L, d);
  const Index ld = qkv.cols ();
  const int jobs = n * heads;
#pragma omp parallel if (par(static_cast <Index> (jobs) * L * L * hd))
  {
    MatrixRM a (L, hd), s (L, L), s2;
#pragma omp for schedule(dynamic, 1)
    for (int job = 0; job < jobs; ++job) {
      const int b = job / heads, h = job % heads;
      const float* base = qkv.data () + static_cast<Index> (b) * L * ld;
      ConstStridedMap Q (base + h * hd, L, hd, Eigen::OuterStride<> (ld));
      ConstStridedMap K (base + d + h * hd, L, hd, Eigen::OuterStride<> (ld));
      ConstStridedMap V (base + 2 * d + h * hd, L, hd, Eigen::OuterStride<> (ld));
      scores (Q, K, scale, a, s, s2);
      StridedMap O (out.data () + static_cast<Index> (b) * L * d + h * hd, L, hd, Eigen::OuterStride<> (d));
      kernels::matmul (s, V, O, false);
    }
  }
}

/// Multi-head self-attention on qkv (n·L, 3d) into out (n·L, d): softmax(Q Kᵀ / √head_dim) V.
void
attention (const MatrixRM& qkv, MatrixRM& out, int n, Index L, int d, int heads, bool causal)
{
  multiHeadAttention (
      qkv, out, n, L, d, heads,
      [causal] (const ConstStridedMap& Q, const ConstStridedMap& K, float scale, MatrixRM& a, MatrixRM& s, MatrixRM&) {
        a.noalias () = Q * scale;
        kernels::matmul (a, K.transpose (), s, false);
        softmaxRows (s, causal);
      });
}

/// Scratch buffers reused by consecutive blocks (no reallocation, no page faults).
struct Workspace
{
  MatrixRM y, qkv, a, h;
};

/// One pre-norm residual block in place on x (n·L, d).
void
residualBlock (MatrixRM& x, const BlockWeights& w, int n, Index L, int heads, bool causal, Activation act, float eps,
               Workspace& ws)
{
  const int d = static_cast<int> (x.cols ());
  MatrixRM& y = ws.y;
  MatrixRM& qkv = ws.qkv;
  MatrixRM& a = ws.a;
  MatrixRM& h = ws.h;
  layerNorm (x, y, w.ln1_w, w.ln1_b, eps);
  linear (y, w.in_proj_w, w.in_proj_b, qkv);
  attention (qkv, a, n, L, d, heads, causal);
  linearAccumulate (a, w.out_proj_w, w.out_proj_b, x);
  layerNorm (x, y, w.ln2_w, w.ln2_b, eps);
  linear (y, w.fc_w, w.fc_b, h);
  activate (h, act);
  linearAccumulate (h, w.proj_w, w.proj_b, x);
}

void
checkBlock (const BlockWeights& b, int d, int mlp, const char* what)
{
  if (b.ln1_w.size () != d || b.ln1_b.size () != d || b.in_proj_w.rows () != 3 * d || b.in_proj_w.cols () != d ||
      b.in_proj_b.size () != 3 * d || b.out_proj_w.rows () != d || b.out_proj_w.cols () != d ||
      b.out_proj_b.size () != d || b.ln2_w.size () != d || b.ln2_b.size () != d || b.fc_w.rows () != mlp ||
      b.fc_w.cols () != d || b.fc_b.size () != mlp || b.proj_w.rows () != d || b.proj_w.cols () != mlp ||
      b.proj_b.size () != d)
    throw InputError ("CLIP weights", std::string (what) + " block weights do not match the config");
}
} // namespace

ClipModel::ClipModel (ClipConfig config, ClipWeights weights)
  : config_ (std::move (config)), weights_ (std::move (weights))
{
  const auto& c = config_;
  const auto& v = weights_.vision;
  const auto& t = weights_.text;
  const int p = c.vision.patch_size;
  if (v.patch_w.rows () != c.vision.width || v.patch_w.cols () != 3 * p * p || v.class_emb.size () != c.vision.width ||
      v.pos_emb.rows () != c.vision.tokens () || v.pos_emb.cols () != c.vision.width ||
      v.proj.rows () != c.vision.width || v.proj.cols () != c.embed_dim ||
      static_cast<int> (v.blocks.size ()) != c.vision.layers || t.token_emb.rows () != c.text.vocab_size ||
      t.token_emb.cols () != c.text.width || t.pos_emb.rows () != c.text.context_length ||
      t.proj.rows () != c.text.width || t.proj.cols () != c.embed_dim ||
      static_cast<int> (t.blocks.size ()) != c.text.layers)
    throw InputError ("CLIP weights", "weights do not match the config");
  for (const auto& b : v.blocks)
    checkBlock (b, c.vision.width, c.vision.mlp_dim, "vision");
  for (const auto& b : t.blocks)
    checkBlock (b, c.text.width, c.text.mlp_dim, "text");
}

ClipModel
ClipModel::load (const std::string& weights_path, const std::string& config_path)
{
  std::string cfg = config_path;
  if (cfg.empty ()) {
    cfg = findConfigBeside (weights_path);
    if (cfg.empty ())
      throw InputError (weights_path, "no model config given and none beside the weights "
                                      "(open_clip_config.json or config.json)");
  }
  ClipConfig config = loadClipConfig (cfg);
  SafeTensorsFile file (weights_path);
  ClipWeights w = loadClipWeights (file, config);
  return ClipModel (std::move (config), std::move (w));
}

MatrixRM
ClipModel::embedPatches (const float* nchw, int n) const
{
  return embedPatches (nchw, n, config_.vision.image_size, config_.vision.image_size);
}

MatrixRM
ClipModel::embedPatches (const float* nchw, int n, int H, int W) const
{
  const auto& vc = config_.vision;
  const int p = vc.patch_size, gr = H / p, gc = W / p, P = gr * gc, T = P + 1;
  const int k = 3 * p * p;
  MatrixRM patches (static_cast<Index> (n) * P, k);
#pragma omp parallel for schedule(static) if (par(patches.size()))
  for (Index r = 0; r < patches.rows (); ++r) {
    const Index b = r / P, pi = (r % P) / gc, pj = r % gc;
    float* dst = patches.data () + r * k;
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < p; ++y) {
        const float* src = nchw + ((b * 3 + c) * H + pi * p + y) * static_cast<Index> (W) + pj * p;
        std::copy (src, src + p, dst + (c * p + y) * p);
      }
  }
  MatrixRM e (patches.rows (), vc.width);
  gemm (patches, weights_.vision.patch_w.transpose (), e, false);
  const MatrixRM pos_interp = (gr == vc.grid () && gc == vc.grid ()) ? MatrixRM () : positionalEmbedding (gr, gc);
  const MatrixRM& pos = pos_interp.size () ? pos_interp : weights_.vision.pos_emb;
  MatrixRM x (static_cast<Index> (n) * T, vc.width);
  const auto& w = weights_.vision;
  for (int b = 0; b < n; ++b) {
    x.row (static_cast<Index> (b) * T) = w.class_emb.transpose () + pos.row (0);
    x.block (static_cast<Index> (b) * T + 1, 0, P, vc.width) =
        e.block (static_cast<Index> (b) * P, 0, P, vc.width) + pos.bottomRows (P);
  }
  return x;
}

MatrixRM
ClipModel::encodeImage (const float* nchw, int n, VisionTrace* trace) const
{
  if (n <= 0)
    return MatrixRM (0, config_.embed_dim);
  const auto& vc = config_.vision;
  const std::size_t per = static_cast<std::size_t> (3) * vc.image_size * vc.image_size;
  if (!trace && batch_parallel_) {
    MatrixRM out (n, config_.embed_dim);
    if (splitBatch (n, [&] (int b0, int b1) { out.middleRows (b0, b1 - b0) = encodeImage (nchw + per * b0, b1 - b0); }))
      return out;
  }
  const auto& w = weights_.vision;
  const float eps = config_.layer_norm_eps;
  const int T = vc.tokens ();
  MatrixRM x0 = embedPatches (nchw, n);
  MatrixRM x;
  layerNorm (x0, x, w.ln_pre_w, w.ln_pre_b, eps);
  x0.resize (0, 0);
  if (trace)
    trace->after_ln_pre = x;
  Workspace ws;
  for (int l = 0; l < vc.layers; ++l) {
    residualBlock (x, w.blocks[l], n, T, vc.heads, false, config_.activation, eps, ws);
    if (trace && l == 0)
      trace->after_block0 = x;
  }
  MatrixRM pooled (n, vc.width);
  layerNorm (x.data (), pooled.data (), n, vc.width, w.ln_post_w, w.ln_post_b, eps, static_cast<Index> (T) * vc.width,
             vc.width);
  if (trace)
    trace->pooled = pooled;
  MatrixRM out (n, config_.embed_dim);
  gemm (pooled, w.proj, out, false);
  return out;
}

MatrixRM
ClipModel::densePatchFeatures (const float* nchw, int n) const
{
  const auto& vc = config_.vision;
  const Index P = static_cast<Index> (vc.grid ()) * vc.grid ();
  const MatrixRM tok = denseTokens (nchw, n, vc.image_size, vc.image_size, DenseMethod::MaskClip);
  MatrixRM out (static_cast<Index> (n) * P, tok.cols ());
  for (int b = 0; b < n; ++b)
    out.middleRows (b * P, P) = tok.middleRows (b * (P + 1) + 1, P);
  return out;
}

namespace
{
/// PyTorch's cubic convolution weights (A = -0.75) of the 4 taps around t in [0, 1).
inline void
cubicWeights (float t, float w[4])
{
  const float A = -0.75f;
  auto c1 = [A] (float x) { return ((A + 2) * x - (A + 3)) * x * x + 1; };
  auto c2 = [A] (float x) { return ((A * x - 5 * A) * x + 8 * A) * x - 4 * A; };
  w[0] = c2 (t + 1.f);
  w[1] = c1 (t);
  w[2] = c1 (1.f - t);
  w[3] = c2 (2.f - t);
}

/// The modified attention of a dense method on qkv (n·L, 3d) into out (n·L, d), heads merged
/// (before out_proj).
void
denseAttention (const MatrixRM& qkv, MatrixRM& out, int n, Index L, int d, int heads, DenseMethod m,
                const MatrixRM* omega)
{
  if (m == DenseMethod::MaskClip) {
    out.resize (static_cast<Index> (n) * L, d);
    out = qkv.middleCols (2 * d, d);
    return;
  }
  multiHeadAttention (qkv, out, n, L, d, heads,
                      [m, omega, L] (const ConstStridedMap& Q, const ConstStridedMap& K, float scale, MatrixRM& a,
                                     MatrixRM& s, MatrixRM& s2) {
                        if (m == DenseMethod::Naclip) {
                          a.noalias () = K * scale;
                          kernels::matmul (a, K.transpose (), s, false);
                          s += *omega;
                          softmaxRows (s);
                        }
                        else {
                          a.noalias () = Q * scale;
                          kernels::matmul (a, Q.transpose (), s, false);
                          softmaxRows (s);
                          if (m == DenseMethod::Sclip) {
                            s2.resize (L, L);
                            a.noalias () = K * scale;
                            kernels::matmul (a, K.transpose (), s2, false);
                            softmaxRows (s2);
                            s += s2;
                          }
                        }
                      });
}
} // namespace

const char*
denseMethodName (DenseMethod m)
{
  switch (m) {
    case DenseMethod::MaskClip:
      return "maskclip";
    case DenseMethod::ClearClip:
      return "clearclip";
    case DenseMethod::Sclip:
      return "sclip";
    case DenseMethod::Naclip:
      return "naclip";
  }
  return "?";
}

DenseMethod
parseDenseMethod (const std::string& name, const std::string& option)
{
  for (DenseMethod m : {DenseMethod::MaskClip, DenseMethod::ClearClip, DenseMethod::Sclip, DenseMethod::Naclip})
    if (name == denseMethodName (m))
      return m;
  throw InputError (option, "unknown dense CLIP method \"" + name + "\" (maskclip, clearclip, sclip, naclip)");
}

MatrixRM
naclipGaussianBias (int rows, int cols, float std)
{
  const Index P = static_cast<Index> (rows) * cols;
  MatrixRM o = MatrixRM::Zero (P + 1, P + 1);
  const float inv = 1.f / (2.f * std * std);
  for (Index i = 0; i < P; ++i)
    for (Index j = 0; j < P; ++j) {
      const float dr = static_cast<float> (i / cols - j / cols), dc = static_cast<float> (i % cols - j % cols);
      o (i + 1, j + 1) = std::exp (-(dr * dr + dc * dc) * inv);
    }
  return o;
}

MatrixRM
ClipModel::positionalEmbedding (int grid_rows, int grid_cols) const
{
  const auto& vc = config_.vision;
  const int g = vc.grid (), C = vc.width;
  const MatrixRM& pe = weights_.vision.pos_emb;
  if (grid_rows == g && grid_cols == g)
    return pe;
  if (grid_rows < 1 || grid_cols < 1)
    throw InputError ("image", "smaller than one patch");
  // PyTorch: scale = 1 / scale_factor (double -> float), src = scale·(dst + 0.5) - 0.5 (no clamp
  // for cubic), taps floor(src)-1 .. floor(src)+2 clamped to the input.
  auto taps = [g] (int out, int i, int idx[4], float w[4]) {
    const float scale = static_cast<float> (1.0 / ((out + 0.1) / g));
    const float src = scale * (static_cast<float> (i) + 0.5f) - 0.5f;
    const float f = std::floor (src);
    cubicWeights (src - f, w);
    for (int k = 0; k < 4; ++k)
      idx[k] = std::clamp (static_cast<int> (f) - 1 + k, 0, g - 1);
  };
  MatrixRM out (1 + static_cast<Index> (grid_rows) * grid_cols, C);
  out.row (0) = pe.row (0);
  Eigen::VectorXf tmp (C);
  for (int r = 0; r < grid_rows; ++r) {
    int ri[4];
    float rw[4];
    taps (grid_rows, r, ri, rw);
    for (int c = 0; c < grid_cols; ++c) {
      int ci[4];
      float cw[4];
      taps (grid_cols, c, ci, cw);
      Eigen::VectorXf acc = Eigen::VectorXf::Zero (C);
      for (int a = 0; a < 4; ++a) {
        tmp.setZero ();
        for (int b = 0; b < 4; ++b)
          tmp += cw[b] * pe.row (1 + ri[a] * g + ci[b]).transpose ();
        acc += rw[a] * tmp;
      }
      out.row (1 + static_cast<Index> (r) * grid_cols + c) = acc.transpose ();
    }
  }
  return out;
}

MatrixRM
ClipModel::denseLastBlock (const MatrixRM& x, int n, int grid_rows, int grid_cols, DenseMethod method,
                           float gaussian_std, MatrixRM* attn_out) const
{
  const auto& vc = config_.vision;
  const auto& w = weights_.vision;
  const Index L = 1 + static_cast<Index> (grid_rows) * grid_cols;
  if (x.rows () != n * L || x.cols () != vc.width)
    throw std::invalid_argument ("ClipModel::denseLastBlock: token matrix does not match the grid");
  const float eps = config_.layer_norm_eps;
  const BlockWeights& last = w.blocks.back ();
  MatrixRM y, qkv, att, a;
  layerNorm (x, y, last.ln1_w, last.ln1_b, eps);
  linear (y, last.in_proj_w, last.in_proj_b, qkv);
  MatrixRM omega;
  if (method == DenseMethod::Naclip)
    omega = naclipGaussianBias (grid_rows, grid_cols, gaussian_std);
  denseAttention (qkv, att, n, L, vc.width, vc.heads, method, &omega);
  qkv.resize (0, 0);
  linear (att, last.out_proj_w, last.out_proj_b, a);
  if (attn_out)
    *attn_out = a;
  if (method == DenseMethod::Sclip) {
    a += x;
    MatrixRM h;
    layerNorm (a, y, last.ln2_w, last.ln2_b, eps);
    linear (y, last.fc_w, last.fc_b, h);
    activate (h, config_.activation);
    linearAccumulate (h, last.proj_w, last.proj_b, a);
  }
  layerNorm (a, y, w.ln_post_w, w.ln_post_b, eps);
  MatrixRM out (y.rows (), config_.embed_dim);
  gemm (y, w.proj, out, false);
  return out;
}

MatrixRM
ClipModel::denseTokens (const float* nchw, int n, int height, int width, DenseMethod method, float gaussian_std,
                        DenseTrace* trace) const
{
  const auto& vc = config_.vision;
  const int p = vc.patch_size, gr = height / p, gc = width / p;
  if (gr < 1 || gc < 1)
    throw InputError ("image", "smaller than one " + std::to_string (p) + " x " + std::to_string (p) + " patch");
  const Index L = 1 + static_cast<Index> (gr) * gc;
  if (n <= 0)
    return MatrixRM (0, config_.embed_dim);
  if (!trace && batch_parallel_) {
    const std::size_t per = static_cast<std::size_t> (3) * height * width;
    MatrixRM out (n * L, config_.embed_dim);
    if (splitBatch (n, [&] (int b0, int b1) {
          out.middleRows (b0 * L, (b1 - b0) * L) =
              denseTokens (nchw + per * b0, b1 - b0, height, width, method, gaussian_std);
        }))
      return out;
  }
  const auto& w = weights_.vision;
  const float eps = config_.layer_norm_eps;
  MatrixRM x0 = embedPatches (nchw, n, height, width);
  MatrixRM x;
  layerNorm (x0, x, w.ln_pre_w, w.ln_pre_b, eps);
  x0.resize (0, 0);
  Workspace ws;
  for (int l = 0; l + 1 < vc.layers; ++l)
    residualBlock (x, w.blocks[l], n, L, vc.heads, false, config_.activation, eps, ws);
  if (trace)
    trace->last_block_in = x;
  return denseLastBlock (x, n, gr, gc, method, gaussian_std, trace ? &trace->attn_out : nullptr);
}

MatrixRM
ClipModel::encodeText (const std::int64_t* tokens, int n, TextTrace* trace) const
{
  if (n <= 0)
    return MatrixRM (0, config_.embed_dim);
  const auto& tc = config_.text;
  const auto& w = weights_.text;
  const float eps = config_.layer_norm_eps;
  const Index C = tc.context_length;
  std::vector<Index> eot (n);
  Index L = trace ? C : 1;
  for (int b = 0; b < n; ++b) {
    const std::int64_t* t = tokens + b * C;
    Index am = 0;
    for (Index i = 0; i < C; ++i) {
      if (t[i] < 0 || t[i] >= tc.vocab_size)
        throw InputError ("tokens", "token id " + std::to_string (t[i]) + " at position " + std::to_string (i) +
                                        " of sequence " + std::to_string (b) + " is outside the vocabulary [0, " +
                                        std::to_string (tc.vocab_size) + ")");
      if (t[i] > t[am])
        am = i;
    }
    eot[b] = am;
    L = std::max (L, am + 1);
  }
  if (!trace && batch_parallel_) {
    MatrixRM out (n, config_.embed_dim);
    if (splitBatch (n, [&] (int b0, int b1) { out.middleRows (b0, b1 - b0) = encodeText (tokens + C * b0, b1 - b0); }))
      return out;
  }
  // With the causal mask, positions after the EOT cannot change the pooled row: only the first
  // max(EOT)+1 positions are computed (all of them when a trace is requested).
  const int d = tc.width;
  MatrixRM x (static_cast<Index> (n) * L, d);
  for (int b = 0; b < n; ++b)
    for (Index i = 0; i < L; ++i)
      x.row (b * L + i) = w.token_emb.row (tokens[b * C + i]) + w.pos_emb.row (i);
  Workspace ws;
  for (int l = 0; l < tc.layers; ++l) {
    residualBlock (x, w.blocks[l], n, L, tc.heads, true, config_.activation, eps, ws);
    if (trace && l == 0)
      trace->after_block0 = x;
  }
  MatrixRM sel (n, d), pooled;
  for (int b = 0; b < n; ++b)
    sel.row (b) = x.row (b * L + eot[b]);
  layerNorm (sel, pooled, w.ln_final_w, w.ln_final_b, eps);
  if (trace)
    trace->pooled = pooled;
  MatrixRM out (n, config_.embed_dim);
  gemm (pooled, w.proj, out, false);
  return out;
}

MatrixRM
normalizeRows (const MatrixRM& x)
{
  MatrixRM y = x;
  for (Index r = 0; r < y.rows (); ++r) {
    const float nrm = std::max (y.row (r).norm (), 1e-12f);
    y.row (r) /= nrm;
  }
  return y;
}

MatrixRM
clipLogits (const MatrixRM& img, const MatrixRM& txt, float logit_scale)
{
  MatrixRM l = normalizeRows (img) * normalizeRows (txt).transpose ();
  l *= std::exp (logit_scale);
  return l;
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
