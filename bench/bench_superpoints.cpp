/*
 * Benchmark of the superpoint graph cut.
 *
 *  - Mesh mode on the largest fixture mesh (icl_livingroom.ply, 145,874 vertices,
 *    281,814 faces), 1 and 2 threads, exact (std::sort) and parallel stable sort.
 *  - Point-cloud mode on ~1M points: the fused ICL-NUIM cloud (207,928 points) upsampled
 *    5x with 2 mm Gaussian jitter, normals estimated (kNN 16), 1 and 2 threads.
 *
 * Counters: per-phase wall time (s, mean per iteration), segments, edges, and peak resident
 * memory of the process during the benchmark (VmHWM after resetting it via clear_refs).
 *
 * Run: build-sp/bench/bench_superpoints [--benchmark_filter=Mesh]
 */
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/superpoints/cloud_graph.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include <pcl/spnerf/common/resources.h>

#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <string>

namespace
{
using namespace pcl::spnerf;
using namespace pcl::spnerf::superpoints;

const std::string kShared = PCL_SPNERF_SHARED_DIR;

struct MeshData
{
  std::vector<float> xyz;
  std::vector<std::int32_t> tri;
};

const MeshData&
iclMesh ()
{
  static const MeshData d = [] {
    const io::PlyMesh m = io::readPly (kShared + "/fixtures/superpoints/icl_livingroom.ply");
    MeshData r;
    for (const auto& p : m.positions)
      r.xyz.insert (r.xyz.end (), {p.x (), p.y (), p.z ()});
    for (const auto& t : m.triangles)
      r.tri.insert (r.tri.end (), {t[0], t[1], t[2]});
    return r;
  }();
  return d;
}

const std::vector<float>&
millionPoints ()
{
  static const std::vector<float> d = [] {
    io::PlyReadOptions o;
    o.read_faces = false;
    const io::PlyMesh m = io::readPly (kShared + "/data/icl_livingroom/points.ply", o);
    std::mt19937 rng (1);
    std::normal_distribution<float> jitter (0.0f, 0.002f);
    std::vector<float> r;
    r.reserve (m.size () * 15);
    for (int copy = 0; copy < 5; ++copy)
      for (const auto& p : m.positions)
        r.insert (r.end (), {p.x () + (copy ? jitter (rng) : 0.0f), p.y () + (copy ? jitter (rng) : 0.0f),
                             p.z () + (copy ? jitter (rng) : 0.0f)});
    return r;
  }();
  return d;
}

using pcl::spnerf::peakMemoryMiB;
using pcl::spnerf::resetPeakMemory;

void
report (benchmark::State& state, const PhaseTimes& sum, std::int64_t segments, std::size_t edges)
{
  const double it = static_cast<double> (state.iterations ());
  state.counters["normals_s"] = sum.normals / it;
  state.counters["graph_s"] = sum.graph / it;
  state.counters["sort_s"] = sum.sort / it;
  state.counters["merge_s"] = sum.merge / it;
  state.counters["segments"] = static_cast<double> (segments);
  state.counters["edges"] = static_cast<double> (edges);
  state.counters["peak_MiB"] = peakMemoryMiB ();
}

void
BM_MeshMode (benchmark::State& state)
{
  const MeshData& m = iclMesh ();
  GraphCutOptions opt;
  opt.num_threads = static_cast<int> (state.range (0));
  opt.sort_mode = state.range (1) ? SortMode::Stable : SortMode::Exact;
  PhaseTimes sum, t;
  std::int64_t segments = 0;
  resetPeakMemory ();
  for (auto _ : state) {
    std::vector<std::int32_t> roots =
        segmentMesh (m.xyz.data (), m.xyz.size () / 3, m.tri.data (), m.tri.size () / 3, opt, &t);
    benchmark::DoNotOptimize (roots.data ());
    sum.normals += t.normals;
    sum.graph += t.graph;
    sum.sort += t.sort;
    sum.merge += t.merge;
    std::vector<std::int32_t> l;
    segments = relabelContiguous (roots, l);
  }
  report (state, sum, segments, m.tri.size ());
  state.SetLabel (state.range (1) ? "icl_livingroom mesh, parallel stable sort"
                                  : "icl_livingroom mesh, exact std::sort");
}
BENCHMARK (BM_MeshMode)
    ->ArgNames ({"threads", "stable"})
    ->Args ({1, 0})
    ->Args ({2, 0})
    ->Args ({2, 1})
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime ()
    ->MinTime (1.0);

void
BM_CloudMode (benchmark::State& state)
{
  const std::vector<float>& xyz = millionPoints ();
  GraphCutOptions cut;
  cut.num_threads = static_cast<int> (state.range (0));
  CloudGraphOptions g;
  g.graph = GraphType::KNN;
  g.k = static_cast<int> (state.range (1));
  PhaseTimes sum;
  std::int64_t segments = 0;
  std::size_t edges = 0;
  double search = 0, pca = 0, orient = 0;
  resetPeakMemory ();
  for (auto _ : state) {
    PhaseTimes t;
    const CloudSegmentation res = segmentCloud (xyz.data (), xyz.size () / 3, nullptr, {}, g, cut, &t);
    sum.normals += t.normals;
    sum.graph += t.graph;
    sum.sort += t.sort;
    sum.merge += t.merge;
    std::vector<std::int32_t> l;
    segments = relabelContiguous (res.roots, l);
    edges = res.edges;
    search += res.search_s;
    pca += res.pca_s;
    orient += res.orient_s;
  }
  report (state, sum, segments, edges);
  const double it = static_cast<double> (state.iterations ());
  state.counters["knn_s"] = search / it;
  state.counters["pca_s"] = pca / it;
  state.counters["edges_orient_s"] = orient / it;
  state.SetLabel (std::to_string (xyz.size () / 3) + " points, normals estimated");
}
BENCHMARK (BM_CloudMode)
    ->ArgNames ({"threads", "k"})
    ->Args ({1, 16})
    ->Args ({2, 16})
    ->Args ({2, 10})
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime ()
    ->Iterations (2);

} // namespace

BENCHMARK_MAIN ();
