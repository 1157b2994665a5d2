/*
 * pcl_spnerf — farthest point sampling (the merging block's representative points).
 */
#pragma once

#include <Eigen/Core>

#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief Farthest point sampling of n points among `candidates` (indices into points):
  * starts at the candidate nearest to the candidates' centroid (deterministic, independent
  * of the order of the points), then repeatedly takes the candidate whose distance to the
  * chosen set is largest (ties → earliest candidate). O(n · |candidates|).
  * Returns all candidates (in FPS order) when n ≥ |candidates|.
  */
std::vector<int>
farthestPointSampling (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& candidates, int n);

} // namespace merging
} // namespace spnerf
} // namespace pcl
