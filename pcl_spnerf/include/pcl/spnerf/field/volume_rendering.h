/*
 * pcl_spnerf — volume rendering of packed ray samples (paper eq. 1), forward and exact backward.
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>

#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Samples of many rays, packed: ray r owns samples [offsets[r], offsets[r+1]), ordered
  * front to back. Sample i sits at distance t[i] along its ray and stands for an interval of
  * length dt[i]. */
struct PackedSamples
{
  std::vector<int> offsets{0}; ///< R + 1 entries
  std::vector<float> t, dt;    ///< per sample
  Mat3X<float> positions;      ///< 3 x S, unit-cube sample positions
  Mat3X<float> dirs;           ///< 3 x S, unit ray direction of each sample
  std::vector<int> ray_index;  ///< per sample: its ray

  int numRays () const { return static_cast<int> (offsets.size ()) - 1; }
  int numSamples () const { return offsets.back (); }
};

/** \brief What the forward pass produces (and the backward pass reuses). */
template <typename Scalar>
struct RenderResult
{
  MatX<Scalar> values;        ///< D x R: sum_i w_i v_i + (1 - A) bg
  VecX<Scalar> opacity;       ///< R: A = sum_i w_i = 1 - T_{m+1}
  VecX<Scalar> depth;         ///< R: sum_i w_i t_i (expected distance; background contributes 0)
  VecX<Scalar> weights;       ///< S: w_i
  VecX<Scalar> transmittance; ///< S: T_i (before sample i)
  std::vector<int> n_used;    ///< R: samples used before early termination (m)
};

/** \brief Volume rendering (eq. 1, NeRF quadrature) of per-sample values of any dimension D.
  * Per ray with samples i = 0..n-1:
  *   alpha_i = 1 - exp(-sigma_i dt_i),  T_i = prod_{j<i} (1 - alpha_j) = exp(-sum_{j<i} sigma_j dt_j),
  *   w_i = T_i alpha_i,  A = sum_i w_i,  V = sum_i w_i v_i + (1 - A) bg,  depth = sum_i w_i t_i.
  * Early termination: once T_i < t_threshold the remaining samples are dropped (m = i), exactly as
  * if they were not there (the backward is consistent with it). t_threshold = 0 disables it.
  * \param[in] offsets packed ray layout (R + 1 entries) \param[in] sigma S densities (>= 0)
  * \param[in] dt S interval lengths \param[in] t S distances (for depth; may be null: depth = 0)
  * \param[in] values D x S per-sample values \param[in] bg D background value (empty: zero)
  * \param[out] out the rendered result */
template <typename Scalar>
void
renderForward (const std::vector<int>& offsets, const Scalar* sigma, const Scalar* dt, const Scalar* t,
               const MatX<Scalar>& values, const VecX<Scalar>& bg, Scalar t_threshold, RenderResult<Scalar>& out);

/** \brief Exact backward of renderForward, O(n) per ray with suffix sums. With the upstream
  * gradients g = dL/dV (D x R), g_A = dL/dA, g_d = dL/ddepth and, per sample,
  *   s_i = g . v_i + g_d t_i + (g_A - g . bg)
  * (A = sum w_i makes the background and opacity terms per-sample constants):
  *   dL/dv_i = w_i g,    dL/dsigma_k = dt_k ( T_{k+1} s_k - sum_{i>k} w_i s_i ),
  * using dw_k/dsigma_k = dt_k T_{k+1} and dw_i/dsigma_k = -dt_k w_i for i > k.
  * \param[in] dvalues g (D x R) \param[in] dopacity g_A (R) or null \param[in] ddepth g_d (R) or null
  * \param[out] dsigma S (overwritten) \param[out] dsample_values D x S (overwritten; null to skip) */
template <typename Scalar>
void
renderBackward (const std::vector<int>& offsets, const Scalar* sigma, const Scalar* dt, const Scalar* t,
                const MatX<Scalar>& values, const VecX<Scalar>& bg, const RenderResult<Scalar>& fwd,
                const MatX<Scalar>& dvalues, const VecX<Scalar>* dopacity, const VecX<Scalar>* ddepth,
                VecX<Scalar>& dsigma, MatX<Scalar>* dsample_values);

/** \brief Renders extra per-sample features (e.g. language embeddings, D2 x S) with weights from a
  * previous renderForward: F = sum_i w_i f_i (no background). Backward: dL/df_i = w_i g. */
template <typename Scalar>
void
renderFeatures (const std::vector<int>& offsets, const VecX<Scalar>& weights, const MatX<Scalar>& features,
                MatX<Scalar>& out);

/** \brief The samples of each ray before its early termination: ray r keeps its first
  * n_used[r] samples (RenderResult::n_used of renderForward), all fields of \a s alike.
  * Rendering the kept samples gives the same result (the dropped ones have weight 0).
  * \param[out] kept when non-null, the index in \a s of each kept sample */
PackedSamples
compactSamples (const PackedSamples& s, const std::vector<int>& n_used, std::vector<int>* kept = nullptr);

/** \brief LERF's language samples: per ray the (at most) k samples of largest weight (torch.topk
  * over the ray's weights; ties go to the earlier sample), kept in their order along the ray.
  * \param[in] weights one per sample of \a s \param[out] kept the index in \a s of each kept
  * sample (their weights are weights[kept[j]]) */
PackedSamples
heaviestSamples (const PackedSamples& s, const VecX<float>& weights, int k, std::vector<int>& kept);

/** \brief Per-ray backgrounds (instant-ngp's random background): from a result rendered over
  * black (bg = 0), V_r = V0_r + (1 - A_r) bg_r for each ray r (bg: D x R). */
template <typename Scalar>
inline MatX<Scalar>
compositeBackground (const RenderResult<Scalar>& over_black, const MatX<Scalar>& bg)
{
  MatX<Scalar> v = over_black.values;
  for (Eigen::Index r = 0; r < v.cols (); ++r)
    v.col (r) += (Scalar (1) - over_black.opacity (r)) * bg.col (r);
  return v;
}

/** \brief Backward of compositeBackground: with g = dL/dV, dL/dV0 = g and
  * dL/dA_r = -g_r . bg_r; pass g and the returned dL/dA (R) to renderBackward (bg = 0). */
template <typename Scalar>
inline VecX<Scalar>
compositeBackgroundOpacityGrad (const MatX<Scalar>& dvalues, const MatX<Scalar>& bg)
{
  return -(dvalues.cwiseProduct (bg)).colwise ().sum ().transpose ();
}

} // namespace field
} // namespace spnerf
} // namespace pcl
