// Language network F_lang(x, s): finite-difference gradient check in double and save/load.
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/field/language_network.h>

#include <gtest/gtest.h>

#include <random>
#include <sstream>

using namespace pcl::spnerf::field;

namespace
{
LanguageNetworkConfig
smallConfig ()
{
  LanguageNetworkConfig c;
  for (auto& g : c.grids) {
    g.n_levels = 3;
    g.log2_hashmap_size = 10;
    g.init_scale = 0.5f; // large entries so the grid term matters in the check
  }
  c.grids[0].max_resolution = 32;
  c.grids[1].base_resolution = 32;
  c.grids[1].max_resolution = 64;
  c.n_neurons = 16;
  c.n_hidden_layers = 1;
  c.out_dim = 5;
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
  int checked = 0;
  for (auto& view : net.paramViews ()) {
    // Check the entries with the largest analytic gradient of each array (touched ones).
    std::vector<std::size_t> idx (view.size);
    for (std::size_t k = 0; k < view.size; ++k)
      idx[k] = k;
    std::partial_sort (idx.begin (), idx.begin () + std::min<std::size_t> (6, view.size), idx.end (),
                       [&] (std::size_t a, std::size_t b) { return std::abs (view.grads[a]) > std::abs (view.grads[b]); });
    for (std::size_t k = 0; k < std::min<std::size_t> (6, view.size); ++k) {
      const std::size_t i = idx[k];
      const double old = view.params[i], h = 1e-6;
      view.params[i] = old + h;
      const double lp = loss ();
      view.params[i] = old - h;
      const double lm = loss ();
      view.params[i] = old;
      const double fd = (lp - lm) / (2 * h);
      EXPECT_NEAR (view.grads[i], fd, 1e-6 * std::max (1.0, std::abs (fd))) << view.name << "[" << i << "]";
      ++checked;
    }
  }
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
