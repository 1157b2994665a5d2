/*
 * pcl_spnerf — superpoint labels (one id per point) to PCL clusters (one PointIndices per id).
 */
#pragma once

#include <pcl/PointIndices.h>

#include <vector>

namespace pcl
{
namespace spnerf
{
namespace superpoints
{
/** \brief One PointIndices per superpoint id 0..K-1 (K = largest label + 1), point indices
  * ascending; points labelled -1 (excluded, invalid) belong to none. The inverse of
  * SupervoxelGraphCut::getLabels() for the clusters of SupervoxelGraphCut::segment().
  * \param[in] labels superpoint id per point, or -1 */
inline std::vector<pcl::PointIndices>
labelsToClusters (const std::vector<int>& labels)
{
  int k = 0;
  for (const int l : labels)
    k = l + 1 > k ? l + 1 : k;
  std::vector<pcl::PointIndices> clusters (static_cast<std::size_t> (k));
  for (std::size_t i = 0; i < labels.size (); ++i)
    if (labels[i] >= 0)
      clusters[static_cast<std::size_t> (labels[i])].indices.push_back (static_cast<pcl::index_t> (i));
  return clusters;
}
} // namespace superpoints
} // namespace spnerf
} // namespace pcl
