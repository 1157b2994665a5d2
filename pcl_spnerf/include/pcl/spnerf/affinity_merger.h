/*
 * pcl_spnerf — AffinityMerger: class labels per point from a language field and superpoints
 * (SPNeRF §3.3, eq. 6-10).
 */
#pragma once

#include <pcl/PointIndices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>

#include <memory>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief Assigns a class to every superpoint, and so to every point, from a trained language
  * field: farthest point sampling of N_p points per superpoint, relevancy of their
  * embeddings to each class against canonical negatives (eq. 6-7), median per superpoint,
  * affinity against the N_a most / least relevant superpoints (eq. 8-10), arg-max class.
  *
  * The field is any function (points, scale) → embeddings (setEmbeddingFunction; a trained
  * LanguageField provides one). The sampled embeddings are cached (computeEmbeddings /
  * getEmbeddings / setEmbeddings), so a new query over a processed scene is a matrix product.
  * The cache belongs to one input: setInputCloud, setIndices, setSuperpoints,
  * setEmbeddingFunction (a new field), setSamplesPerSuperpoint and setScales drop it, and
  * the cloud and indices it was computed for are compared again before every use (as PCL's
  * segmenters keep their search tree in step with the input). A cloud edited in place must be
  * handed in again with setInputCloud.
  *
  * Instantiated in the library for PCL_SPNERF_POINT_TYPES (common/instantiate.h); define
  * PCL_NO_PRECOMPILE or include impl/affinity_merger.hpp for other types.
  *
  * Bad input (no cloud, no field, no superpoints, an index outside the cloud, queries of
  * another dimension than the field's) throws pcl::spnerf::InputError.
  *
  * \code
  * pcl::spnerf::AffinityMerger<pcl::PointXYZRGBNormal> merger;
  * merger.setInputCloud (cloud);
  * merger.setSuperpoints (superpoints);          // from SupervoxelGraphCut::segment
  * merger.setEmbeddingFunction (field_query);
  * merger.setQueries (class_text_embeddings);    // C x D, CLIP text encoder
  * merger.setNegatives (negative_text_embeddings);
  * std::vector<int> labels;                      // one class id per point, -1 outside superpoints
  * merger.segment (labels);
  * \endcode
  */
template <typename PointT>
class AffinityMerger : public pcl::PCLBase<PointT>
{
public:
  using Ptr = std::shared_ptr<AffinityMerger<PointT>>;
  using ConstPtr = std::shared_ptr<const AffinityMerger<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using EmbeddingMatrix = merging::EmbeddingMatrix;

  AffinityMerger () = default;
  ~AffinityMerger () override = default;

  /** \brief The cloud to label; drops cached embeddings of another cloud. */
  void setInputCloud (const typename PointCloud::ConstPtr& cloud) override
  {
    pcl::PCLBase<PointT>::setInputCloud (cloud);
    cache_valid_ = false;
  }
  /** \brief Points to label (the others get −1); each overload drops the cached embeddings. */
  void setIndices (const pcl::IndicesPtr& indices) override
  {
    pcl::PCLBase<PointT>::setIndices (indices);
    cache_valid_ = false;
  }
  void setIndices (const pcl::IndicesConstPtr& indices) override
  {
    pcl::PCLBase<PointT>::setIndices (indices);
    cache_valid_ = false;
  }
  void setIndices (const pcl::PointIndicesConstPtr& indices) override
  {
    pcl::PCLBase<PointT>::setIndices (indices);
    cache_valid_ = false;
  }
  void setIndices (std::size_t row_start, std::size_t col_start, std::size_t nb_rows, std::size_t nb_cols) override
  {
    pcl::PCLBase<PointT>::setIndices (row_start, col_start, nb_rows, nb_cols);
    cache_valid_ = false;
  }

  /** \brief The superpoints (e.g. from SupervoxelGraphCut::segment); indices into the input cloud. */
  void setSuperpoints (const std::vector<pcl::PointIndices>& superpoints)
  {
    superpoints_ = superpoints;
    cache_valid_ = false;
  }
  /** \brief The field query (points in world coordinates, scale) → embeddings. A new field is
    * a new function: set it again after retraining a field in place. */
  void setEmbeddingFunction (merging::EmbedFunction f)
  {
    embed_ = std::move (f);
    cache_valid_ = false;
  }
  /** \brief Text embeddings of the classes, C×D (normalised inside). */
  void setQueries (const EmbeddingMatrix& q) { queries_ = q; }
  /** \brief Canonical negatives, K×D (LERF's "object", "things", "stuff", "texture"). */
  void setNegatives (const EmbeddingMatrix& n) { negatives_ = n; }
  /** \brief N_p, representative points per superpoint (default 32). */
  void setSamplesPerSuperpoint (int n)
  {
    samples_ = n;
    cache_valid_ = false;
  }
  int getSamplesPerSuperpoint () const { return samples_; }
  /** \brief N_a, positive / negative superpoints of the affinity (default 5). */
  void setAffinityCount (int n) { params_.affinity_count = n; }
  /** \brief w of eq. 10 (default 1). */
  void setAffinityWeight (float w) { params_.affinity_weight = w; }
  /** \brief Turns the affinity refinement (eq. 8-10) on or off. */
  void setUseAffinity (bool on) { params_.use_affinity = on; }
  /** \brief τ of eq. 6 (default 10, LERF's). */
  void setTemperature (float t) { params_.temperature = t; }
  /** \brief Query scales of the language field (default {0.5}, in the field's scale unit). */
  void setScales (const std::vector<float>& s)
  {
    scales_ = s;
    cache_valid_ = false;
  }
  /** \brief How the scales enter a query (default: LERF's best scale per query). */
  void setScaleSelection (merging::ScaleSelection s) { params_.scale_selection = s; }
  /** \brief All merging parameters at once. */
  void setParams (const merging::MergeParams& p) { params_ = p; }
  const merging::MergeParams& getParams () const { return params_; }

  /** \brief Labels every input point with the class of its superpoint (−1 for points in no
    * superpoint or outside the indices); computes the embeddings first when the cache is
    * stale. Throws InputError for missing or inconsistent inputs. */
  void segment (std::vector<int>& labels);

  /** \brief Per-superpoint relevancies of the last segment() (superpoints × classes). */
  const Eigen::MatrixXf& getSuperpointRelevancy () const { return result_.relevancy; }
  /** \brief Per-superpoint affinity-scaled relevancies of the last segment(). */
  const Eigen::MatrixXf& getScaledRelevancy () const { return result_.scaled; }
  /** \brief Per-superpoint class of the last segment(). */
  const std::vector<int>& getSuperpointLabels () const { return result_.labels; }

  /** \brief Relevancy per point for one text query (its superpoint's relevancy; NaN for
    * points in no superpoint), from the cached embeddings — the field is queried only when
    * the cache is stale (computeEmbeddings). */
  std::vector<float> computePointRelevancy (const EmbeddingMatrix& query);

  /** \brief Queries the field for the sampled embeddings of every superpoint, unless the
    * cache already holds them for this cloud, these indices and superpoints. */
  void computeEmbeddings ();
  /** \brief True when the cache holds embeddings of the current input (no field query needed). */
  bool hasEmbeddings () const { return cacheCurrent (); }
  /** \brief The cached sampled embeddings; throws std::logic_error when they are stale or were
    * never computed (call computeEmbeddings, segment or setEmbeddings first). */
  const merging::SuperpointEmbeddings& getEmbeddings () const;
  /** \brief Reuses embeddings computed earlier (e.g. loaded from disk) for the current cloud,
    * indices and superpoints: call it after setInputCloud / setIndices / setSuperpoints, which
    * drop them. */
  void setEmbeddings (merging::SuperpointEmbeddings e);

protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;
  using pcl::PCLBase<PointT>::fake_indices_;
  using pcl::PCLBase<PointT>::initCompute;
  using pcl::PCLBase<PointT>::deinitCompute;

  std::vector<std::vector<int>> superpointLists () const;
  /** \brief The cache was filled for the input and indices set now. */
  bool cacheCurrent () const { return cache_valid_ && cache_input_ == input_ && cache_indices_ == userIndices (); }
  /** \brief The indices the user set; null for none (PCLBase's "fake" all-points indices). */
  pcl::IndicesPtr userIndices () const { return (indices_ && !fake_indices_) ? indices_ : pcl::IndicesPtr (); }
  void markCacheCurrent ();

  std::vector<pcl::PointIndices> superpoints_;
  merging::EmbedFunction embed_;
  EmbeddingMatrix queries_, negatives_;
  int samples_ = 32;
  std::vector<float> scales_ = {0.5f};
  merging::MergeParams params_;
  merging::SuperpointEmbeddings cache_;
  bool cache_valid_ = false;
  typename PointCloud::ConstPtr cache_input_; ///< the cloud the cache was computed for
  pcl::IndicesPtr cache_indices_;             ///< and its indices (compared by identity)
  merging::MergeResult result_;
};

} // namespace spnerf
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl/spnerf/impl/affinity_merger.hpp>
#endif
