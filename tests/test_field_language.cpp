// Language network F_lang(x, s): finite-difference gradient check in double and save/load.
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/field/language_network.h>

#include "util/language_test_util.h"

#include <gtest/gtest.h>

#include <random>
#include <sstream>

using namespace pcl::spnerf::field;

namespace
{
LanguageNetworkConfig
smallConfig ()
{
  LanguageNetworkConfig c = pcl::spnerf::test::tinyLanguageConfig (5, 16, 3, 10);
  c.grids[0].init_scale = c.grids[1].init_scale = 0.5f;
  c.grids[0].max_resolution = 32;
  c.grids[1].base_resolution = 32;
  c.grids[1].max_resolution = 64;
  return c;
}
} // namespace

TEST (LanguageNetwork, GradientsMatchFiniteDifferences)
{
  LanguageNetwork<double> net (smallConfig ());
  std::mt19937 rng (5);
  std::uniform_real_distribution<double> u (0.05, 0.95);
  const int N = 7;
  Mat3X<double> x (3, N);
  VecX<double> s (N);
  for (int i = 0; i < N; ++i) {
    x.col (i) << u (rng), u (rng), u (rng);
    s[i] = u (rng);
  }
  MatX<double> r = MatX<double>::Random (5, N); // L = sum r .* out
  auto loss = [&] () {
    MatX<double> out;
    net.forward (x, s, out);
    return (r.array () * out.array ()).sum ();
  };
  LanguageNetworkContext<double> ctx;
  MatX<double> out;
  net.zeroGrad ();
  net.forward (x, s, out, &ctx);
  net.backward (ctx, r);
  const int checked = pcl::spnerf::test::expectGradientsMatchFiniteDifferences (net, loss, 6, 1e-6, 0.0);
  EXPECT_GE (checked, 20);
  // The scale input matters: changing s changes the output.
  MatX<double> o1, o2;
  net.forward (x, s, o1);
  net.forward (x, (s.array () + 0.3).matrix (), o2);
  EXPECT_GT ((o1 - o2).norm (), 1e-6);
}

TEST (LanguageNetwork, SaveLoadGivesIdenticalOutputs)
{
  LanguageNetwork<float> a (smallConfig ());
  for (auto& v : a.paramViews ())
    for (std::size_t i = 0; i < v.size; ++i)
      v.params[i] += 1e-3f * float (i % 7);
  std::stringstream ss;
  a.save (ss);
  LanguageNetwork<float> b;
  b.load (ss, "mem");
  Mat3X<float> x = Mat3X<float>::Constant (3, 4, 0.3f);
  x (0, 1) = 0.7f;
  VecX<float> s = VecX<float>::Constant (4, 0.2f);
  MatX<float> oa, ob;
  a.forward (x, s, oa);
  b.forward (x, s, ob);
  EXPECT_TRUE (oa == ob);
  std::stringstream bad ("garbage");
  EXPECT_THROW (b.load (bad, "bad.bin"), pcl::spnerf::InputError);
}

namespace
{
/** Random packed rays (some empty), weights that do not sum to 1. */
template <typename Scalar>
void
randomRays (int R, std::uint32_t seed, std::vector<int>& off, Mat3X<Scalar>& x, VecX<Scalar>& s, VecX<Scalar>& w)
{
  std::mt19937 rng (seed);
  std::uniform_int_distribution<int> count (0, 6);
  std::uniform_real_distribution<double> u (0.05, 0.95);
  off.assign (1, 0);
  for (int r = 0; r < R; ++r)
    off.push_back (off.back () + (r % 4 == 1 ? 0 : count (rng)));
  const int S = off.back ();
  x.resize (3, S);
  s.resize (S);
  w.resize (S);
  for (int i = 0; i < S; ++i) {
    x.col (i) << Scalar (u (rng)), Scalar (u (rng)), Scalar (u (rng));
    s[i] = Scalar (u (rng));
    w[i] = Scalar (0.4 * u (rng));
  }
}

/** The naive twin: per-sample forward (D x S), then the weighted sum per ray. */
template <typename Scalar>
MatX<Scalar>
renderNaive (const LanguageNetwork<Scalar>& net, const std::vector<int>& off, const Mat3X<Scalar>& x,
             const VecX<Scalar>& s, const VecX<Scalar>& w)
{
  MatX<Scalar> f;
  net.forward (x, s, f);
  MatX<Scalar> out = MatX<Scalar>::Zero (f.rows (), Eigen::Index (off.size ()) - 1);
  for (std::size_t r = 0; r + 1 < off.size (); ++r)
    for (int i = off[r]; i < off[r + 1]; ++i)
      out.col (Eigen::Index (r)) += w[i] * f.col (i);
  return out;
}

template <typename Scalar>
void
checkRenderMatchesNaive (double tol)
{
  LanguageNetworkConfig c = pcl::spnerf::test::tinyLanguageConfig (512, 64, 3, 10);
  c.n_hidden_layers = 2;
  LanguageNetwork<Scalar> net (c);
  for (auto& v : net.paramViews ()) // non-zero biases
    if (v.name.find (".b") != std::string::npos)
      for (std::size_t i = 0; i < v.size; ++i)
        v.params[i] = Scalar (0.01 * double (i % 5) - 0.02);
  for (int R : {1, 7, 300}) {
    std::vector<int> off;
    Mat3X<Scalar> x;
    VecX<Scalar> s, w;
    randomRays (R, std::uint32_t (11 + R), off, x, s, w);
    MatX<Scalar> fast;
    net.renderRays (x, s, off, w, fast);
    const MatX<Scalar> ref = renderNaive (net, off, x, s, w);
    ASSERT_EQ (fast.rows (), 512);
    ASSERT_EQ (fast.cols (), R);
    const double scale = std::max (1e-30, double (ref.cwiseAbs ().maxCoeff ()));
    EXPECT_LE (double ((fast - ref).cwiseAbs ().maxCoeff ()), tol * scale) << "R = " << R;
    for (int r = 0; r < R; ++r)
      if (off[std::size_t (r)] == off[std::size_t (r) + 1]) {
        EXPECT_EQ (fast.col (r).cwiseAbs ().maxCoeff (), Scalar (0)) << "empty ray " << r;
      }
    // Backward: the same gradients as the per-sample path.
    const MatX<Scalar> g = MatX<Scalar>::Random (512, R);
    LanguageNetworkContext<Scalar> ctx;
    net.zeroGrad ();
    net.renderRays (x, s, off, w, fast, &ctx);
    net.renderRaysBackward (ctx, g);
    std::vector<std::vector<Scalar>> g_fast;
    for (auto& v : net.paramViews ())
      g_fast.emplace_back (v.grads, v.grads + v.size);
    MatX<Scalar> f, df (512, x.cols ());
    LanguageNetworkContext<Scalar> c2;
    net.zeroGrad ();
    net.forward (x, s, f, &c2);
    for (int r = 0; r < R; ++r)
      for (int i = off[std::size_t (r)]; i < off[std::size_t (r) + 1]; ++i)
        df.col (i) = w[i] * g.col (r);
    net.backward (c2, df);
    std::size_t k = 0;
    for (auto& v : net.paramViews ()) {
      double gmax = 0, emax = 0;
      for (std::size_t i = 0; i < v.size; ++i) {
        gmax = std::max (gmax, double (std::abs (v.grads[i])));
        emax = std::max (emax, double (std::abs (v.grads[i] - g_fast[k][i])));
      }
      EXPECT_LE (emax, tol * std::max (gmax, 1e-30)) << v.name << " R = " << R;
      ++k;
    }
  }
}
} // namespace

TEST (LanguageNetwork, RenderRaysMatchesPerSampleRenderingFloat)
{
  checkRenderMatchesNaive<float> (1e-5);
}

TEST (LanguageNetwork, RenderRaysMatchesPerSampleRenderingDouble)
{
  checkRenderMatchesNaive<double> (1e-12);
}

TEST (LanguageNetwork, RenderRaysRejectsBadOffsets)
{
  LanguageNetwork<float> net (smallConfig ());
  const Mat3X<float> x = Mat3X<float>::Constant (3, 4, 0.5f);
  const VecX<float> s = VecX<float>::Constant (4, 0.2f), w = VecX<float>::Constant (4, 0.3f);
  MatX<float> out;
  EXPECT_THROW (net.renderRays (x, s, {0, 3}, w, out), std::invalid_argument);
  EXPECT_THROW (net.renderRays (x, s, {0, 3, 2, 4}, w, out), std::invalid_argument);
  net.renderRays (x, s, {0, 0, 4, 4}, w, out);
  EXPECT_EQ (out.cols (), 3);
}
