/*
 * pcl_spnerf — the compact, memory-mapped form of a run's superpoint embeddings for text
 * queries (pcl_spnerf_query): half-precision sample embeddings, the query-independent part of
 * the relevancy precomputed, and the point -> superpoint map, so that a query is one pass over
 * the embeddings and a process loads nothing it does not read.
 */
#pragma once

#include <pcl/spnerf/merging/superpoint_relevancy.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief IEEE half precision, round to nearest even (overflow to infinity, subnormals kept). */
std::uint16_t
floatToHalf (float f);
float
halfToFloat (std::uint16_t h);

/** \brief The kernels of halfDots: the one the CPU runs fastest (chosen at run time), the plain
  * twin (one sum in order of d), or one ISA's (for tests and benchmarks). */
enum class HalfDotKernel
{
  kDispatched,
  kPlain,
  kAvx2,  ///< AVX2 + FMA + F16C: register blocks of 2 samples x 6 queries, 8 partial sums
  kAvx512 ///< AVX-512 F: register blocks of 3 samples x 8 queries, 16 partial sums
};

/** \brief Whether this CPU can run the kernel (kDispatched and kPlain: always). */
bool
halfDotKernelAvailable (HalfDotKernel kernel);

/** \brief dots[i C + c] = Σ_d q_c[d] e_i[d] for the C queries (rows of q, D floats each,
  * row-major) against every sample's half-precision embedding (D halves, samples after each
  * other): the kernel of QueryIndex::superpointRelevancy. Each SIMD kernel converts a block of
  * samples once and keeps the block's sums in registers, over chunks of 48 samples shared by
  * the threads. Throws std::invalid_argument for a kernel the CPU lacks.
  * \param[out] dots samples x C, row-major */
void
halfDots (const std::uint16_t* emb, std::size_t samples, int D, const float* q, int C, float* dots,
          HalfDotKernel kernel = HalfDotKernel::kDispatched);

/** \brief The query file ("query_index.bin" beside embeddings.bin): magic "SPNQIDX1", version,
  * then in 64-byte aligned sections: the scales, the superpoint offsets and sample points, per
  * scale the samples' unit embeddings in half precision (samples x D) and the largest
  * similarity of each sample to the negatives (float), per cloud point its superpoint label
  * (-1: none) and its position (3 floats, for the output cloud). Opened by memory mapping;
  * nothing is copied. */
class QueryIndex
{
public:
  /** \brief Writes the file (atomically) from the run's embeddings (unit rows, float), its
    * negatives (K x D, normalised here as mergeSuperpoints does) and the per-point superpoint
    * labels (-1 = in no superpoint) and positions. Throws InputError when they do not fit
    * together. */
  static void write (const std::string& path, const SuperpointEmbeddings& emb, const EmbeddingMatrix& negatives,
                     const std::vector<int>& point_labels, const std::vector<Eigen::Vector3f>& positions);
  /** \brief Maps a file written by write(); InputError naming the file for a missing, truncated
    * or inconsistent one (wrong magic, version, sizes, offsets or labels out of range). */
  static QueryIndex open (const std::string& path);

  int dim () const { return dim_; }
  int superpoints () const { return nsp_; }
  std::size_t samples () const { return samples_; }
  std::size_t points () const { return points_; }
  const std::vector<float>& scales () const { return scales_; }
  /** \brief Superpoint label of point i (-1: none). */
  const std::int32_t* pointLabels () const { return labels_; }
  /** \brief Position of point i: pointPositions()[3 i + a]. */
  const float* pointPositions () const { return positions_; }

  /** \brief Superpoint relevancies (superpoints x C) of the C queries (rows, any norm), as
    * mergeSuperpoints (…, use_affinity false) computes them from the float embeddings: per
    * sample 1 / (1 + exp(τ (max_k s_neg_k - s_pos))), the median over each superpoint's samples,
    * at the scale LERF picks per query (BestPerQuery) or averaged over the scales (Mean). The
    * half-precision embeddings change s_pos by ~1e-4 at most (tests: relevancy within 1e-3).
    * \param[out] chosen_scale per query the scale used (-1 for Mean; nullable) */
  Eigen::MatrixXf superpointRelevancy (const EmbeddingMatrix& queries, float temperature, ScaleSelection selection,
                                       std::vector<int>* chosen_scale = nullptr) const;
  /** \brief Per point the relevancy of its superpoint (NaN for a point in none). */
  std::vector<float> pointRelevancy (const Eigen::MatrixXf& superpoint_relevancy, int query) const;
  /** \brief The same into out[0, points()) (a caller's buffer, reused over queries). */
  void pointRelevancy (const Eigen::MatrixXf& superpoint_relevancy, int query, float* out) const;

private:
  struct Mapping;
  std::shared_ptr<Mapping> map_;
  std::string path_;
  int dim_ = 0, nsp_ = 0;
  std::size_t samples_ = 0, points_ = 0;
  std::vector<float> scales_;
  const std::int32_t* offsets_ = nullptr;
  const std::uint16_t* emb_ = nullptr; ///< scales x samples x dim
  const float* worst_ = nullptr;       ///< scales x samples
  const std::int32_t* labels_ = nullptr;
  const float* positions_ = nullptr;
};

} // namespace merging
} // namespace spnerf
} // namespace pcl
