/*
 * pcl_spnerf — superpoint graph cut core (ScanNet Segmentator port), see graph_cut.h.
 *
 * Bit-exactness notes: every float operation below is written out per component in the
 * reference's order. GCC contracts a*b+c into an FMA by default even in ISO C++ mode, so the
 * superpoint sources are compiled with -ffp-contract=off (pcl_spnerf/CMakeLists.txt; a
 * `#pragma GCC optimize` would do it too, but it keeps GCC from inlining std::sort's helpers
 * and costs ~25 % of the sort). Clang gets the pragma below.
 */
#if defined(__clang__)
#pragma clang fp contract(off)
#endif

#include <pcl/spnerf/superpoints/graph_cut.h>

#include <pcl/spnerf/common/error.h>

#include "superpoints_util.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <map>
#include <numeric>
#include <string>
#include <tuple>
#include <unordered_map>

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

/** The edge order (by weight). A function object, not a function: std::sort then inlines the
  * comparison (through a function pointer it did not: ~17 % of the whole superpoints app's samples
  * were the call); same order, so the same partition. */
struct WeightLess
{
  bool operator() (const Edge& x, const Edge& y) const { return x.w < y.w; }
};
constexpr WeightLess weightLess{};

/** Union-find of the reference (Felzenszwalb's "universe"). */
class Universe
{
public:
  explicit Universe (std::size_t n) : rank_ (n, 0), parent_ (n), size_ (n, 1)
  {
    std::iota (parent_.begin (), parent_.end (), 0);
  }

  std::int32_t find (std::int32_t x)
  {
    std::int32_t y = x;
    while (y != parent_[y])
      y = parent_[y];
    parent_[x] = y;
    return y;
  }

  void join (std::int32_t x, std::int32_t y)
  {
    if (rank_[x] > rank_[y]) {
      parent_[y] = x;
      size_[x] += size_[y];
    }
    else {
      parent_[x] = y;
      size_[y] += size_[x];
      if (rank_[x] == rank_[y])
        rank_[y]++;
    }
  }

  std::int32_t size (std::int32_t x) const { return size_[x]; }

private:
  std::vector<std::int32_t> rank_;
  std::vector<std::int32_t> parent_;
  std::vector<std::int32_t> size_;
};

/** Order-preserving map of a non-NaN float to uint32 (-0 and +0 map alike, as they compare
  * equal). */
inline std::uint32_t
floatKey (float f)
{
  if (f == 0.0f)
    f = 0.0f;
  std::uint32_t u;
  std::memcpy (&u, &f, sizeof (u));
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

/** Parallel LSD radix sort of edges[0, n) by weight, 11/11/10-bit digits. Stable (threads own
  * contiguous chunks, scattered in chunk order), so the result is exactly std::stable_sort
  * with a.w < b.w for any thread count. */
void
radixSortStable (Edge* edges, std::size_t n, int nt)
{
  constexpr int kBits[3] = {11, 11, 10};
  constexpr int kShift[3] = {0, 11, 22};
  constexpr int kRadix = 2048;
  nt = std::max (1, std::min<int> (nt, static_cast<int> (n / 16384) + 1));
  std::unique_ptr<Edge[]> tmp (new Edge[n]); // Edge is trivial: left uninitialised, every slot is written
  Edge* src = edges;
  Edge* dst = tmp.get ();
  std::vector<std::size_t> bounds (nt + 1);
  for (int t = 0; t <= nt; ++t)
    bounds[t] = n * static_cast<std::size_t> (t) / static_cast<std::size_t> (nt);
  std::vector<std::size_t> hist (static_cast<std::size_t> (nt) * kRadix);
  for (int pass = 0; pass < 3; ++pass) {
    const int shift = kShift[pass];
    const std::uint32_t mask = (1u << kBits[pass]) - 1u;
    std::fill (hist.begin (), hist.end (), 0);
#pragma omp parallel for schedule(static, 1) num_threads(nt)
    for (int t = 0; t < nt; ++t) {
      std::size_t* h = hist.data () + static_cast<std::size_t> (t) * kRadix;
      for (std::size_t i = bounds[t]; i < bounds[t + 1]; ++i)
        ++h[(floatKey (src[i].w) >> shift) & mask];
    }
    // Skip a pass where every key has the same digit.
    bool trivial = false;
    for (int d = 0; d < kRadix && !trivial; ++d) {
      std::size_t c = 0;
      for (int t = 0; t < nt; ++t)
        c += hist[static_cast<std::size_t> (t) * kRadix + d];
      trivial = c == n;
    }
    if (trivial)
      continue;
    std::size_t sum = 0;
    for (int d = 0; d < kRadix; ++d)
      for (int t = 0; t < nt; ++t) {
        std::size_t& h = hist[static_cast<std::size_t> (t) * kRadix + d];
        const std::size_t c = h;
        h = sum;
        sum += c;
      }
#pragma omp parallel for schedule(static, 1) num_threads(nt)
    for (int t = 0; t < nt; ++t) {
      std::size_t* h = hist.data () + static_cast<std::size_t> (t) * kRadix;
      for (std::size_t i = bounds[t]; i < bounds[t + 1]; ++i)
        dst[h[(floatKey (src[i].w) >> shift) & mask]++] = src[i];
    }
    std::swap (src, dst);
  }
  if (src != edges)
    std::copy (src, src + n, edges);
}

/** edgeWeight, inlinable: the exported function of a shared library is not inlined by GCC
  * (it could be interposed), and the call cost ~7 % of the superpoints app. */
inline float
edgeWeightInline (const float* pa, const float* pb, const float* na, const float* nb)
{
  float dx = pb[0] - pa[0], dy = pb[1] - pa[1], dz = pb[2] - pa[2];
  const float len = std::sqrt (dx * dx + dy * dy + dz * dz);
  dx = dx / len;
  dy = dy / len;
  dz = dz / len;
  const float dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
  float w = 1.0f - dot;
  const float convex = nb[0] * dx + nb[1] * dy + nb[2] * dz;
  if (convex > 0.0f)
    w = w * w;
  return w;
}

} // namespace

void
computeMeshVertexNormals (const float* xyz, std::size_t n, const std::int32_t* tri, std::size_t m,
                          std::vector<float>& normals)
{
  normals.assign (3 * n, 0.0f);
  std::vector<std::int32_t> count (n, 0);
  for (std::size_t f = 0; f < m; ++f) {
    const std::int32_t i[3] = {tri[3 * f], tri[3 * f + 1], tri[3 * f + 2]};
    const float* p1 = xyz + 3 * static_cast<std::size_t> (i[0]);
    const float* p2 = xyz + 3 * static_cast<std::size_t> (i[1]);
    const float* p3 = xyz + 3 * static_cast<std::size_t> (i[2]);
    const float ux = p2[0] - p1[0], uy = p2[1] - p1[1], uz = p2[2] - p1[2];
    const float vx = p3[0] - p1[0], vy = p3[1] - p1[1], vz = p3[2] - p1[2];
    const float cx = uy * vz - uz * vy;
    const float cy = uz * vx - ux * vz;
    const float cz = ux * vy - uy * vx;
    const float len = std::sqrt (cx * cx + cy * cy + cz * cz);
    const float fn[3] = {cx / len, cy / len, cz / len};
    for (int s = 0; s < 3; ++s) {
      float* nv = normals.data () + 3 * static_cast<std::size_t> (i[s]);
      const float w = 1.0f / (static_cast<float> (count[i[s]]) + 1.0f);
      const float w1 = 1.0f - w;
      for (int c = 0; c < 3; ++c) {
        const float a = w * fn[c];
        const float b = w1 * nv[c];
        nv[c] = a + b;
      }
    }
    for (int s = 0; s < 3; ++s)
      ++count[i[s]];
  }
}

std::vector<Edge>
buildMeshEdges (const std::int32_t* tri, std::size_t m)
{
  std::vector<Edge> edges (3 * m);
  for (std::size_t f = 0; f < m; ++f) {
    const std::int32_t i1 = tri[3 * f], i2 = tri[3 * f + 1], i3 = tri[3 * f + 2];
    edges[3 * f] = Edge{0.0f, i1, i2};
    edges[3 * f + 1] = Edge{0.0f, i1, i3};
    edges[3 * f + 2] = Edge{0.0f, i3, i2};
  }
  return edges;
}

void
fillMeshEdges (const float* xyz, const float* normals, const std::int32_t* tri, std::size_t m, Edge* out,
               int num_threads)
{
  const std::int64_t nf = static_cast<std::int64_t> (m);
  const int nt = threadCount (num_threads);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::int64_t f = 0; f < nf; ++f) {
    const std::int32_t i1 = tri[3 * f], i2 = tri[3 * f + 1], i3 = tri[3 * f + 2];
    const std::int32_t ends[3][2] = {{i1, i2}, {i1, i3}, {i3, i2}};
    for (int k = 0; k < 3; ++k) {
      const std::size_t a = static_cast<std::size_t> (ends[k][0]), b = static_cast<std::size_t> (ends[k][1]);
      out[3 * f + k] =
          Edge{edgeWeightInline (xyz + 3 * a, xyz + 3 * b, normals + 3 * a, normals + 3 * b), ends[k][0], ends[k][1]};
    }
  }
}

float
edgeWeight (const float* pa, const float* pb, const float* na, const float* nb)
{
  return edgeWeightInline (pa, pb, na, nb);
}

void
computeEdgeWeights (const float* xyz, const float* normals, std::vector<Edge>& edges, int num_threads)
{
  const std::int64_t ne = static_cast<std::int64_t> (edges.size ());
  const int nt = threadCount (num_threads);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::int64_t e = 0; e < ne; ++e) {
    Edge& ed = edges[e];
    const std::size_t a = static_cast<std::size_t> (ed.a), b = static_cast<std::size_t> (ed.b);
    ed.w = edgeWeightInline (xyz + 3 * a, xyz + 3 * b, normals + 3 * a, normals + 3 * b);
  }
}

std::size_t
sortEdges (Edge* edges, std::size_t n, SortMode mode, int num_threads)
{
  Edge* const end = edges + n;
  std::size_t nan_count = 0;
  for (const Edge* e = edges; e != end; ++e)
    nan_count += std::isnan (e->w) ? 1 : 0;
  Edge* finite_end = end;
  if (nan_count > 0)
    finite_end = std::stable_partition (edges, end, [] (const Edge& e) { return !std::isnan (e.w); });
  const std::size_t nf = static_cast<std::size_t> (finite_end - edges);

  if (mode == SortMode::Exact) {
    std::sort (edges, finite_end, weightLess);
    return nan_count;
  }

  if (nf < 4096) {
    std::stable_sort (edges, finite_end, weightLess);
    return nan_count;
  }
  radixSortStable (edges, nf, threadCount (num_threads));
  return nan_count;
}

std::size_t
sortEdges (std::vector<Edge>& edges, SortMode mode, int num_threads)
{
  return sortEdges (edges.data (), edges.size (), mode, num_threads);
}

std::vector<std::int32_t>
segmentSortedEdges (std::size_t n, const std::vector<Edge>& edges, const GraphCutOptions& options)
{
  return segmentSortedEdges (n, edges.data (), edges.size (), options);
}

std::vector<std::int32_t>
segmentSortedEdges (std::size_t n, const Edge* edges_begin, std::size_t num_edges, const GraphCutOptions& options)
{
  const Edge* const edges_end = edges_begin + num_edges;
  Universe u (n);
  const float k = options.k_threshold;
  const std::int64_t max_size = options.max_segment_size;
  std::vector<float> threshold (n, k / 1.0f);
  for (const Edge* pe = edges_begin; pe != edges_end; ++pe) {
    const Edge& e = *pe;
    std::int32_t a = u.find (e.a);
    std::int32_t b = u.find (e.b);
    if (a != b && e.w <= threshold[a] && e.w <= threshold[b]) {
      if (max_size > 0 && static_cast<std::int64_t> (u.size (a)) + u.size (b) > max_size)
        continue;
      u.join (a, b);
      a = u.find (a);
      threshold[a] = e.w + k / static_cast<float> (u.size (a));
    }
  }
  const std::int32_t min_size = options.min_segment_size;
  if (min_size > 1) {
    for (const Edge* pe = edges_begin; pe != edges_end; ++pe) {
      const Edge& e = *pe;
      const std::int32_t a = u.find (e.a);
      const std::int32_t b = u.find (e.b);
      if (a != b && (u.size (a) < min_size || u.size (b) < min_size)) {
        if (max_size > 0 && static_cast<std::int64_t> (u.size (a)) + u.size (b) > max_size)
          continue;
        u.join (a, b);
      }
    }
  }
  std::vector<std::int32_t> roots (n);
  for (std::size_t v = 0; v < n; ++v)
    roots[v] = u.find (static_cast<std::int32_t> (v));
  return roots;
}

std::vector<std::int32_t>
segmentMesh (const float* xyz, std::size_t n, const std::int32_t* tri, std::size_t m, const GraphCutOptions& options,
             PhaseTimes* times)
{
  for (std::size_t i = 0; i < 3 * m; ++i)
    if (tri[i] < 0 || static_cast<std::size_t> (tri[i]) >= n)
      throw InputError ("polygons", "triangle " + std::to_string (i / 3) + " has vertex index " +
                                        std::to_string (tri[i]) + " outside [0, " + std::to_string (n) + ")");
  PhaseTimes t;
  auto t0 = Clock::now ();
  std::vector<float> normals;
  computeMeshVertexNormals (xyz, n, tri, m, normals);
  t.normals = secondsSince (t0);

  t0 = Clock::now ();
  // Not a std::vector: its value-initialisation would zero 12 bytes per edge on one thread
  // before the (parallel) fill writes them.
  const std::size_t ne = 3 * m;
  std::unique_ptr<Edge[]> edges (new Edge[ne]);
  fillMeshEdges (xyz, normals.data (), tri, m, edges.get (), options.num_threads);
  t.graph = secondsSince (t0);

  t0 = Clock::now ();
  sortEdges (edges.get (), ne, options.sort_mode, options.num_threads);
  t.sort = secondsSince (t0);

  t0 = Clock::now ();
  std::vector<std::int32_t> roots = segmentSortedEdges (n, edges.get (), ne, options);
  t.merge = secondsSince (t0);
  if (times)
    *times = t;
  return roots;
}

std::vector<std::int32_t>
segmentMesh (const std::vector<std::array<float, 3>>& xyz, const std::vector<std::array<std::int32_t, 3>>& triangles,
             const GraphCutOptions& options, PhaseTimes* times)
{
  static_assert (sizeof (std::array<float, 3>) == 3 * sizeof (float), "packed xyz");
  static_assert (sizeof (std::array<std::int32_t, 3>) == 3 * sizeof (std::int32_t), "packed tri");
  return segmentMesh (xyz.empty () ? nullptr : xyz[0].data (), xyz.size (),
                      triangles.empty () ? nullptr : triangles[0].data (), triangles.size (), options, times);
}

std::int32_t
relabelContiguous (const std::vector<std::int32_t>& roots, std::vector<std::int32_t>& labels)
{
  labels.assign (roots.size (), -1);
  std::unordered_map<std::int32_t, std::int32_t> ids;
  ids.reserve (1024);
  std::int32_t next = 0;
  for (std::size_t v = 0; v < roots.size (); ++v) {
    if (roots[v] < 0)
      continue;
    auto it = ids.emplace (roots[v], next);
    if (it.second)
      ++next;
    labels[v] = it.first->second;
  }
  return next;
}

namespace
{
std::vector<std::int32_t>
consecutiveSorted (const std::vector<std::int32_t>& x, std::int32_t& count)
{
  std::vector<std::int32_t> u (x);
  std::sort (u.begin (), u.end ());
  u.erase (std::unique (u.begin (), u.end ()), u.end ());
  std::vector<std::int32_t> out (x.size ());
  for (std::size_t i = 0; i < x.size (); ++i)
    out[i] = static_cast<std::int32_t> (std::lower_bound (u.begin (), u.end (), x[i]) - u.begin ());
  count = static_cast<std::int32_t> (u.size ());
  return out;
}
} // namespace

std::size_t
differingVertices (const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b)
{
  if (a.size () != b.size ())
    throw InputError ("labels", "labelings of different sizes (" + std::to_string (a.size ()) + " and " +
                                    std::to_string (b.size ()) + ")");
  std::int32_t na = 0, nb = 0;
  const std::vector<std::int32_t> ca = consecutiveSorted (a, na), cb = consecutiveSorted (b, nb);
  std::map<std::pair<std::int32_t, std::int32_t>, std::size_t> pairs;
  for (std::size_t i = 0; i < a.size (); ++i)
    ++pairs[{ca[i], cb[i]}];
  std::vector<std::tuple<std::size_t, std::int32_t, std::int32_t>> list;
  for (const auto& p : pairs)
    list.emplace_back (p.second, p.first.first, p.first.second);
  std::sort (list.begin (), list.end (), [] (const auto& x, const auto& y) {
    if (std::get<0> (x) != std::get<0> (y))
      return std::get<0> (x) > std::get<0> (y);
    if (std::get<1> (x) != std::get<1> (y))
      return std::get<1> (x) < std::get<1> (y);
    return std::get<2> (x) < std::get<2> (y);
  });
  std::vector<bool> used_a (na, false), used_b (nb, false);
  std::size_t matched = 0;
  for (const auto& t : list) {
    const std::int32_t ia = std::get<1> (t), ib = std::get<2> (t);
    if (used_a[ia] || used_b[ib])
      continue;
    used_a[ia] = used_b[ib] = true;
    matched += std::get<0> (t);
  }
  return a.size () - matched;
}

bool
samePartition (const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b)
{
  if (a.size () != b.size ())
    return false;
  std::int32_t na = 0, nb = 0;
  const std::vector<std::int32_t> ca = consecutiveSorted (a, na), cb = consecutiveSorted (b, nb);
  std::vector<std::pair<std::int32_t, std::int32_t>> pairs (a.size ());
  for (std::size_t i = 0; i < a.size (); ++i)
    pairs[i] = {ca[i], cb[i]};
  std::sort (pairs.begin (), pairs.end ());
  const std::size_t distinct = static_cast<std::size_t> (std::unique (pairs.begin (), pairs.end ()) - pairs.begin ());
  return distinct == static_cast<std::size_t> (na) && distinct == static_cast<std::size_t> (nb);
}

} // namespace superpoints
} // namespace spnerf
} // namespace pcl
