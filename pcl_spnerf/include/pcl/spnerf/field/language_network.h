/*
 * pcl_spnerf — the scale-conditioned language network F_lang(x, s) (LERF, SPNeRF eq. 1).
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>
#include <pcl/spnerf/field/hash_grid.h>
#include <pcl/spnerf/field/mlp.h>

#include <nlohmann/json.hpp>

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
/** \brief Architecture of the language network. LERF uses two hash grids (12 levels each,
  * resolutions 16→128 and 128→512, 8 features per level, table 2^19) and a 256-wide MLP; the
  * CPU default here is smaller (see doc/field.md for the measured cost).
  * JSON: {"grids": [HashGrid, ...], "network": {"n_neurons", "n_hidden_layers"}, "out_dim"}. */
struct LanguageNetworkConfig
{
  std::vector<HashGridConfig> grids;
  int n_neurons = 64;
  int n_hidden_layers = 2;
  int out_dim = 512; ///< CLIP embedding dimension D
  std::uint64_t seed = 7;

  LanguageNetworkConfig (); ///< two grids: 8 levels 16→128 and 8 levels 128→512, 2 features, 2^18
  /** \brief The smallest valid configuration: a placeholder for an object that load() will
    * overwrite (the default one allocates and initialises its full tables first). */
  static LanguageNetworkConfig placeholder ();
  /** \brief The JSON keys, listed once (read, written, documented): grids (a non-empty array of
    * HashGrid configs, each read from HashGridConfig's defaults), network {n_neurons,
    * n_hidden_layers}, out_dim, seed. */
  static const config::Table<LanguageNetworkConfig>& table ();
  static LanguageNetworkConfig fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
  /** \brief Throws InputError("language network config", ...) on out-of-range values. */
  void validate () const;
  int inputDims () const; ///< sum of grid outputs + 1 (the scale)
};

/** \brief What forward() keeps for backward(). */
template <typename Scalar>
struct LanguageNetworkContext
{
  Mat3X<Scalar> positions;
  MatX<Scalar> input; ///< concatenated grid features and scale, inputDims() x N
  MlpContext<Scalar> mlp;
  // renderRays() only:
  std::vector<int> offsets; ///< packed ray layout (R + 1 entries)
  VecX<Scalar> weights;     ///< S rendering weights w_i
  MatX<Scalar> hidden_rays; ///< H_r = Σ_i w_i h_i, n_neurons x R (last hidden activations)
  VecX<Scalar> weight_sums; ///< ω_r = Σ_i w_i, R
};

/** \brief F_lang(x, s) = MLP([enc_1(x); ...; enc_G(x); s]): unit-cube positions x and a scale s
  * per point (unit-cube units: the world size of the CLIP crop the point should answer for) →
  * an unnormalised D-dimensional embedding. Rendering (weights from the radiance field) and the
  * normalisation to the unit sphere happen outside (eq. 1). Backward accumulates into grads(). */
template <typename Scalar>
class LanguageNetwork
{
public:
  explicit LanguageNetwork (const LanguageNetworkConfig& config = LanguageNetworkConfig ());

  const LanguageNetworkConfig& config () const { return config_; }
  int outputDims () const { return config_.out_dim; }
  std::size_t numParams () const;

  /** \param[in] positions 3 x N unit-cube points \param[in] scales N scales
    * \param[out] out D x N \param[out] ctx for backward (nullable) */
  void forward (const Mat3X<Scalar>& positions, const VecX<Scalar>& scales, MatX<Scalar>& out,
                LanguageNetworkContext<Scalar>* ctx = nullptr) const;
  /** \brief grads() += dL/dparams for dL/dout (D x N). */
  void backward (const LanguageNetworkContext<Scalar>& ctx, const MatX<Scalar>& dout);

  /** \brief Renders packed rays: out.col(r) = Σ_{i in ray r} w_i F_lang(x_i, s_i) (eq. 1 before the
    * normalisation), computed before the (linear) output layer:
    *   Σ_i w_i (W h_i + b) = W H_r + b ω_r,   H_r = Σ_i w_i h_i,  ω_r = Σ_i w_i,
    * h_i the last hidden activation of sample i (Mlp::forwardHidden / applyOutput), so the
    * n_neurons → D layer runs once per ray instead of once per sample. Equal to forward()
    * followed by the weighted sum up to rounding; a ray without samples gives 0.
    * \param[in] positions 3 x S \param[in] scales S \param[in] offsets R + 1 entries, ray r owns
    * samples [offsets[r], offsets[r+1]) \param[in] weights S (need not sum to 1)
    * \param[out] out D x R \param[out] ctx for renderRaysBackward() (nullable) */
  void renderRays (const Mat3X<Scalar>& positions, const VecX<Scalar>& scales, const std::vector<int>& offsets,
                   const VecX<Scalar>& weights, MatX<Scalar>& out, LanguageNetworkContext<Scalar>* ctx = nullptr) const;
  /** \brief grads() += dL/dparams for G = dL/dout (D x R) of renderRays():
    *   dW += G Hᵀ, db += G ω, dh_i = w_i Wᵀ G_r, then dh_i back through the hidden layers and grids. */
  void renderRaysBackward (const LanguageNetworkContext<Scalar>& ctx, const MatX<Scalar>& dout);

  void zeroGrad ();
  /** \brief "<prefix>grid0", "<prefix>grid1", ..., then the MLP's views. */
  std::vector<ParamView<Scalar>> paramViews (const std::string& prefix = "language.");
  std::vector<HashGrid<Scalar>>& grids () { return grids_; }
  Mlp<Scalar>& network () { return mlp_; }

  /** \brief Binary, versioned (magic "SPLN"): config JSON, then every parameter array. */
  void save (std::ostream& os) const;
  /** \brief Loads a saved network. With the same architecture the parameters are copied into
    * the existing arrays (ParamViews held by an optimizer stay valid); otherwise the network
    * is replaced. */
  void load (std::istream& is, const std::string& source);

private:
  void encode (const Mat3X<Scalar>& positions, const VecX<Scalar>& scales, MatX<Scalar>& input) const;
  void backwardGrids (const Mat3X<Scalar>& positions, const MatX<Scalar>& din);

  LanguageNetworkConfig config_;
  std::vector<HashGrid<Scalar>> grids_;
  Mlp<Scalar> mlp_;
};

extern template class LanguageNetwork<float>;
extern template class LanguageNetwork<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
