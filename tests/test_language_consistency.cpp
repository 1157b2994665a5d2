// L_c_batch (eq. 3-4): pair sampling inside superpoints, and finite-difference gradients
// through the normalisation and the language network on both sides of the Huber transition.
#include <pcl/spnerf/language/consistency_loss.h>

#include "util/language_test_util.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

TEST (SuperpointPairSampler, PairsStayInsideSuperpoints)
{
  // superpoints: 0 → 3 points, 1 → 1 point (never eligible), 2 → 6 points, -1 → excluded.
  const std::vector<int> labels = {0, 0, 0, 1, 2, 2, 2, 2, 2, 2, -1, -1};
  language::SuperpointPairSampler s (labels);
  EXPECT_EQ (s.eligiblePoints (), 9u);
  std::mt19937_64 rng (1);
  std::vector<int> a, b;
  s.sample (6000, rng, a, b);
  ASSERT_EQ (a.size (), 6000u);
  std::map<int, int> per_sp;
  for (std::size_t k = 0; k < a.size (); ++k) {
    ASSERT_NE (a[k], b[k]);
    ASSERT_EQ (labels[a[k]], labels[b[k]]);
    ASSERT_GE (labels[a[k]], 0);
    ASSERT_NE (labels[a[k]], 1);
    ++per_sp[labels[a[k]]];
  }
  // Proportional to superpoint size: 3/9 and 6/9.
  EXPECT_NEAR (per_sp[0] / 6000.0, 1.0 / 3.0, 0.03);
  EXPECT_NEAR (per_sp[2] / 6000.0, 2.0 / 3.0, 0.03);
  language::SuperpointPairSampler none ({0, 1, 2});
  a.clear ();
  none.sample (10, rng, a, b);
  EXPECT_TRUE (a.empty ());
}

TEST (ConsistencyLoss, GradientsMatchFiniteDifferencesAcrossHuberTransition)
{
  LanguageNetwork<double> net (test::tinyLanguageConfig (6, 12));
  std::mt19937 rng (11);
  std::uniform_real_distribution<double> u (0.1, 0.9);
  const int P = 10;
  Mat3X<double> xi (3, P), xj (3, P);
  for (int p = 0; p < P; ++p) {
    xi.col (p) << u (rng), u (rng), u (rng);
    xj.col (p) = xi.col (p) + Eigen::Vector3d (u (rng), u (rng), u (rng)) * (p % 2 ? 0.5 : 0.02);
    xj.col (p) = xj.col (p).cwiseMin (0.95).cwiseMax (0.05);
  }
  const std::vector<double> scales = {0.1, 0.4, 0.9};
  // δ = median pair distance: half of the terms are quadratic, half linear.
  MatX<double> raw, f;
  VecX<double> n;
  std::vector<double> d;
  for (double sc : scales) {
    Mat3X<double> x (3, 2 * P);
    x << xi, xj;
    net.forward (x, VecX<double>::Constant (2 * P, sc), raw);
    language::normalizeColumns (raw, f, n);
    for (int p = 0; p < P; ++p)
      d.push_back ((f.col (p) - f.col (P + p)).norm ());
  }
  std::sort (d.begin (), d.end ());
  const double delta = d[d.size () / 2];
  ASSERT_GT (d.back (), delta);
  ASSERT_LT (d.front (), delta);

  const double w = 0.7;
  net.zeroGrad ();
  const double L = language::consistencyLoss (net, xi, xj, scales, delta, w, true);
  EXPECT_GT (L, 0.0);
  const int checked = test::expectGradientsMatchFiniteDifferences (
      net, [&] { return w * language::consistencyLoss (net, xi, xj, scales, delta, 1.0, false); });
  EXPECT_GE (checked, 15);
}

TEST (ConsistencyLoss, CenteredGradientsMatchFiniteDifferences)
{
  LanguageNetwork<double> net (test::tinyLanguageConfig (6, 12));
  std::mt19937 rng (5);
  std::uniform_real_distribution<double> u (0.1, 0.9);
  const int P = 9;
  Mat3X<double> xi (3, P), xj (3, P);
  for (int p = 0; p < P; ++p) {
    xi.col (p) << u (rng), u (rng), u (rng);
    xj.col (p) << u (rng), u (rng), u (rng);
  }
  const std::vector<double> scales = {0.2, 0.7};
  const double w = 0.6, delta = 0.8;
  net.zeroGrad ();
  const double L = language::consistencyLoss (net, xi, xj, scales, delta, w, true, true);
  EXPECT_GT (L, 0.0);
  const int checked = test::expectGradientsMatchFiniteDifferences (
      net, [&] { return w * language::consistencyLoss (net, xi, xj, scales, delta, 1.0, false, true); });
  EXPECT_GE (checked, 15);
}

// The centered form by hand at one scale: f = normalize(y − mean over the 2P outputs). A
// shared shift of every embedding (the cone of issue 23) changes the plain loss, not this one.
TEST (ConsistencyLoss, CenteredIsTheLossOfTheCenteredEmbeddingsAndIgnoresAShift)
{
  LanguageNetwork<double> net (test::tinyLanguageConfig (6, 12));
  const int P = 4;
  Mat3X<double> xi (3, P), xj (3, P);
  xi << 0.1, 0.5, 0.7, 0.3, 0.2, 0.6, 0.8, 0.4, 0.3, 0.2, 0.9, 0.5;
  xj << 0.15, 0.45, 0.6, 0.35, 0.25, 0.65, 0.7, 0.45, 0.35, 0.3, 0.8, 0.55;
  const double sc = 0.4, delta = 0.5;
  Mat3X<double> x (3, 2 * P);
  x << xi, xj;
  MatX<double> y;
  net.forward (x, VecX<double>::Constant (2 * P, sc), y);
  const auto handLoss = [&] (const MatX<double>& out) {
    const VecX<double> mu = out.rowwise ().mean ();
    double L = 0;
    for (int p = 0; p < P; ++p) {
      const double d = ((out.col (p) - mu).normalized () - (out.col (P + p) - mu).normalized ()).norm ();
      L += d <= delta ? 0.5 * d * d : delta * d - 0.5 * delta * delta;
    }
    return L / P;
  };
  EXPECT_NEAR (language::consistencyLoss (net, xi, xj, {sc}, delta, 1.0, false, true), handLoss (y), 1e-12);
  // Shift every output by the same vector through the output bias: centered unchanged, plain changed.
  auto& mlp = net.network ();
  const std::size_t b = mlp.biasOffset (mlp.numLayers () - 1);
  const double plain0 = language::consistencyLoss (net, xi, xj, {sc}, delta, 1.0, false, false);
  const double centered0 = language::consistencyLoss (net, xi, xj, {sc}, delta, 1.0, false, true);
  for (int d = 0; d < net.outputDims (); ++d)
    mlp.params ()[b + std::size_t (d)] += 3.0 * (d % 2 ? 1.0 : -0.5);
  EXPECT_NEAR (language::consistencyLoss (net, xi, xj, {sc}, delta, 1.0, false, true), centered0, 1e-12);
  EXPECT_LT (language::consistencyLoss (net, xi, xj, {sc}, delta, 1.0, false, false), 0.5 * plain0);
}

TEST (ConsistencyLoss, NormalizationBackwardMatchesFiniteDifferences)
{
  MatX<double> x = MatX<double>::Random (4, 3), g = MatX<double>::Random (4, 3), y, dx;
  VecX<double> n;
  language::normalizeColumns (x, y, n);
  language::normalizeColumnsBackward (y, n, g, dx);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) {
      MatX<double> xp = x, xm = x, yp, ym;
      xp (r, c) += 1e-6;
      xm (r, c) -= 1e-6;
      language::normalizeColumns (xp, yp, n);
      language::normalizeColumns (xm, ym, n);
      const double fd = ((yp - ym).array () * g.array ()).sum () / 2e-6;
      EXPECT_NEAR (dx (r, c), fd, 1e-7);
    }
}
