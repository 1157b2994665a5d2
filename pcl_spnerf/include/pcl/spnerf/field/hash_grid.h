/*
 * pcl_spnerf — multi-resolution hash encoding (instant-ngp, Mueller et al. 2022).
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>

#include <cstdint>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Configuration of a HashGrid (JSON keys as tiny-cuda-nn's "HashGrid" encoding). */
struct HashGridConfig
{
  int n_levels = 16;            ///< L
  int n_features_per_level = 2; ///< F
  int log2_hashmap_size = 19;   ///< T: at most 2^T entries per level
  int base_resolution = 16;     ///< N_min (cells per unit-cube side at level 0)
  int max_resolution = 1024;    ///< N_max (cells per side at level L-1)
  float init_scale = 1e-4f;     ///< entries start uniform in [-init_scale, init_scale]
  std::uint64_t seed = 1337;    ///< initialization seed

  /** \brief Per-level growth factor b = exp((ln N_max - ln N_min) / (L - 1)). */
  double growthFactor () const;
  /** \brief The smallest valid configuration: a placeholder for an object that load() will
    * overwrite (the default one allocates and initialises its full tables first). */
  static HashGridConfig placeholder ();
  /** \brief The JSON keys (otype "HashGrid", n_levels, n_features_per_level,
    * log2_hashmap_size, base_resolution, max_resolution, init_scale, seed), listed once: read,
    * written and documented from here. tiny-cuda-nn's per_level_scale is not a key: the growth
    * per level is (max_resolution / base_resolution)^(1 / (n_levels - 1)). */
  static const config::Table<HashGridConfig>& table ();
  /** \brief Strict read (unknown keys and wrong types are InputErrors naming the key path),
    * then validate(). */
  static HashGridConfig fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
  /** \brief Throws InputError("hash grid", ...) on out-of-range values. */
  void validate () const;
  /** \brief Number of parameters a HashGrid of this config holds (computed without allocating). */
  std::size_t paramCount () const;
};

/** \brief How backward() scatters gradients into the tables from several threads.
  * kLevelPartition (default): each thread owns whole levels, so no two threads touch the same
  * entry; no atomics, no extra memory, and the result does not depend on the thread count.
  * kAtomic: threads split the points and use atomic adds (order, hence rounding, varies).
  * kPerThreadBuffer: threads split the points into private full-size gradient buffers that are
  * summed in thread order (deterministic for a fixed thread count, costs threads x table memory).
  * bench_field measures all three (doc/field.md has the numbers). */
enum class ScatterMode
{
  kLevelPartition,
  kAtomic,
  kPerThreadBuffer
};

/** \brief Multi-resolution hash encoding of points in the unit cube [0,1]^3.
  *
  * Level l has resolution N_l = floor(N_min b^l) cells per side and (N_l + 1)^3 grid vertices.
  * When (N_l + 1)^3 <= 2^T the level is a dense grid indexed x + (N_l+1)(y + (N_l+1) z);
  * otherwise vertex (x, y, z) maps to entry (x * 1 XOR y * 2654435761 XOR z * 805459861) mod 2^T
  * (32-bit unsigned arithmetic). The encoding of p is, per level, the trilinear interpolation
  * of the F-vectors at the 8 vertices of the cell containing N_l p:
  *   enc_l(p) = sum_{c in {0,1}^3} prod_d (c_d ? f_d : 1 - f_d) * theta_l[idx(floor(N_l p) + c)],
  * f = N_l p - floor(N_l p). Output: L*F rows (level-major: row l*F + k), one column per point.
  * Inputs outside [0,1] are clamped (their position gradient is zero in the clamped axes).
  * Parameters are stored level after level, entry after entry, feature after feature.
  */
template <typename Scalar>
class HashGrid
{
public:
  explicit HashGrid (const HashGridConfig& config = HashGridConfig ());

  const HashGridConfig& config () const { return config_; }
  /** \brief L * F. */
  int outputDims () const { return config_.n_levels * config_.n_features_per_level; }
  /** \brief N_l, cells per side at level l. */
  int levelResolution (int l) const { return res_[l]; }
  /** \brief Number of table entries (F scalars each) of level l. */
  std::uint32_t levelSize (int l) const { return sizes_[l]; }
  /** \brief True when level l is stored densely (no hashing, no collisions). */
  bool levelDense (int l) const { return dense_[l]; }
  /** \brief First entry of level l in params(). */
  std::size_t levelOffset (int l) const { return offsets_[l]; }
  /** \brief Table entry of integer vertex (x, y, z) at level l (dense index or spatial hash). */
  std::uint32_t entryIndex (int l, std::uint32_t x, std::uint32_t y, std::uint32_t z) const;

  std::size_t numParams () const { return params_.size (); }
  std::vector<Scalar>& params () { return params_; }
  const std::vector<Scalar>& params () const { return params_; }
  std::vector<Scalar>& grads () { return grads_; }
  const std::vector<Scalar>& grads () const { return grads_; }
  /** \brief Refills the tables uniformly in [-init_scale, init_scale] from a seed. */
  void initParams (std::uint64_t seed);
  /** \brief Sets all gradients to zero. */
  void zeroGrad ();
  /** \brief The parameter array for the optimizer. */
  ParamView<Scalar> paramView (const std::string& name = "encoding");

  /** \brief Encodes a batch. \param[in] x 3 x N positions in [0,1]^3 \param[out] out (L F) x N */
  void forward (const Eigen::Ref<const Mat3X<Scalar>>& x, MatX<Scalar>& out) const;

  /** \brief Backward pass: grads() += (d enc / d theta)^T dout; optionally dx = (d enc / d x)^T dout.
    * \param[in] x the positions given to forward
    * \param[in] dout dL/d(encoding), (L F) x N
    * \param[out] dx when non-null, dL/dx (3 x N, overwritten) */
  void backward (const Eigen::Ref<const Mat3X<Scalar>>& x, const Eigen::Ref<const MatX<Scalar>>& dout,
                 Mat3X<Scalar>* dx = nullptr);

  /** \brief Naive single-threaded reference of forward (point by point, corner by corner). */
  void forwardReference (const Eigen::Ref<const Mat3X<Scalar>>& x, MatX<Scalar>& out) const;
  /** \brief Naive single-threaded reference of backward. */
  void backwardReference (const Eigen::Ref<const Mat3X<Scalar>>& x, const Eigen::Ref<const MatX<Scalar>>& dout,
                          Mat3X<Scalar>* dx = nullptr);

  ScatterMode scatter_mode = ScatterMode::kLevelPartition;

private:
  void backwardLevelRange (int l0, int l1, const Eigen::Ref<const Mat3X<Scalar>>& x,
                           const Eigen::Ref<const MatX<Scalar>>& dout, Scalar* g, bool atomic, Eigen::Index i0,
                           Eigen::Index i1) const;

  HashGridConfig config_;
  std::vector<int> res_;
  std::vector<std::uint32_t> sizes_;
  std::vector<bool> dense_;
  std::vector<std::size_t> offsets_;
  std::vector<Scalar> params_;
  std::vector<Scalar> grads_;
};

extern template class HashGrid<float>;
extern template class HashGrid<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
