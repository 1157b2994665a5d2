// L_lang (eq. 1-2): finite-difference gradients of the rendered, normalised language feature
// through the language network, for the cosine and the Huber variant.
#include <pcl/spnerf/language/language_loss.h>

#include "util/language_test_util.h"

#include <gtest/gtest.h>

#include <random>

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
void
checkVariant (language::LanguageLossType type, float delta, bool per_sample = false)
{
  LanguageNetwork<double> net (test::tinyLanguageConfig (5, 10));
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
  p.per_sample_normalization = per_sample;
  net.zeroGrad ();
  MatX<double> phi;
  const double L = language::languageLoss (net, offsets, x, s, w, tgt, p, true, &phi);
  EXPECT_NEAR (phi.col (1).norm (), 1.0, 1e-12);
  if (per_sample) { // a twin by hand: normalise each sample's output, sum with the weights, normalise
    MatX<double> raw;
    net.forward (x, s, raw);
    for (int r = 0; r < R; ++r) {
      VecX<double> acc = VecX<double>::Zero (raw.rows ());
      for (int i = offsets[std::size_t (r)]; i < offsets[std::size_t (r) + 1]; ++i)
        acc += w[i] * raw.col (i).normalized ();
      EXPECT_LT ((acc.normalized () - phi.col (r)).norm (), 1e-12) << r;
    }
  }
  if (type == language::LanguageLossType::Cosine) {
    double ref = 0;
    for (int r = 0; r < R; ++r)
      ref -= phi.col (r).dot (tgt.col (r));
    EXPECT_NEAR (L, 0.5 * ref / R, 1e-12);
  }
  const int checked = test::expectGradientsMatchFiniteDifferences (
      net, [&] { return language::languageLoss (net, offsets, x, s, w, tgt, p, false); }, 5, 1e-6, 1e-10);
  EXPECT_GE (checked, 15);
}
} // namespace

TEST (LanguageLoss, CosineGradientsMatchFiniteDifferences)
{
  checkVariant (language::LanguageLossType::Cosine, 1.25f);
}

TEST (LanguageLoss, HuberGradientsMatchFiniteDifferencesBothRegimes)
{
  // δ = 0.3 puts some components (differences of unit vectors) beyond δ and some within.
  checkVariant (language::LanguageLossType::Huber, 0.3f);
  checkVariant (language::LanguageLossType::Huber, 1.25f);
}

TEST (LanguageLoss, PerSampleNormalizationGradientsMatchFiniteDifferences)
{
  checkVariant (language::LanguageLossType::Cosine, 1.25f, true);
  checkVariant (language::LanguageLossType::Huber, 0.3f, true);
}

TEST (LanguageLoss, SampleScaleGrowsWithDistance)
{
  EXPECT_FLOAT_EQ (language::sampleScale (0.1f, 480, 525.f, 2.f), 0.1f * 480.f * 2.f / 525.f);
  EXPECT_GT (language::sampleScale (0.1f, 480, 525.f, 3.f), language::sampleScale (0.1f, 480, 525.f, 2.f));
}
