/*
 * Tests of the losses: values by hand, finite-difference gradients, Huber transitions.
 */
#include <pcl/spnerf/field/losses.h>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

using namespace pcl::spnerf::field;

namespace
{
/** Central differences of f w.r.t. every entry of x, compared to g. */
void
checkGrad (MatX<double>& x, const std::function<double ()>& f, const MatX<double>& g, double tol = 1e-7)
{
  const double h = 1e-6;
  for (Eigen::Index e = 0; e < x.size (); ++e) {
    const double x0 = x (e);
    x (e) = x0 + h;
    const double fp = f ();
    x (e) = x0 - h;
    const double fm = f ();
    x (e) = x0;
    EXPECT_NEAR (g (e), (fp - fm) / (2 * h), tol) << "entry " << e;
  }
}
} // namespace

TEST (FieldLosses, MseAndHuber)
{
  MatX<double> p (2, 3), y (2, 3), g;
  p << 0.1, 0.5, 2.0, -1.0, 0.3, 0.0;
  y << 0.0, 0.5, 0.0, 0.0, 0.0, 0.05;
  const double mse = mseLoss (p, y, g);
  EXPECT_NEAR (mse, (0.01 + 4.0 + 1.0 + 0.09 + 0.0025) / 6, 1e-15);
  checkGrad (
      p,
      [&] {
        MatX<double> t;
        return mseLoss (p, y, t);
      },
      g);
  // Huber with delta 0.25: elements on both sides of the transition.
  const double L = huberLoss (p, y, 0.25, g);
  const double expect =
      (0.5 * 0.01 + 0 + 0.25 * (2.0 - 0.125) + 0.25 * (1.0 - 0.125) + 0.25 * (0.3 - 0.125) + 0.5 * 0.0025) / 6;
  EXPECT_NEAR (L, expect, 1e-15);
  checkGrad (
      p,
      [&] {
        MatX<double> t;
        return huberLoss (p, y, 0.25, t);
      },
      g);
  // Continuous value and slope at |d| = delta.
  MatX<double> a (1, 1), b (1, 1), z = MatX<double>::Zero (1, 1), ga, gb;
  a (0) = 0.25 - 1e-9;
  b (0) = 0.25 + 1e-9;
  EXPECT_NEAR (huberLoss (a, z, 0.25, ga), huberLoss (b, z, 0.25, gb), 1e-8);
  EXPECT_NEAR (ga (0), gb (0), 1e-8);
}

TEST (FieldLosses, DepthL1AndMseIgnoreInvalid)
{
  VecX<double> p (4), y (4), g;
  p << 1.0, 2.0, 3.0, 4.0;
  y << 1.5, 0.0, 2.0, 4.5; // ray 1 has no depth
  EXPECT_NEAR (depthLoss (p, y, DepthLossType::kL1, g), (0.5 + 1.0 + 0.5) / 3, 1e-15);
  EXPECT_DOUBLE_EQ (g (1), 0.0);
  EXPECT_DOUBLE_EQ (g (0), -1.0 / 3);
  EXPECT_DOUBLE_EQ (g (2), 1.0 / 3);
  EXPECT_NEAR (depthLoss (p, y, DepthLossType::kMSE, g), (0.25 + 1.0 + 0.25) / 3, 1e-15);
  MatX<double> pm = p;
  checkGrad (
      pm,
      [&] {
        VecX<double> t;
        VecX<double> q = pm;
        return depthLoss (q, y, DepthLossType::kMSE, t);
      },
      g);
  VecX<double> none = VecX<double>::Zero (4);
  EXPECT_EQ (depthLoss (p, none, DepthLossType::kL1, g), 0.0);
  EXPECT_EQ (g.cwiseAbs ().maxCoeff (), 0.0);
}

TEST (FieldLosses, DensityLossBothModes)
{
  VecX<double> s (4), g;
  s << 0.0, 0.5, 5.0, 100.0;
  const double delta = 0.01;
  double expect = 0;
  for (int i = 0; i < 4; ++i)
    expect += std::pow (1 - (1 - std::exp (-s (i) * delta)), 2);
  EXPECT_NEAR (densityLoss (s, DensityLossMode::kOccupancy, delta, g), expect / 4, 1e-14);
  for (int i = 0; i < 4; ++i)
    EXPECT_LT (g (i), 0.0); // only ever pushes density up
  MatX<double> sm = s;
  checkGrad (
      sm,
      [&] {
        VecX<double> t;
        VecX<double> q = sm;
        return densityLoss (q, DensityLossMode::kOccupancy, delta, t);
      },
      g, 1e-9);
  EXPECT_NEAR (densityLoss (s, DensityLossMode::kRaw, delta, g), (1 + 0.25 + 16 + 99 * 99) / 4.0, 1e-10);
  EXPECT_GT (g (3), 0.0); // raw mode pulls a large density down
  checkGrad (
      sm,
      [&] {
        VecX<double> t;
        VecX<double> q = sm;
        return densityLoss (q, DensityLossMode::kRaw, delta, t);
      },
      g, 1e-6);
}

TEST (FieldLosses, PairHuberAcrossTheTransition)
{
  const double delta = 0.5;
  MatX<double> fi (3, 4), fj (3, 4), gi, gj;
  fi.setRandom ();
  fj = fi;
  fj.col (0) += Eigen::Vector3d (0.1, -0.1, 0.05); // quadratic
  fj.col (1) += Eigen::Vector3d (1.0, 0.5, -0.7);  // linear
  fj.col (2) += Eigen::Vector3d (0.3, 0.3, 0.3);   // quadratic, |d| = 0.52 > 0.5 -> linear actually
  fj.col (3) += Eigen::Vector3d (0.0, 0.0, -0.2);  // quadratic
  const double L = pairHuberLoss (fi, fj, delta, gi, gj);
  double expect = 0;
  for (int p = 0; p < 4; ++p) {
    const double n = (fi.col (p) - fj.col (p)).norm ();
    expect += n <= delta ? 0.5 * n * n : delta * n - 0.5 * delta * delta;
  }
  EXPECT_NEAR (L, expect / 4, 1e-14);
  checkGrad (
      fi,
      [&] {
        MatX<double> a, b;
        return pairHuberLoss (fi, fj, delta, a, b);
      },
      gi);
  checkGrad (
      fj,
      [&] {
        MatX<double> a, b;
        return pairHuberLoss (fi, fj, delta, a, b);
      },
      gj);
  EXPECT_LE ((gi + gj).cwiseAbs ().maxCoeff (), 1e-15);
  // Continuity at |d| = delta.
  MatX<double> a = MatX<double>::Zero (2, 1), b = a, z = a, g1, g2, h1, h2;
  a (0) = delta - 1e-9;
  b (0) = delta + 1e-9;
  EXPECT_NEAR (pairHuberLoss (a, z, delta, g1, h1), pairHuberLoss (b, z, delta, g2, h2), 1e-8);
  EXPECT_NEAR (g1 (0), g2 (0), 1e-8);
  EXPECT_NEAR (psnrFromMse (0.01), 20.0, 1e-12);
}
