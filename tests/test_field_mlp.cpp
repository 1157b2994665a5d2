/*
 * Tests of the batched MLP and the activations: naive reference, finite differences, determinism.
 */
#include <pcl/spnerf/field/mlp.h>
#include <pcl/spnerf/common/error.h>

#include <gtest/gtest.h>

#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf::field;

namespace
{
MlpConfig
cfg (int in, int out, int width, int hidden, Activation out_act)
{
  MlpConfig c;
  c.n_input = in;
  c.n_output = out;
  c.n_neurons = width;
  c.n_hidden_layers = hidden;
  c.output_activation = out_act;
  c.seed = 7;
  return c;
}

struct ThreadGuard
{
  int saved = 1;
  explicit ThreadGuard (int n)
  {
#ifdef _OPENMP
    saved = omp_get_max_threads ();
    omp_set_num_threads (n);
#endif
  }
  ~ThreadGuard ()
  {
#ifdef _OPENMP
    omp_set_num_threads (saved);
#endif
  }
};
} // namespace

TEST (FieldActivation, DerivativesAndTruncatedExp)
{
  for (Activation a : {Activation::kNone, Activation::kReLU, Activation::kSigmoid, Activation::kTruncExp})
    for (double x : {-2.3, -0.4, 0.3, 1.7})
    {
      const double h = 1e-6;
      const double fd = (activate (a, x + h) - activate (a, x - h)) / (2 * h);
      EXPECT_NEAR (activateBackward (a, x, activate (a, x), 1.0), fd, 1e-6 * (1 + std::abs (fd))) << toString (a);
    }
  // Truncated exp: exact forward, gradient clamped at exp(15).
  EXPECT_DOUBLE_EQ (activate (Activation::kTruncExp, 20.0), std::exp (20.0));
  EXPECT_DOUBLE_EQ (activateBackward (Activation::kTruncExp, 20.0, std::exp (20.0), 2.0), 2.0 * std::exp (15.0));
  EXPECT_DOUBLE_EQ (activateBackward (Activation::kTruncExp, -20.0, std::exp (-20.0), 1.0), std::exp (-15.0));
  EXPECT_EQ (activationFromString ("relu"), Activation::kReLU);
  EXPECT_THROW (activationFromString ("gelu"), pcl::spnerf::InputError);
}

TEST (FieldMlp, FastMatchesNaiveReference)
{
  for (int hidden : {0, 1, 3})
  {
    Mlp<float> fast (cfg (32, 16, 64, hidden, Activation::kNone)), ref (cfg (32, 16, 64, hidden, Activation::kNone));
    const MatX<float> x = MatX<float>::Random (32, 1000);
    MatX<float> a, b;
    MlpContext<float> ctx;
    fast.forward (x, a, &ctx);
    ref.forwardReference (x, b);
    EXPECT_LE ((a - b).cwiseAbs ().maxCoeff (), 1e-4f) << hidden;
    const MatX<float> dout = MatX<float>::Random (16, 1000);
    MatX<float> dxa, dxb;
    fast.backward (ctx, dout, &dxa);
    ref.backwardReference (x, dout, &dxb);
    float max_err = 0, max_g = 0;
    for (std::size_t i = 0; i < fast.numParams (); ++i)
    {
      max_err = std::max (max_err, std::abs (fast.grads ()[i] - ref.grads ()[i]));
      max_g = std::max (max_g, std::abs (ref.grads ()[i]));
    }
    EXPECT_LE (max_err, 1e-4f * max_g) << hidden;
    EXPECT_LE ((dxa - dxb).cwiseAbs ().maxCoeff (), 1e-4f * (1 + dxb.cwiseAbs ().maxCoeff ()));
  }
}

TEST (FieldMlp, FiniteDifferenceGradients)
{
  ThreadGuard tg (1);
  for (Activation out_act : {Activation::kNone, Activation::kSigmoid, Activation::kTruncExp})
    for (int hidden : {1, 2})
    {
      Mlp<double> net (cfg (5, 3, 8, hidden, out_act));
      for (auto& p : net.params ()) // non-zero biases so that every term matters
        p += 0.05;
      const int n = 6;
      const MatX<double> x = MatX<double>::Random (5, n);
      const MatX<double> r = MatX<double>::Random (3, n);
      auto loss = [&] (const MatX<double>& in) {
        MatX<double> o;
        net.forward (in, o);
        return (o.array () * r.array ()).sum ();
      };
      MlpContext<double> ctx;
      MatX<double> o, dx;
      net.forward (x, o, &ctx);
      net.zeroGrad ();
      net.backward (ctx, r, &dx);
      const double h = 1e-6;
      for (std::size_t i = 0; i < net.numParams (); ++i)
      {
        const double p0 = net.params ()[i];
        net.params ()[i] = p0 + h;
        const double lp = loss (x);
        net.params ()[i] = p0 - h;
        const double lm = loss (x);
        net.params ()[i] = p0;
        const double fd = (lp - lm) / (2 * h);
        ASSERT_NEAR (net.grads ()[i], fd, 1e-6 * (1 + std::abs (fd))) << toString (out_act) << " param " << i;
      }
      for (int j = 0; j < n; ++j)
        for (int a = 0; a < 5; ++a)
        {
          MatX<double> xp = x, xm = x;
          xp (a, j) += h;
          xm (a, j) -= h;
          const double fd = (loss (xp) - loss (xm)) / (2 * h);
          ASSERT_NEAR (dx (a, j), fd, 1e-6 * (1 + std::abs (fd)));
        }
    }
}

TEST (FieldMlp, DeterministicAcrossThreadCounts)
{
  const MatX<float> x = MatX<float>::Random (32, 5000);
  const MatX<float> dout = MatX<float>::Random (16, 5000);
  std::vector<float> g1, g2;
  MatX<float> o1, o2;
  for (int t : {1, 2})
  {
    ThreadGuard tg (t);
    Mlp<float> net (cfg (32, 16, 64, 2, Activation::kNone));
    MlpContext<float> ctx;
    MatX<float>& o = t == 1 ? o1 : o2;
    net.forward (x, o, &ctx);
    net.backward (ctx, dout);
    (t == 1 ? g1 : g2) = net.grads ();
  }
  EXPECT_EQ (g1, g2);
  EXPECT_TRUE (o1 == o2);
}

TEST (FieldMlp, ConfigFromJson)
{
  const MlpConfig c = MlpConfig::fromJson ({{"n_neurons", 32}, {"n_hidden_layers", 2}, {"output_activation", "Sigmoid"}}, 10, 3);
  Mlp<float> net (c);
  EXPECT_EQ (net.numLayers (), 3);
  EXPECT_EQ (net.numParams (), std::size_t (10 * 32 + 32 + 32 * 32 + 32 + 32 * 3 + 3));
  EXPECT_EQ (net.macsPerSample (), std::size_t (10 * 32 + 32 * 32 + 32 * 3));
  EXPECT_THROW (MlpConfig::fromJson ({{"n_hidden_layers", -1}}, 10, 3), pcl::spnerf::InputError);
  MatX<float> out;
  EXPECT_THROW (net.forward (MatX<float>::Zero (9, 4), out), pcl::spnerf::InputError);
}
