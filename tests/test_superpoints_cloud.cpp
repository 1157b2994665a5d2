/*
 * Superpoints: the PCL-style SupervoxelGraphCut API, point-cloud mode, and bad input.
 */
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/superpoints/labels.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include "util/test_util.h"

#include <pcl/conversions.h>

#include "util/superpoints_reference.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <pcl/search/kdtree.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <set>

using namespace pcl::spnerf;
using namespace pcl::spnerf::superpoints;

namespace
{
// A surface point with the box and face it was sampled from.
struct Sample
{
  Eigen::Vector3f p;
  int box;
  int face;
};

// Surface of an axis-aligned box on a regular grid (spacing h), with a little noise.
void
sampleBox (const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float h, int box, std::mt19937& rng,
           std::vector<Sample>& out)
{
  std::normal_distribution<float> noise (0.0f, h * 0.02f);
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int nu = std::max (1, static_cast<int> (std::round ((hi[u] - lo[u]) / h)));
      const int nv = std::max (1, static_cast<int> (std::round ((hi[v] - lo[v]) / h)));
      for (int i = 0; i <= nu; ++i)
        for (int j = 0; j <= nv; ++j) {
          // shared box edges are sampled once (by the lower axis)
          Eigen::Vector3f p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = lo[u] + (hi[u] - lo[u]) * i / nu;
          p[v] = lo[v] + (hi[v] - lo[v]) * j / nv;
          if ((i == 0 || i == nu) && u < axis)
            continue;
          if ((j == 0 || j == nv) && v < axis)
            continue;
          for (int c = 0; c < 3; ++c)
            p[c] += noise (rng);
          out.push_back ({p, box, axis * 2 + side});
        }
    }
}

std::vector<Sample>
boxesScene ()
{
  std::mt19937 rng (11);
  std::vector<Sample> s;
  sampleBox ({0, 0, 0}, {1.0f, 0.6f, 0.5f}, 0.02f, 0, rng, s);
  sampleBox ({1.06f, 0, 0}, {1.5f, 0.4f, 0.8f}, 0.02f, 1, rng, s);   // 6 cm gap
  sampleBox ({0.2f, 0.7f, 0}, {0.6f, 1.3f, 0.3f}, 0.02f, 2, rng, s); // 10 cm gap
  return s;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
toCloud (const std::vector<Sample>& s)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  for (const Sample& x : s)
    c->push_back (pcl::PointXYZ (x.p.x (), x.p.y (), x.p.z ()));
  return c;
}

TEST (SuperpointsCloud, BoxesFacesRecoveredNoSegmentSpansTwoBoxes)
{
  const std::vector<Sample> s = boxesScene ();
  for (auto graph : {GraphType::KNN, GraphType::Radius}) {
    SupervoxelGraphCut<pcl::PointXYZ> sp;
    sp.setInputCloud (toCloud (s));
    sp.setGraph (graph);
    sp.setK (16);
    sp.setRadius (0.05f);
    sp.setMaxSegmentFraction (0.0); // faces whole: the graph cut without a cap
    std::vector<pcl::PointIndices> seg;
    sp.segment (seg);
    const std::vector<int>& labels = sp.getLabels ();
    ASSERT_EQ (labels.size (), s.size ());
    EXPECT_GE (sp.getSegmentCount (), 18); // 3 boxes x 6 faces at least
    std::map<int, std::set<int>> boxes_of;
    std::map<int, std::map<int, int>> faces_of;
    for (std::size_t i = 0; i < s.size (); ++i) {
      ASSERT_GE (labels[i], 0);
      boxes_of[labels[i]].insert (s[i].box);
      faces_of[labels[i]][s[i].box * 6 + s[i].face]++;
    }
    for (const auto& b : boxes_of)
      EXPECT_EQ (b.second.size (), 1u) << "superpoint " << b.first << " spans several boxes";
    // Purity: points in a superpoint whose majority face is their own face.
    std::size_t pure = 0;
    for (const auto& f : faces_of) {
      int best = 0;
      for (const auto& c : f.second)
        best = std::max (best, c.second);
      pure += static_cast<std::size_t> (best);
    }
    const double purity = static_cast<double> (pure) / s.size ();
    std::cout << "[ superpoints ] boxes (" << (graph == GraphType::KNN ? "knn" : "radius") << "): " << s.size ()
              << " points, " << sp.getSegmentCount () << " segments, face purity " << purity << "\n";
    EXPECT_GT (purity, 0.94); // the rest are box-edge points (PCA normals blend there)
    // Every face is mostly covered by superpoints that belong to it.
    std::map<int, int> face_size, face_pure;
    for (std::size_t i = 0; i < s.size (); ++i) {
      const int f = s[i].box * 6 + s[i].face;
      face_size[f]++;
      const auto& m = faces_of[labels[i]];
      const int major =
          std::max_element (m.begin (), m.end (), [] (auto& a, auto& b) { return a.second < b.second; })->first;
      face_pure[f] += major == f ? 1 : 0;
    }
    for (const auto& f : face_size)
      EXPECT_GT (face_pure[f.first], 0.85 * f.second) << "face " << f.first;
    // Clusters and labels agree.
    std::size_t total = 0;
    for (std::size_t c = 0; c < seg.size (); ++c) {
      for (const auto i : seg[c].indices)
        EXPECT_EQ (labels[i], static_cast<int> (c));
      total += seg[c].indices.size ();
    }
    EXPECT_EQ (total, s.size ());
  }
}

// ---------------------------------------------------------------------------------------
// Naive reference for point-cloud mode: brute-force kNN, std::set of undirected pairs,
// symmetric weight, std::sort, union-find without rank or compression.
// ---------------------------------------------------------------------------------------
float
naiveWeight (const float* pa, const float* pb, const float* na, const float* nb)
{
  float d[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
  const float len = std::sqrt (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (float& x : d)
    x = x / len;
  float w = 1.0f - (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]);
  if (nb[0] * d[0] + nb[1] * d[1] + nb[2] * d[2] > 0.0f)
    w = w * w;
  return w;
}

std::vector<std::int32_t>
naiveCloud (const std::vector<float>& xyz, const std::vector<float>& nrm, int k, float kt, int min_size)
{
  const std::size_t n = xyz.size () / 3;
  std::set<std::pair<int, int>> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::pair<float, int>> d;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i)
        continue;
      float s = 0;
      for (int c = 0; c < 3; ++c)
        s += (xyz[3 * i + c] - xyz[3 * j + c]) * (xyz[3 * i + c] - xyz[3 * j + c]);
      d.emplace_back (s, static_cast<int> (j));
    }
    std::sort (d.begin (), d.end ());
    for (int t = 0; t < k && t < static_cast<int> (d.size ()); ++t)
      pairs.insert ({std::min<int> (i, d[t].second), std::max<int> (i, d[t].second)});
  }
  std::vector<pcl::spnerf::test::NaiveEdge> edges;
  for (const auto& p : pairs) {
    const int a = p.first, b = p.second;
    const float w1 = naiveWeight (&xyz[3 * a], &xyz[3 * b], &nrm[3 * a], &nrm[3 * b]);
    const float w2 = naiveWeight (&xyz[3 * b], &xyz[3 * a], &nrm[3 * b], &nrm[3 * a]);
    edges.push_back ({std::min (w1, w2), a, b});
  }
  return pcl::spnerf::test::naiveSegment (n, edges, kt, min_size, false);
}

TEST (SuperpointsCloud, AgreesWithNaiveReferenceOnRandomClouds)
{
  std::mt19937 rng (5);
  std::uniform_real_distribution<float> u (0.0f, 1.0f);
  for (int trial = 0; trial < 4; ++trial) {
    const std::size_t n = 1500 + 300 * trial;
    std::vector<float> xyz (3 * n), nrm (3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const float x = u (rng), y = u (rng), z = 0.3f * u (rng);
      xyz[3 * i] = x;
      xyz[3 * i + 1] = y;
      xyz[3 * i + 2] = z;
      // smooth normal field with a few creases
      float a = 0.5f * std::sin (4.0f * x) + (y > 0.5f ? 0.8f : 0.0f) + 0.05f * u (rng);
      nrm[3 * i] = std::sin (a);
      nrm[3 * i + 1] = 0.1f * (u (rng) - 0.5f);
      nrm[3 * i + 2] = std::cos (a);
    }
    for (int k : {6, 12}) {
      GraphCutOptions cut;
      cut.k_threshold = 0.02f;
      cut.min_segment_size = 10;
      cut.num_threads = 2;
      CloudGraphOptions g;
      g.graph = GraphType::KNN;
      g.k = k;
      const CloudSegmentation res = segmentCloud (xyz.data (), n, nrm.data (), {}, g, cut);
      const auto naive = naiveCloud (xyz, nrm, k, cut.k_threshold, cut.min_segment_size);
      EXPECT_TRUE (samePartition (res.roots, naive))
          << "trial " << trial << " k " << k << ": " << differingVertices (res.roots, naive);
      std::vector<std::int32_t> l;
      EXPECT_GT (relabelContiguous (res.roots, l), 1);
      // thread count does not change the result
      cut.num_threads = 1;
      const CloudSegmentation res1 = segmentCloud (xyz.data (), n, nrm.data (), {}, g, cut);
      EXPECT_EQ (res1.roots, res.roots);
    }
  }
}

TEST (SuperpointsCloud, TheDefaultCapIsAFractionOfThePointCloudAndNoneOnAMesh)
{
  // SupervoxelGraphCut's default on a point cloud: no segment larger than 3 % of the points
  // (round (0.03 N), hand-computed); on the mesh graph none; each setter replaces the other.
  const std::vector<Sample> s = boxesScene ();
  SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setInputCloud (toCloud (s));
  const int cap = int (std::lround (0.03 * double (s.size ())));
  EXPECT_EQ (sp.getMaxSegmentFraction (), 0.03);
  EXPECT_EQ (sp.getEffectiveMaxSegmentSize (), cap);
  std::vector<pcl::PointIndices> seg;
  sp.segment (seg);
  std::size_t largest = 0;
  for (const auto& c : seg)
    largest = std::max (largest, c.indices.size ());
  EXPECT_LE (largest, std::size_t (cap));
  EXPECT_GT (largest, std::size_t (cap / 2)) << "the cap, not k, sets the granularity here";
  sp.setMaxSegmentSize (100);
  EXPECT_EQ (sp.getEffectiveMaxSegmentSize (), 100);
  EXPECT_EQ (sp.getMaxSegmentFraction (), 0.0);
  sp.setMaxSegmentFraction (0.5);
  EXPECT_EQ (sp.getMaxSegmentSize (), 0);
  EXPECT_EQ (sp.getEffectiveMaxSegmentSize (), int (std::lround (0.5 * double (s.size ()))));
  sp.setMaxSegmentFraction (0.0);
  EXPECT_EQ (sp.getEffectiveMaxSegmentSize (), 0);
  sp.setMaxSegmentFraction (0.03);
  sp.setGraph (GraphType::Mesh); // the mesh graph: the Segmentator's, uncapped
  EXPECT_EQ (sp.getEffectiveMaxSegmentSize (), 0);
  sp.setGraph (GraphType::KNN);
  sp.setMaxSegmentFraction (1.5);
  EXPECT_THROW (sp.segment (seg), InputError);
}

TEST (SuperpointsCloud, OrientationTowardsViewpoint)
{
  const std::vector<Sample> s = boxesScene ();
  SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setInputCloud (toCloud (s));
  const Eigen::Vector3f vp (0.7f, 0.6f, 3.0f);
  sp.setViewpoints ({vp});
  std::vector<pcl::PointIndices> seg;
  sp.segment (seg);
  const auto& n = sp.getUsedNormals ();
  ASSERT_EQ (n.size (), s.size ());
  for (std::size_t i = 0; i < s.size (); ++i)
    if (n[i].allFinite ()) {
      EXPECT_GE (n[i].dot (vp - s[i].p), 0.0f);
    }
}

TEST (SuperpointsCloud, PropagatedOrientationIsConsistentOnASphere)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  const int N = 20000;
  const float golden = static_cast<float> (M_PI * (3.0 - std::sqrt (5.0)));
  for (int i = 0; i < N; ++i) {
    const float z = 1.0f - 2.0f * (i + 0.5f) / N, r = std::sqrt (1.0f - z * z);
    c->push_back (pcl::PointXYZ (r * std::cos (golden * i), r * std::sin (golden * i), z));
  }
  SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setInputCloud (c);
  std::vector<pcl::PointIndices> seg;
  sp.segment (seg);
  int inward = 0;
  for (int i = 0; i < N; ++i)
    inward += sp.getUsedNormals ()[i].dot (c->points[i].getVector3fMap ()) < 0.0f ? 1 : 0;
  EXPECT_EQ (inward, N); // seeded facing the centroid, propagated consistently
}

TEST (SuperpointsCloud, IndicesAndNaNPointsGetMinusOne)
{
  const std::vector<Sample> s = boxesScene ();
  auto cloud = toCloud (s);
  (*cloud)[5].x = std::numeric_limits<float>::quiet_NaN ();
  (*cloud)[9].z = std::numeric_limits<float>::infinity ();
  pcl::IndicesPtr idx (new pcl::Indices);
  for (std::size_t i = 0; i < cloud->size (); ++i)
    if (i % 10 != 3)
      idx->push_back (static_cast<pcl::index_t> (i));
  SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setInputCloud (cloud);
  sp.setIndices (idx);
  std::vector<pcl::PointIndices> seg;
  sp.segment (seg);
  const auto& l = sp.getLabels ();
  EXPECT_EQ (sp.getInvalidPointCount (), 2u);
  EXPECT_EQ (l[5], -1);
  EXPECT_EQ (l[9], -1);
  int maxl = -1;
  for (std::size_t i = 0; i < l.size (); ++i) {
    if (i % 10 == 3) {
      EXPECT_EQ (l[i], -1);
    }
    else if (i != 5 && i != 9) {
      EXPECT_GE (l[i], 0);
    }
    maxl = std::max (maxl, l[i]);
  }
  EXPECT_EQ (maxl + 1, sp.getSegmentCount ());
  EXPECT_EQ (static_cast<int> (seg.size ()), sp.getSegmentCount ());
}

namespace
{
// pcl::search::KdTree that counts its queries (to see that the user's search is the one used).
class CountingKdTree : public pcl::search::KdTree<pcl::PointXYZ>
{
public:
  CountingKdTree () : pcl::search::KdTree<pcl::PointXYZ> (true) {}
  int nearestKSearch (const pcl::PointXYZ& p, int k, pcl::Indices& idx, std::vector<float>& d) const override
  {
    ++queries;
    return pcl::search::KdTree<pcl::PointXYZ>::nearestKSearch (p, k, idx, d);
  }
  int radiusSearch (const pcl::PointXYZ& p, double r, pcl::Indices& idx, std::vector<float>& d,
                    unsigned int max_nn) const override
  {
    ++queries;
    return pcl::search::KdTree<pcl::PointXYZ>::radiusSearch (p, r, idx, d, max_nn);
  }
  mutable std::atomic<long> queries{0};
};
} // namespace

TEST (SuperpointsCloud, UserSearchMethodGivesTheDefaultLabels)
{
  const std::vector<Sample> s = boxesScene ();
  auto cloud = toCloud (s);
  (*cloud)[7].y = std::numeric_limits<float>::quiet_NaN (); // skipped: the search sees indices
  pcl::IndicesPtr idx (new pcl::Indices);
  for (std::size_t i = 0; i < cloud->size (); ++i)
    if (i % 7 != 2)
      idx->push_back (static_cast<pcl::index_t> (i));
  for (auto graph : {GraphType::KNN, GraphType::Radius}) {
    auto run = [&] (const std::shared_ptr<CountingKdTree>& search, int threads) {
      SupervoxelGraphCut<pcl::PointXYZ> sp;
      sp.setInputCloud (cloud);
      sp.setIndices (idx);
      sp.setGraph (graph);
      sp.setRadius (0.05f);
      sp.setNumberOfThreads (threads);
      if (search)
        sp.setSearchMethod (search);
      EXPECT_EQ (sp.getSearchMethod (), search);
      std::vector<pcl::PointIndices> seg;
      sp.segment (seg);
      return sp.getLabels ();
    };
    const std::vector<int> def = run (nullptr, 1);
    for (int threads : {1, 2}) {
      auto tree = std::make_shared<CountingKdTree> ();
      const std::vector<int> user = run (tree, threads);
      EXPECT_EQ (tree->queries.load (), static_cast<long> (idx->size ()) - 1); // once per valid point
      ASSERT_EQ (user.size (), def.size ());
      std::size_t differ = 0;
      for (std::size_t i = 0; i < def.size (); ++i)
        differ += user[i] != def[i];
      EXPECT_EQ (differ, 0u) << (graph == GraphType::KNN ? "knn" : "radius") << ", " << threads << " thread(s)";
    }
    EXPECT_EQ (def[7], -1);
    EXPECT_EQ (def[2], -1);
  }
}

TEST (SuperpointsCloud, MeshModeThroughThePclApiMatchesTheOracle)
{
  const io::PlyMesh m = io::readPly (test::sharedPath ("fixtures/superpoints/room_jitter.ply"));
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (const auto& p : m.positions)
    cloud.push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  pcl::PolygonMesh mesh;
  pcl::toPCLPointCloud2 (cloud, mesh.cloud);
  for (const auto& t : m.triangles) {
    pcl::Vertices v;
    v.vertices = {t[0], t[1], t[2]};
    mesh.polygons.push_back (v);
  }
  std::ifstream is (test::sharedPath ("fixtures/superpoints/room_jitter.0.010000.segs.json"));
  const auto oracle = nlohmann::json::parse (is)["segIndices"].get<std::vector<std::int32_t>> ();

  SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setMesh (mesh);
  std::vector<pcl::PointIndices> seg;
  sp.segment (seg);
  EXPECT_EQ (sp.getSegmentCount (), 23);
  EXPECT_TRUE (samePartition (oracle, std::vector<std::int32_t> (sp.getLabels ().begin (), sp.getLabels ().end ())));

  // Same through PointXYZRGBNormal and setPolygons.
  pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr c2 (new pcl::PointCloud<pcl::PointXYZRGBNormal>);
  for (const auto& p : m.positions) {
    pcl::PointXYZRGBNormal q;
    q.x = p.x ();
    q.y = p.y ();
    q.z = p.z ();
    c2->push_back (q);
  }
  SupervoxelGraphCut<pcl::PointXYZRGBNormal> sp2;
  sp2.setInputCloud (c2);
  sp2.setPolygons (mesh.polygons);
  sp2.segment (seg);
  EXPECT_EQ (sp2.getLabels (), sp.getLabels ());

  // Same through setTriangles (the flat, shared triangles the superpoints app hands over), for
  // both sort modes; it replaces the polygons and vice versa.
  const auto tris = std::make_shared<const SupervoxelGraphCut<pcl::PointXYZ>::Triangles> (m.triangles);
  for (const auto mode : {SortMode::Exact, SortMode::Stable}) {
    SupervoxelGraphCut<pcl::PointXYZ> a, b;
    pcl::PointCloud<pcl::PointXYZ>::Ptr c3 (new pcl::PointCloud<pcl::PointXYZ> (cloud));
    a.setInputCloud (c3);
    b.setInputCloud (c3);
    a.setSortMode (mode);
    b.setSortMode (mode);
    a.setPolygons (mesh.polygons);
    b.setPolygons (mesh.polygons);
    b.setTriangles (tris);
    EXPECT_TRUE (b.getPolygons ().empty ());
    a.segment (seg);
    b.segment (seg);
    EXPECT_EQ (b.getLabels (), a.getLabels ());
    // A skipped (NaN) point: the triangles that touch it are dropped, as for polygons.
    pcl::PointCloud<pcl::PointXYZ>::Ptr c4 (new pcl::PointCloud<pcl::PointXYZ> (cloud));
    (*c4)[5].x = std::numeric_limits<float>::quiet_NaN ();
    a.setInputCloud (c4);
    b.setInputCloud (c4);
    a.segment (seg);
    b.segment (seg);
    EXPECT_EQ (b.getLabels (), a.getLabels ());
    EXPECT_EQ (b.getLabels ()[5], -1);
    b.setPolygons (mesh.polygons);
    EXPECT_FALSE (b.getTriangles ());
  }
}

TEST (SuperpointsCloud, BadInputGivesClearErrors)
{
  std::vector<pcl::PointIndices> seg;
  {
    SupervoxelGraphCut<pcl::PointXYZ> sp;
    EXPECT_THROW (sp.segment (seg), InputError); // no cloud
    sp.setInputCloud (pcl::PointCloud<pcl::PointXYZ>::Ptr (new pcl::PointCloud<pcl::PointXYZ>));
    try {
      sp.segment (seg);
      ADD_FAILURE () << "empty cloud accepted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("empty"), std::string::npos) << e.what ();
    }
  }
  auto cloud = toCloud (boxesScene ());
  {
    SupervoxelGraphCut<pcl::PointXYZ> sp;
    sp.setInputCloud (cloud);
    pcl::PointCloud<pcl::Normal>::Ptr normals (new pcl::PointCloud<pcl::Normal>);
    normals->resize (cloud->size () - 1);
    sp.setInputNormals (normals);
    try {
      sp.segment (seg);
      ADD_FAILURE () << "wrong normal count accepted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("normals"), std::string::npos) << e.what ();
    }
  }
  {
    SupervoxelGraphCut<pcl::PointXYZ> sp;
    sp.setInputCloud (cloud);
    pcl::Vertices v;
    v.vertices = {0, 1, static_cast<pcl::index_t> (cloud->size ())};
    sp.setPolygons ({v});
    try {
      sp.segment (seg);
      ADD_FAILURE () << "out-of-range polygon accepted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("outside"), std::string::npos) << e.what ();
    }
    v.vertices = {0, 1, 2, 3};
    sp.setPolygons ({v});
    try {
      sp.segment (seg);
      ADD_FAILURE () << "quad accepted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("triangles"), std::string::npos) << e.what ();
    }
    for (const std::int32_t bad : {static_cast<std::int32_t> (cloud->size ()), -1}) {
      sp.setTriangles (std::make_shared<const SupervoxelGraphCut<pcl::PointXYZ>::Triangles> (
          SupervoxelGraphCut<pcl::PointXYZ>::Triangles{{0, 1, 2}, {0, bad, 2}}));
      try {
        sp.segment (seg);
        ADD_FAILURE () << "out-of-range triangle accepted";
      }
      catch (const InputError& e) {
        EXPECT_NE (std::string (e.what ()).find ("triangle 1 has vertex index " + std::to_string (bad) + " outside"),
                   std::string::npos)
            << e.what ();
      }
    }
    sp.setPolygons ({});
    sp.setGraph (GraphType::Mesh);
    EXPECT_THROW (sp.segment (seg), InputError);
    sp.setTriangles (std::make_shared<const SupervoxelGraphCut<pcl::PointXYZ>::Triangles> ());
    EXPECT_THROW (sp.segment (seg), InputError); // no triangles either
    sp.setGraph (GraphType::Radius);
    sp.setRadius (0.0f);
    EXPECT_THROW (sp.segment (seg), InputError);
    sp.setGraph (GraphType::KNN);
    sp.setK (0);
    EXPECT_THROW (sp.segment (seg), InputError);
    sp.setK (16);
    sp.setKThreshold (-1.0f);
    EXPECT_THROW (sp.segment (seg), InputError);
  }
  {
    // all points invalid
    pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
    c->push_back (pcl::PointXYZ (NAN, 0, 0));
    SupervoxelGraphCut<pcl::PointXYZ> sp;
    sp.setInputCloud (c);
    EXPECT_THROW (sp.segment (seg), InputError);
  }
}

} // namespace

namespace
{
TEST (SuperpointsCloud, TinyAndDegenerateCloudsDoNotCrash)
{
  std::vector<pcl::PointIndices> seg;
  for (std::size_t n : {1u, 2u, 3u, 5u, 40u}) {
    for (bool same : {false, true}) {
      pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
      for (std::size_t i = 0; i < n; ++i)
        c->push_back (same ? pcl::PointXYZ (1, 2, 3) : pcl::PointXYZ (0.01f * i, 0.02f * (i % 3), 0));
      for (auto g : {GraphType::KNN, GraphType::Radius}) {
        SupervoxelGraphCut<pcl::PointXYZ> sp;
        sp.setInputCloud (c);
        sp.setGraph (g);
        sp.setRadius (0.05f);
        sp.segment (seg);
        ASSERT_EQ (sp.getLabels ().size (), n);
        for (int l : sp.getLabels ())
          EXPECT_GE (l, 0);
        EXPECT_GE (sp.getSegmentCount (), 1);
      }
    }
  }
}
} // namespace

TEST (SuperpointLabels, ToClustersAndBack)
{
  const std::vector<int> labels = {1, -1, 0, 1, 2, -1, 0};
  const auto c = superpoints::labelsToClusters (labels);
  ASSERT_EQ (c.size (), 3u);
  EXPECT_EQ (c[0].indices, (std::vector<pcl::index_t>{2, 6}));
  EXPECT_EQ (c[1].indices, (std::vector<pcl::index_t>{0, 3}));
  EXPECT_EQ (c[2].indices, (std::vector<pcl::index_t>{4}));
  EXPECT_TRUE (superpoints::labelsToClusters ({-1, -1}).empty ());
}
