/*
 * pcl_spnerf — non-template core of the superpoint graph cut (ScanNet Segmentator port).
 *
 * Felzenszwalb–Huttenlocher segmentation of a graph whose edge weights come from vertex
 * normals. Mesh mode reproduces ScanNet's `Segmentator` bit for bit (float32 arithmetic in
 * the reference order, no FMA contraction, the same edge array and libstdc++ std::sort);
 * see doc/superpoints.md and ../shared/fixtures/superpoints/README.md for the rules.
 *
 * This header is free of PCL so that it is cheap to include.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace superpoints
{
/** \brief One (directed) graph edge: weight and its two vertices (layout of the reference). */
struct Edge
{
  float w;
  std::int32_t a;
  std::int32_t b;
};

/** \brief How the sorted edge order is produced. */
enum class SortMode
{
  /** libstdc++ std::sort with comparator a.w < b.w, single-threaded: the reference's order,
    * ties included (needed for bit-exact results on meshes with equal weights). */
  Exact,
  /** Parallel stable sort by weight (LSD radix sort on the float bits, OpenMP threads own
    * contiguous chunks): identical to std::stable_sort, so deterministic for any thread
    * count. Same partition as Exact on tie-free inputs. */
  Stable
};

/** \brief SupervoxelGraphCut's default cap on point clouds: no superpoint larger than this
  * fraction of the points (none on meshes). SPNeRF's best measured granularity (the sweep of
  * doc/superpoints.md, "Granularity": 600 of 20 000 points); the pipeline's default too. */
constexpr double kDefaultMaxSegmentFraction = 0.03;

/** \brief Parameters of the graph cut. */
struct GraphCutOptions
{
  float k_threshold = 0.01f; ///< Felzenszwalb k ("kThresh"); larger gives bigger segments
  int min_segment_size = 20; ///< second pass joins segments smaller than this ("segMinVerts")
  int max_segment_size = 0;  ///< 0 = unlimited; otherwise no join (either pass) may exceed it
  int num_threads = 0;       ///< OpenMP threads for weights / sort; 0 = OpenMP default
  SortMode sort_mode = SortMode::Exact;
};

/** \brief Wall time per phase, in seconds. */
struct PhaseTimes
{
  double normals = 0.0; ///< vertex normals (mesh) or kNN + PCA + orientation (cloud)
  double graph = 0.0;   ///< edge list and weights
  double sort = 0.0;    ///< edge sort
  double merge = 0.0;   ///< both union-find passes
  double total () const { return normals + graph + sort + merge; }
};

/** \brief Vertex normals as the reference computes them: the running mean of the unit face
  * normals of the faces using the vertex, not renormalised (NaN for zero-area faces).
  * \param[in] xyz n vertex positions (x y z float32, contiguous)
  * \param[in] n number of vertices
  * \param[in] tri m triangles (3 vertex indices each, all in [0, n))
  * \param[in] m number of triangles
  * \param[out] normals 3n floats
  */
void
computeMeshVertexNormals (const float* xyz, std::size_t n, const std::int32_t* tri, std::size_t m,
                          std::vector<float>& normals);

/** \brief The reference's edge array: (i1,i2), (i1,i3), (i3,i2) per face at 3f, 3f+1, 3f+2,
  * no deduplication; weights left at 0. */
std::vector<Edge>
buildMeshEdges (const std::int32_t* tri, std::size_t m);

/** \brief Weight of the directed edge a->b (reference rule): d = normalize(p_b - p_a),
  * w = 1 - n_a.n_b, squared when n_b.d > 0. Parallel over edges (results do not depend on the
  * thread count). */
void
computeEdgeWeights (const float* xyz, const float* normals, std::vector<Edge>& edges, int num_threads = 0);

/** \brief buildMeshEdges and computeEdgeWeights in one parallel pass over the faces, into
  * out[0, 3m) (no prior initialisation needed, so the pages are first touched by the threads
  * that fill them): the same edges and weights, bit for bit, for any thread count. */
void
fillMeshEdges (const float* xyz, const float* normals, const std::int32_t* tri, std::size_t m, Edge* out,
               int num_threads = 0);

/** \brief The weight of one directed edge (same arithmetic as computeEdgeWeights). */
float
edgeWeight (const float* pa, const float* pb, const float* na, const float* nb);

/** \brief Sorts edges ascending by weight. Edges with a NaN weight (zero-area faces) are first
  * moved, in their order, behind all others (std::sort needs a strict weak order); the rest is
  * sorted per mode. \return number of NaN edges. */
std::size_t
sortEdges (std::vector<Edge>& edges, SortMode mode, int num_threads = 0);

/** \brief sortEdges on edges[0, n). */
std::size_t
sortEdges (Edge* edges, std::size_t n, SortMode mode, int num_threads = 0);

/** \brief Both union-find passes over sorted edges (reference rules: union by rank, find
  * re-points only the queried vertex, threshold = w + k/size; then the minimum-size pass).
  * \return the root vertex id of every vertex (like the reference's segIndices). */
std::vector<std::int32_t>
segmentSortedEdges (std::size_t n, const std::vector<Edge>& edges, const GraphCutOptions& options);

/** \brief segmentSortedEdges on edges[0, num_edges). */
std::vector<std::int32_t>
segmentSortedEdges (std::size_t n, const Edge* edges, std::size_t num_edges, const GraphCutOptions& options);

/** \brief The whole mesh pipeline: vertex normals, edges, weights, sort, both passes.
  * Throws InputError("polygons", ...) for an index out of [0, n).
  * \return root vertex id per vertex (identical to ScanNet Segmentator's segIndices when
  * options.sort_mode is Exact). */
std::vector<std::int32_t>
segmentMesh (const float* xyz, std::size_t n, const std::int32_t* tri, std::size_t m, const GraphCutOptions& options,
             PhaseTimes* times = nullptr);

/** \brief Overload on vectors. */
std::vector<std::int32_t>
segmentMesh (const std::vector<std::array<float, 3>>& xyz, const std::vector<std::array<std::int32_t, 3>>& triangles,
             const GraphCutOptions& options, PhaseTimes* times = nullptr);

/** \brief Maps root ids (or any labels) to contiguous ids 0..K-1 in order of first appearance;
  * negative entries stay -1. \return K. */
std::int32_t
relabelContiguous (const std::vector<std::int32_t>& roots, std::vector<std::int32_t>& labels);

/** \brief Number of vertices that differ between two labelings (fixture README metric):
  * count (a, b) label pairs, match pairs greedily one-to-one by decreasing count (ties: smaller
  * a id, then smaller b id), return N - sum of matched counts. Labels are any integers. */
std::size_t
differingVertices (const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b);

/** \brief True when both labelings are the same partition up to relabeling. */
bool
samePartition (const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b);

} // namespace superpoints
} // namespace spnerf
} // namespace pcl
