/*
 * pcl_spnerf — small fully-connected network, batched through Eigen GEMMs.
 */
#pragma once

#include <pcl/spnerf/field/activation.h>
#include <pcl/spnerf/field/field_common.h>

#include <cstdint>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Configuration of an Mlp (JSON keys as tiny-cuda-nn's "FullyFusedMLP"). */
struct MlpConfig
{
  int n_input = 32;
  int n_output = 16;
  int n_neurons = 64;      ///< width of every hidden layer
  int n_hidden_layers = 1; ///< 0 gives a single linear layer
  Activation activation = Activation::kReLU;
  Activation output_activation = Activation::kNone;
  bool biases = true;
  std::uint64_t seed = 1;

  /** \brief Keys: n_neurons, n_hidden_layers, activation, output_activation, biases, seed;
    * n_input / n_output come from the caller (the composing model knows them). */
  static MlpConfig fromJson (const nlohmann::json& j, int n_input, int n_output);
  nlohmann::json toJson () const;
  void validate () const;
  /** \brief Number of parameters an Mlp of this config holds (computed without allocating). */
  std::size_t paramCount () const;
};

/** \brief What forward() keeps for backward(): the input and every layer's output. */
template <typename Scalar>
struct MlpContext
{
  std::vector<MatX<Scalar>> h; ///< h[0] = input, h[k] = output of hidden layer k (post-activation)
  MatX<Scalar> z_out;          ///< output pre-activation
  MatX<Scalar> out;            ///< output (post-activation)
};

/** \brief y = f_out(W_K g(... g(W_1 x + b_1) ...) + b_K), batch as columns.
  *
  * Layer k maps n_{k-1} -> n_k: z_k = W_k h_{k-1} + b_k, h_k = g(z_k). Backward:
  *   delta_K = dL/dy * f_out'(z_K);  dL/dW_k = delta_k h_{k-1}^T;  dL/db_k = sum_cols delta_k;
  *   delta_{k-1} = (W_k^T delta_k) * g'(z_{k-1});  dL/dx = W_1^T delta_1.
  * The batch is split into at most 64 contiguous groups fixed by N alone (not by the thread count),
  * each group's weight gradient is summed in a private buffer and the groups are reduced in order,
  * so results are bit-identical for any thread count. Weights start Xavier-uniform, biases 0.
  * Parameters: per layer, W_k (column-major, n_k x n_{k-1}) then b_k.
  */
template <typename Scalar>
class Mlp
{
public:
  explicit Mlp (const MlpConfig& config);

  const MlpConfig& config () const { return config_; }
  int numLayers () const { return config_.n_hidden_layers + 1; }
  int layerIn (int k) const { return dims_[k]; }
  int layerOut (int k) const { return dims_[k + 1]; }

  std::size_t numParams () const { return params_.size (); }
  std::vector<Scalar>& params () { return params_; }
  const std::vector<Scalar>& params () const { return params_; }
  std::vector<Scalar>& grads () { return grads_; }
  const std::vector<Scalar>& grads () const { return grads_; }
  /** \brief Offsets of W_k and b_k in params(). */
  std::size_t weightOffset (int k) const { return w_off_[k]; }
  std::size_t biasOffset (int k) const { return b_off_[k]; }
  void initParams (std::uint64_t seed);
  void zeroGrad ();
  /** \brief Two views: weights (weight decay applies) and biases. Biases are stored right after
    * each layer's weights, so views are per layer: "<prefix>.W<k>", "<prefix>.b<k>". */
  std::vector<ParamView<Scalar>> paramViews (const std::string& prefix);

  /** \brief Evaluates the network. \param[in] in n_input x N \param[out] out n_output x N
    * \param[out] ctx when non-null, keeps what backward() needs */
  void forward (const Eigen::Ref<const MatX<Scalar>>& in, MatX<Scalar>& out, MlpContext<Scalar>* ctx = nullptr) const;

  /** \brief grads() += dL/dparams; din (if non-null) = dL/din (overwritten).
    * \param[in] ctx from forward() \param[in] dout dL/dout, n_output x N */
  void backward (const MlpContext<Scalar>& ctx, const Eigen::Ref<const MatX<Scalar>>& dout,
                 MatX<Scalar>* din = nullptr);

  /** \name Rendering before the output layer (only when output_activation == kNone).
    *
    * With a linear output layer y = W_K h + b_K, a weighted sum of outputs over a group of
    * samples (a ray) equals the output layer applied once to the weighted sum of last hidden
    * activations:
    *   Σ_i w_i (W_K h_i + b_K) = W_K (Σ_i w_i h_i) + b_K (Σ_i w_i) = W_K H + b_K ω.
    * forwardHidden() gives h_i, the caller composites H and ω, applyOutput() maps them to y.
    * Backward, with G = dL/dy per group:  dL/dW_K += G Hᵀ,  dL/db_K += G ω,  dL/dH = W_K^T G
    * (applyOutputBackward), then dL/dh_i = w_i dL/dH of its group, and backwardHidden() takes
    * dL/dh_i through the hidden layers. Each throws std::logic_error if output_activation is not
    * kNone. Thread-count independent rounding, as forward()/backward(). */
  ///@{
  /** \brief Every layer but the output one: hidden = h_{K-1} (n_neurons x N; the input itself when
    * n_hidden_layers == 0). \param[out] ctx when non-null, keeps what backwardHidden() needs
    * (ctx->h as forward() fills it; z_out and out are left empty). */
  void forwardHidden (const Eigen::Ref<const MatX<Scalar>>& in, MatX<Scalar>& hidden,
                      MlpContext<Scalar>* ctx = nullptr) const;
  /** \brief out = W_K H + b_K ωᵀ. \param[in] H layerIn(K-1) x R composited hidden activations
    * \param[in] wsum R weights ω_r multiplying the bias (all ones gives the plain output layer)
    * \param[out] out n_output x R */
  void applyOutput (const Eigen::Ref<const MatX<Scalar>>& H, const Eigen::Ref<const VecX<Scalar>>& wsum,
                    MatX<Scalar>& out) const;
  /** \brief grads() of the output layer += (dW_K = G Hᵀ, db_K = G ω); dH (if non-null) = W_Kᵀ G
    * (overwritten). \param[in] dout G = dL/dout, n_output x R */
  void applyOutputBackward (const Eigen::Ref<const MatX<Scalar>>& H, const Eigen::Ref<const VecX<Scalar>>& wsum,
                            const Eigen::Ref<const MatX<Scalar>>& dout, MatX<Scalar>* dH = nullptr);
  /** \brief grads() of the hidden layers += dL/dparams for dL/dhidden (n_neurons x N, the
    * per-sample gradient of forwardHidden()'s output); din (if non-null) = dL/din (overwritten).
    * \param[in] ctx from forwardHidden() */
  void backwardHidden (const MlpContext<Scalar>& ctx, const Eigen::Ref<const MatX<Scalar>>& dhidden,
                       MatX<Scalar>* din = nullptr);
  ///@}

  /** \brief Naive reference (plain loops, single thread). */
  void forwardReference (const Eigen::Ref<const MatX<Scalar>>& in, MatX<Scalar>& out) const;
  /** \brief Naive reference backward (recomputes the forward). */
  void backwardReference (const Eigen::Ref<const MatX<Scalar>>& in, const Eigen::Ref<const MatX<Scalar>>& dout,
                          MatX<Scalar>* din = nullptr);

  /** \brief Multiply-adds per sample of one forward pass (sum of n_k n_{k-1}). */
  std::size_t macsPerSample () const;

private:
  MlpConfig config_;
  std::vector<int> dims_;
  std::vector<std::size_t> w_off_, b_off_;
  std::vector<Scalar> params_, grads_;
};

extern template class Mlp<float>;
extern template class Mlp<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
