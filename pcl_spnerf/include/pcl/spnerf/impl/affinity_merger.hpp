#pragma once

#include <pcl/spnerf/affinity_merger.h>

#include <limits>
#include <stdexcept>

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
        throw std::invalid_argument ("AffinityMerger: superpoint index " + std::to_string (i) +
                                     " is outside the input cloud");
      if (allowed[i])
        l.push_back (i);
    }
    lists.push_back (std::move (l));
  }
  return lists;
}

template <typename PointT>
const merging::SuperpointEmbeddings&
AffinityMerger<PointT>::getEmbeddings ()
{
  if (!cache_valid_) {
    if (!input_)
      throw std::invalid_argument ("AffinityMerger: no input cloud");
    if (!embed_)
      throw std::invalid_argument ("AffinityMerger: no language field / embedding function");
    std::vector<Eigen::Vector3f> pts (input_->size ());
    for (std::size_t i = 0; i < pts.size (); ++i)
      pts[i] = (*input_)[i].getVector3fMap ();
    cache_ = merging::computeSuperpointEmbeddings (pts, superpointLists (), samples_, scales_, embed_);
    cache_valid_ = true;
  }
  return cache_;
}

template <typename PointT>
void
AffinityMerger<PointT>::segment (std::vector<int>& labels)
{
  labels.clear ();
  if (!initCompute ())
    throw std::invalid_argument ("AffinityMerger: no input cloud");
  if (superpoints_.empty ())
    throw std::invalid_argument ("AffinityMerger: no superpoints");
  if (queries_.rows () == 0 || negatives_.rows () == 0)
    throw std::invalid_argument ("AffinityMerger: queries and negatives are required");
  const auto& cache = getEmbeddings ();
  if (cache.superpoints () != int (superpoints_.size ()))
    throw std::invalid_argument ("AffinityMerger: cached embeddings belong to other superpoints");
  result_ = merging::mergeSuperpoints (cache, queries_, negatives_, params_);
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
    throw std::invalid_argument ("AffinityMerger: no input cloud");
  if (negatives_.rows () == 0)
    throw std::invalid_argument ("AffinityMerger: negatives are required");
  merging::MergeParams p = params_;
  p.use_affinity = false;
  const auto r = merging::mergeSuperpoints (getEmbeddings (), query, negatives_, p);
  std::vector<float> out (input_->size (), std::numeric_limits<float>::quiet_NaN ());
  const auto lists = superpointLists ();
  for (std::size_t sp = 0; sp < lists.size (); ++sp)
    for (int i : lists[sp])
      out[i] = r.relevancy (Eigen::Index (sp), 0);
  return out;
}

} // namespace spnerf
} // namespace pcl

#define PCL_SPNERF_INSTANTIATE_AffinityMerger(T) template class pcl::spnerf::AffinityMerger<T>;
