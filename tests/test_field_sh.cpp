/*
 * Tests of the spherical-harmonics encoding: orthonormality on the sphere, finite differences.
 */
#include <pcl/spnerf/field/sh_encoding.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace pcl::spnerf::field;

TEST (FieldSH, OrthonormalOnTheSphere)
{
  // Fibonacci-sphere quadrature: (4 pi / N) sum_k Y_i(d_k) Y_j(d_k) -> delta_ij.
  const int n = 40000;
  Mat3X<double> d (3, n);
  const double golden = M_PI * (3.0 - std::sqrt (5.0));
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (k + 0.5) * 2.0 / n, r = std::sqrt (1 - z * z), phi = golden * k;
    d.col (k) << r * std::cos (phi), r * std::sin (phi), z;
  }
  SHEncoding sh;
  MatX<double> y;
  sh.forward (d, y);
  ASSERT_EQ (y.rows (), 16);
  const MatX<double> gram = y * y.transpose () * (4 * M_PI / n);
  EXPECT_LE ((gram - MatX<double>::Identity (16, 16)).cwiseAbs ().maxCoeff (), 2e-3);
}

TEST (FieldSH, FiniteDifferenceGradient)
{
  for (int degree = 1; degree <= 4; ++degree) {
    SHEncoding sh;
    sh.degree = degree;
    Mat3X<double> d = Mat3X<double>::Random (3, 10);
    d.colwise ().normalize ();
    const MatX<double> r = MatX<double>::Random (degree * degree, 10);
    Mat3X<double> g;
    sh.backward (d, r, g);
    for (int i = 0; i < 10; ++i)
      for (int a = 0; a < 3; ++a) {
        Mat3X<double> dp = d, dm = d;
        dp (a, i) += 1e-6;
        dm (a, i) -= 1e-6;
        MatX<double> yp, ym;
        sh.forward (dp, yp);
        sh.forward (dm, ym);
        const double fd = ((yp - ym).array () * r.array ()).sum () / 2e-6;
        EXPECT_NEAR (g (a, i), fd, 1e-7 * (1 + std::abs (fd))) << degree;
      }
  }
}

TEST (FieldSH, LowBandsMatchClosedForm)
{
  Mat3X<float> d (3, 1);
  d << 0.f, 0.f, 1.f; // +z
  SHEncoding sh;
  MatX<float> y;
  sh.forward (d, y);
  EXPECT_NEAR (y (0, 0), 0.5f / std::sqrt (float (M_PI)), 1e-6f);
  EXPECT_NEAR (y (2, 0), std::sqrt (3.f / (4.f * float (M_PI))), 1e-6f);
  EXPECT_NEAR (y (6, 0), 2.f * 0.25f * std::sqrt (5.f / float (M_PI)), 1e-6f);
  EXPECT_NEAR (y (12, 0), 2.f * 0.25f * std::sqrt (7.f / float (M_PI)), 1e-6f);
}
