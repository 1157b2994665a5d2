/*
 * pcl_spnerf — radiance field: hash grid -> density MLP -> (SH(dir), geometry features) -> colour MLP.
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>
#include <pcl/spnerf/field/hash_grid.h>
#include <pcl/spnerf/field/mlp.h>
#include <pcl/spnerf/field/sh_encoding.h>

#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Architecture of a RadianceField (instant-ngp's NeRF network).
  * JSON: {"encoding": {HashGrid keys}, "density_network": {n_neurons, n_hidden_layers},
  *        "color_network": {n_neurons, n_hidden_layers}, "n_geo_features": 15, "sh_degree": 4}. */
struct RadianceFieldConfig
{
  HashGridConfig encoding;
  int n_geo_features = 15; ///< density MLP outputs 1 + n_geo_features
  int density_neurons = 64;
  int density_hidden_layers = 1;
  int color_neurons = 64;
  int color_hidden_layers = 2;
  int sh_degree = 4;
  std::uint64_t seed = 42; ///< seeds all three parts

  /** \brief The smallest valid configuration: a placeholder for an object that load() will
    * overwrite (the default one allocates and initialises its full tables first). */
  static RadianceFieldConfig placeholder ();
  /** \brief The JSON keys, listed once (read, written, documented): encoding (a HashGrid),
    * n_geo_features, sh_degree, seed, density_network / color_network {n_neurons, n_hidden_layers}. */
  static const config::Table<RadianceFieldConfig>& table ();
  static RadianceFieldConfig fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
  /** \brief Throws InputError on out-of-range values (the encoding and both MLPs included). */
  void validate () const;
};

/** \brief Intermediate values of one forward pass, kept for backward. */
template <typename Scalar>
struct RadianceFieldContext
{
  Mat3X<Scalar> positions;
  MatX<Scalar> encoding; ///< (L F) x N
  MlpContext<Scalar> density_ctx;
  MatX<Scalar> density_out; ///< (1 + G) x N, row 0 = log-density
  MlpContext<Scalar> color_ctx;
  bool has_color = false;
};

/** \brief sigma(x) = exp(h_0(x)), rgb(x, d) = sigmoid(c([SH(d); h(x)])), h = MLP_density(enc(x)).
  * The colour MLP sees the whole density output (log-density and geometry features), as in
  * instant-ngp. Positions are unit-cube coordinates; directions are unit vectors. Gradients
  * accumulate into the parts' grads() until zeroGrad(). Not thread-safe for concurrent backward.
  */
template <typename Scalar>
class RadianceField
{
public:
  explicit RadianceField (const RadianceFieldConfig& config = RadianceFieldConfig ());

  const RadianceFieldConfig& config () const { return config_; }
  HashGrid<Scalar>& encoding () { return grid_; }
  Mlp<Scalar>& densityNet () { return density_; }
  Mlp<Scalar>& colorNet () { return color_; }
  const HashGrid<Scalar>& encoding () const { return grid_; }
  const Mlp<Scalar>& densityNet () const { return density_; }
  const Mlp<Scalar>& colorNet () const { return color_; }
  std::size_t numParams () const { return grid_.numParams () + density_.numParams () + color_.numParams (); }

  /** \brief Density and colour at N samples. \param[out] ctx keeps what backward() needs (nullable) */
  void forward (const Mat3X<Scalar>& positions, const Mat3X<Scalar>& dirs, VecX<Scalar>& sigma, MatX<Scalar>& rgb,
                RadianceFieldContext<Scalar>* ctx = nullptr) const;
  /** \brief Density only (occupancy updates, density loss). */
  void density (const Mat3X<Scalar>& positions, VecX<Scalar>& sigma, RadianceFieldContext<Scalar>* ctx = nullptr) const;
  /** \brief Density and the density network's whole output h (row 0 the log-density, the rest
    * the geometry features the colour network sees), for inference: pass columns of h to
    * color() later. forward() = densityFeatures() + color(). */
  void densityFeatures (const Mat3X<Scalar>& positions, VecX<Scalar>& sigma, MatX<Scalar>& h) const;
  /** \brief Colours from the density network's output h (densityFeatures) and unit directions. */
  void color (const MatX<Scalar>& h, const Mat3X<Scalar>& dirs, MatX<Scalar>& rgb) const;

  /** \brief Accumulates dL/dparams. \param[in] dsigma dL/dsigma (N) \param[in] drgb dL/drgb (3 x N; may be
    * empty after density()) \param[out] dpositions optional dL/dpositions */
  void backward (const RadianceFieldContext<Scalar>& ctx, const VecX<Scalar>& dsigma, const MatX<Scalar>& drgb,
                 Mat3X<Scalar>* dpositions = nullptr);

  void zeroGrad ();
  /** \brief Parameter arrays for the optimizer, named "encoding", "density.W0", ..., "color.b2". */
  std::vector<ParamView<Scalar>> paramViews ();

  /** \brief Binary, versioned: magic "SPRF", version, scalar size, config JSON, then the parameters. */
  void save (std::ostream& os) const;
  /** \brief Replaces this field by the one in the stream (architecture included). */
  void load (std::istream& is, const std::string& source);
  void saveFile (const std::string& path) const;
  void loadFile (const std::string& path);

private:
  void colorForward (const MatX<Scalar>& h, const Mat3X<Scalar>& dirs, MatX<Scalar>& rgb,
                     MlpContext<Scalar>* ctx) const;

  RadianceFieldConfig config_;
  HashGrid<Scalar> grid_;
  Mlp<Scalar> density_;
  Mlp<Scalar> color_;
  SHEncoding sh_;
};

extern template class RadianceField<float>;
extern template class RadianceField<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
