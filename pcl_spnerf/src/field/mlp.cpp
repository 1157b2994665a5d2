/*
 * pcl_spnerf — small fully-connected network: forward, backward, naive reference.
 */
#include <pcl/spnerf/field/mlp.h>
#include <pcl/spnerf/common/error.h>

#include "../kernels/sgemm.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <random>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace field
{
Activation
activationFromString (const std::string& s)
{
  std::string l;
  for (char c : s)
    l += static_cast<char> (std::tolower (static_cast<unsigned char> (c)));
  if (l == "none" || l == "linear")
    return Activation::kNone;
  if (l == "relu")
    return Activation::kReLU;
  if (l == "sigmoid")
    return Activation::kSigmoid;
  if (l == "truncexp" || l == "trunc_exp" || l == "exponential")
    return Activation::kTruncExp;
  throw InputError ("activation", "unknown activation \"" + s + "\" (None, ReLU, Sigmoid, TruncExp)");
}

std::string
toString (Activation a)
{
  switch (a) {
    case Activation::kReLU:
      return "ReLU";
    case Activation::kSigmoid:
      return "Sigmoid";
    case Activation::kTruncExp:
      return "TruncExp";
    case Activation::kNone:
    default:
      return "None";
  }
}

MlpConfig
MlpConfig::fromJson (const nlohmann::json& j, int n_input, int n_output)
{
  const std::string ctx = "mlp config";
  MlpConfig c;
  c.n_input = n_input;
  c.n_output = n_output;
  c.n_neurons = jsonGet (j, "n_neurons", c.n_neurons, ctx);
  c.n_hidden_layers = jsonGet (j, "n_hidden_layers", c.n_hidden_layers, ctx);
  c.activation = activationFromString (jsonGet (j, "activation", toString (c.activation), ctx));
  c.output_activation = activationFromString (jsonGet (j, "output_activation", toString (c.output_activation), ctx));
  c.biases = jsonGet (j, "biases", c.biases, ctx);
  c.seed = jsonGet (j, "seed", c.seed, ctx);
  c.validate ();
  return c;
}

nlohmann::json
MlpConfig::toJson () const
{
  return {{"otype", "FullyConnected"},
          {"n_input", n_input},
          {"n_output", n_output},
          {"n_neurons", n_neurons},
          {"n_hidden_layers", n_hidden_layers},
          {"activation", toString (activation)},
          {"output_activation", toString (output_activation)},
          {"biases", biases},
          {"seed", seed}};
}

void
MlpConfig::validate () const
{
  const std::string ctx = "mlp";
  require (n_input >= 1 && n_input <= 4096, ctx, "n_input must be in [1, 4096]");
  require (n_output >= 1 && n_output <= 4096, ctx, "n_output must be in [1, 4096]");
  require (n_neurons >= 1 && n_neurons <= 4096, ctx,
           "n_neurons must be in [1, 4096], got " + std::to_string (n_neurons));
  require (n_hidden_layers >= 0 && n_hidden_layers <= 16, ctx,
           "n_hidden_layers must be in [0, 16], got " + std::to_string (n_hidden_layers));
}

std::size_t
MlpConfig::paramCount () const
{
  validate ();
  std::size_t n = 0;
  int prev = n_input;
  for (int k = 0; k <= n_hidden_layers; ++k) {
    const int next = k == n_hidden_layers ? n_output : n_neurons;
    n += std::size_t (prev) * std::size_t (next) + (biases ? std::size_t (next) : 0);
    prev = next;
  }
  return n;
}

template <typename Scalar>
Mlp<Scalar>::Mlp (const MlpConfig& config) : config_ (config)
{
  config_.validate ();
  dims_.push_back (config_.n_input);
  for (int k = 0; k < config_.n_hidden_layers; ++k)
    dims_.push_back (config_.n_neurons);
  dims_.push_back (config_.n_output);
  std::size_t off = 0;
  for (int k = 0; k < numLayers (); ++k) {
    w_off_.push_back (off);
    off += std::size_t (dims_[k]) * dims_[k + 1];
    b_off_.push_back (off);
    if (config_.biases)
      off += dims_[k + 1];
  }
  params_.assign (off, Scalar (0));
  grads_.assign (off, Scalar (0));
  initParams (config_.seed);
}

template <typename Scalar>
void
Mlp<Scalar>::initParams (std::uint64_t seed)
{
  std::mt19937_64 rng (seed);
  std::fill (params_.begin (), params_.end (), Scalar (0));
  for (int k = 0; k < numLayers (); ++k) {
    const double a = std::sqrt (6.0 / (dims_[k] + dims_[k + 1]));
    std::uniform_real_distribution<double> u (-a, a);
    for (std::size_t i = 0; i < std::size_t (dims_[k]) * dims_[k + 1]; ++i)
      params_[w_off_[k] + i] = static_cast<Scalar> (u (rng));
  }
}

template <typename Scalar>
void
Mlp<Scalar>::zeroGrad ()
{
  std::fill (grads_.begin (), grads_.end (), Scalar (0));
}

template <typename Scalar>
std::vector<ParamView<Scalar>>
Mlp<Scalar>::paramViews (const std::string& prefix)
{
  std::vector<ParamView<Scalar>> v;
  for (int k = 0; k < numLayers (); ++k) {
    ParamView<Scalar> w;
    w.name = prefix + ".W" + std::to_string (k);
    w.params = params_.data () + w_off_[k];
    w.grads = grads_.data () + w_off_[k];
    w.size = std::size_t (dims_[k]) * dims_[k + 1];
    w.is_weight_matrix = true;
    v.push_back (w);
    if (config_.biases) {
      ParamView<Scalar> b;
      b.name = prefix + ".b" + std::to_string (k);
      b.params = params_.data () + b_off_[k];
      b.grads = grads_.data () + b_off_[k];
      b.size = dims_[k + 1];
      v.push_back (b);
    }
  }
  return v;
}

template <typename Scalar>
std::size_t
Mlp<Scalar>::macsPerSample () const
{
  std::size_t m = 0;
  for (int k = 0; k < numLayers (); ++k)
    m += std::size_t (dims_[k]) * dims_[k + 1];
  return m;
}

namespace
{
constexpr Eigen::Index kBlock = 256; // columns per GEMM block (fits L1/L2 with 64-wide layers)
constexpr Eigen::Index kMaxGroups = 64;

template <typename Scalar>
using ConstMatMap = Eigen::Map<const MatX<Scalar>>;
template <typename Scalar>
using VecMap = Eigen::Map<const VecX<Scalar>>;

/** a = g(z) elementwise; the same values as activate() (ReLU: z > 0 ? z : 0, so -0 and NaN give
  * +0), but ReLU and the identity run vectorized instead of through activate()'s switch. */
template <typename Scalar, typename Dst>
void
activateBlock (Activation g, const MatX<Scalar>& z, Dst&& a)
{
  if (g == Activation::kReLU)
    a = (z.array () > Scalar (0)).select (z, Scalar (0));
  else if (g == Activation::kNone)
    a = z;
  else
    a = z.unaryExpr ([g] (Scalar v) { return activate (g, v); });
}
} // namespace

template <typename Scalar>
void
Mlp<Scalar>::forward (const Eigen::Ref<const MatX<Scalar>>& in, MatX<Scalar>& out, MlpContext<Scalar>* ctx) const
{
  require (in.rows () == config_.n_input, "mlp",
           "forward: input has " + std::to_string (in.rows ()) + " rows, expected " + std::to_string (config_.n_input));
  const Eigen::Index n = in.cols ();
  const int K = numLayers ();
  MatX<Scalar> z_out_local;
  MatX<Scalar>& z_out = ctx ? ctx->z_out : z_out_local;
  z_out.resize (config_.n_output, n);
  out.resize (config_.n_output, n);
  if (ctx) {
    ctx->h.resize (K);
    ctx->h[0] = in;
    for (int k = 1; k < K; ++k)
      ctx->h[k].resize (dims_[k], n);
  }
  const Eigen::Index n_blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (Eigen::Index blk = 0; blk < n_blocks; ++blk) {
    const Eigen::Index c0 = blk * kBlock, nc = std::min (n, c0 + kBlock) - c0;
    MatX<Scalar> a = in.middleCols (c0, nc), z;
    for (int k = 0; k < K; ++k) {
      ConstMatMap<Scalar> W (params_.data () + w_off_[k], dims_[k + 1], dims_[k]);
      z.resize (W.rows (), a.cols ());
      kernels::matmul (W, a, z, false);
      if (config_.biases)
        z.colwise () += VecMap<Scalar> (params_.data () + b_off_[k], dims_[k + 1]);
      if (k + 1 < K) {
        activateBlock (config_.activation, z, a);
        if (ctx)
          ctx->h[k + 1].middleCols (c0, nc) = a;
      }
      else {
        z_out.middleCols (c0, nc) = z;
        activateBlock (config_.output_activation, z, out.middleCols (c0, nc));
      }
    }
  }
  if (ctx)
    ctx->out = out;
}

template <typename Scalar>
void
Mlp<Scalar>::backward (const MlpContext<Scalar>& ctx, const Eigen::Ref<const MatX<Scalar>>& dout, MatX<Scalar>* din)
{
  const int K = numLayers ();
  require (static_cast<int> (ctx.h.size ()) == K, "mlp", "backward: context does not come from forward()");
  const Eigen::Index n = ctx.h[0].cols ();
  require (dout.rows () == config_.n_output && dout.cols () == n, "mlp", "backward: dout has the wrong shape");
  if (din)
    din->resize (config_.n_input, n);
  // Groups depend on n only, so the reduction order (hence rounding) is thread-count independent.
  const Eigen::Index n_groups = std::max<Eigen::Index> (1, std::min (kMaxGroups, (n + kBlock - 1) / kBlock));
  std::vector<std::vector<Scalar>> partial (n_groups);
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index g = 0; g < n_groups; ++g) {
    std::vector<Scalar>& pg = partial[g];
    pg.assign (params_.size (), Scalar (0));
    const Eigen::Index g0 = n * g / n_groups, g1 = n * (g + 1) / n_groups;
    MatX<Scalar> delta, prev;
    for (Eigen::Index c0 = g0; c0 < g1; c0 += kBlock) {
      const Eigen::Index nc = std::min (g1, c0 + kBlock) - c0;
      delta.resize (config_.n_output, nc);
      for (Eigen::Index j = 0; j < nc; ++j)
        for (int r = 0; r < config_.n_output; ++r)
          delta (r, j) = activateBackward (config_.output_activation, ctx.z_out (r, c0 + j), ctx.out (r, c0 + j),
                                           dout (r, c0 + j));
      for (int k = K - 1; k >= 0; --k) {
        Eigen::Map<MatX<Scalar>> dW (pg.data () + w_off_[k], dims_[k + 1], dims_[k]);
        kernels::matmul (delta, ctx.h[k].middleCols (c0, nc).transpose (), dW, true);
        if (config_.biases) {
          // Plain loop: Eigen's vectorized rowwise().sum() peels by pointer alignment, which varies
          // with malloc and would make the rounding (hence training) differ from run to run.
          Scalar* db = pg.data () + b_off_[k];
          for (Eigen::Index j = 0; j < nc; ++j)
            for (int r = 0; r < dims_[k + 1]; ++r)
              db[r] += delta (r, j);
        }
        if (k == 0 && !din)
          break;
        ConstMatMap<Scalar> W (params_.data () + w_off_[k], dims_[k + 1], dims_[k]);
        prev.resize (W.cols (), delta.cols ());
        kernels::matmul (W.transpose (), delta, prev, false);
        if (k == 0)
          din->middleCols (c0, nc) = prev;
        else {
          // g'(z) from the post-activation value h = g(z): exact for ReLU (h > 0 <=> z > 0) and
          // the identity; other hidden activations are recomputed from h where invertible.
          const auto hk = ctx.h[k].middleCols (c0, nc);
          if (config_.activation == Activation::kReLU)
            delta = (hk.array () > Scalar (0)).select (prev, Scalar (0));
          else if (config_.activation == Activation::kSigmoid)
            delta = prev.array () * hk.array () * (Scalar (1) - hk.array ());
          else if (config_.activation == Activation::kTruncExp)
            delta = prev.array () * hk.array ().min (Scalar (std::exp (kTruncExpClamp)));
          else
            delta = prev;
        }
      }
    }
  }
  const std::ptrdiff_t m = static_cast<std::ptrdiff_t> (params_.size ());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t p = 0; p < m; ++p) {
    Scalar s = grads_[p];
    for (Eigen::Index g = 0; g < n_groups; ++g)
      s += partial[g][p];
    grads_[p] = s;
  }
}

namespace
{
void
requireLinearOutput (const MlpConfig& c, const char* what)
{
  if (c.output_activation != Activation::kNone)
    throw std::logic_error (std::string ("Mlp::") + what +
                            ": rendering before the output layer needs output_activation None, got " +
                            toString (c.output_activation));
}

/** delta = prev * g'(z) from the post-activation h = g(z) (as in backward()). */
template <typename Scalar, typename Prev, typename H>
void
hiddenDelta (Activation a, const Prev& prev, const H& hk, MatX<Scalar>& delta)
{
  if (a == Activation::kReLU)
    delta = (hk.array () > Scalar (0)).select (prev, Scalar (0));
  else if (a == Activation::kSigmoid)
    delta = prev.array () * hk.array () * (Scalar (1) - hk.array ());
  else if (a == Activation::kTruncExp)
    delta = prev.array () * hk.array ().min (Scalar (std::exp (kTruncExpClamp)));
  else
    delta = prev;
}

Eigen::Index
numGroups (Eigen::Index n)
{
  return std::max<Eigen::Index> (1, std::min (kMaxGroups, (n + kBlock - 1) / kBlock));
}
} // namespace

template <typename Scalar>
void
Mlp<Scalar>::forwardHidden (const Eigen::Ref<const MatX<Scalar>>& in, MatX<Scalar>& hidden,
                            MlpContext<Scalar>* ctx) const
{
  requireLinearOutput (config_, "forwardHidden");
  require (in.rows () == config_.n_input, "mlp",
           "forwardHidden: input has " + std::to_string (in.rows ()) + " rows, expected " +
               std::to_string (config_.n_input));
  const Eigen::Index n = in.cols ();
  const int K = numLayers ();
  if (ctx) {
    ctx->h.resize (K);
    ctx->h[0] = in;
    for (int k = 1; k < K; ++k)
      ctx->h[k].resize (dims_[k], n);
    ctx->z_out.resize (0, 0);
    ctx->out.resize (0, 0);
  }
  if (K == 1) {
    hidden = in;
    return;
  }
  hidden.resize (dims_[K - 1], n);
  const Eigen::Index n_blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (Eigen::Index blk = 0; blk < n_blocks; ++blk) {
    const Eigen::Index c0 = blk * kBlock, nc = std::min (n, c0 + kBlock) - c0;
    MatX<Scalar> a = in.middleCols (c0, nc), z;
    for (int k = 0; k + 1 < K; ++k) {
      ConstMatMap<Scalar> W (params_.data () + w_off_[k], dims_[k + 1], dims_[k]);
      z.resize (W.rows (), a.cols ());
      kernels::matmul (W, a, z, false);
      if (config_.biases)
        z.colwise () += VecMap<Scalar> (params_.data () + b_off_[k], dims_[k + 1]);
      activateBlock (config_.activation, z, a);
      if (ctx)
        ctx->h[k + 1].middleCols (c0, nc) = a;
    }
    hidden.middleCols (c0, nc) = a;
  }
}

template <typename Scalar>
void
Mlp<Scalar>::applyOutput (const Eigen::Ref<const MatX<Scalar>>& H, const Eigen::Ref<const VecX<Scalar>>& wsum,
                          MatX<Scalar>& out) const
{
  requireLinearOutput (config_, "applyOutput");
  const int K = numLayers ();
  const Eigen::Index R = H.cols ();
  require (H.rows () == dims_[K - 1] && wsum.size () == R, "mlp", "applyOutput: H / wsum have the wrong shape");
  out.resize (config_.n_output, R);
  ConstMatMap<Scalar> W (params_.data () + w_off_[K - 1], dims_[K], dims_[K - 1]);
  const Eigen::Index n_blocks = (R + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (Eigen::Index blk = 0; blk < n_blocks; ++blk) {
    const Eigen::Index c0 = blk * kBlock, nc = std::min (R, c0 + kBlock) - c0;
    MatX<Scalar> z;
    z.resize (W.rows (), nc);
    kernels::matmul (W, H.middleCols (c0, nc), z, false);
    if (config_.biases) {
      const Scalar* b = params_.data () + b_off_[K - 1];
      for (Eigen::Index j = 0; j < nc; ++j)
        for (int r = 0; r < dims_[K]; ++r)
          z (r, j) += b[r] * wsum[c0 + j];
    }
    out.middleCols (c0, nc) = z;
  }
}

template <typename Scalar>
void
Mlp<Scalar>::applyOutputBackward (const Eigen::Ref<const MatX<Scalar>>& H, const Eigen::Ref<const VecX<Scalar>>& wsum,
                                  const Eigen::Ref<const MatX<Scalar>>& dout, MatX<Scalar>* dH)
{
  requireLinearOutput (config_, "applyOutputBackward");
  const int K = numLayers ();
  const Eigen::Index R = H.cols ();
  require (H.rows () == dims_[K - 1] && wsum.size () == R && dout.rows () == config_.n_output && dout.cols () == R,
           "mlp", "applyOutputBackward: H / wsum / dout have the wrong shape");
  if (dH)
    dH->resize (dims_[K - 1], R);
  // The output layer's W then b are the last parameters; a private buffer per group of columns,
  // groups fixed by R, reduced in order (thread-count independent, as backward()).
  const std::size_t off = w_off_[K - 1], len = params_.size () - off;
  const std::size_t wlen = std::size_t (dims_[K]) * dims_[K - 1];
  const Eigen::Index n_groups = numGroups (R);
  std::vector<std::vector<Scalar>> partial (n_groups);
  ConstMatMap<Scalar> W (params_.data () + off, dims_[K], dims_[K - 1]);
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index g = 0; g < n_groups; ++g) {
    std::vector<Scalar>& pg = partial[g];
    pg.assign (len, Scalar (0));
    const Eigen::Index g0 = R * g / n_groups, g1 = R * (g + 1) / n_groups;
    Eigen::Map<MatX<Scalar>> dW (pg.data (), dims_[K], dims_[K - 1]);
    for (Eigen::Index c0 = g0; c0 < g1; c0 += kBlock) {
      const Eigen::Index nc = std::min (g1, c0 + kBlock) - c0;
      kernels::matmul (dout.middleCols (c0, nc), H.middleCols (c0, nc).transpose (), dW, true);
      if (config_.biases) {
        Scalar* db = pg.data () + wlen;
        for (Eigen::Index j = 0; j < nc; ++j)
          for (int r = 0; r < dims_[K]; ++r)
            db[r] += dout (r, c0 + j) * wsum[c0 + j];
      }
      if (dH)
        kernels::matmul (W.transpose (), dout.middleCols (c0, nc), dH->middleCols (c0, nc), false);
    }
  }
  const std::ptrdiff_t m = static_cast<std::ptrdiff_t> (len);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t p = 0; p < m; ++p) {
    Scalar s = grads_[off + p];
    for (Eigen::Index g = 0; g < n_groups; ++g)
      s += partial[g][p];
    grads_[off + p] = s;
  }
}

template <typename Scalar>
void
Mlp<Scalar>::backwardHidden (const MlpContext<Scalar>& ctx, const Eigen::Ref<const MatX<Scalar>>& dhidden,
                             MatX<Scalar>* din)
{
  requireLinearOutput (config_, "backwardHidden");
  const int K = numLayers ();
  require (static_cast<int> (ctx.h.size ()) == K, "mlp", "backwardHidden: context does not come from forwardHidden()");
  const Eigen::Index n = ctx.h[0].cols ();
  require (dhidden.rows () == dims_[K - 1] && dhidden.cols () == n, "mlp",
           "backwardHidden: dhidden has the wrong shape");
  if (K == 1) {
    if (din)
      *din = dhidden;
    return;
  }
  if (din)
    din->resize (config_.n_input, n);
  const std::size_t len = w_off_[K - 1]; // the hidden layers' parameters come first
  const Eigen::Index n_groups = numGroups (n);
  std::vector<std::vector<Scalar>> partial (n_groups);
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index g = 0; g < n_groups; ++g) {
    std::vector<Scalar>& pg = partial[g];
    pg.assign (len, Scalar (0));
    const Eigen::Index g0 = n * g / n_groups, g1 = n * (g + 1) / n_groups;
    MatX<Scalar> delta, prev;
    for (Eigen::Index c0 = g0; c0 < g1; c0 += kBlock) {
      const Eigen::Index nc = std::min (g1, c0 + kBlock) - c0;
      prev = dhidden.middleCols (c0, nc);
      for (int k = K - 2; k >= 0; --k) {
        // delta_k = dL/dh_{k+1} * g'(z_k), then the layer-k gradients.
        hiddenDelta<Scalar> (config_.activation, prev, ctx.h[k + 1].middleCols (c0, nc), delta);
        Eigen::Map<MatX<Scalar>> dW (pg.data () + w_off_[k], dims_[k + 1], dims_[k]);
        kernels::matmul (delta, ctx.h[k].middleCols (c0, nc).transpose (), dW, true);
        if (config_.biases) {
          Scalar* db = pg.data () + b_off_[k];
          for (Eigen::Index j = 0; j < nc; ++j)
            for (int r = 0; r < dims_[k + 1]; ++r)
              db[r] += delta (r, j);
        }
        if (k == 0 && !din)
          break;
        ConstMatMap<Scalar> W (params_.data () + w_off_[k], dims_[k + 1], dims_[k]);
        prev.resize (W.cols (), delta.cols ());
        kernels::matmul (W.transpose (), delta, prev, false);
        if (k == 0)
          din->middleCols (c0, nc) = prev;
      }
    }
  }
  const std::ptrdiff_t m = static_cast<std::ptrdiff_t> (len);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t p = 0; p < m; ++p) {
    Scalar s = grads_[p];
    for (Eigen::Index g = 0; g < n_groups; ++g)
      s += partial[g][p];
    grads_[p] = s;
  }
}

template <typename Scalar>
void
Mlp<Scalar>::forwardReference (const Eigen::Ref<const MatX<Scalar>>& in, MatX<Scalar>& out) const
{
  const int K = numLayers ();
  out.resize (config_.n_output, in.cols ());
  for (Eigen::Index j = 0; j < in.cols (); ++j) {
    std::vector<Scalar> a (in.rows ());
    for (Eigen::Index r = 0; r < in.rows (); ++r)
      a[r] = in (r, j);
    for (int k = 0; k < K; ++k) {
      std::vector<Scalar> z (dims_[k + 1], Scalar (0));
      for (int o = 0; o < dims_[k + 1]; ++o) {
        Scalar s = config_.biases ? params_[b_off_[k] + o] : Scalar (0);
        for (int i = 0; i < dims_[k]; ++i)
          s += params_[w_off_[k] + std::size_t (i) * dims_[k + 1] + o] * a[i];
        z[o] = activate (k + 1 < K ? config_.activation : config_.output_activation, s);
      }
      a.swap (z);
    }
    for (int o = 0; o < config_.n_output; ++o)
      out (o, j) = a[o];
  }
}

template <typename Scalar>
void
Mlp<Scalar>::backwardReference (const Eigen::Ref<const MatX<Scalar>>& in, const Eigen::Ref<const MatX<Scalar>>& dout,
                                MatX<Scalar>* din)
{
  const int K = numLayers ();
  if (din)
    din->resize (config_.n_input, in.cols ());
  for (Eigen::Index j = 0; j < in.cols (); ++j) {
    std::vector<std::vector<Scalar>> zs (K), hs (K + 1);
    hs[0].resize (in.rows ());
    for (Eigen::Index r = 0; r < in.rows (); ++r)
      hs[0][r] = in (r, j);
    for (int k = 0; k < K; ++k) {
      zs[k].resize (dims_[k + 1]);
      hs[k + 1].resize (dims_[k + 1]);
      for (int o = 0; o < dims_[k + 1]; ++o) {
        Scalar s = config_.biases ? params_[b_off_[k] + o] : Scalar (0);
        for (int i = 0; i < dims_[k]; ++i)
          s += params_[w_off_[k] + std::size_t (i) * dims_[k + 1] + o] * hs[k][i];
        zs[k][o] = s;
        hs[k + 1][o] = activate (k + 1 < K ? config_.activation : config_.output_activation, s);
      }
    }
    std::vector<Scalar> delta (config_.n_output);
    for (int o = 0; o < config_.n_output; ++o)
      delta[o] = activateBackward (config_.output_activation, zs[K - 1][o], hs[K][o], dout (o, j));
    for (int k = K - 1; k >= 0; --k) {
      std::vector<Scalar> prev (dims_[k], Scalar (0));
      for (int o = 0; o < dims_[k + 1]; ++o) {
        if (config_.biases)
          grads_[b_off_[k] + o] += delta[o];
        for (int i = 0; i < dims_[k]; ++i) {
          grads_[w_off_[k] + std::size_t (i) * dims_[k + 1] + o] += delta[o] * hs[k][i];
          prev[i] += params_[w_off_[k] + std::size_t (i) * dims_[k + 1] + o] * delta[o];
        }
      }
      if (k > 0)
        for (int i = 0; i < dims_[k]; ++i)
          prev[i] = activateBackward (config_.activation, zs[k - 1][i], hs[k][i], prev[i]);
      delta.swap (prev);
    }
    if (din)
      for (int i = 0; i < config_.n_input; ++i)
        (*din) (i, j) = delta[i];
  }
}

template class Mlp<float>;
template class Mlp<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
