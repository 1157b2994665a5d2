/*
 * pcl_spnerf — relevancy of embeddings to a text query (SPNeRF eq. 6-7, after LERF).
 */
#pragma once

#include <pcl/spnerf/features/embedding.h>

#include <Eigen/Core>

#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief τ of eqs. 6 and 8: LERF's 10, which SPNeRF follows ("as proposed by LERF"; the paper's
  * eq. 6 as printed has τ = 1). The one default of every relevancy in the project: the merging
  * block, the baselines, the run configuration's merge.temperature and baseline.temperature. */
constexpr float kDefaultTemperature = 10.f;

/** \brief Row-major float matrix: one embedding per row (features/embedding.h). */
using EmbeddingMatrix = features::EmbeddingMatrix;

/** \brief Normalises every row to unit length (rows of norm < 1e-12 are left as zero). */
void
normalizeRows (EmbeddingMatrix& m);

/** \brief The label-free calibration of the `... calibrated` rows (doc/baselines.md): removes
  * the scene's shared component, m_i ← normalize(m_i − (1/n) Σ_j m_j) over the n rows with a
  * non-zero norm (the scene-mean feature, each row counted once with its unit direction);
  * zero rows stay zero. Not in any paper: image features of one scene share a large component
  * (CLIP's shared image direction; the image–text modality gap keeps it away from every text),
  * and a field or a fusion that keeps it reads every point as the class nearest to it. */
void
removeSharedComponent (EmbeddingMatrix& m);

/** \brief Relevancy of each embedding to each positive query (eq. 6-7):
  *
  *   F(a, b)   = exp(τ · cos(a, b))
  *   R(f, pos) = min_k  F(f, pos) / (F(f, pos) + F(f, neg_k))
  *             = min_k  1 / (1 + exp(τ · (cos(f, neg_k) − cos(f, pos))))
  *
  * i.e. the pairwise softmax of the positive against each canonical negative, keeping the
  * worst case. The paper's eq. 6 has τ = 1; LERF's implementation (which the paper follows,
  * "as proposed by LERF") multiplies the similarities by τ = 10 before the softmax. With τ = 1
  * cosine differences of CLIP embeddings (typically < 0.1) give relevancies within ±0.03 of
  * 0.5; τ only rescales, the ranking for one query is the same.
  *
  * \param[in] feats N×D embeddings (normalised inside when normalize is true)
  * \param[in] positives C×D query embeddings
  * \param[in] negatives K×D canonical negative embeddings (K ≥ 1)
  * \param[in] temperature τ
  * \param[in] normalize normalise all rows first
  * \return N×C relevancies in (0, 1)
  */
Eigen::MatrixXf
relevancy (const EmbeddingMatrix& feats, const EmbeddingMatrix& positives, const EmbeddingMatrix& negatives,
           float temperature = kDefaultTemperature, bool normalize = true);

/** \brief The same relevancy from precomputed cosine similarities: sim_pos N×C, sim_neg N×K. */
Eigen::MatrixXf
relevancyFromSimilarities (const Eigen::MatrixXf& sim_pos, const Eigen::MatrixXf& sim_neg, float temperature);

/** \brief Index of the median of values[0..n) (stride apart): the element of rank (n − 1) / 2
  * in ascending order (the lower median for even n, so it is always an actual sample, as the
  * superpoint embedding must be), ties broken by position. -1 for n = 0. */
int
medianIndex (const float* values, int n, int stride = 1);

/** \brief The value of the element medianIndex (values, n) picks, without sorting: a copy in
  * \a scratch (reused between calls) and std::nth_element. Equal values are equal, so the tie
  * order does not matter. n >= 1. */
float
medianValue (const float* values, int n, std::vector<float>& scratch);

} // namespace merging
} // namespace spnerf
} // namespace pcl
