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
