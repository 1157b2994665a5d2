/*
 * Superpoints, mesh mode: the port against ScanNet Segmentator's oracle outputs
 * (../shared/fixtures/superpoints/), and against a slow obvious reference implementation.
 */
// The reference arithmetic below must not be contracted into FMAs (GCC contracts by default in
// C++, even with -std=c++17, when -march has FMA).
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include "util/test_util.h"

#include "util/superpoints_reference.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <random>

using namespace pcl::spnerf;
using namespace pcl::spnerf::superpoints;

namespace
{
struct Fixture
{
  std::vector<float> xyz;
  std::vector<std::int32_t> tri;
  std::size_t n = 0, m = 0;
};

Fixture
loadMesh (const std::string& name)
{
  const io::PlyMesh mesh = io::readPly (test::sharedPath ("fixtures/superpoints/" + name + ".ply"));
  Fixture f;
  f.n = mesh.positions.size ();
  f.m = mesh.triangles.size ();
  f.xyz.resize (3 * f.n);
  for (std::size_t i = 0; i < f.n; ++i)
    for (int c = 0; c < 3; ++c)
      f.xyz[3 * i + c] = mesh.positions[i][c];
  f.tri.resize (3 * f.m);
  for (std::size_t i = 0; i < f.m; ++i)
    for (int c = 0; c < 3; ++c)
      f.tri[3 * i + c] = mesh.triangles[i][c];
  return f;
}

std::vector<std::int32_t>
loadOracle (const std::string& file, double& k, int& min_verts)
{
  std::ifstream is (test::sharedPath ("fixtures/superpoints/" + file));
  EXPECT_TRUE (is.good ()) << file;
  const nlohmann::json j = nlohmann::json::parse (is);
  k = j["params"]["kThresh"].get<double> ();
  min_verts = j["params"]["segMinVerts"].get<int> ();
  return j["segIndices"].get<std::vector<std::int32_t>> ();
}

std::int32_t
countSegments (const std::vector<std::int32_t>& roots)
{
  std::vector<std::int32_t> labels;
  return relabelContiguous (roots, labels);
}

using pcl::spnerf::test::NaiveEdge;
using pcl::spnerf::test::naiveSegment;

std::vector<std::int32_t>
naiveMesh (const Fixture& f, float k, int min_size, bool stable)
{
  std::vector<float> nrm (3 * f.n, 0.0f);
  std::vector<int> cnt (f.n, 0);
  for (std::size_t t = 0; t < f.m; ++t) {
    const int i[3] = {f.tri[3 * t], f.tri[3 * t + 1], f.tri[3 * t + 2]};
    float u[3], v[3], c[3];
    for (int d = 0; d < 3; ++d) {
      u[d] = f.xyz[3 * i[1] + d] - f.xyz[3 * i[0] + d];
      v[d] = f.xyz[3 * i[2] + d] - f.xyz[3 * i[0] + d];
    }
    c[0] = u[1] * v[2] - u[2] * v[1];
    c[1] = u[2] * v[0] - u[0] * v[2];
    c[2] = u[0] * v[1] - u[1] * v[0];
    const float len = std::sqrt (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    for (int s = 0; s < 3; ++s) {
      const float w = 1.0f / (cnt[i[s]] + 1.0f);
      for (int d = 0; d < 3; ++d) {
        const float fn = c[d] / len;
        const float x = w * fn;
        const float y = (1.0f - w) * nrm[3 * i[s] + d];
        nrm[3 * i[s] + d] = x + y;
      }
    }
    for (int s = 0; s < 3; ++s)
      cnt[i[s]]++;
  }
  std::vector<NaiveEdge> edges;
  auto add = [&] (int a, int b) {
    float d[3];
    for (int c = 0; c < 3; ++c)
      d[c] = f.xyz[3 * b + c] - f.xyz[3 * a + c];
    const float len = std::sqrt (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (float& x : d)
      x = x / len;
    const float* na = &nrm[3 * a];
    const float* nb = &nrm[3 * b];
    float w = 1.0f - (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]);
    if (nb[0] * d[0] + nb[1] * d[1] + nb[2] * d[2] > 0.0f)
      w = w * w;
    edges.push_back ({w, a, b});
  };
  for (std::size_t t = 0; t < f.m; ++t) {
    add (f.tri[3 * t], f.tri[3 * t + 1]);
    add (f.tri[3 * t], f.tri[3 * t + 2]);
    add (f.tri[3 * t + 2], f.tri[3 * t + 1]);
  }
  return naiveSegment (f.n, edges, k, min_size, stable);
}

struct OracleCase
{
  std::string mesh;
  std::string segs;
  bool exact;            // must give exactly the oracle partition
  std::size_t tolerance; // max differing vertices otherwise
};

void
PrintTo (const OracleCase& c, std::ostream* os)
{
  *os << c.segs;
}

class OracleTest : public ::testing::TestWithParam<OracleCase>
{};

TEST_P (OracleTest, MatchesScanNetSegmentator)
{
  const OracleCase& c = GetParam ();
  const Fixture f = loadMesh (c.mesh);
  double k = 0.0;
  int min_verts = 0;
  const std::vector<std::int32_t> oracle = loadOracle (c.segs, k, min_verts);
  ASSERT_EQ (oracle.size (), f.n);

  GraphCutOptions opt;
  opt.k_threshold = static_cast<float> (k);
  opt.min_segment_size = min_verts;
  opt.sort_mode = SortMode::Exact;
  PhaseTimes times;
  const std::vector<std::int32_t> roots = segmentMesh (f.xyz.data (), f.n, f.tri.data (), f.m, opt, &times);
  const std::size_t diff = differingVertices (oracle, roots);
  std::cout << "[ superpoints ] " << c.segs << ": " << countSegments (roots) << " segments (oracle "
            << countSegments (oracle) << "), differing vertices " << diff << ", root ids identical "
            << (roots == oracle ? "yes" : "no") << ", time " << times.total () * 1e3 << " ms\n";
  if (c.exact) {
    EXPECT_TRUE (samePartition (oracle, roots));
    EXPECT_EQ (diff, 0u);
  }
  else {
    EXPECT_LE (diff, c.tolerance);
  }

  // Parallel stable sort: same partition on tie-free meshes.
  opt.sort_mode = SortMode::Stable;
  opt.num_threads = 2;
  const std::vector<std::int32_t> stable = segmentMesh (f.xyz.data (), f.n, f.tri.data (), f.m, opt);
  const std::size_t diff_stable = differingVertices (oracle, stable);
  std::cout << "[ superpoints ] " << c.segs << " (parallel stable sort): differing vertices " << diff_stable << "\n";
  if (c.exact && c.mesh != "room" && c.mesh != "messy_finite") {
    EXPECT_EQ (diff_stable, 0u);
  }

  // The naive reference with the same sort agrees on the partition (its union-find has no
  // rank or compression, so it is quadratic in the worst case: small meshes only).
  if (f.n > 30000)
    return;
  const std::vector<std::int32_t> naive = naiveMesh (f, opt.k_threshold, min_verts, false);
  EXPECT_TRUE (samePartition (naive, roots)) << differingVertices (naive, roots);
  const std::vector<std::int32_t> naive_stable = naiveMesh (f, opt.k_threshold, min_verts, true);
  EXPECT_TRUE (samePartition (naive_stable, stable)) << differingVertices (naive_stable, stable);
}

INSTANTIATE_TEST_SUITE_P (Fixtures, OracleTest,
                          ::testing::Values (OracleCase{"heightfield", "heightfield.0.010000.segs.json", true, 0},
                                             OracleCase{"room_jitter", "room_jitter.0.010000.segs.json", true, 0},
                                             OracleCase{"icl_livingroom", "icl_livingroom.0.010000.segs.json", true, 0},
                                             OracleCase{"icl_livingroom", "icl_livingroom.0.050000.segs.json", true, 0},
                                             OracleCase{"room", "room.0.010000.segs.json", true, 0},
                                             OracleCase{"room", "room.0.050000.segs.json", true, 0},
                                             OracleCase{"messy_finite", "messy_finite.0.010000.segs.json", true, 0},
                                             OracleCase{"messy", "messy.0.010000.segs.json", false, 150}),
                          [] (const ::testing::TestParamInfo<OracleCase>& info) {
                            std::string s = info.param.segs.substr (0, info.param.segs.size () - 10);
                            for (char& ch : s)
                              if (!std::isalnum (static_cast<unsigned char> (ch)))
                                ch = '_';
                            return s;
                          });

TEST (SuperpointsMesh, MessyIsolatedVerticesAreSingletons)
{
  const Fixture f = loadMesh ("messy");
  GraphCutOptions opt;
  const std::vector<std::int32_t> roots = segmentMesh (f.xyz.data (), f.n, f.tri.data (), f.m, opt);
  for (std::int32_t v : {3541, 7084}) {
    EXPECT_EQ (roots[v], v);
    EXPECT_EQ (std::count (roots.begin (), roots.end (), roots[v]), 1);
  }
}

// Random meshes: jittered grids with random diagonals, folds and duplicate faces.
Fixture
randomMesh (std::mt19937& rng, int gx, int gy)
{
  Fixture f;
  std::normal_distribution<float> noise (0.0f, 0.01f);
  std::uniform_real_distribution<float> uni (0.0f, 1.0f);
  const float fold = uni (rng) * 2.0f;
  for (int y = 0; y < gy; ++y)
    for (int x = 0; x < gx; ++x) {
      const float px = x * 0.05f, py = y * 0.05f;
      const float pz = (px > 0.5f ? (px - 0.5f) * fold : 0.0f) + 0.1f * std::sin (py * 7.0f) + noise (rng);
      f.xyz.insert (f.xyz.end (), {px + noise (rng) * 0.1f, py, pz});
    }
  f.n = static_cast<std::size_t> (gx) * gy;
  for (int y = 0; y + 1 < gy; ++y)
    for (int x = 0; x + 1 < gx; ++x) {
      const int v00 = y * gx + x, v10 = v00 + 1, v01 = v00 + gx, v11 = v01 + 1;
      if (uni (rng) < 0.5f)
        f.tri.insert (f.tri.end (), {v00, v10, v11, v00, v11, v01});
      else
        f.tri.insert (f.tri.end (), {v00, v10, v01, v10, v11, v01});
      if (uni (rng) < 0.02f) // duplicate face, flipped
        f.tri.insert (f.tri.end (), {v00, v01, v10});
    }
  f.m = f.tri.size () / 3;
  return f;
}

TEST (SuperpointsMesh, AgreesWithNaiveReferenceOnRandomMeshes)
{
  std::mt19937 rng (7);
  for (int trial = 0; trial < 6; ++trial) {
    const Fixture f = randomMesh (rng, 20 + 7 * trial, 25 + 3 * trial);
    for (float k : {0.005f, 0.01f, 0.05f}) {
      GraphCutOptions opt;
      opt.k_threshold = k;
      opt.min_segment_size = 5 + trial * 3;
      const auto roots = segmentMesh (f.xyz.data (), f.n, f.tri.data (), f.m, opt);
      const auto naive = naiveMesh (f, k, opt.min_segment_size, false);
      EXPECT_TRUE (samePartition (roots, naive)) << "trial " << trial << " k " << k;
      opt.sort_mode = SortMode::Stable;
      opt.num_threads = 2;
      const auto roots_st = segmentMesh (f.xyz.data (), f.n, f.tri.data (), f.m, opt);
      const auto naive_st = naiveMesh (f, k, opt.min_segment_size, true);
      EXPECT_TRUE (samePartition (roots_st, naive_st)) << "trial " << trial << " k " << k;
    }
  }
}

TEST (SuperpointsMesh, StableSortEqualsStdStableSortForAnyThreadCount)
{
  std::mt19937 rng (3);
  std::uniform_int_distribution<int> wdist (0, 50); // many ties
  std::uniform_real_distribution<float> cont (-1.0f, 4.0f);
  std::vector<Edge> edges (300000);
  for (std::size_t i = 0; i < edges.size (); ++i) {
    float w = static_cast<float> (wdist (rng) - 5) * 0.01f;
    if (i % 3 == 0)
      w = cont (rng);
    if (i % 101 == 0)
      w = (i % 202 == 0) ? -0.0f : 0.0f;
    if (i % 997 == 0)
      w = std::numeric_limits<float>::quiet_NaN ();
    edges[i] = Edge{w, static_cast<std::int32_t> (i), 0};
  }
  std::vector<Edge> expect = edges;
  auto fin = std::stable_partition (expect.begin (), expect.end (), [] (const Edge& e) { return !std::isnan (e.w); });
  std::stable_sort (expect.begin (), fin, [] (const Edge& a, const Edge& b) { return a.w < b.w; });
  for (int t : {1, 2, 3, 4, 7}) {
    std::vector<Edge> e = edges;
    sortEdges (e, SortMode::Stable, t);
    bool same = true;
    for (std::size_t i = 0; i < e.size () && same; ++i)
      same = e[i].a == expect[i].a;
    EXPECT_TRUE (same) << t << " threads";
  }
}

TEST (SuperpointsMesh, FusedEdgeFillEqualsBuildThenWeigh)
{
  // fillMeshEdges (one parallel pass, used by segmentMesh) against its two-step twin
  // buildMeshEdges + computeEdgeWeights: same edges, bit-identical weights (NaN included, from
  // zero-area faces), for any thread count.
  std::mt19937 rng (11);
  Fixture f = randomMesh (rng, 40, 37);
  f.tri.insert (f.tri.end (), {0, 0, 1}); // degenerate: NaN normals and weights
  f.m = f.tri.size () / 3;
  std::vector<float> normals;
  computeMeshVertexNormals (f.xyz.data (), f.n, f.tri.data (), f.m, normals);
  std::vector<Edge> expect = buildMeshEdges (f.tri.data (), f.m);
  computeEdgeWeights (f.xyz.data (), normals.data (), expect, 1);
  ASSERT_EQ (expect.size (), 3 * f.m);
  for (int t : {1, 2, 3}) {
    std::vector<Edge> got (expect.size (), Edge{-7.0f, -1, -1});
    fillMeshEdges (f.xyz.data (), normals.data (), f.tri.data (), f.m, got.data (), t);
    std::size_t bad = 0;
    for (std::size_t i = 0; i < got.size (); ++i)
      bad += got[i].a != expect[i].a || got[i].b != expect[i].b ||
             std::memcmp (&got[i].w, &expect[i].w, sizeof (float)) != 0;
    EXPECT_EQ (bad, 0u) << t << " threads";
  }
}

TEST (SuperpointsMesh, NoFmaContraction)
{
  // dot = (-1)*1 + a*a with a = 1 + 2^-12: the rounded product a*a is 1 + 2^-11 (the exact
  // 1 + 2^-11 + 2^-24 is a tie, rounded to even), so without FMA dot = 2^-11 and
  // w = 1 - 2^-11; an FMA would keep the 2^-24 and give w = 1 - 2^-11 - 2^-24.
  volatile float av = 1.0f + std::ldexp (1.0f, -12);
  const float a = av;
  const float pa[3] = {0, 0, 0}, pb[3] = {1, 0, 0};
  const float na[3] = {1.0f, a, 0}, nb[3] = {-1.0f, a, 0};
  const float w = edgeWeight (pa, pb, na, nb);
  EXPECT_EQ (w, 1.0f - std::ldexp (1.0f, -11));
}

TEST (SuperpointsMesh, BadIndicesThrow)
{
  std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::vector<std::int32_t> tri = {0, 1, 3};
  GraphCutOptions opt;
  EXPECT_THROW (segmentMesh (xyz.data (), 3, tri.data (), 1, opt), InputError);
  tri = {0, -1, 2};
  EXPECT_THROW (segmentMesh (xyz.data (), 3, tri.data (), 1, opt), InputError);
}

TEST (SuperpointsMesh, MaxSegmentSizeIsRespected)
{
  const Fixture f = loadMesh ("room_jitter");
  GraphCutOptions opt;
  opt.max_segment_size = 500;
  const auto roots = segmentMesh (f.xyz.data (), f.n, f.tri.data (), f.m, opt);
  std::map<std::int32_t, int> sizes;
  for (auto r : roots)
    sizes[r]++;
  for (const auto& s : sizes)
    EXPECT_LE (s.second, 500);
}

TEST (SuperpointsMesh, DifferingVerticesMetric)
{
  EXPECT_EQ (differingVertices ({0, 0, 1, 1}, {5, 5, 7, 7}), 0u);
  EXPECT_EQ (differingVertices ({0, 0, 1, 1}, {5, 5, 5, 7}), 1u);
  EXPECT_TRUE (samePartition ({0, 0, 1, 2}, {9, 9, 3, 4}));
  EXPECT_FALSE (samePartition ({0, 0, 1, 2}, {9, 9, 3, 3}));
}

} // namespace
