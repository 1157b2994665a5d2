/*
 * pcl_spnerf — radiance field composition, backward, serialization.
 */
#include <pcl/spnerf/field/radiance_field.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include <fstream>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace field
{
namespace
{
MlpConfig
densityConfig (const RadianceFieldConfig& c)
{
  MlpConfig m;
  m.n_input = c.encoding.n_levels * c.encoding.n_features_per_level;
  m.n_output = 1 + c.n_geo_features;
  m.n_neurons = c.density_neurons;
  m.n_hidden_layers = c.density_hidden_layers;
  m.output_activation = Activation::kNone;
  m.seed = c.seed + 1;
  return m;
}

MlpConfig
colorConfig (const RadianceFieldConfig& c)
{
  MlpConfig m;
  m.n_input = c.sh_degree * c.sh_degree + 1 + c.n_geo_features;
  m.n_output = 3;
  m.n_neurons = c.color_neurons;
  m.n_hidden_layers = c.color_hidden_layers;
  m.output_activation = Activation::kSigmoid;
  m.seed = c.seed + 2;
  return m;
}

HashGridConfig
gridConfig (const RadianceFieldConfig& c)
{
  HashGridConfig g = c.encoding;
  g.seed = c.seed;
  return g;
}
} // namespace

RadianceFieldConfig
RadianceFieldConfig::placeholder ()
{
  RadianceFieldConfig c;
  c.encoding = HashGridConfig::placeholder ();
  c.n_geo_features = 0;
  c.sh_degree = 1;
  c.density_neurons = c.color_neurons = 1;
  c.density_hidden_layers = c.color_hidden_layers = 0;
  return c;
}

const config::Table<RadianceFieldConfig>&
RadianceFieldConfig::table ()
{
  using S = RadianceFieldConfig;
  static const config::Table<S> density ({
      config::field ("n_neurons", &S::density_neurons, "width"),
      config::field ("n_hidden_layers", &S::density_hidden_layers, "hidden layers"),
  });
  static const config::Table<S> color ({
      config::field ("n_neurons", &S::color_neurons, "width"),
      config::field ("n_hidden_layers", &S::color_hidden_layers, "hidden layers"),
  });
  static const config::Table<S> t ({
      config::section ("encoding", &S::encoding, HashGridConfig::table (), "the position encoding"),
      config::field ("n_geo_features", &S::n_geo_features, "the density MLP outputs 1 + n_geo_features"),
      config::field ("sh_degree", &S::sh_degree, "spherical-harmonics degree of the view directions"),
      config::field ("seed", &S::seed, "seeds all three parts"),
      config::group ("density_network", density, "the density MLP"),
      config::group ("color_network", color, "the colour MLP"),
  });
  return t;
}

RadianceFieldConfig
RadianceFieldConfig::fromJson (const nlohmann::json& j)
{
  RadianceFieldConfig c;
  table ().read (c, j, config::Where{"radiance field config", ""});
  c.validate ();
  return c;
}

void
RadianceFieldConfig::validate () const
{
  const std::string ctx = "radiance field config";
  encoding.validate ();
  require (n_geo_features >= 0 && n_geo_features <= 256, ctx, "n_geo_features must be in [0, 256]");
  require (sh_degree >= 1 && sh_degree <= 4, ctx, "sh_degree must be in [1, 4]");
  densityConfig (*this).validate ();
  colorConfig (*this).validate ();
}

nlohmann::json
RadianceFieldConfig::toJson () const
{
  return table ().write (*this);
}

template <typename Scalar>
RadianceField<Scalar>::RadianceField (const RadianceFieldConfig& config)
  : config_ (config), grid_ (gridConfig (config)), density_ (densityConfig (config)), color_ (colorConfig (config))
{
  sh_.degree = config_.sh_degree;
}

template <typename Scalar>
void
RadianceField<Scalar>::density (const Mat3X<Scalar>& positions, VecX<Scalar>& sigma,
                                RadianceFieldContext<Scalar>* ctx) const
{
  RadianceFieldContext<Scalar> local;
  RadianceFieldContext<Scalar>& c = ctx ? *ctx : local;
  grid_.forward (positions, c.encoding);
  density_.forward (c.encoding, c.density_out, ctx ? &c.density_ctx : nullptr);
  sigma = c.density_out.row (0).transpose ().unaryExpr ([] (Scalar v) { return activate (Activation::kTruncExp, v); });
  if (ctx) {
    c.positions = positions;
    c.has_color = false;
  }
}

template <typename Scalar>
void
RadianceField<Scalar>::forward (const Mat3X<Scalar>& positions, const Mat3X<Scalar>& dirs, VecX<Scalar>& sigma,
                                MatX<Scalar>& rgb, RadianceFieldContext<Scalar>* ctx) const
{
  require (dirs.cols () == positions.cols (), "radiance field", "positions and dirs must have the same count");
  RadianceFieldContext<Scalar> local;
  RadianceFieldContext<Scalar>& c = ctx ? *ctx : local;
  density (positions, sigma, &c);
  colorForward (c.density_out, dirs, rgb, ctx ? &c.color_ctx : nullptr);
  c.has_color = true;
}

template <typename Scalar>
void
RadianceField<Scalar>::densityFeatures (const Mat3X<Scalar>& positions, VecX<Scalar>& sigma, MatX<Scalar>& h) const
{
  MatX<Scalar> encoding;
  grid_.forward (positions, encoding);
  density_.forward (encoding, h, nullptr);
  sigma = h.row (0).transpose ().unaryExpr ([] (Scalar v) { return activate (Activation::kTruncExp, v); });
}

template <typename Scalar>
void
RadianceField<Scalar>::color (const MatX<Scalar>& h, const Mat3X<Scalar>& dirs, MatX<Scalar>& rgb) const
{
  require (dirs.cols () == h.cols () && h.rows () == density_.config ().n_output, "radiance field",
           "color: h must be the density network's output, one column per direction");
  colorForward (h, dirs, rgb, nullptr);
}

template <typename Scalar>
void
RadianceField<Scalar>::colorForward (const MatX<Scalar>& h, const Mat3X<Scalar>& dirs, MatX<Scalar>& rgb,
                                     MlpContext<Scalar>* ctx) const
{
  MatX<Scalar> sh;
  sh_.forward (dirs, sh);
  MatX<Scalar> color_in (sh.rows () + h.rows (), dirs.cols ());
  color_in.topRows (sh.rows ()) = sh;
  color_in.bottomRows (h.rows ()) = h;
  color_.forward (color_in, rgb, ctx);
}

template <typename Scalar>
void
RadianceField<Scalar>::backward (const RadianceFieldContext<Scalar>& ctx, const VecX<Scalar>& dsigma,
                                 const MatX<Scalar>& drgb, Mat3X<Scalar>* dpositions)
{
  const Eigen::Index n = ctx.positions.cols ();
  require (dsigma.size () == n, "radiance field", "backward: dsigma must have one entry per sample");
  MatX<Scalar> dout = MatX<Scalar>::Zero (ctx.density_out.rows (), n);
  if (drgb.size ()) {
    require (ctx.has_color && drgb.rows () == 3 && drgb.cols () == n, "radiance field",
             "backward: drgb needs a forward() context and 3 x N values");
    MatX<Scalar> dcolor_in;
    color_.backward (ctx.color_ctx, drgb, &dcolor_in);
    dout = dcolor_in.bottomRows (ctx.density_out.rows ());
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar z = ctx.density_out (0, i);
    dout (0, i) += activateBackward (Activation::kTruncExp, z, std::exp (z), dsigma (i));
  }
  MatX<Scalar> denc;
  density_.backward (ctx.density_ctx, dout, &denc);
  grid_.backward (ctx.positions, denc, dpositions);
}

template <typename Scalar>
void
RadianceField<Scalar>::zeroGrad ()
{
  grid_.zeroGrad ();
  density_.zeroGrad ();
  color_.zeroGrad ();
}

template <typename Scalar>
std::vector<ParamView<Scalar>>
RadianceField<Scalar>::paramViews ()
{
  std::vector<ParamView<Scalar>> v{grid_.paramView ("encoding")};
  for (auto& p : density_.paramViews ("density"))
    v.push_back (p);
  for (auto& p : color_.paramViews ("color"))
    v.push_back (p);
  return v;
}

namespace
{
constexpr std::uint32_t kFieldMagic = 0x46525053; // "SPRF"
constexpr std::uint32_t kFieldVersion = 1;

template <typename Scalar>
void
writeArray (std::ostream& os, const std::vector<Scalar>& a)
{
  bin::writeU64 (os, a.size ());
  if (sizeof (Scalar) == 4)
    bin::writeFloats (os, reinterpret_cast<const float*> (a.data ()), a.size ());
  else
    bin::writeDoubles (os, reinterpret_cast<const double*> (a.data ()), a.size ());
}

template <typename Scalar>
void
readArray (std::istream& is, std::vector<Scalar>& a, const std::string& source, const char* what)
{
  const std::uint64_t n = bin::readU64 (is, source);
  require (n == a.size (), source, std::string ("parameter count of ") + what + " does not match its architecture");
  if (sizeof (Scalar) == 4)
    bin::readFloats (is, reinterpret_cast<float*> (a.data ()), a.size (), source);
  else
    bin::readDoubles (is, reinterpret_cast<double*> (a.data ()), a.size (), source);
}
} // namespace

template <typename Scalar>
void
RadianceField<Scalar>::save (std::ostream& os) const
{
  bin::writeU32 (os, kFieldMagic);
  bin::writeU32 (os, kFieldVersion);
  bin::writeU32 (os, sizeof (Scalar));
  bin::writeString (os, config_.toJson ().dump ());
  writeArray (os, grid_.params ());
  writeArray (os, density_.params ());
  writeArray (os, color_.params ());
}

template <typename Scalar>
void
RadianceField<Scalar>::load (std::istream& is, const std::string& source)
{
  require (bin::readU32 (is, source) == kFieldMagic, source, "not a radiance field file (bad magic)");
  const std::uint32_t ver = bin::readU32 (is, source);
  require (ver == kFieldVersion, source, "unsupported radiance field version " + std::to_string (ver));
  require (bin::readU32 (is, source) == sizeof (Scalar), source, "radiance field stored with another scalar type");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse (bin::readString (is, source, 1 << 20));
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (source, std::string ("bad config JSON: ") + e.what ());
  }
  const RadianceFieldConfig cfg = RadianceFieldConfig::fromJson (j);
  // The three arrays (count + values each) must be in the stream: check before allocating them
  // (a corrupt config could ask for a 2^26-entry grid of 32 levels).
  const std::uint64_t n_params = std::uint64_t (gridConfig (cfg).paramCount ()) + densityConfig (cfg).paramCount () +
                                 colorConfig (cfg).paramCount ();
  const std::uint64_t left = bin::remaining (is);
  require (n_params <= (left / sizeof (Scalar)), source,
           "truncated radiance field: its config needs " + std::to_string (n_params) + " parameters (" +
               std::to_string (n_params * sizeof (Scalar)) + " bytes) but " + std::to_string (left) +
               " bytes are left");
  RadianceField<Scalar> f (cfg);
  readArray (is, f.grid_.params (), source, "the encoding");
  readArray (is, f.density_.params (), source, "the density network");
  readArray (is, f.color_.params (), source, "the colour network");
  *this = std::move (f);
}

template <typename Scalar>
void
RadianceField<Scalar>::saveFile (const std::string& path) const
{
  writeFileAtomic (path, [this] (std::ostream& os) { save (os); });
}

template <typename Scalar>
void
RadianceField<Scalar>::loadFile (const std::string& path)
{
  std::ifstream is (path, std::ios::binary);
  require (static_cast<bool> (is), path, "cannot open");
  load (is, path);
}

template class RadianceField<float>;
template class RadianceField<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
