/*
 * pcl_spnerf — superpoints on raw point clouds (no faces): kNN / radius graph through PCL's
 * FLANN kd-tree, PCA normals, consistent orientation, then the same graph cut as mesh mode.
 *
 * PCL is used only in the .cpp, so this header stays cheap.
 */
#pragma once

#include <pcl/spnerf/superpoints/graph_cut.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace superpoints
{
/** \brief Which graph the cut runs on. */
enum class GraphType
{
  Auto,  ///< Mesh when polygons are given, else KNN
  Mesh,  ///< mesh edges (reference-exact)
  KNN,   ///< k nearest neighbours (symmetrised, each undirected edge once)
  Radius ///< neighbours within a radius (at most k of them, nearest first)
};

/** \brief Parameters of the point-cloud graph. */
struct CloudGraphOptions
{
  GraphType graph = GraphType::KNN;
  int k = 16;          ///< kNN graph size; in Radius mode the cap on neighbours per point
  float radius = 0.0f; ///< Radius mode search radius (same unit as the points)
  int normal_k = 0;    ///< neighbours for PCA normals; 0 = the graph's neighbourhood
  /** \brief Neighbour search of the caller (SupervoxelGraphCut::setSearchMethod); empty: a FLANN
    * kd-tree over the points (sorted results). It fills `out` with the indices (0..n-1) of point
    * i's `k` nearest points, nearest first (Radius graph: those within `radius`, at most k), and
    * may include i itself. It is called from several threads at once. */
  std::function<void (std::size_t i, int k, std::vector<std::int32_t>& out)> search;
};

/** \brief Result of segmentCloud. */
struct CloudSegmentation
{
  std::vector<std::int32_t> roots;   ///< union-find root per point
  std::vector<float> normals;        ///< 3n oriented normals that were used (NaN where undefined)
  std::size_t edges = 0;             ///< undirected graph edges
  std::size_t undefined_normals = 0; ///< points whose normal could not be estimated (< 3 neighbours)
  double search_s = 0.0;             ///< part of PhaseTimes::normals: kd-tree build + neighbour search
  double pca_s = 0.0;                ///< part of PhaseTimes::normals: PCA normals
  double orient_s = 0.0;             ///< part of PhaseTimes::normals: edge list + orientation
};

/** \brief Superpoints of a point cloud.
  *
  * Graph: every point is joined to its k nearest neighbours (or those within the radius, at
  * most k), symmetrised so that each undirected edge appears once, in a deterministic order.
  * Normals: the given ones, else PCA over the same neighbourhood (pcl::computeMeanAndCovariance
  * Matrix + pcl::solvePlaneParameters, i.e. what pcl::NormalEstimation does, sharing the kNN
  * search with the graph), oriented towards the nearest viewpoint when viewpoints are given,
  * otherwise propagated over the 8 nearest neighbours along the most parallel normals first (a bucketed
  * Prim traversal, as in Hoppe et al.), each connected part seeded at its point farthest from
  * the centroid with the normal facing the centroid (so rooms get inward normals, like scans).
  * Weight of {a, b}: the smaller of the two directed reference weights (mesh mode has both
  * directions). Sort: parallel stable sort (deterministic for any thread count).
  *
  * \param[in] xyz n finite points (x y z float32)
  * \param[in] n number of points
  * \param[in] normals 3n given normals, or nullptr to estimate them
  * \param[in] viewpoints capture positions to orient estimated normals towards (may be empty)
  * \param[in] graph graph options
  * \param[in] cut graph-cut options
  * \param[out] times optional per-phase wall times
  */
CloudSegmentation
segmentCloud (const float* xyz, std::size_t n, const float* normals,
              const std::vector<std::array<float, 3>>& viewpoints, const CloudGraphOptions& graph,
              const GraphCutOptions& cut, PhaseTimes* times = nullptr);

} // namespace superpoints
} // namespace spnerf
} // namespace pcl
