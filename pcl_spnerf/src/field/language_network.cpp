#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/field/language_network.h>

#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace field
{
namespace
{
constexpr std::uint32_t kLangMagic = 0x4E4C5053u; // "SPLN"
constexpr std::uint32_t kLangVersion = 1;

template <typename Scalar>
void
writeParams (std::ostream& os, const std::vector<Scalar>& v)
{
  bin::writeU64 (os, v.size ());
  if constexpr (std::is_same<Scalar, float>::value)
    bin::writeFloats (os, v.data (), v.size ());
  else
    bin::writeDoubles (os, v.data (), v.size ());
}

template <typename Scalar>
void
readParams (std::istream& is, std::vector<Scalar>& v, const std::string& source, const std::string& what)
{
  const std::uint64_t n = bin::readU64 (is, source);
  require (n == v.size (), source,
           what + ": " + std::to_string (n) + " parameters, the architecture needs " + std::to_string (v.size ()));
  if constexpr (std::is_same<Scalar, float>::value)
    bin::readFloats (is, v.data (), v.size (), source);
  else
    bin::readDoubles (is, v.data (), v.size (), source);
}
} // namespace

LanguageNetworkConfig::LanguageNetworkConfig ()
{
  HashGridConfig a;
  a.n_levels = 8;
  a.n_features_per_level = 2;
  a.log2_hashmap_size = 18;
  a.base_resolution = 16;
  a.max_resolution = 128;
  a.seed = 2001;
  HashGridConfig b = a;
  b.base_resolution = 128;
  b.max_resolution = 512;
  b.seed = 2002;
  grids = {a, b};
}

int
LanguageNetworkConfig::inputDims () const
{
  int n = 1;
  for (const auto& g : grids)
    n += g.n_levels * g.n_features_per_level;
  return n;
}

LanguageNetworkConfig
LanguageNetworkConfig::placeholder ()
{
  LanguageNetworkConfig c;
  c.grids = {HashGridConfig::placeholder ()};
  c.n_neurons = 1;
  c.n_hidden_layers = 0;
  c.out_dim = 1;
  return c;
}

const config::Table<LanguageNetworkConfig>&
LanguageNetworkConfig::table ()
{
  using S = LanguageNetworkConfig;
  config::Field<S> grids;
  grids.name = "grids";
  grids.doc = "the hash grids (a non-empty array of HashGrid configs)";
  grids.read = [] (S& s, const nlohmann::json& v, const config::Where& w, std::set<std::string>* given) {
    if (!v.is_array () || v.empty ())
      w.fail ("must be a non-empty array of HashGrid configs, got " + v.dump ());
    s.grids.clear ();
    for (std::size_t i = 0; i < v.size (); ++i) {
      HashGridConfig g;
      HashGridConfig::table ().read (g, v[i], w.index (i), nullptr);
      s.grids.push_back (g);
    }
    if (given)
      given->insert (w.path);
  };
  grids.write = [] (const S& s) {
    nlohmann::json a = nlohmann::json::array ();
    for (const auto& g : s.grids)
      a.push_back (g.toJson ());
    return a;
  };
  grids.subkeys = [] {
    std::vector<std::string> k;
    for (const auto& g : HashGridConfig::table ().keys ())
      k.push_back ("[]." + g);
    return k;
  };
  static const config::Table<S> network ({
      config::field ("n_neurons", &S::n_neurons, "width"),
      config::field ("n_hidden_layers", &S::n_hidden_layers, "hidden layers"),
  });
  static const config::Table<S> t ({
      grids,
      config::group ("network", network, "the MLP"),
      config::field ("out_dim", &S::out_dim, "embedding dimension D"),
      config::field ("seed", &S::seed, "initialisation seed"),
  });
  return t;
}

LanguageNetworkConfig
LanguageNetworkConfig::fromJson (const nlohmann::json& j)
{
  const config::Where w{"language network config", ""};
  if (!j.is_object ())
    w.fail ("expected a JSON object");
  LanguageNetworkConfig c;
  table ().read (c, j, w);
  c.validate ();
  return c;
}

void
LanguageNetworkConfig::validate () const
{
  for (const auto& g : grids)
    g.validate ();
  if (out_dim < 1 || out_dim > 8192 || n_neurons < 1 || n_neurons > 4096 || n_hidden_layers < 0 || n_hidden_layers > 16)
    throw InputError ("language network config", "out_dim, n_neurons or n_hidden_layers out of range");
}

nlohmann::json
LanguageNetworkConfig::toJson () const
{
  return table ().write (*this);
}

namespace
{
MlpConfig
mlpConfig (const LanguageNetworkConfig& c)
{
  MlpConfig m;
  m.n_input = c.inputDims ();
  m.n_output = c.out_dim;
  m.n_neurons = c.n_neurons;
  m.n_hidden_layers = c.n_hidden_layers;
  m.seed = c.seed;
  return m;
}
} // namespace

template <typename Scalar>
LanguageNetwork<Scalar>::LanguageNetwork (const LanguageNetworkConfig& config)
  : config_ (config), mlp_ (mlpConfig (config))
{
  for (const auto& g : config_.grids)
    grids_.emplace_back (g);
}

template <typename Scalar>
std::size_t
LanguageNetwork<Scalar>::numParams () const
{
  std::size_t n = mlp_.numParams ();
  for (const auto& g : grids_)
    n += g.numParams ();
  return n;
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::encode (const Mat3X<Scalar>& positions, const VecX<Scalar>& scales, MatX<Scalar>& input) const
{
  const Eigen::Index N = positions.cols ();
  input.resize (config_.inputDims (), N);
  Eigen::Index row = 0;
  MatX<Scalar> enc;
  for (const auto& g : grids_) {
    g.forward (positions, enc);
    input.middleRows (row, enc.rows ()) = enc;
    row += enc.rows ();
  }
  input.row (row) = scales.transpose ();
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::backwardGrids (const Mat3X<Scalar>& positions, const MatX<Scalar>& din)
{
  Eigen::Index row = 0;
  for (auto& g : grids_) {
    const Eigen::Index n = g.outputDims ();
    const MatX<Scalar> d = din.middleRows (row, n);
    g.backward (positions, d, nullptr);
    row += n;
  }
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::forward (const Mat3X<Scalar>& positions, const VecX<Scalar>& scales, MatX<Scalar>& out,
                                  LanguageNetworkContext<Scalar>* ctx) const
{
  const Eigen::Index N = positions.cols ();
  if (scales.size () != N)
    throw std::invalid_argument ("LanguageNetwork::forward: one scale per position is needed");
  MatX<Scalar> input;
  encode (positions, scales, input);
  if (ctx) {
    ctx->positions = positions;
    ctx->input = std::move (input);
    mlp_.forward (ctx->input, out, &ctx->mlp);
  }
  else
    mlp_.forward (input, out, nullptr);
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::backward (const LanguageNetworkContext<Scalar>& ctx, const MatX<Scalar>& dout)
{
  MatX<Scalar> din;
  mlp_.backward (ctx.mlp, dout, &din);
  backwardGrids (ctx.positions, din);
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::renderRays (const Mat3X<Scalar>& positions, const VecX<Scalar>& scales,
                                     const std::vector<int>& offsets, const VecX<Scalar>& weights, MatX<Scalar>& out,
                                     LanguageNetworkContext<Scalar>* ctx) const
{
  const Eigen::Index N = positions.cols ();
  if (scales.size () != N || weights.size () != N)
    throw std::invalid_argument ("LanguageNetwork::renderRays: one scale and one weight per position are needed");
  if (offsets.empty () || offsets.front () != 0 || offsets.back () != N)
    throw std::invalid_argument ("LanguageNetwork::renderRays: offsets must run from 0 to the number of samples");
  for (std::size_t r = 0; r + 1 < offsets.size (); ++r)
    if (offsets[r + 1] < offsets[r])
      throw std::invalid_argument ("LanguageNetwork::renderRays: offsets must not decrease");
  const int R = static_cast<int> (offsets.size ()) - 1;
  MatX<Scalar> input_local, hidden;
  MatX<Scalar>& input = ctx ? ctx->input : input_local;
  encode (positions, scales, input);
  mlp_.forwardHidden (input, hidden, ctx ? &ctx->mlp : nullptr);
  // Composite the last hidden activations per ray: H_r = Σ_i w_i h_i, ω_r = Σ_i w_i.
  MatX<Scalar> H_local;
  VecX<Scalar> ws_local;
  MatX<Scalar>& H = ctx ? ctx->hidden_rays : H_local;
  VecX<Scalar>& ws = ctx ? ctx->weight_sums : ws_local;
  H.setZero (hidden.rows (), R);
  ws.setZero (R);
#pragma omp parallel for schedule(static, 64)
  for (int r = 0; r < R; ++r)
    for (int i = offsets[std::size_t (r)]; i < offsets[std::size_t (r) + 1]; ++i) {
      H.col (r) += weights[i] * hidden.col (i);
      ws[r] += weights[i];
    }
  mlp_.applyOutput (H, ws, out);
  if (ctx) {
    ctx->positions = positions;
    ctx->offsets = offsets;
    ctx->weights = weights;
  }
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::renderRaysBackward (const LanguageNetworkContext<Scalar>& ctx, const MatX<Scalar>& dout)
{
  const int R = static_cast<int> (ctx.offsets.size ()) - 1;
  if (R < 0 || ctx.hidden_rays.cols () != R || dout.cols () != R || dout.rows () != config_.out_dim)
    throw std::invalid_argument (
        "LanguageNetwork::renderRaysBackward: context not from renderRays() or dout shape wrong");
  MatX<Scalar> dH;
  mlp_.applyOutputBackward (ctx.hidden_rays, ctx.weight_sums, dout, &dH);
  // dh_i = w_i dL/dH_r for sample i of ray r.
  MatX<Scalar> dh (dH.rows (), ctx.positions.cols ());
#pragma omp parallel for schedule(static, 64)
  for (int r = 0; r < R; ++r)
    for (int i = ctx.offsets[std::size_t (r)]; i < ctx.offsets[std::size_t (r) + 1]; ++i)
      dh.col (i) = ctx.weights[i] * dH.col (r);
  MatX<Scalar> din;
  mlp_.backwardHidden (ctx.mlp, dh, &din);
  backwardGrids (ctx.positions, din);
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::zeroGrad ()
{
  for (auto& g : grids_)
    g.zeroGrad ();
  mlp_.zeroGrad ();
}

template <typename Scalar>
std::vector<ParamView<Scalar>>
LanguageNetwork<Scalar>::paramViews (const std::string& prefix)
{
  std::vector<ParamView<Scalar>> v;
  for (std::size_t i = 0; i < grids_.size (); ++i)
    v.push_back (grids_[i].paramView (prefix + "grid" + std::to_string (i)));
  for (auto& p : mlp_.paramViews (prefix + "net."))
    v.push_back (p);
  return v;
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::save (std::ostream& os) const
{
  bin::writeU32 (os, kLangMagic);
  bin::writeU32 (os, kLangVersion);
  bin::writeU32 (os, sizeof (Scalar));
  bin::writeString (os, config_.toJson ().dump ());
  for (const auto& g : grids_)
    writeParams (os, g.params ());
  writeParams (os, mlp_.params ());
}

template <typename Scalar>
void
LanguageNetwork<Scalar>::load (std::istream& is, const std::string& source)
{
  require (bin::readU32 (is, source) == kLangMagic, source, "not a language network (bad magic)");
  const std::uint32_t ver = bin::readU32 (is, source);
  require (ver == kLangVersion, source, "unsupported language network version " + std::to_string (ver));
  require (bin::readU32 (is, source) == sizeof (Scalar), source, "language network stored with another scalar type");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse (bin::readString (is, source, 1 << 20));
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (source, std::string ("bad language network config JSON: ") + e.what ());
  }
  const LanguageNetworkConfig cfg = LanguageNetworkConfig::fromJson (j);
  // Check the parameter count against the stream before allocating (a corrupt config could
  // ask for many huge grids).
  std::uint64_t n_params = mlpConfig (cfg).paramCount ();
  for (const auto& g : cfg.grids)
    n_params += g.paramCount ();
  const std::uint64_t left = bin::remaining (is);
  require (n_params <= left / sizeof (Scalar), source,
           "truncated language network: its config needs " + std::to_string (n_params) + " parameters but " +
               std::to_string (left) + " bytes are left");
  LanguageNetwork<Scalar> n (cfg);
  for (std::size_t i = 0; i < n.grids_.size (); ++i)
    readParams (is, n.grids_[i].params (), source, "language grid " + std::to_string (i));
  readParams (is, n.mlp_.params (), source, "language network");
  if (n.config_.toJson () == config_.toJson ()) {
    // Same architecture: copy into the existing arrays, so optimizer views stay valid.
    for (std::size_t i = 0; i < grids_.size (); ++i)
      grids_[i].params () = n.grids_[i].params ();
    mlp_.params () = n.mlp_.params ();
  }
  else
    *this = std::move (n);
}

template class LanguageNetwork<float>;
template class LanguageNetwork<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
