// L_lang (eq. 1-2): finite-difference gradients of the rendered, normalised language feature
// through the language network, for the cosine and the Huber variant.
#include <pcl/spnerf/language/language_loss.h>

#include <gtest/gtest.h>

#include <random>

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
void
checkVariant (language::LanguageLossType type, float delta)
{
  LanguageNetworkConfig c;
  for (auto& g : c.grids) {
    g.n_levels = 2;
    g.log2_hashmap_size = 8;
    g.init_scale = 0.8f;
  }
  c.grids[0].max_resolution = 16;
  c.grids[1].base_resolution = 16;
  c.grids[1].max_resolution = 32;
  c.n_neurons = 10;
  c.n_hidden_layers = 1;
  c.out_dim = 5;
  LanguageNetwork<double> net (c);
  std::mt19937 rng (3);
  std::uniform_real_distribution<double> u (0.1, 0.9);
  const std::vector<int> offsets = {0, 3, 4, 8};
  const int S = 8, R = 3;
  Mat3X<double> x (3, S);
  VecX<double> s (S), w (S);
  for (int i = 0; i < S; ++i) {
    x.col (i) << u (rng), u (rng), u (rng);
    s[i] = u (rng);
    w[i] = 0.1 + 0.2 * u (rng);
  }
  MatX<double> tgt = MatX<double>::Random (5, R);
  tgt.colwise ().normalize ();
  language::LanguageLossParams p;
  p.type = type;
  p.weight = 0.5f;
  p.delta = delta;
  net.zeroGrad ();
  MatX<double> phi;
  const double L = language::languageLoss (net, offsets, x, s, w, tgt, p, true, &phi);
  EXPECT_NEAR (phi.col (1).norm (), 1.0, 1e-12);
  if (type == language::LanguageLossType::Cosine) {
    double ref = 0;
    for (int r = 0; r < R; ++r)
      ref -= phi.col (r).dot (tgt.col (r));
    EXPECT_NEAR (L, 0.5 * ref / R, 1e-12);
  }
  int checked = 0;
  for (auto& view : net.paramViews ()) {
    std::vector<std::size_t> idx (view.size);
    for (std::size_t k = 0; k < view.size; ++k)
      idx[k] = k;
    const std::size_t m = std::min<std::size_t> (5, view.size);
    std::partial_sort (idx.begin (), idx.begin () + m, idx.end (),
                       [&] (std::size_t a, std::size_t b) { return std::abs (view.grads[a]) > std::abs (view.grads[b]); });
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = idx[k];
      const double old = view.params[i], h = 1e-6;
      view.params[i] = old + h;
      const double lp = language::languageLoss (net, offsets, x, s, w, tgt, p, false);
      view.params[i] = old - h;
      const double lm = language::languageLoss (net, offsets, x, s, w, tgt, p, false);
      view.params[i] = old;
      const double fd = (lp - lm) / (2 * h);
      EXPECT_NEAR (view.grads[i], fd, 1e-6 * std::max (1.0, std::abs (fd)) + 1e-10) << view.name << "[" << i << "]";
      ++checked;
    }
  }
  EXPECT_GE (checked, 15);
}
} // namespace

TEST (LanguageLoss, CosineGradientsMatchFiniteDifferences) { checkVariant (language::LanguageLossType::Cosine, 1.25f); }

TEST (LanguageLoss, HuberGradientsMatchFiniteDifferencesBothRegimes)
{
  // δ = 0.3 puts some components (differences of unit vectors) beyond δ and some within.
  checkVariant (language::LanguageLossType::Huber, 0.3f);
  checkVariant (language::LanguageLossType::Huber, 1.25f);
}

TEST (LanguageLoss, SampleScaleGrowsWithDistance)
{
  EXPECT_FLOAT_EQ (language::sampleScale (0.1f, 480, 525.f, 2.f), 0.1f * 480.f * 2.f / 525.f);
  EXPECT_GT (language::sampleScale (0.1f, 480, 525.f, 3.f), language::sampleScale (0.1f, 480, 525.f, 2.f));
}
