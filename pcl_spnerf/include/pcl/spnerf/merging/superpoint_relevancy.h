/*
 * pcl_spnerf — the merging block without PCL types: representative points per superpoint,
 * their cached embeddings, and per-class superpoint relevancy (SPNeRF §3.3).
 */
#pragma once

#include <pcl/spnerf/merging/affinity.h>
#include <pcl/spnerf/merging/relevancy.h>

#include <functional>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief Field query: embeddings (one row per point, any norm) of world points at one scale
  * (features/embedding.h). */
using EmbedFunction = features::EmbedFunction;

/** \brief How the scales enter a query. */
enum class ScaleSelection
{
  Mean,        ///< relevancy averaged over the scales (the paper averages scales in training)
  BestPerQuery ///< LERF: per query, the scale whose best superpoint relevancy is highest
};

/** \brief Embeddings of the N_p farthest-point-sampled points of every superpoint at every
  * scale: computed once per processed scene, so a new text query is a matrix product. */
struct SuperpointEmbeddings
{
  std::vector<float> scales;              ///< the query scales
  std::vector<int> offsets;               ///< superpoint s owns samples [offsets[s], offsets[s+1])
  std::vector<int> sample_points;         ///< point index of each sample
  std::vector<EmbeddingMatrix> per_scale; ///< per scale: samples × D, unit rows

  int superpoints () const { return offsets.empty () ? 0 : int (offsets.size ()) - 1; }
  int samples () const { return int (sample_points.size ()); }
  int dim () const { return per_scale.empty () ? 0 : int (per_scale[0].cols ()); }

  /** \brief Binary save/load (versioned, checksummed); load throws InputError naming the file. */
  void save (const std::string& path) const;
  static SuperpointEmbeddings load (const std::string& path);
  /** \brief load() on file bytes already in memory / on the payload after the checked header. */
  static SuperpointEmbeddings fromBytes (const std::string& bytes, const std::string& name);
  static SuperpointEmbeddings parsePayload (const std::string& payload, const std::string& name);
};

/** \brief Samples N_p points per superpoint by FPS and queries the field at every scale. */
SuperpointEmbeddings
computeSuperpointEmbeddings (const std::vector<Eigen::Vector3f>& points,
                             const std::vector<std::vector<int>>& superpoints, int samples_per_superpoint,
                             const std::vector<float>& scales, const EmbedFunction& embed);

/** \brief Parameters of the merging block. */
struct MergeParams
{
  float temperature = kDefaultTemperature; ///< τ of eq. 6 (see relevancy())
  bool use_affinity = true;                ///< eq. 8-10 on/off (the "w/o affinity" ablation)
  int affinity_count = 5;                  ///< N_a
  float affinity_weight = 1.f;             ///< w
  AffinityScaling scaling = AffinityScaling::Paper;
  ScaleSelection scale_selection = ScaleSelection::BestPerQuery;
  /// The `spnerf calibrated` row, not the paper's: removeSharedComponent() on every scale's
  /// sample embeddings (over all superpoints) before eq. 6-10
  bool calibrated = false;
};

/** \brief Superpoint relevancies for C queries. */
struct MergeResult
{
  Eigen::MatrixXf relevancy;     ///< superpoints × C: R_sp, median over the samples (eq. 6-7)
  Eigen::MatrixXf scaled;        ///< superpoints × C: R*_sp (eq. 10), = relevancy without affinity
  std::vector<int> chosen_scale; ///< per query: the scale index used (-1 = mean over scales)
  std::vector<int> labels;       ///< per superpoint: arg-max_c scaled (−1 for an empty superpoint)
};

/** \brief Relevancy, affinity and class per superpoint for the queries (C×D text embeddings)
  * against the canonical negatives (K×D). */
MergeResult
mergeSuperpoints (const SuperpointEmbeddings& cache, const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives,
                  const MergeParams& params);

} // namespace merging
} // namespace spnerf
} // namespace pcl
