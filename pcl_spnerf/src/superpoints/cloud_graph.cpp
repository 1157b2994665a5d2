/*
 * pcl_spnerf — point-cloud mode of the superpoint graph cut, see cloud_graph.h.
 */

#include <pcl/spnerf/superpoints/cloud_graph.h>

#include <pcl/spnerf/common/error.h>

#include "superpoints_util.h"

#include <pcl/common/centroid.h>
#include <pcl/features/feature.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl
{
namespace spnerf
{
namespace superpoints
{
namespace
{
using detail::Clock;
using detail::secondsSince;
using detail::threadCount;

inline float
dot3 (const float* a, const float* b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/** Neighbour lists with a fixed stride (self excluded, nearest first). */
struct Neighbours
{
  int stride = 0;
  std::vector<std::int32_t> idx;   // n * stride, -1 padded
  std::vector<std::int32_t> count; // n

  const std::int32_t* of (std::size_t i) const { return idx.data () + i * stride; }
};

Neighbours
searchNeighbours (const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const pcl::search::KdTree<pcl::PointXYZ>& tree,
                  const CloudGraphOptions& opt, int want, int nt)
{
  const std::size_t n = cloud->size ();
  Neighbours nb;
  nb.stride = want;
  nb.idx.assign (n * static_cast<std::size_t> (want), -1);
  nb.count.assign (n, 0);
  const bool radius = opt.graph == GraphType::Radius;
  const double r = opt.radius;
  if (opt.search) { // the caller's search (setSearchMethod)
#pragma omp parallel num_threads(nt)
    {
      std::vector<std::int32_t> found;
#pragma omp for schedule(dynamic, 2048)
      for (std::int64_t i = 0; i < static_cast<std::int64_t> (n); ++i) {
        found.clear ();
        opt.search (static_cast<std::size_t> (i), want + 1, found);
        std::int32_t* out = nb.idx.data () + static_cast<std::size_t> (i) * want;
        int c = 0;
        for (std::size_t j = 0; j < found.size () && c < want; ++j)
          if (found[j] != static_cast<std::int32_t> (i) && found[j] >= 0 && static_cast<std::size_t> (found[j]) < n)
            out[c++] = found[j];
        nb.count[i] = c;
      }
    }
    return nb;
  }
#pragma omp parallel num_threads(nt)
  {
    pcl::Indices idx;
    std::vector<float> dist;
#pragma omp for schedule(dynamic, 2048)
    for (std::int64_t i = 0; i < static_cast<std::int64_t> (n); ++i) {
      const pcl::PointXYZ& p = (*cloud)[i];
      if (radius)
        tree.radiusSearch (p, r, idx, dist, static_cast<unsigned int> (want + 1));
      else
        tree.nearestKSearch (p, want + 1, idx, dist);
      std::int32_t* out = nb.idx.data () + static_cast<std::size_t> (i) * want;
      int c = 0;
      for (std::size_t j = 0; j < idx.size () && c < want; ++j)
        if (idx[j] != static_cast<pcl::index_t> (i))
          out[c++] = static_cast<std::int32_t> (idx[j]);
      nb.count[i] = c;
    }
  }
  return nb;
}

void
estimateNormals (const pcl::PointCloud<pcl::PointXYZ>& cloud, const Neighbours& nb, int normal_k, int nt,
                 std::vector<float>& normals, std::size_t& undefined)
{
  const std::size_t n = cloud.size ();
  normals.assign (3 * n, std::numeric_limits<float>::quiet_NaN ());
  std::size_t bad = 0;
#pragma omp parallel num_threads(nt) reduction(+ : bad)
  {
    pcl::Indices idx;
    Eigen::Matrix3f cov;
    Eigen::Vector4f centroid;
#pragma omp for schedule(dynamic, 4096)
    for (std::int64_t i = 0; i < static_cast<std::int64_t> (n); ++i) {
      const int c = std::min (nb.count[i], normal_k);
      if (c < 2) { // with the point itself fewer than 3 points: no plane
        ++bad;
        continue;
      }
      idx.resize (static_cast<std::size_t> (c) + 1);
      idx[0] = static_cast<pcl::index_t> (i);
      const std::int32_t* l = nb.of (static_cast<std::size_t> (i));
      for (int j = 0; j < c; ++j)
        idx[j + 1] = l[j];
      if (pcl::computeMeanAndCovarianceMatrix (cloud, idx, cov, centroid) == 0) {
        ++bad;
        continue;
      }
      float nx, ny, nz, curvature;
      pcl::solvePlaneParameters (cov, nx, ny, nz, curvature);
      if (!std::isfinite (nx) || !std::isfinite (ny) || !std::isfinite (nz)) {
        ++bad;
        continue;
      }
      normals[3 * i] = nx;
      normals[3 * i + 1] = ny;
      normals[3 * i + 2] = nz;
    }
  }
  undefined = bad;
}

void
orientTowardsViewpoints (const float* xyz, std::size_t n, const std::vector<std::array<float, 3>>& viewpoints, int nt,
                         std::vector<float>& normals)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr vp (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& v : viewpoints) {
    if (!std::isfinite (v[0]) || !std::isfinite (v[1]) || !std::isfinite (v[2]))
      throw InputError ("viewpoints", "a viewpoint is not finite");
    vp->push_back (pcl::PointXYZ (v[0], v[1], v[2]));
  }
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud (vp);
#pragma omp parallel num_threads(nt)
  {
    pcl::Indices idx;
    std::vector<float> dist;
#pragma omp for schedule(dynamic, 4096)
    for (std::int64_t i = 0; i < static_cast<std::int64_t> (n); ++i) {
      float* nv = normals.data () + 3 * i;
      if (std::isnan (nv[0]))
        continue;
      const float* p = xyz + 3 * i;
      tree.nearestKSearch (pcl::PointXYZ (p[0], p[1], p[2]), 1, idx, dist);
      const pcl::PointXYZ& c = (*vp)[idx[0]];
      const float d[3] = {c.x - p[0], c.y - p[1], c.z - p[2]};
      if (dot3 (nv, d) < 0.0f)
        for (int k = 0; k < 3; ++k)
          nv[k] = -nv[k];
    }
  }
}

/** Orientation by propagation: a Prim-like traversal over the (at most max_links) nearest
  * neighbours of each point that always continues along the most parallel pair of normals
  * (costs 1 - |n_u.n_v| quantised into 16 buckets), flipping each newly reached normal to agree
  * with the one it was reached from. Parts not reached are seeded again (farthest from the
  * centroid first, normal facing the centroid). */
void
propagateOrientation (const float* xyz, std::size_t n, const Neighbours& nb, int max_links, std::vector<float>& normals)
{
  double c[3] = {0, 0, 0};
  std::size_t valid = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isnan (normals[3 * i])) {
      for (int k = 0; k < 3; ++k)
        c[k] += xyz[3 * i + k];
      ++valid;
    }
  if (valid == 0)
    return;
  const float centre[3] = {static_cast<float> (c[0] / valid), static_cast<float> (c[1] / valid),
                           static_cast<float> (c[2] / valid)};
  // Seeds: farthest from the centre first (ties by index).
  std::vector<std::pair<float, std::int32_t>> order (n);
  for (std::size_t i = 0; i < n; ++i) {
    const float d[3] = {xyz[3 * i] - centre[0], xyz[3 * i + 1] - centre[1], xyz[3 * i + 2] - centre[2]};
    order[i] = {-dot3 (d, d), static_cast<std::int32_t> (i)};
  }
  std::sort (order.begin (), order.end ());

  constexpr int kBuckets = 16;
  std::vector<std::vector<std::pair<std::int32_t, std::int32_t>>> bucket (kBuckets);
  std::vector<char> visited (n, 0);
  for (const auto& o : order) {
    const std::int32_t seed = o.second;
    if (visited[seed] || std::isnan (normals[3 * static_cast<std::size_t> (seed)]))
      continue;
    float* ns = normals.data () + 3 * static_cast<std::size_t> (seed);
    const float* ps = xyz + 3 * static_cast<std::size_t> (seed);
    const float towards[3] = {centre[0] - ps[0], centre[1] - ps[1], centre[2] - ps[2]};
    if (dot3 (ns, towards) < 0.0f)
      for (int k = 0; k < 3; ++k)
        ns[k] = -ns[k];
    int cur = 0;
    bucket[0].emplace_back (seed, -1);
    while (true) {
      while (cur < kBuckets && bucket[cur].empty ())
        ++cur;
      if (cur == kBuckets)
        break;
      const auto [v, parent] = bucket[cur].back ();
      bucket[cur].pop_back ();
      if (visited[v])
        continue;
      visited[v] = 1;
      float* nv = normals.data () + 3 * static_cast<std::size_t> (v);
      if (parent >= 0 && dot3 (nv, normals.data () + 3 * static_cast<std::size_t> (parent)) < 0.0f)
        for (int k = 0; k < 3; ++k)
          nv[k] = -nv[k];
      const std::int32_t* l = nb.of (static_cast<std::size_t> (v));
      const int links = std::min (nb.count[v], max_links);
      for (int e = 0; e < links; ++e) {
        const std::int32_t u = l[e];
        if (visited[u])
          continue;
        const float* nu = normals.data () + 3 * static_cast<std::size_t> (u);
        if (std::isnan (nu[0]))
          continue;
        const float cost = 1.0f - std::fabs (dot3 (nv, nu));
        const int b = std::min (kBuckets - 1, std::max (0, static_cast<int> (cost * kBuckets)));
        bucket[b].emplace_back (u, v);
        cur = std::min (cur, b);
      }
    }
  }
}

/** Each undirected neighbour pair once: (i, j) from i's list when i < j, or when i > j and i
  * is not in j's list. Ordered by i, then by neighbour rank: deterministic. */
std::vector<Edge>
buildCloudEdges (std::size_t n, const Neighbours& nb, int nt)
{
  std::vector<std::int64_t> start (n + 1, 0);
  auto keep = [&] (std::size_t i, std::int32_t j) {
    if (static_cast<std::size_t> (j) > i)
      return true;
    if (static_cast<std::size_t> (j) == i)
      return false;
    const std::int32_t* lj = nb.of (static_cast<std::size_t> (j));
    for (int t = 0; t < nb.count[j]; ++t)
      if (static_cast<std::size_t> (lj[t]) == i)
        return false;
    return true;
  };
#pragma omp parallel for schedule(dynamic, 4096) num_threads(nt)
  for (std::int64_t i = 0; i < static_cast<std::int64_t> (n); ++i) {
    const std::int32_t* l = nb.of (static_cast<std::size_t> (i));
    std::int64_t c = 0;
    for (int t = 0; t < nb.count[i]; ++t) // FLANN lists hold distinct indices
      if (keep (static_cast<std::size_t> (i), l[t]))
        ++c;
    start[i + 1] = c;
  }
  for (std::size_t i = 0; i < n; ++i)
    start[i + 1] += start[i];
  std::vector<Edge> edges (static_cast<std::size_t> (start[n]));
#pragma omp parallel for schedule(dynamic, 4096) num_threads(nt)
  for (std::int64_t i = 0; i < static_cast<std::int64_t> (n); ++i) {
    const std::int32_t* l = nb.of (static_cast<std::size_t> (i));
    std::int64_t p = start[i];
    for (int t = 0; t < nb.count[i]; ++t)
      if (keep (static_cast<std::size_t> (i), l[t]))
        edges[p++] = Edge{0.0f, static_cast<std::int32_t> (i), l[t]};
  }
  return edges;
}

} // namespace

CloudSegmentation
segmentCloud (const float* xyz, std::size_t n, const float* normals,
              const std::vector<std::array<float, 3>>& viewpoints, const CloudGraphOptions& graph,
              const GraphCutOptions& cut, PhaseTimes* times)
{
  if (n == 0)
    throw InputError ("input cloud", "the cloud has no (valid) points");
  if (n > static_cast<std::size_t> (std::numeric_limits<std::int32_t>::max () - 1))
    throw InputError ("input cloud", "too many points (" + std::to_string (n) + ")");
  if (graph.graph != GraphType::KNN && graph.graph != GraphType::Radius)
    throw InputError ("graph", "segmentCloud needs a KNN or Radius graph");
  if (graph.k < 1)
    throw InputError ("k", "must be at least 1 (got " + std::to_string (graph.k) + ")");
  if (graph.graph == GraphType::Radius && !(graph.radius > 0.0f && std::isfinite (graph.radius)))
    throw InputError ("radius", "the radius graph needs a radius > 0 (got " + std::to_string (graph.radius) + ")");
  if (graph.normal_k < 0)
    throw InputError ("normal_k", "must be >= 0");
  for (std::size_t i = 0; i < 3 * n; ++i)
    if (!std::isfinite (xyz[i]))
      throw InputError ("input cloud", "point " + std::to_string (i / 3) + " is not finite");

  const int nt = threadCount (cut.num_threads);
  PhaseTimes t;
  CloudSegmentation out;

  auto t0 = Clock::now ();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize (n);
  for (std::size_t i = 0; i < n; ++i)
    (*cloud)[i] = pcl::PointXYZ (xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  pcl::search::KdTree<pcl::PointXYZ> tree (true);
  if (!graph.search)
    tree.setInputCloud (cloud);
  const int normal_k = graph.normal_k > 0 ? graph.normal_k : graph.k;
  const int want = normals ? graph.k : std::max (graph.k, normal_k);
  const Neighbours nb = searchNeighbours (cloud, tree, graph, want, nt);
  out.search_s = secondsSince (t0);
  auto t1 = Clock::now ();
  const bool estimate = normals == nullptr;
  if (estimate)
    estimateNormals (*cloud, nb, normal_k, nt, out.normals, out.undefined_normals);
  else {
    out.normals.assign (normals, normals + 3 * n);
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite (normals[3 * i]) || !std::isfinite (normals[3 * i + 1]) || !std::isfinite (normals[3 * i + 2]))
        ++out.undefined_normals;
  }
  out.pca_s = secondsSince (t1);
  t1 = Clock::now ();
  Neighbours graph_nb;
  const Neighbours* g = &nb;
  if (want > graph.k) { // graph uses the first k neighbours only
    graph_nb.stride = nb.stride;
    graph_nb.idx = nb.idx;
    graph_nb.count.resize (n);
    for (std::size_t i = 0; i < n; ++i)
      graph_nb.count[i] = std::min (nb.count[i], graph.k);
    g = &graph_nb;
  }
  std::vector<Edge> edges = buildCloudEdges (n, *g, nt);
  if (estimate) {
    if (!viewpoints.empty ())
      orientTowardsViewpoints (xyz, n, viewpoints, nt, out.normals);
    else
      propagateOrientation (xyz, n, *g, 8, out.normals);
  }
  out.orient_s = secondsSince (t1);
  t.normals = secondsSince (t0);

  t0 = Clock::now ();
  const float* nrm = out.normals.data ();
  const std::int64_t ne = static_cast<std::int64_t> (edges.size ());
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::int64_t e = 0; e < ne; ++e) {
    Edge& ed = edges[e];
    const std::size_t a = static_cast<std::size_t> (ed.a), b = static_cast<std::size_t> (ed.b);
    const float wab = edgeWeight (xyz + 3 * a, xyz + 3 * b, nrm + 3 * a, nrm + 3 * b);
    const float wba = edgeWeight (xyz + 3 * b, xyz + 3 * a, nrm + 3 * b, nrm + 3 * a);
    ed.w = std::fmin (wab, wba);
  }
  out.edges = edges.size ();
  t.graph = secondsSince (t0);

  t0 = Clock::now ();
  GraphCutOptions c2 = cut;
  c2.sort_mode = SortMode::Stable;
  sortEdges (edges, c2.sort_mode, nt);
  t.sort = secondsSince (t0);

  t0 = Clock::now ();
  out.roots = segmentSortedEdges (n, edges, c2);
  t.merge = secondsSince (t0);
  if (times)
    *times = t;
  return out;
}

} // namespace superpoints
} // namespace spnerf
} // namespace pcl
