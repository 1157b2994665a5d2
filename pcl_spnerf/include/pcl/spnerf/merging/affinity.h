/*
 * pcl_spnerf — superpoint affinity (SPNeRF eq. 8-10).
 */
#pragma once

#include <pcl/spnerf/merging/relevancy.h>

#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief How eq. 10 uses the affinity weight w. */
enum class AffinityScaling
{
  /** R* = R · w · (1 + (A − min A)) exactly as printed. w multiplies every class alike, so it
    * cannot change the arg-max; it only scales the reported scores. */
  Paper,
  /** R* = R · (1 + w · (A − min A)): w sets how strongly affinity re-ranks (w = 1 gives the
    * same labels as Paper). */
  Weighted
};

/** \brief Result of the affinity block for one class. */
struct AffinityResult
{
  std::vector<int> positives; ///< the N_a superpoints of highest relevancy (descending)
  std::vector<int> negatives; ///< the N_a superpoints of lowest relevancy (ascending)
  Eigen::VectorXf affinity;   ///< A_sp per superpoint (eq. 9)
  Eigen::VectorXf scaled;     ///< R*_sp per superpoint (eq. 10)
};

/** \brief Affinity-scaled relevancy of every superpoint for one class (eq. 8-10).
  *
  * With R_n the superpoint relevancies and f_n the superpoint embeddings (the embedding of
  * each superpoint's median-relevancy point for this class):
  *   P = the N_a superpoints of highest R, Q = the N_a of lowest R (ties → lower index),
  *   A_{n,j} = min_{k∈Q} F(f_n, f_j) / (F(f_n, f_j) + F(f_n, f_k)),   F(a,b) = exp(τ cos(a,b))  (eq. 8)
  *   A_n     = (1/N_a) Σ_{j∈P} R_j · A_{n,j}                                                     (eq. 9)
  *   R*_n    = R_n · w · (1 + (A_n − min_m A_m))    (Paper)   or   R_n · (1 + w (A_n − min_m A_m))  (eq. 10)
  * N_a is clamped to the number of superpoints.
  *
  * \param[in] relevancy R_n, one per superpoint
  * \param[in] embeddings f_n, one row per superpoint (normalised inside)
  * \param[in] count N_a
  * \param[in] weight w
  * \param[in] temperature τ (as in relevancy())
  * \param[in] scaling how w enters eq. 10
  */
AffinityResult
affinity (const Eigen::VectorXf& relevancy, const EmbeddingMatrix& embeddings, int count, float weight,
          float temperature = kDefaultTemperature, AffinityScaling scaling = AffinityScaling::Paper);

} // namespace merging
} // namespace spnerf
} // namespace pcl
