/*
 * pcl_spnerf — SupervoxelGraphCut: superpoints as produced by ScanNet's Segmentator.
 */
#pragma once

#include <pcl/spnerf/superpoints/cloud_graph.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include <pcl/PointIndices.h>
#include <pcl/PolygonMesh.h>
#include <pcl/Vertices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/search.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief Superpoints by a normal-based Felzenszwalb–Huttenlocher graph cut (ScanNet's
  * `Segmentator`, used for superpoints by SAI3D, SAM3D, OpenMask3D and SPNeRF).
  *
  * Mesh mode (polygons given): reproduces the reference exactly — vertex normals as the
  * running mean of unit face normals, three directed edges per triangle, w = 1 - n_a.n_b
  * (squared on convex edges), float32, libstdc++ std::sort, merge when w <= Int(C) + k/|C| on
  * both sides, then a pass joining segments smaller than the minimum size.
  *
  * Point-cloud mode (no polygons): a kNN or radius graph through PCL's FLANN kd-tree (or the
  * search given with setSearchMethod), normals
  * from the input or estimated by PCA over the same neighbourhood, oriented towards the nearest
  * viewpoint (setViewpoints) or else by propagation over the graph; see
  * superpoints::segmentCloud and doc/superpoints.md.
  *
  * Points excluded by setIndices or with NaN/Inf coordinates get label -1 (and are counted in a
  * warning); in mesh mode triangles touching them are dropped.
  *
  * Example:
  * \code
  * pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZ> sp;
  * sp.setInputCloud (cloud);
  * sp.setPolygons (mesh.polygons);   // optional: mesh mode
  * std::vector<pcl::PointIndices> segments;
  * sp.segment (segments);
  * const std::vector<int>& labels = sp.getLabels ();
  * \endcode
  *
  * Instantiated in the library for PCL_SPNERF_POINT_TYPES (PointXYZ, PointXYZRGB, PointXYZRGBA,
  * PointNormal, PointXYZRGBNormal) with NormalT = pcl::Normal, and for
  * PCL_SPNERF_POINT_NORMAL_TYPES (PointNormal, PointXYZRGBNormal) as their own NormalT
  * (common/instantiate.h); define PCL_NO_PRECOMPILE or include impl/supervoxel_graph_cut.hpp
  * for other types.
  */
template <typename PointT, typename NormalT = pcl::Normal>
class SupervoxelGraphCut : public pcl::PCLBase<PointT>
{
  using BasePCLBase = pcl::PCLBase<PointT>;

public:
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;
  using Normals = pcl::PointCloud<NormalT>;
  using NormalsConstPtr = typename Normals::ConstPtr;
  using Ptr = std::shared_ptr<SupervoxelGraphCut<PointT, NormalT>>;
  using ConstPtr = std::shared_ptr<const SupervoxelGraphCut<PointT, NormalT>>;
  using GraphType = superpoints::GraphType;
  using Search = pcl::search::Search<PointT>;
  using SearchPtr = typename Search::Ptr;
  using Triangles = std::vector<std::array<std::int32_t, 3>>;
  using TrianglesConstPtr = std::shared_ptr<const Triangles>;

  using BasePCLBase::setIndices;
  using BasePCLBase::setInputCloud;

  SupervoxelGraphCut () = default;
  ~SupervoxelGraphCut () override = default;

  /** \brief Optional normals, one per input point (point-cloud mode; mesh mode always uses the
    * reference's face-based vertex normals). Given normals are used as they are (not
    * re-oriented).
    * \param[in] normals the normals
    */
  void setInputNormals (const NormalsConstPtr& normals) { normals_ = normals; }
  /** \brief The normals given with setInputNormals (may be null). */
  NormalsConstPtr getInputNormals () const { return normals_; }

  /** \brief Triangles over the input cloud's points (selects mesh mode with GraphType::Auto).
    * \param[in] polygons triangles (any other size is an error in segment())
    */
  void setPolygons (const std::vector<pcl::Vertices>& polygons)
  {
    polygons_ = polygons;
    triangles_.reset ();
  }
  /** \brief The polygons (empty when the mesh was given with setTriangles). */
  const std::vector<pcl::Vertices>& getPolygons () const { return polygons_; }

  /** \brief Triangles as flat index triples (the layout of io::PlyMesh::triangles): the mesh
    * without one pcl::Vertices (a heap allocation) per face, shared rather than copied. Same
    * graph and result as setPolygons with the same triangles; each replaces what the other set.
    * \param[in] triangles the triangles (indices into the input cloud; checked in segment())
    */
  void setTriangles (const TrianglesConstPtr& triangles)
  {
    triangles_ = triangles;
    polygons_.clear ();
  }
  /** \brief The triangles given with setTriangles (null otherwise). */
  TrianglesConstPtr getTriangles () const { return triangles_; }

  /** \brief Sets the input cloud from mesh.cloud and the polygons from mesh.polygons.
    * \param[in] mesh the mesh
    */
  void setMesh (const pcl::PolygonMesh& mesh);

  /** \brief Felzenszwalb's k (ScanNet "kThresh"); larger gives larger segments.
    * \param[in] k threshold constant, > 0 (default 0.01)
    */
  void setKThreshold (float k) { options_.k_threshold = k; }
  /** \brief Felzenszwalb's k. */
  float getKThreshold () const { return options_.k_threshold; }

  /** \brief Segments smaller than this are joined to a neighbour in a second pass.
    * \param[in] size minimum size in points (default 20; <= 1 disables the pass)
    */
  void setMinSegmentSize (int size) { options_.min_segment_size = size; }
  /** \brief Minimum segment size. */
  int getMinSegmentSize () const { return options_.min_segment_size; }

  /** \brief No join may create a segment larger than this many points (both passes, every
    * graph). Replaces the fraction cap (setMaxSegmentFraction).
    * \param[in] size maximum size in points (0 = unlimited; not part of the reference)
    */
  void setMaxSegmentSize (int size)
  {
    options_.max_segment_size = size;
    max_segment_fraction_ = 0.0;
  }
  /** \brief The cap in points of setMaxSegmentSize (0 = none or the fraction cap). */
  int getMaxSegmentSize () const { return options_.max_segment_size; }

  /** \brief On a point-cloud graph (k-NN, radius) no join may create a segment larger than this
    * fraction of the input points (of the indices when given): the cap is
    * max(1, round(fraction · N)) points. The mesh graph has no cap (the Segmentator's
    * behaviour). On point clouds the cap, not k, sets the granularity (doc/superpoints.md,
    * "Granularity"). Replaces setMaxSegmentSize.
    * \param[in] fraction in [0, 1]; 0 = no cap (default superpoints::kDefaultMaxSegmentFraction)
    */
  void setMaxSegmentFraction (double fraction)
  {
    max_segment_fraction_ = fraction;
    options_.max_segment_size = 0;
  }
  /** \brief The fraction cap (0 = none or the cap in points). */
  double getMaxSegmentFraction () const { return max_segment_fraction_; }
  /** \brief The cap segment () applies to the current input, in points (0 = none): the size
    * of setMaxSegmentSize, else on a point-cloud graph the fraction's. */
  int getEffectiveMaxSegmentSize () const;

  /** \brief Which graph to cut.
    * \param[in] graph Auto (default: Mesh when polygons are set, else KNN), Mesh, KNN or Radius
    */
  void setGraph (GraphType graph) { graph_.graph = graph; }
  /** \brief The graph type. */
  GraphType getGraph () const { return graph_.graph; }

  /** \brief Neighbours per point of the kNN graph (and the cap in radius mode).
    * \param[in] k neighbours (default 16)
    */
  void setK (int k) { graph_.k = k; }
  /** \brief Neighbours per point. */
  int getK () const { return graph_.k; }

  /** \brief Search radius of the radius graph.
    * \param[in] radius in the unit of the points
    */
  void setRadius (float radius) { graph_.radius = radius; }
  /** \brief Search radius. */
  float getRadius () const { return graph_.radius; }

  /** \brief Neighbours used for PCA normals (0 = the graph's neighbourhood, the default).
    * \param[in] k neighbours
    */
  void setNormalK (int k) { graph_.normal_k = k; }
  /** \brief Neighbours for normals. */
  int getNormalK () const { return graph_.normal_k; }

  /** \brief The neighbour search of the point-cloud graph (kNN or radius), as PCL's segmenters
    * take it. segment() gives it the input cloud with the selected, finite points as indices
    * and queries it from setNumberOfThreads threads at once; it should return its results
    * sorted, nearest first (pcl::search::KdTree does by default). Default (null): a FLANN
    * kd-tree over the same points, which gives the same graph as a pcl::search::KdTree<PointT>.
    * Not used in mesh mode.
    * \param[in] search the search object (null = the built-in kd-tree)
    */
  void setSearchMethod (const SearchPtr& search) { search_ = search; }
  /** \brief The search set with setSearchMethod (null = the built-in kd-tree). */
  SearchPtr getSearchMethod () const { return search_; }

  /** \brief Capture positions (camera centres): estimated normals are oriented towards the
    * nearest one. Without viewpoints the orientation is propagated over the graph.
    * \param[in] viewpoints camera centres in the cloud's frame
    */
  void setViewpoints (const std::vector<Eigen::Vector3f>& viewpoints) { viewpoints_ = viewpoints; }
  /** \brief The viewpoints. */
  const std::vector<Eigen::Vector3f>& getViewpoints () const { return viewpoints_; }

  /** \brief OpenMP threads (0 = default). Results do not depend on it.
    * \param[in] threads thread count
    */
  void setNumberOfThreads (int threads) { options_.num_threads = threads; }

  /** \brief Sort used in mesh mode: Exact (libstdc++ std::sort, reproduces the reference's tie
    * order, default) or Stable (parallel stable sort; same partition on tie-free meshes).
    * Point-cloud mode always uses the parallel stable sort.
    * \param[in] mode sort mode
    */
  void setSortMode (superpoints::SortMode mode) { options_.sort_mode = mode; }

  /** \brief Runs the segmentation.
    * \param[out] clusters one PointIndices per superpoint, in label order, indices ascending
    * Throws pcl::spnerf::InputError for: no or empty input cloud, normals of the wrong size,
    * polygons with an out-of-range index or that are not triangles, Mesh graph without
    * polygons, bad parameters.
    */
  void segment (std::vector<pcl::PointIndices>& clusters);

  /** \brief One contiguous label per input point (0..K-1), -1 for points excluded by the
    * indices or with non-finite coordinates. Valid after segment(). */
  const std::vector<int>& getLabels () const { return labels_; }

  /** \brief Number of superpoints found by the last segment(). */
  int getSegmentCount () const { return segment_count_; }

  /** \brief Points skipped by the last segment() because of NaN/Inf coordinates. */
  std::size_t getInvalidPointCount () const { return invalid_count_; }

  /** \brief Per-phase wall times of the last segment(). */
  const superpoints::PhaseTimes& getPhaseTimes () const { return times_; }

  /** \brief Normals used by the last point-cloud-mode segment() (oriented; NaN where
    * undefined), one per input point (NaN for skipped points); empty after mesh mode. */
  const std::vector<Eigen::Vector3f>& getUsedNormals () const { return used_normals_; }

protected:
  using BasePCLBase::deinitCompute;
  using BasePCLBase::indices_;
  using BasePCLBase::initCompute;
  using BasePCLBase::input_;
  using BasePCLBase::use_indices_;

  NormalsConstPtr normals_;
  SearchPtr search_;
  std::vector<pcl::Vertices> polygons_;
  TrianglesConstPtr triangles_;
  std::vector<Eigen::Vector3f> viewpoints_;
  superpoints::GraphCutOptions options_;
  double max_segment_fraction_ = superpoints::kDefaultMaxSegmentFraction;
  superpoints::CloudGraphOptions graph_{GraphType::Auto, 16, 0.0f, 0, {}};
  std::vector<int> labels_;
  std::vector<Eigen::Vector3f> used_normals_;
  int segment_count_ = 0;
  std::size_t invalid_count_ = 0;
  superpoints::PhaseTimes times_;
};

} // namespace spnerf
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl/spnerf/impl/supervoxel_graph_cut.hpp>
#endif
