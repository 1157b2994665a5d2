// Feature maps: grid lookup (bilinear / across scales) against a direct evaluation, and the
// simulated extractor's properties on a small demo scene.
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/features/simulated_extractor.h>
#include <pcl/spnerf/io/synthetic_scene.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl::spnerf;

TEST (GridImageFeatures, BilinearAndAcrossScales)
{
  // Two scales, 3x2 grid, D = 2; scale 0 feature = (x, 1), scale 1 = (1, y).
  std::vector<GridImageFeatures::Grid> g (2);
  for (int s = 0; s < 2; ++s) {
    g[s].width = 3;
    g[s].height = 2;
    g[s].stride = 10.f;
    g[s].origin_x = g[s].origin_y = 4.5f;
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) {
        g[s].data.push_back (s == 0 ? float (x) : 1.f);
        g[s].data.push_back (s == 0 ? 1.f : float (y));
      }
  }
  const GridImageFeatures f (2, {0.1f, 0.2f}, g);
  float o[2];
  f.lookup (9.5f, 4.5f, 0.f, o); // gx = 0.5 → (0.5, 1) normalised
  EXPECT_NEAR (o[0], 0.5f / std::sqrt (1.25f), 1e-6);
  f.lookup (4.5f, 9.5f, 1.f, o); // gy = 0.5 → (1, 0.5)
  EXPECT_NEAR (o[1], 0.5f / std::sqrt (1.25f), 1e-6);
  f.lookup (4.5f, 4.5f, 0.5f, o); // mean of (0,1) and (1,0)
  EXPECT_NEAR (o[0], o[1], 1e-6);
  f.lookup (-100.f, 1000.f, 7.f, o); // clamped to the grid and to the last scale: (1, 1)
  EXPECT_NEAR (o[0], std::sqrt (0.5f), 1e-6);
}

TEST (SimulatedFeatures, ClassStructureOnDemoScene)
{
  io::SyntheticSceneConfig cfg;
  cfg.width = 160;
  cfg.height = 120;
  cfg.views = 6;
  cfg.points = 5000;
  const io::SyntheticScene scene = io::generateSyntheticScene (cfg);
  const PosedImageSet images = io::toPosedImageSet (scene);
  const int C = int (scene.class_names.size ());
  SimulatedFeatureParams p;
  p.dim = 128;
  SimulatedFeatureExtractor ex (C, p);
  EXPECT_NE (ex.identity (), SimulatedFeatureExtractor (C, SimulatedFeatureParams ()).identity ());

  const auto dirs = ex.classDirections ();
  // Inter-class image similarity ≈ generic_share².
  EXPECT_NEAR (dirs.row (0).dot (dirs.row (1)), p.generic_share * p.generic_share, 0.1);
  const auto text = ex.textEmbeddings ();
  const auto neg = ex.negativeEmbeddings ();
  ASSERT_EQ (text.rows (), C);
  ASSERT_EQ (neg.rows (), 4);

  // Small-crop features of labelled pixels are nearest (by text cosine) to their own class
  // far more often than chance; large crops are more mixed.
  int correct_small = 0, correct_large = 0, total = 0;
  std::vector<float> feat (p.dim);
  const auto f = ex.extract (images, 2);
  const LabelImage lab = images.loadLabels (2);
  for (int y = 4; y < cfg.height; y += 7)
    for (int x = 4; x < cfg.width; x += 7) {
      const int l = lab.at (x, y);
      if (l < 0)
        continue;
      ++total;
      for (int pass = 0; pass < 2; ++pass) {
        f->lookup (float (x), float (y), pass == 0 ? 0.f : 6.f, feat.data ());
        const Eigen::Map<const Eigen::VectorXf> v (feat.data (), p.dim);
        EXPECT_NEAR (v.norm (), 1.f, 1e-4);
        Eigen::Index best;
        (text * v).maxCoeff (&best);
        (pass == 0 ? correct_small : correct_large) += int (best) == l;
      }
    }
  ASSERT_GT (total, 100);
  EXPECT_GT (double (correct_small) / total, 0.6);
  EXPECT_GT (correct_small, correct_large);
  // Deterministic.
  const auto f2 = ex.extract (images, 2);
  std::vector<float> a (p.dim), b (p.dim);
  f->lookup (50.3f, 40.7f, 2.5f, a.data ());
  f2->lookup (50.3f, 40.7f, 2.5f, b.data ());
  EXPECT_EQ (a, b);
}

TEST (FeatureScales, LerfScalesAndScaleIndex)
{
  const auto s = lerfScales ();
  ASSERT_EQ (s.size (), 7u);
  EXPECT_EQ (s.front (), 0.05f);
  EXPECT_EQ (s.back (), 0.5f); // exactly: the crop sizes int(H * r) depend on it
  EXPECT_EQ (lerfScales (3, 0.25f, 0.5f), std::vector<float> ({0.25f, 0.375f, 0.5f}));
  EXPECT_EQ (lerfScales (1, 0.3f, 0.5f), std::vector<float> ({0.3f}));
  EXPECT_FLOAT_EQ (scaleIndex (s, 0.05f), 0.f);
  EXPECT_FLOAT_EQ (scaleIndex (s, 0.01f), 0.f);
  EXPECT_FLOAT_EQ (scaleIndex (s, 0.9f), 6.f);
  EXPECT_NEAR (scaleIndex (s, 0.5f * (s[2] + s[3])), 2.5f, 1e-5);
  EXPECT_FLOAT_EQ (scaleIndex ({1.f}, 0.3f), 0.f);
}
