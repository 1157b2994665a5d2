// The query index of pcl_spnerf_query (merging/query_index.h): half-precision conversion
// against hand-picked values, every half-precision dot kernel this CPU runs against a double sum,
// superpoint and point relevancy against the float path (mergeSuperpoints) within the stated
// tolerance with the same arg-max labels, both scale selections, and bad files.
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/query_index.h>
#include <pcl/spnerf/merging/relevancy.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

using namespace pcl::spnerf;
using merging::EmbeddingMatrix;

namespace
{
EmbeddingMatrix
randomUnitRows (int n, int d, std::mt19937& rng, const Eigen::RowVectorXf& shared = Eigen::RowVectorXf ())
{
  std::normal_distribution<float> g (0.f, 1.f);
  EmbeddingMatrix m (n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j)
      m (i, j) = g (rng) + (shared.size () ? shared[j] : 0.f);
  merging::normalizeRows (m);
  return m;
}

/** A cache of 40 superpoints (0..7 samples each, some empty), 3 scales, D = 512, the samples of
  * superpoint s near a direction of its own; 2000 points with labels (some -1). */
struct Fixture
{
  merging::SuperpointEmbeddings emb;
  EmbeddingMatrix negatives, queries;
  std::vector<int> labels;
  std::vector<Eigen::Vector3f> positions;

  Fixture ()
  {
    std::mt19937 rng (5);
    const int D = 512, nsp = 40;
    const EmbeddingMatrix dirs = randomUnitRows (nsp, D, rng);
    emb.scales = {0.1f, 0.5f, 1.f};
    emb.offsets.push_back (0);
    for (int s = 0; s < nsp; ++s) {
      const int n = s % 9 == 4 ? 0 : 1 + int (rng () % 7);
      for (int k = 0; k < n; ++k)
        emb.sample_points.push_back (s * 50 + k);
      emb.offsets.push_back (int (emb.sample_points.size ()));
    }
    for (std::size_t sc = 0; sc < emb.scales.size (); ++sc) {
      EmbeddingMatrix m (emb.samples (), D);
      for (int s = 0; s < nsp; ++s)
        for (int i = emb.offsets[s]; i < emb.offsets[s + 1]; ++i)
          m.row (i) = randomUnitRows (1, D, rng, 6.f * dirs.row (s)).row (0);
      emb.per_scale.push_back (m);
    }
    negatives = randomUnitRows (4, D, rng);
    queries = EmbeddingMatrix (6, D);
    for (int c = 0; c < 6; ++c)
      queries.row (c) = randomUnitRows (1, D, rng, 3.f * dirs.row (c * 5)).row (0) * float (c + 1); // any norm
    for (int i = 0; i < 2000; ++i) {
      labels.push_back (i % 13 == 0 ? -1 : int (rng () % nsp));
      positions.emplace_back (float (i), 0.5f * float (i), -float (i));
    }
  }
};
} // namespace

TEST (QueryIndex, HalfPrecisionConversion)
{
  EXPECT_EQ (merging::floatToHalf (0.f), 0x0000);
  EXPECT_EQ (merging::floatToHalf (-0.f), 0x8000);
  EXPECT_EQ (merging::floatToHalf (1.f), 0x3c00);
  EXPECT_EQ (merging::floatToHalf (-2.f), 0xc000);
  EXPECT_EQ (merging::floatToHalf (65504.f), 0x7bff);
  EXPECT_EQ (merging::floatToHalf (1e6f), 0x7c00);                        // overflow: infinity
  EXPECT_EQ (merging::floatToHalf (std::ldexp (1.f, -24)), 0x0001);       // smallest subnormal
  EXPECT_EQ (merging::floatToHalf (1.f + std::ldexp (1.f, -11)), 0x3c00); // tie: to even
  EXPECT_EQ (merging::floatToHalf (1.f + 3 * std::ldexp (1.f, -11)), 0x3c02);
  EXPECT_EQ (merging::halfToFloat (0x3555), 0.333251953125f);
  EXPECT_EQ (merging::halfToFloat (0x0001), std::ldexp (1.f, -24));
  // Every finite half survives the round trip; random floats in [-1, 1] round within 2^-12.
  for (std::uint32_t h = 0; h < 0x10000; ++h)
    if ((h & 0x7c00u) != 0x7c00u) {
      ASSERT_EQ (merging::floatToHalf (merging::halfToFloat (std::uint16_t (h))), h) << h;
    }
  std::mt19937 rng (1);
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  for (int i = 0; i < 10000; ++i) {
    const float f = u (rng);
    ASSERT_LE (std::abs (merging::halfToFloat (merging::floatToHalf (f)) - f), std::ldexp (std::abs (f), -11) + 1e-8f);
  }
}

TEST (QueryIndex, EveryDotKernelMatchesTheDoubleSum)
{
  using K = merging::HalfDotKernel;
  std::mt19937 rng (2);
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  int ran = 0;
  for (const K kernel : {K::kPlain, K::kDispatched, K::kAvx2, K::kAvx512}) {
    if (!merging::halfDotKernelAvailable (kernel))
      continue;
    ++ran;
    // D with and without a tail past the vector width; C over one and several query blocks
    // with remainders; N = 101 leaves partial sample blocks and a partial 48-sample chunk.
    for (int D : {512, 37, 16, 1})
      for (int C : {1, 3, 8, 11, 14}) {
        const std::size_t N = 101;
        std::vector<std::uint16_t> e (N * D);
        for (auto& h : e)
          h = merging::floatToHalf (u (rng) * 0.1f);
        std::vector<float> q (std::size_t (C) * D), a (N * C, -7.f);
        for (float& v : q)
          v = u (rng) * 0.1f;
        merging::halfDots (e.data (), N, D, q.data (), C, a.data (), kernel);
        for (std::size_t i = 0; i < a.size (); ++i) {
          double ref = 0;
          const std::size_t s = i / C, c = i % C;
          for (int d = 0; d < D; ++d)
            ref += double (merging::halfToFloat (e[s * D + d])) * q[c * D + d];
          ASSERT_NEAR (a[i], ref, 1e-6) << "kernel " << int (kernel) << ", D " << D << " C " << C << " at " << i;
        }
      }
  }
  EXPECT_GE (ran, 2); // the plain twin and the dispatched one at least
}

TEST (QueryIndex, RelevancyMatchesTheFloatPathWithTheSameLabels)
{
  const Fixture f;
  const std::string dir = test::makeTempDir ("qidx");
  merging::QueryIndex::write (dir + "/q.bin", f.emb, f.negatives, f.labels, f.positions);
  const merging::QueryIndex qi = merging::QueryIndex::open (dir + "/q.bin");
  ASSERT_EQ (qi.superpoints (), 40);
  ASSERT_EQ (qi.points (), 2000u);
  EXPECT_EQ (qi.pointPositions ()[3 * 7 + 1], 3.5f);
  for (const auto sel : {merging::ScaleSelection::BestPerQuery, merging::ScaleSelection::Mean}) {
    merging::MergeParams p;
    p.use_affinity = false;
    p.scale_selection = sel;
    p.temperature = 10.f;
    const merging::MergeResult ref = merging::mergeSuperpoints (f.emb, f.queries, f.negatives, p);
    std::vector<int> chosen;
    const Eigen::MatrixXf r = qi.superpointRelevancy (f.queries, p.temperature, sel, &chosen);
    ASSERT_EQ (r.rows (), ref.relevancy.rows ());
    ASSERT_EQ (r.cols (), ref.relevancy.cols ());
    // The stated tolerance: 1e-3 (half precision moves a similarity by < 1e-3, the relevancy's
    // slope is at most τ/4 = 2.5; measured here ~1e-4).
    EXPECT_LT ((r - ref.relevancy).cwiseAbs ().maxCoeff (), 1e-3f);
    EXPECT_GT ((r - ref.relevancy).cwiseAbs ().maxCoeff (), 0.f); // half precision is not float
    EXPECT_EQ (chosen, ref.chosen_scale);
    // Per point: the superpoint's value, NaN outside; arg-max over the queries as the float path.
    for (int c = 0; c < r.cols (); ++c) {
      const std::vector<float> pr = qi.pointRelevancy (r, c);
      for (std::size_t i = 0; i < pr.size (); ++i) {
        if (f.labels[i] < 0) {
          ASSERT_TRUE (std::isnan (pr[i]));
        }
        else {
          ASSERT_EQ (pr[i], r (f.labels[i], c));
        }
      }
    }
    for (int sp = 0; sp < r.rows (); ++sp) {
      Eigen::Index a, b;
      r.row (sp).maxCoeff (&a);
      ref.relevancy.row (sp).maxCoeff (&b);
      if (f.emb.offsets[sp + 1] > f.emb.offsets[sp]) {
        EXPECT_EQ (a, b) << "superpoint " << sp;
      }
    }
  }
}

TEST (QueryIndex, BadFilesNameTheFile)
{
  const Fixture f;
  const std::string dir = test::makeTempDir ("qidx_bad");
  const std::string path = dir + "/q.bin";
  merging::QueryIndex::write (path, f.emb, f.negatives, f.labels, f.positions);
  auto expectError = [&] (const std::string& what) {
    try {
      merging::QueryIndex::open (path);
      FAIL () << "no error for " << what;
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("q.bin"), std::string::npos) << e.what ();
      EXPECT_NE (std::string (e.what ()).find (what), std::string::npos) << e.what ();
    }
  };
  std::string bytes;
  {
    std::ifstream is (path, std::ios::binary);
    bytes.assign (std::istreambuf_iterator<char> (is), {});
  }
  auto rewrite = [&] (const std::string& b) { std::ofstream (path, std::ios::binary) << b; };
  rewrite (bytes.substr (0, bytes.size () - 4));
  expectError ("truncated");
  std::string b = bytes;
  b[0] = 'X';
  rewrite (b);
  expectError ("bad magic");
  b = bytes;
  b[8] = 9; // version
  rewrite (b);
  expectError ("version");
  // A point label past the superpoints (the last section before the positions).
  b = bytes;
  const std::size_t labels_at = bytes.size () - 12 * 2000 - 4 * 2000;
  std::int32_t big = 1000;
  std::memcpy (&b[labels_at + 4], &big, 4);
  rewrite (b);
  expectError ("superpoint 1000");
  EXPECT_THROW (merging::QueryIndex::open (dir + "/missing.bin"), InputError);
  // Writing checks that the pieces fit together.
  std::vector<int> bad = f.labels;
  bad[3] = 40;
  EXPECT_THROW (merging::QueryIndex::write (dir + "/w.bin", f.emb, f.negatives, bad, f.positions), InputError);
}
