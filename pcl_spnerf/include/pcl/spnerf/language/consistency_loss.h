/*
 * pcl_spnerf — superpoint consistency loss L_c_batch (SPNeRF eq. 3-4): pair sampling inside
 * superpoints and the loss through the language network.
 */
#pragma once

#include <pcl/spnerf/field/language_network.h>

#include <cstdint>
#include <random>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace language
{
/** \brief Draws pairs of distinct cloud points that lie in the same superpoint.
  * The first point of a pair is uniform over the points of superpoints with at least two
  * points (so large superpoints get proportionally more pairs), the second uniform over the
  * other points of its superpoint. Deterministic for a given generator state. */
class SuperpointPairSampler
{
public:
  /** \param[in] labels superpoint id per point (−1 = in no superpoint, skipped) */
  explicit SuperpointPairSampler (const std::vector<int>& labels);

  /** \brief Number of points eligible as a pair member. */
  std::size_t eligiblePoints () const { return eligible_.size (); }
  /** \brief Appends n pairs (point indices) to first / second. No-op when no superpoint has two points. */
  void sample (std::size_t n, std::mt19937_64& rng, std::vector<int>& first, std::vector<int>& second) const;

private:
  std::vector<int> eligible_;      ///< points of superpoints with >= 2 points
  std::vector<int> members_;       ///< points grouped by superpoint
  std::vector<int> start_, count_; ///< per eligible point: its superpoint's range in members_
};

/** \brief L_c_batch for the pairs (x_i, x_j) (unit-cube positions, 3 x P each) at S scales:
  *
  *   L = (1/P) Σ_pairs (1/S) Σ_k h(f(x_i, s_k) − f(x_j, s_k)),
  *   h(d) = ½‖d‖² if ‖d‖ ≤ δ, δ‖d‖ − ½δ² otherwise                          (eq. 3-4)
  *
  * where f is the language network's embedding normalised to the unit sphere (the same
  * normalisation as the rendered features, so δ is a distance between unit vectors, ≤ 2).
  * When `backward` is true, weight · dL/dθ is accumulated into the network's gradients.
  *
  * `centered`: f is instead the embedding minus the mean embedding of the batch at that scale
  * (the 2P points, with the gradient through the mean), then normalised:
  *   f_i = (y_i − μ_k) / ‖y_i − μ_k‖,  μ_k = (1/2P) Σ_{batch at s_k} y,
  * backward: dL/dy_i = g_i − (1/2P) Σ_batch g (g = dL/d(y − μ) through the normalisation).
  * The plain form can be lowered for every pair at once by adding one shared vector to all
  * embeddings (the normalised features then close up into a narrow cone around it, and the
  * language loss barely resists: its targets share a large component too); the centered form
  * is invariant to that shift and to the scale of the deviations, so it can only be lowered by
  * making the points of a superpoint alike (doc/field.md, "The consistency loss and the cone").
  * \return L (unweighted) */
template <typename Scalar>
Scalar
consistencyLoss (field::LanguageNetwork<Scalar>& net, const field::Mat3X<Scalar>& xi, const field::Mat3X<Scalar>& xj,
                 const std::vector<Scalar>& scales, Scalar delta, Scalar weight, bool backward, bool centered = false);

/** \brief y = x / ‖x‖ per column, and its backward dx = (g − y (y·g)) / ‖x‖. */
template <typename Scalar>
void
normalizeColumns (const field::MatX<Scalar>& x, field::MatX<Scalar>& y, field::VecX<Scalar>& norms);
template <typename Scalar>
void
normalizeColumnsBackward (const field::MatX<Scalar>& y, const field::VecX<Scalar>& norms, const field::MatX<Scalar>& g,
                          field::MatX<Scalar>& dx);

} // namespace language
} // namespace spnerf
} // namespace pcl
