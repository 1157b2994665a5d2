// The merging block (eq. 6-10): hand-computed relevancy / affinity cases, FPS against a naive
// O(N^2) version, the cached-embedding query path, and the AffinityMerger stage.
#include <pcl/point_types.h>
#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/affinity.h>
#include <pcl/spnerf/merging/farthest_point_sampling.h>
#include <pcl/spnerf/merging/relevancy.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

using namespace pcl::spnerf;
using merging::EmbeddingMatrix;

namespace
{
EmbeddingMatrix
rows (std::initializer_list<std::initializer_list<float>> r)
{
  EmbeddingMatrix m (Eigen::Index (r.size ()), Eigen::Index (r.begin ()->size ()));
  int i = 0;
  for (const auto& row : r) {
    int j = 0;
    for (float v : row)
      m (i, j++) = v;
    ++i;
  }
  return m;
}
} // namespace

TEST (Relevancy, HandComputedMinOverNegatives)
{
  // f = (1,0), pos = (1,0), negatives (0,1) and (0.6,0.8): cos = 1, 0, 0.6.
  // R = min(e^1/(e^1+e^0), e^1/(e^1+e^0.6)) = 1/(1+e^-0.4) with tau = 1.
  const auto R = merging::relevancy (rows ({{1, 0}}), rows ({{1, 0}}), rows ({{0, 1}, {0.6f, 0.8f}}), 1.f);
  ASSERT_EQ (R.rows (), 1);
  EXPECT_NEAR (R (0, 0), 0.598687660112452, 1e-6);
  // tau = 10: 1/(1+e^-4)
  const auto R10 = merging::relevancy (rows ({{1, 0}}), rows ({{1, 0}}), rows ({{0, 1}, {0.6f, 0.8f}}), 10.f);
  EXPECT_NEAR (R10 (0, 0), 1.0 / (1.0 + std::exp (-4.0)), 1e-6);
  // Unnormalised inputs are normalised: scaling the embedding changes nothing.
  const auto R2 = merging::relevancy (rows ({{5, 0}}), rows ({{2, 0}}), rows ({{0, 3}, {3, 4}}), 1.f);
  EXPECT_NEAR (R2 (0, 0), R (0, 0), 1e-6);
}

TEST (Relevancy, MedianIsAnActualSample)
{
  const float v[] = {0.3f, 0.9f, 0.1f, 0.5f};
  EXPECT_EQ (merging::medianIndex (v, 4), 0); // sorted 0.1 0.3 0.5 0.9 → rank 1 = 0.3
  const float w[] = {0.3f, 0.9f, 0.1f};
  EXPECT_EQ (merging::medianIndex (w, 3), 0);
  EXPECT_EQ (merging::medianIndex (w, 0), -1);
}

TEST (Relevancy, MedianValueIsTheValueMedianIndexPicks)
{
  // Random lengths 1..12 with ties (values from a small set), against the sorting twin.
  std::mt19937 rng (11);
  std::vector<float> scratch;
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 1 + int (rng () % 12);
    std::vector<float> v (static_cast<std::size_t> (n));
    for (float& x : v)
      x = float (rng () % 5) * 0.25f;
    ASSERT_EQ (merging::medianValue (v.data (), n, scratch), v[std::size_t (merging::medianIndex (v.data (), n))])
        << "trial " << trial;
  }
}

TEST (Affinity, HandComputedThreeSuperpoints)
{
  // R = (0.9, 0.5, 0.1), N_a = 1: positive {0}, negative {2}; f0=(1,0), f1=(0.8,0.6), f2=(0,1).
  Eigen::VectorXf R (3);
  R << 0.9f, 0.5f, 0.1f;
  const EmbeddingMatrix f = rows ({{1, 0}, {0.8f, 0.6f}, {0, 1}});
  const auto a = merging::affinity (R, f, 1, 2.f, 1.f, merging::AffinityScaling::Paper);
  ASSERT_EQ (a.positives, std::vector<int> ({0}));
  ASSERT_EQ (a.negatives, std::vector<int> ({2}));
  EXPECT_NEAR (a.affinity[0], 0.6579527207670044, 1e-6);
  EXPECT_NEAR (a.affinity[1], 0.4948505975812302, 1e-6);
  EXPECT_NEAR (a.affinity[2], 0.2420472792329956, 1e-6);
  EXPECT_NEAR (a.scaled[0], 2.548629794761216, 1e-5);
  EXPECT_NEAR (a.scaled[1], 1.2528033183482348, 1e-5);
  EXPECT_NEAR (a.scaled[2], 0.2, 1e-6);
  const auto b = merging::affinity (R, f, 1, 2.f, 1.f, merging::AffinityScaling::Weighted);
  EXPECT_NEAR (b.scaled[0], 1.6486297947612158, 1e-5);
  EXPECT_NEAR (b.scaled[1], 0.7528033183482346, 1e-5);
  EXPECT_NEAR (b.scaled[2], 0.1, 1e-6);
}

TEST (Affinity, TwoClassesAffinityFlipsABorderlineSuperpoint)
{
  // Superpoint 2 is slightly more relevant to class B by relevancy, but its embedding is
  // the same as that of superpoint 0, the most relevant superpoint of class A, so the
  // affinity pulls it to A. Without affinity it stays B.
  Eigen::VectorXf RA (4), RB (4);
  RA << 0.9f, 0.1f, 0.50f, 0.2f;
  RB << 0.1f, 0.9f, 0.52f, 0.2f;
  const EmbeddingMatrix f = rows ({{1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}});
  const auto a = merging::affinity (RA, f, 1, 1.f, 10.f);
  const auto b = merging::affinity (RB, f, 1, 1.f, 10.f);
  EXPECT_GT (RB[2], RA[2]);
  EXPECT_GT (a.scaled[2], b.scaled[2]);
}

// ---------------------------------------------------------------------------------------
namespace
{
/** Naive FPS: recomputes every candidate's distance to the whole chosen set each step. */
std::vector<int>
naiveFPS (const std::vector<Eigen::Vector3f>& pts, const std::vector<int>& cand, int n)
{
  Eigen::Vector3d c = Eigen::Vector3d::Zero ();
  for (int i : cand)
    c += pts[i].cast<double> ();
  c /= double (cand.size ());
  int start = 0;
  for (std::size_t i = 1; i < cand.size (); ++i)
    if ((pts[cand[i]].cast<double> () - c).squaredNorm () < (pts[cand[start]].cast<double> () - c).squaredNorm ())
      start = int (i);
  std::vector<int> chosen = {start};
  while (int (chosen.size ()) < std::min<int> (n, int (cand.size ()))) {
    int best = -1;
    float best_d = -1.f;
    for (std::size_t i = 0; i < cand.size (); ++i) {
      if (std::find (chosen.begin (), chosen.end (), int (i)) != chosen.end ())
        continue;
      float d = std::numeric_limits<float>::infinity ();
      for (int k : chosen)
        d = std::min (d, (pts[cand[i]] - pts[cand[k]]).squaredNorm ());
      if (d > best_d) {
        best_d = d;
        best = int (i);
      }
    }
    chosen.push_back (best);
  }
  std::vector<int> out;
  for (int k : chosen)
    out.push_back (cand[k]);
  return out;
}
} // namespace

TEST (Affinity, TemperatureChangesLabelsOnlyWithAffinity)
{
  // doc/parameters.md: the arg-max over classes of R = min_k sigma(tau (cos_pos - cos_neg_k))
  // does not depend on tau, the affinity-scaled one (eq. 8-10) does; and in the paper's
  // scaling the weight w changes no label.
  std::mt19937 rng (4);
  std::normal_distribution<float> g;
  const int n = 60, C = 4, D = 8;
  EmbeddingMatrix f (n, D), q (C, D), neg (2, D);
  for (EmbeddingMatrix* m : {&f, &q, &neg})
    for (Eigen::Index i = 0; i < m->size (); ++i)
      m->data ()[i] = g (rng);
  auto labels = [&] (float tau, bool aff, float w, merging::AffinityScaling sc) {
    const Eigen::MatrixXf R = merging::relevancy (f, q, neg, tau, true);
    Eigen::MatrixXf S = R;
    if (aff)
      for (int c = 0; c < C; ++c)
        S.col (c) = merging::affinity (R.col (c), f, 5, w, tau, sc).scaled;
    std::vector<int> l (n);
    for (int i = 0; i < n; ++i) {
      Eigen::Index a;
      S.row (i).maxCoeff (&a);
      l[std::size_t (i)] = int (a);
    }
    return l;
  };
  using merging::AffinityScaling;
  EXPECT_EQ (labels (1.f, false, 1.f, AffinityScaling::Paper), labels (10.f, false, 1.f, AffinityScaling::Paper));
  EXPECT_NE (labels (1.f, true, 1.f, AffinityScaling::Paper), labels (10.f, true, 1.f, AffinityScaling::Paper));
  EXPECT_EQ (labels (10.f, true, 1.f, AffinityScaling::Paper), labels (10.f, true, 3.f, AffinityScaling::Paper));
  EXPECT_EQ (labels (10.f, true, 1.f, AffinityScaling::Paper), labels (10.f, true, 1.f, AffinityScaling::Weighted));
  EXPECT_NE (labels (10.f, true, 1.f, AffinityScaling::Paper), labels (10.f, true, 4.f, AffinityScaling::Weighted));
}

TEST (FarthestPointSampling, MatchesNaiveReference)
{
  std::mt19937 rng (3);
  std::normal_distribution<float> g (0.f, 1.f);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Vector3f> pts (300);
    for (auto& p : pts)
      p = Eigen::Vector3f (g (rng), g (rng), 0.3f * g (rng));
    std::vector<int> cand;
    for (int i = trial % 3; i < 300; i += 1 + trial % 4)
      cand.push_back (i);
    const int n = 1 + trial * 3;
    EXPECT_EQ (merging::farthestPointSampling (pts, cand, n), naiveFPS (pts, cand, n)) << "trial " << trial;
  }
  // n larger than the set: every candidate once.
  std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  auto s = merging::farthestPointSampling (pts, {0, 1, 2}, 10);
  std::sort (s.begin (), s.end ());
  EXPECT_EQ (s, std::vector<int> ({0, 1, 2}));
  // Starts at the point nearest the centroid (1), then the farthest (0, first on ties), then 2.
  EXPECT_EQ (merging::farthestPointSampling (pts, {0, 1, 2}, 3), std::vector<int> ({1, 0, 2}));
}

// ---------------------------------------------------------------------------------------
namespace
{
/** Tiny scene: 3 superpoints of 10 points along x; the "field" maps x to a direction so
  * superpoint k embeds near e_k, with a little per-point variation. */
struct TinyScene
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  std::vector<pcl::PointIndices> sps;
  merging::EmbedFunction embed = [] (const std::vector<Eigen::Vector3f>& p, float scale) {
    EmbeddingMatrix e (Eigen::Index (p.size ()), 4);
    for (std::size_t i = 0; i < p.size (); ++i) {
      const int k = int (std::floor (p[i].x ()));
      e.row (Eigen::Index (i)).setConstant (0.05f);
      e (Eigen::Index (i), k) = 1.f + 0.1f * p[i].y () + 0.01f * scale;
      e (Eigen::Index (i), 3) = 0.3f; // a shared generic component
    }
    return e;
  };
  TinyScene ()
  {
    sps.resize (3);
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 10; ++j) {
        sps[k].indices.push_back (int (cloud->size ()));
        cloud->push_back (pcl::PointXYZ (k + 0.05f * j, 0.1f * j, 0.f));
      }
  }
};
} // namespace

TEST (AffinityMerger, LabelsFollowTheFieldAndQueriesUseTheCache)
{
  TinyScene s;
  int calls = 0;
  auto counting = [&] (const std::vector<Eigen::Vector3f>& p, float sc) {
    ++calls;
    return s.embed (p, sc);
  };
  AffinityMerger<pcl::PointXYZ> m;
  m.setInputCloud (s.cloud);
  m.setSuperpoints (s.sps);
  m.setEmbeddingFunction (counting);
  m.setSamplesPerSuperpoint (4);
  m.setScales ({0.5f, 1.f});
  m.setAffinityCount (1);
  // Class A ~ e_2, class B ~ e_0 (so labels are 1, ., 0 by construction).
  m.setQueries (rows ({{0.05f, 0.05f, 1.f, 0.3f}, {1.f, 0.05f, 0.05f, 0.3f}}));
  m.setNegatives (rows ({{0.f, 0.f, 0.f, 1.f}}));
  std::vector<int> labels;
  m.segment (labels);
  ASSERT_EQ (labels.size (), 30u);
  EXPECT_EQ (labels[0], 1);
  EXPECT_EQ (labels[25], 0);
  EXPECT_EQ (m.getSuperpointRelevancy ().rows (), 3);
  EXPECT_EQ (m.getSuperpointRelevancy ().cols (), 2);
  EXPECT_EQ (calls, 2); // one field query per scale
  // A new query is answered from the cache, without touching the field.
  const auto rel = m.computePointRelevancy (rows ({{0.05f, 1.f, 0.05f, 0.3f}}));
  EXPECT_EQ (calls, 2);
  ASSERT_EQ (rel.size (), 30u);
  EXPECT_GT (rel[15], rel[0]);
  EXPECT_GT (rel[15], rel[25]);
  EXPECT_FLOAT_EQ (rel[15], rel[19]); // same superpoint, same relevancy
}

TEST (AffinityMerger, NewCloudIndicesOrFieldDropTheCachedEmbeddings)
{
  TinyScene s;
  int calls = 0;
  auto counting = [&] (const std::vector<Eigen::Vector3f>& p, float sc) {
    ++calls;
    return s.embed (p, sc);
  };
  AffinityMerger<pcl::PointXYZ> m;
  m.setInputCloud (s.cloud);
  m.setSuperpoints (s.sps);
  m.setEmbeddingFunction (counting);
  m.setSamplesPerSuperpoint (4);
  m.setAffinityCount (1);
  m.setQueries (rows ({{0.05f, 0.05f, 1.f, 0.3f}, {1.f, 0.05f, 0.05f, 0.3f}}));
  m.setNegatives (rows ({{0.f, 0.f, 0.f, 1.f}}));
  EXPECT_FALSE (m.hasEmbeddings ());
  EXPECT_THROW (m.getEmbeddings (), std::logic_error); // a getter does not query the field
  std::vector<int> labels;
  m.segment (labels);
  EXPECT_EQ (calls, 1);
  EXPECT_TRUE (m.hasEmbeddings ());
  EXPECT_EQ (labels[0], 1);
  EXPECT_EQ (labels[25], 0);

  // Same superpoints (same count, same indices), another cloud: superpoints 0 and 2 swap places.
  pcl::PointCloud<pcl::PointXYZ>::Ptr swapped (new pcl::PointCloud<pcl::PointXYZ> (*s.cloud));
  for (int j = 0; j < 10; ++j)
    std::swap ((*swapped)[j], (*swapped)[20 + j]);
  m.setInputCloud (swapped);
  EXPECT_FALSE (m.hasEmbeddings ());
  m.segment (labels);
  EXPECT_EQ (calls, 2);
  EXPECT_EQ (labels[0], 0);
  EXPECT_EQ (labels[25], 1);
  // The same cloud, edited in place and handed in again.
  for (int j = 0; j < 10; ++j)
    std::swap ((*swapped)[j], (*swapped)[20 + j]);
  m.setInputCloud (swapped);
  m.segment (labels);
  EXPECT_EQ (calls, 3);
  EXPECT_EQ (labels[0], 1);
  EXPECT_EQ (labels[25], 0);
  // New indices: the field is queried for the selected points only.
  pcl::IndicesPtr idx (new pcl::Indices);
  for (int i = 10; i < 30; ++i)
    idx->push_back (i);
  m.setIndices (idx);
  m.segment (labels);
  EXPECT_EQ (calls, 4);
  EXPECT_EQ (labels[0], -1);
  EXPECT_EQ (labels[25], 0);
  // A new field: superpoint 2 now embeds like superpoint 0.
  m.setEmbeddingFunction ([&] (const std::vector<Eigen::Vector3f>& p, float sc) {
    ++calls;
    std::vector<Eigen::Vector3f> q = p;
    for (auto& x : q)
      if (x.x () >= 2.f)
        x.x () -= 2.f;
    return s.embed (q, sc);
  });
  m.segment (labels);
  EXPECT_EQ (calls, 5);
  EXPECT_EQ (labels[25], 1);
  // Embeddings handed in for the current input are used as they are (no field query) ...
  const merging::SuperpointEmbeddings kept = m.getEmbeddings ();
  m.setInputCloud (s.cloud);
  m.setEmbeddings (kept);
  m.segment (labels);
  EXPECT_EQ (calls, 5);
  EXPECT_EQ (labels[25], 1);
  // ... until the input changes again.
  m.setInputCloud (swapped);
  m.computeEmbeddings ();
  EXPECT_EQ (calls, 6);
  m.computeEmbeddings (); // current: nothing to do
  EXPECT_EQ (calls, 6);
}

TEST (AffinityMerger, IndicesExcludePointsAndMissingInputsThrow)
{
  TinyScene s;
  AffinityMerger<pcl::PointXYZ> m;
  std::vector<int> labels;
  EXPECT_THROW (m.segment (labels), InputError);
  m.setInputCloud (s.cloud);
  m.setSuperpoints (s.sps);
  EXPECT_THROW (m.segment (labels), InputError); // no field / queries
  m.setEmbeddingFunction (s.embed);
  m.setQueries (rows ({{1.f, 0.f, 0.f, 0.f}}));
  m.setNegatives (rows ({{0.f, 0.f, 0.f, 1.f}}));
  pcl::IndicesPtr idx (new pcl::Indices);
  for (int i = 0; i < 20; ++i)
    idx->push_back (i);
  m.setIndices (idx);
  m.segment (labels);
  EXPECT_EQ (labels[5], 0);
  EXPECT_EQ (labels[25], -1);
  // Queries of another dimension than the field's, a superpoint index outside the cloud.
  m.setQueries (rows ({{1.f, 0.f, 0.f}}));
  EXPECT_THROW (m.segment (labels), InputError);
  m.setQueries (rows ({{1.f, 0.f, 0.f, 0.f}}));
  auto bad = s.sps;
  bad[1].indices.push_back (30);
  m.setSuperpoints (bad);
  EXPECT_THROW (m.segment (labels), InputError);
}

TEST (SuperpointEmbeddings, SaveLoadRoundTripAndCorruption)
{
  TinyScene s;
  std::vector<Eigen::Vector3f> pts;
  for (const auto& p : *s.cloud)
    pts.push_back (p.getVector3fMap ());
  std::vector<std::vector<int>> lists;
  for (const auto& sp : s.sps)
    lists.push_back (std::vector<int> (sp.indices.begin (), sp.indices.end ()));
  const auto c = merging::computeSuperpointEmbeddings (pts, lists, 5, {0.5f, 2.f}, s.embed);
  const std::string dir = test::makeTempDir ("spemb");
  c.save (dir + "/e.bin");
  const auto d = merging::SuperpointEmbeddings::load (dir + "/e.bin");
  EXPECT_EQ (d.offsets, c.offsets);
  EXPECT_EQ (d.sample_points, c.sample_points);
  ASSERT_EQ (d.per_scale.size (), 2u);
  EXPECT_TRUE (d.per_scale[1] == c.per_scale[1]);
  // Flip one byte in the payload: checksum mismatch.
  {
    std::fstream f (dir + "/e.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp (40);
    f.put ('\x7f');
  }
  try {
    merging::SuperpointEmbeddings::load (dir + "/e.bin");
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("e.bin"), std::string::npos);
    EXPECT_NE (std::string (e.what ()).find ("corrupt"), std::string::npos);
  }
}

// The calibrated readout's one helper, by hand: rows (3,4), (0,2), (0,0): units (0.6, 0.8),
// (0, 1), zero (ignored); mean of the two units (0.3, 0.9); deviations (0.3, -0.1), (-0.3, 0.1)
// normalised to (3, -1)/sqrt(10) and (-3, 1)/sqrt(10); the zero row stays zero.
TEST (Calibration, RemoveSharedComponentByHand)
{
  EmbeddingMatrix m = rows ({{3.f, 4.f}, {0.f, 2.f}, {0.f, 0.f}});
  merging::removeSharedComponent (m);
  const float k = 1.f / std::sqrt (10.f);
  EXPECT_NEAR (m (0, 0), 3.f * k, 1e-6f);
  EXPECT_NEAR (m (0, 1), -1.f * k, 1e-6f);
  EXPECT_NEAR (m (1, 0), -3.f * k, 1e-6f);
  EXPECT_NEAR (m (1, 1), 1.f * k, 1e-6f);
  EXPECT_EQ (m (2, 0), 0.f);
  EXPECT_EQ (m (2, 1), 0.f);
}

// mergeSuperpoints with `calibrated` is the plain merge of the cache with every scale's sample
// embeddings centred by hand (a twin that computes the mean itself), and it changes labels on a
// cache whose samples share a large component that leans to one class.
TEST (Calibration, CalibratedMergeIsThePlainMergeOfTheCentredCache)
{
  std::mt19937 rng (9);
  std::normal_distribution<float> g;
  const int D = 6, C = 3, nsp = 12, per = 4;
  EmbeddingMatrix q (C, D), neg (2, D);
  for (EmbeddingMatrix* m : {&q, &neg})
    for (Eigen::Index i = 0; i < m->size (); ++i)
      m->data ()[i] = g (rng);
  merging::SuperpointEmbeddings cache;
  cache.scales = {0.1f, 0.5f};
  for (int s = 0; s <= nsp; ++s)
    cache.offsets.push_back (s * per);
  for (int i = 0; i < nsp * per; ++i)
    cache.sample_points.push_back (i);
  for (std::size_t s = 0; s < cache.scales.size (); ++s) {
    EmbeddingMatrix e (nsp * per, D);
    for (int i = 0; i < nsp * per; ++i)
      for (int d = 0; d < D; ++d)
        e (i, d) = 0.3f * g (rng) + 2.f * q (0, d); // every sample leans to class 0
    merging::normalizeRows (e);
    cache.per_scale.push_back (e);
  }
  merging::MergeParams p;
  p.calibrated = true;
  const merging::MergeResult cal = merging::mergeSuperpoints (cache, q, neg, p);
  merging::SuperpointEmbeddings twin = cache;
  for (EmbeddingMatrix& e : twin.per_scale) {
    Eigen::RowVectorXf mean = Eigen::RowVectorXf::Zero (D);
    for (Eigen::Index i = 0; i < e.rows (); ++i)
      mean += e.row (i) / float (e.rows ());
    for (Eigen::Index i = 0; i < e.rows (); ++i)
      e.row (i) = (e.row (i) - mean).normalized ();
  }
  p.calibrated = false;
  const merging::MergeResult hand = merging::mergeSuperpoints (twin, q, neg, p);
  EXPECT_EQ (cal.labels, hand.labels);
  EXPECT_LT ((cal.scaled - hand.scaled).cwiseAbs ().maxCoeff (), 1e-5f);
  const merging::MergeResult plain = merging::mergeSuperpoints (cache, q, neg, p);
  EXPECT_EQ (std::count (plain.labels.begin (), plain.labels.end (), 0), nsp); // the shared lean wins everywhere
  EXPECT_NE (plain.labels, cal.labels);
}
