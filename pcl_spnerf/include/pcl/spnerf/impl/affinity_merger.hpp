#pragma once

#include <pcl/spnerf/affinity_merger.h>

#include <limits>
#include <stdexcept>
#include <string>

namespace pcl
{
namespace spnerf
{
template <typename PointT>
std::vector<std::vector<int>>
AffinityMerger<PointT>::superpointLists () const
{
  const std::size_t n = input_ ? input_->size () : 0;
  std::vector<char> allowed (n, indices_ ? 0 : 1);
  if (indices_)
    for (int i : *indices_)
      if (i >= 0 && std::size_t (i) < n)
        allowed[i] = 1;
  std::vector<std::vector<int>> lists;
  lists.reserve (superpoints_.size ());
  for (const auto& sp : superpoints_) {
    std::vector<int> l;
    l.reserve (sp.indices.size ());
    for (int i : sp.indices) {
      if (i < 0 || std::size_t (i) >= n)
        throw InputError ("AffinityMerger", "superpoint index " + std::to_string (i) +
                                                " is outside the input cloud of " + std::to_string (n) + " points");
      if (allowed[i])
        l.push_back (i);
    }
    lists.push_back (std::move (l));
  }
  return lists;
}

template <typename PointT>
void
AffinityMerger<PointT>::markCacheCurrent ()
{
  cache_valid_ = true;
  cache_input_ = input_;
  cache_indices_ = userIndices ();
}

template <typename PointT>
void
AffinityMerger<PointT>::computeEmbeddings ()
{
  if (cacheCurrent ())
    return;
  cache_valid_ = false;
  if (!input_)
    throw InputError ("AffinityMerger", "no input cloud");
  if (!embed_)
    throw InputError ("AffinityMerger", "no language field / embedding function");
  std::vector<Eigen::Vector3f> pts (input_->size ());
  for (std::size_t i = 0; i < pts.size (); ++i)
    pts[i] = (*input_)[i].getVector3fMap ();
  cache_ = merging::computeSuperpointEmbeddings (pts, superpointLists (), samples_, scales_, embed_);
  markCacheCurrent ();
}

template <typename PointT>
const merging::SuperpointEmbeddings&
AffinityMerger<PointT>::getEmbeddings () const
{
  if (!cacheCurrent ())
    throw std::logic_error ("AffinityMerger::getEmbeddings: no embeddings of the current input "
                            "(call computeEmbeddings, segment or setEmbeddings first)");
  return cache_;
}

template <typename PointT>
void
AffinityMerger<PointT>::setEmbeddings (merging::SuperpointEmbeddings e)
{
  cache_ = std::move (e);
  markCacheCurrent ();
}

template <typename PointT>
void
AffinityMerger<PointT>::segment (std::vector<int>& labels)
{
  labels.clear ();
  if (!initCompute ())
    throw InputError ("AffinityMerger", "no input cloud");
  if (superpoints_.empty ()) {
    deinitCompute ();
    throw InputError ("AffinityMerger", "no superpoints");
  }
  if (queries_.rows () == 0 || negatives_.rows () == 0) {
    deinitCompute ();
    throw InputError ("AffinityMerger", "queries and negatives are required");
  }
  try {
    computeEmbeddings ();
    if (cache_.superpoints () != int (superpoints_.size ()))
      throw InputError ("AffinityMerger", "the embeddings hold " + std::to_string (cache_.superpoints ()) +
                                              " superpoints, " + std::to_string (superpoints_.size ()) + " were set");
    result_ = merging::mergeSuperpoints (cache_, queries_, negatives_, params_);
  }
  catch (...) {
    deinitCompute ();
    throw;
  }
  labels.assign (input_->size (), -1);
  const auto lists = superpointLists ();
  for (std::size_t sp = 0; sp < lists.size (); ++sp)
    for (int i : lists[sp])
      labels[i] = result_.labels[sp];
  deinitCompute ();
}

template <typename PointT>
std::vector<float>
AffinityMerger<PointT>::computePointRelevancy (const EmbeddingMatrix& query)
{
  if (!input_)
    throw InputError ("AffinityMerger", "no input cloud");
  if (negatives_.rows () == 0)
    throw InputError ("AffinityMerger", "negatives are required");
  computeEmbeddings ();
  if (cache_.superpoints () != int (superpoints_.size ()))
    throw InputError ("AffinityMerger", "the embeddings hold " + std::to_string (cache_.superpoints ()) +
                                            " superpoints, " + std::to_string (superpoints_.size ()) + " were set");
  merging::MergeParams p = params_;
  p.use_affinity = false;
  const auto r = merging::mergeSuperpoints (cache_, query, negatives_, p);
  std::vector<float> out (input_->size (), std::numeric_limits<float>::quiet_NaN ());
  const auto lists = superpointLists ();
  for (std::size_t sp = 0; sp < lists.size (); ++sp)
    for (int i : lists[sp])
      out[i] = r.relevancy (Eigen::Index (sp), 0);
  return out;
}

} // namespace spnerf
} // namespace pcl

/** \brief Instantiates AffinityMerger<T> (src/merging/affinity_merger.cpp expands it over
  * PCL_SPNERF_POINT_TYPES). */
#define PCL_INSTANTIATE_AffinityMerger(T) template class pcl::spnerf::AffinityMerger<T>;
