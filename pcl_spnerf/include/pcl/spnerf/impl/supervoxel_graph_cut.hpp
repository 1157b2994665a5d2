/*
 * pcl_spnerf — SupervoxelGraphCut template body (thin: the work is in src/superpoints/).
 */
#pragma once

#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/superpoints/labels.h>

#include <pcl/conversions.h>
#include <pcl/console/print.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace pcl
{
namespace spnerf
{
template <typename PointT, typename NormalT>
void
SupervoxelGraphCut<PointT, NormalT>::setMesh (const pcl::PolygonMesh& mesh)
{
  typename PointCloud::Ptr cloud (new PointCloud);
  pcl::fromPCLPointCloud2 (mesh.cloud, *cloud);
  this->setInputCloud (cloud);
  polygons_ = mesh.polygons;
}

template <typename PointT, typename NormalT>
int
SupervoxelGraphCut<PointT, NormalT>::getEffectiveMaxSegmentSize () const
{
  if (options_.max_segment_size > 0 || !(max_segment_fraction_ > 0.0) || !input_)
    return options_.max_segment_size;
  GraphType graph = graph_.graph;
  if (graph == GraphType::Auto)
    graph = polygons_.empty () && !(triangles_ && !triangles_->empty ()) ? GraphType::KNN : GraphType::Mesh;
  if (graph == GraphType::Mesh)
    return 0;
  const std::size_t n = indices_ && use_indices_ ? indices_->size () : input_->size ();
  return std::max (1, static_cast<int> (std::lround (max_segment_fraction_ * static_cast<double> (n))));
}

template <typename PointT, typename NormalT>
void
SupervoxelGraphCut<PointT, NormalT>::segment (std::vector<pcl::PointIndices>& clusters)
{
  clusters.clear ();
  labels_.clear ();
  used_normals_.clear ();
  segment_count_ = 0;
  invalid_count_ = 0;
  times_ = superpoints::PhaseTimes ();

  if (!input_)
    throw InputError ("input cloud", "no input cloud was set");
  if (input_->empty ())
    throw InputError ("input cloud", "the cloud is empty");
  if (!(options_.k_threshold > 0.0f) || !std::isfinite (options_.k_threshold))
    throw InputError ("k_threshold", "must be a finite value > 0 (got " + std::to_string (options_.k_threshold) + ")");
  if (options_.max_segment_size < 0)
    throw InputError ("max_segment_size", "must be >= 0 (0 = unlimited)");
  if (!(max_segment_fraction_ >= 0.0 && max_segment_fraction_ <= 1.0))
    throw InputError ("max_segment_fraction",
                      "must be in [0, 1] (0 = no cap; got " + std::to_string (max_segment_fraction_) + ")");
  superpoints::GraphCutOptions options = options_; // with the cap in points for this input
  options.max_segment_size = getEffectiveMaxSegmentSize ();
  if (!initCompute ())
    throw InputError ("input cloud", "could not initialise the input (cloud or indices)");

  const std::size_t n = input_->size ();
  if (n > static_cast<std::size_t> (std::numeric_limits<std::int32_t>::max () - 1)) {
    deinitCompute ();
    throw InputError ("input cloud", "too many points (" + std::to_string (n) + ")");
  }
  if (normals_ && normals_->size () != n) {
    deinitCompute ();
    throw InputError ("normals", "has " + std::to_string (normals_->size ()) + " normals for a cloud of " +
                                     std::to_string (n) + " points");
  }

  // Included and valid points.
  std::vector<char> valid (n, 0);
  for (const auto i : *indices_) {
    if (i < 0 || static_cast<std::size_t> (i) >= n) {
      deinitCompute ();
      throw InputError ("indices",
                        "index " + std::to_string (i) + " is outside the cloud of " + std::to_string (n) + " points");
    }
    valid[i] = 1;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid[i])
      continue;
    const PointT& p = (*input_)[i];
    if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z)) {
      valid[i] = 0;
      ++invalid_count_;
    }
  }

  const bool shared_triangles = triangles_ && !triangles_->empty (); // setTriangles, else setPolygons
  GraphType graph = graph_.graph;
  if (graph == GraphType::Auto)
    graph = polygons_.empty () && !shared_triangles ? GraphType::KNN : GraphType::Mesh;

  std::vector<std::int32_t> roots (n, -1);
  if (graph == GraphType::Mesh) {
    if (polygons_.empty () && !shared_triangles) {
      deinitCompute ();
      throw InputError ("polygons", "the mesh graph was selected but no polygons were given");
    }
    std::vector<float> xyz (3 * n, 0.0f);
    for (std::size_t i = 0; i < n; ++i)
      if (valid[i]) {
        const PointT& p = (*input_)[i];
        xyz[3 * i] = p.x;
        xyz[3 * i + 1] = p.y;
        xyz[3 * i + 2] = p.z;
      }
    // One check for both sources: each face a triangle of in-range indices. Shared triangles
    // are handed over in place when no point is skipped; otherwise the faces go into a flat
    // copy without those that touch a skipped point.
    static_assert (sizeof (std::array<std::int32_t, 3>) == 3 * sizeof (std::int32_t), "packed triangles");
    const std::size_t m = shared_triangles ? triangles_->size () : polygons_.size ();
    const bool in_place = shared_triangles && invalid_count_ == 0;
    std::vector<std::int32_t> tri;
    if (!in_place)
      tri.reserve (3 * m);
    for (std::size_t f = 0; f < m; ++f) {
      std::int64_t v[3];
      if (shared_triangles)
        for (int k = 0; k < 3; ++k)
          v[k] = (*triangles_)[f][k];
      else {
        const auto& p = polygons_[f].vertices;
        if (p.size () != 3) {
          deinitCompute ();
          throw InputError ("polygons", "polygon " + std::to_string (f) + " has " + std::to_string (p.size ()) +
                                            " vertices; only triangles are supported");
        }
        for (int k = 0; k < 3; ++k)
          v[k] = p[k];
      }
      bool keep = true;
      for (const std::int64_t idx : v) {
        if (idx < 0 || static_cast<std::uint64_t> (idx) >= n) {
          deinitCompute ();
          throw InputError ("polygons", (shared_triangles ? "triangle " : "polygon ") + std::to_string (f) +
                                            " has vertex index " + std::to_string (idx) + " outside the cloud of " +
                                            std::to_string (n) + " points");
        }
        keep = keep && valid[idx];
      }
      if (keep && !in_place)
        for (const std::int64_t idx : v)
          tri.push_back (static_cast<std::int32_t> (idx));
    }
    const std::int32_t* tri_data = in_place ? (*triangles_)[0].data () : tri.data ();
    const std::size_t tri_count = in_place ? m : tri.size () / 3;
    roots = superpoints::segmentMesh (xyz.data (), n, tri_data, tri_count, options, &times_);
    for (std::size_t i = 0; i < n; ++i)
      if (!valid[i])
        roots[i] = -1;
  }
  else {
    std::vector<std::int32_t> map;
    map.reserve (n);
    for (std::size_t i = 0; i < n; ++i)
      if (valid[i])
        map.push_back (static_cast<std::int32_t> (i));
    if (map.empty ()) {
      deinitCompute ();
      throw InputError ("input cloud", "no valid (finite, selected) points");
    }
    std::vector<float> xyz (3 * map.size ());
    std::vector<float> nrm;
    for (std::size_t j = 0; j < map.size (); ++j) {
      const PointT& p = (*input_)[map[j]];
      xyz[3 * j] = p.x;
      xyz[3 * j + 1] = p.y;
      xyz[3 * j + 2] = p.z;
    }
    if (normals_) {
      nrm.resize (3 * map.size ());
      for (std::size_t j = 0; j < map.size (); ++j) {
        const NormalT& q = (*normals_)[map[j]];
        nrm[3 * j] = q.normal_x;
        nrm[3 * j + 1] = q.normal_y;
        nrm[3 * j + 2] = q.normal_z;
      }
    }
    std::vector<std::array<float, 3>> vp;
    vp.reserve (viewpoints_.size ());
    for (const auto& v : viewpoints_)
      vp.push_back ({v.x (), v.y (), v.z ()});
    superpoints::CloudGraphOptions g = graph_;
    g.graph = graph;
    std::vector<std::int32_t> compact;
    if (search_) { // the user's search over the selected, finite points of the input
      search_->setInputCloud (input_, pcl::IndicesPtr (new pcl::Indices (map.begin (), map.end ())));
      compact.assign (n, -1);
      for (std::size_t j = 0; j < map.size (); ++j)
        compact[map[j]] = static_cast<std::int32_t> (j);
      const bool radius = graph == GraphType::Radius;
      const double r = graph_.radius;
      g.search = [this, &map, &compact, radius, r, n] (std::size_t j, int k, std::vector<std::int32_t>& out) {
        thread_local pcl::Indices idx;
        thread_local std::vector<float> dist;
        const PointT& p = (*input_)[map[j]];
        if (radius)
          search_->radiusSearch (p, r, idx, dist, static_cast<unsigned int> (k));
        else
          search_->nearestKSearch (p, k, idx, dist);
        for (const auto q : idx)
          if (q >= 0 && static_cast<std::size_t> (q) < n && compact[q] >= 0)
            out.push_back (compact[q]);
      };
    }
    superpoints::CloudSegmentation res;
    try {
      res = superpoints::segmentCloud (xyz.data (), map.size (), normals_ ? nrm.data () : nullptr, vp, g, options,
                                       &times_);
    }
    catch (...) {
      deinitCompute ();
      throw;
    }
    const float qnan = std::numeric_limits<float>::quiet_NaN ();
    used_normals_.assign (n, Eigen::Vector3f (qnan, qnan, qnan));
    for (std::size_t j = 0; j < map.size (); ++j) {
      roots[map[j]] = map[res.roots[j]];
      used_normals_[map[j]] = Eigen::Vector3f (res.normals[3 * j], res.normals[3 * j + 1], res.normals[3 * j + 2]);
    }
  }

  segment_count_ = superpoints::relabelContiguous (roots, labels_);
  clusters = superpoints::labelsToClusters (labels_); // labels are 0..segment_count_-1, all used
  for (auto& c : clusters)
    c.header = input_->header;

  if (invalid_count_ > 0)
    PCL_WARN ("[pcl::spnerf::SupervoxelGraphCut::segment] %zu point(s) with NaN/Inf coordinates "
              "were skipped (label -1).\n",
              invalid_count_);
  deinitCompute ();
}

} // namespace spnerf
} // namespace pcl

/** \brief Instantiates SupervoxelGraphCut<T, N> (src/superpoints/supervoxel_graph_cut.cpp expands
  * it over PCL_SPNERF_POINT_TYPES × pcl::Normal and PCL_SPNERF_POINT_NORMAL_TYPES as their own N). */
#define PCL_INSTANTIATE_SupervoxelGraphCut(T, N) template class pcl::spnerf::SupervoxelGraphCut<T, N>;
