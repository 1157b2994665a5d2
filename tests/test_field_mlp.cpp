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
    for (double x : {-2.3, -0.4, 0.3, 1.7}) {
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
  for (int hidden : {0, 1, 3}) {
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
    for (std::size_t i = 0; i < fast.numParams (); ++i) {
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
    for (int hidden : {1, 2}) {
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
      for (std::size_t i = 0; i < net.numParams (); ++i) {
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
        for (int a = 0; a < 5; ++a) {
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
  for (int t : {1, 2}) {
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
  const MlpConfig c =
      MlpConfig::fromJson ({{"n_neurons", 32}, {"n_hidden_layers", 2}, {"output_activation", "Sigmoid"}}, 10, 3);
  Mlp<float> net (c);
  EXPECT_EQ (net.numLayers (), 3);
  EXPECT_EQ (net.numParams (), std::size_t (10 * 32 + 32 + 32 * 32 + 32 + 32 * 3 + 3));
  EXPECT_EQ (net.macsPerSample (), std::size_t (10 * 32 + 32 * 32 + 32 * 3));
  EXPECT_THROW (MlpConfig::fromJson ({{"n_hidden_layers", -1}}, 10, 3), pcl::spnerf::InputError);
  MatX<float> out;
  EXPECT_THROW (net.forward (MatX<float>::Zero (9, 4), out), pcl::spnerf::InputError);
}

namespace
{
/** Composites per-group sums of the columns of m with weights w: out.col(r) = Σ_i w_i m.col(i). */
MatX<double>
composite (const std::vector<int>& off, const VecX<double>& w, const MatX<double>& m)
{
  MatX<double> out = MatX<double>::Zero (m.rows (), Eigen::Index (off.size ()) - 1);
  for (std::size_t r = 0; r + 1 < off.size (); ++r)
    for (int i = off[r]; i < off[r + 1]; ++i)
      out.col (Eigen::Index (r)) += w[i] * m.col (i);
  return out;
}
} // namespace

TEST (FieldMlp, RenderBeforeOutputLayerFiniteDifferenceGradients)
{
  // L = Σ r .* (W H + b ω), H_r = Σ_i w_i h_i: analytic (applyOutputBackward, then backwardHidden
  // of dh_i = w_i dL/dH_r) against central differences, every parameter (output W and b included)
  // and the input; rays with zero samples and weights that do not sum to 1.
  ThreadGuard tg (1);
  const std::vector<int> off = {0, 3, 3, 4, 9, 9};
  const int n = 9, R = 5;
  VecX<double> w (n);
  for (int i = 0; i < n; ++i)
    w[i] = 0.15 + 0.1 * i;
  for (int hidden : {0, 1, 2}) {
    Mlp<double> net (cfg (4, 5, 6, hidden, Activation::kNone));
    for (auto& p : net.params ())
      p += 0.05;
    const MatX<double> x = MatX<double>::Random (4, n);
    const MatX<double> rr = MatX<double>::Random (5, R);
    VecX<double> ws = VecX<double>::Zero (R);
    for (int r = 0; r < R; ++r)
      for (int i = off[r]; i < off[r + 1]; ++i)
        ws[r] += w[i];
    auto loss = [&] (const MatX<double>& in) {
      MatX<double> h, o;
      net.forwardHidden (in, h);
      net.applyOutput (composite (off, w, h), ws, o);
      return (o.array () * rr.array ()).sum ();
    };
    MlpContext<double> ctx;
    MatX<double> h, o, dH, dx;
    net.forwardHidden (x, h, &ctx);
    const MatX<double> H = composite (off, w, h);
    net.applyOutput (H, ws, o);
    // Same as the per-sample output layer followed by the weighted sum.
    MatX<double> full;
    net.forward (x, full);
    EXPECT_LE ((o - composite (off, w, full)).cwiseAbs ().maxCoeff (), 1e-12) << hidden;
    net.zeroGrad ();
    net.applyOutputBackward (H, ws, rr, &dH);
    MatX<double> dh (dH.rows (), n);
    for (int r = 0; r < R; ++r)
      for (int i = off[r]; i < off[r + 1]; ++i)
        dh.col (i) = w[i] * dH.col (r);
    net.backwardHidden (ctx, dh, &dx);
    const double step = 1e-6;
    for (std::size_t i = 0; i < net.numParams (); ++i) {
      const double p0 = net.params ()[i];
      net.params ()[i] = p0 + step;
      const double lp = loss (x);
      net.params ()[i] = p0 - step;
      const double lm = loss (x);
      net.params ()[i] = p0;
      const double fd = (lp - lm) / (2 * step);
      ASSERT_NEAR (net.grads ()[i], fd, 1e-7 * (1 + std::abs (fd))) << "hidden " << hidden << " param " << i;
    }
    for (int j = 0; j < n; ++j)
      for (int a = 0; a < 4; ++a) {
        MatX<double> xp = x, xm = x;
        xp (a, j) += step;
        xm (a, j) -= step;
        const double fd = (loss (xp) - loss (xm)) / (2 * step);
        ASSERT_NEAR (dx (a, j), fd, 1e-7 * (1 + std::abs (fd)));
      }
    // The per-sample path gives the same gradients.
    std::vector<double> g_new = net.grads ();
    MlpContext<double> c2;
    MatX<double> o2, dx2;
    net.forward (x, o2, &c2);
    MatX<double> dout (5, n);
    for (int r = 0; r < R; ++r)
      for (int i = off[r]; i < off[r + 1]; ++i)
        dout.col (i) = w[i] * rr.col (r);
    net.zeroGrad ();
    net.backward (c2, dout, &dx2);
    for (std::size_t i = 0; i < g_new.size (); ++i)
      EXPECT_NEAR (g_new[i], net.grads ()[i], 1e-12 * (1 + std::abs (g_new[i])));
    EXPECT_LE ((dx - dx2).cwiseAbs ().maxCoeff (), 1e-12);
  }
}

TEST (FieldMlp, RenderBeforeOutputLayerNeedsLinearOutput)
{
  Mlp<float> net (cfg (4, 5, 6, 1, Activation::kSigmoid));
  MatX<float> h, o;
  EXPECT_THROW (net.forwardHidden (MatX<float>::Zero (4, 3), h), std::logic_error);
  EXPECT_THROW (net.applyOutput (MatX<float>::Zero (6, 2), VecX<float>::Ones (2), o), std::logic_error);
}

TEST (FieldMlp, RenderBeforeOutputLayerDeterministicAcrossThreadCounts)
{
  const MatX<float> x = MatX<float>::Random (32, 5000);
  const MatX<float> dh = MatX<float>::Random (64, 5000);
  const MatX<float> H = MatX<float>::Random (64, 700), g = MatX<float>::Random (16, 700);
  const VecX<float> ws = VecX<float>::Random (700);
  std::vector<float> g1, g2;
  MatX<float> o[2], d[2];
  for (int t : {1, 2}) {
    ThreadGuard tg (t);
    Mlp<float> net (cfg (32, 16, 64, 2, Activation::kNone));
    MlpContext<float> ctx;
    MatX<float> h;
    net.forwardHidden (x, h, &ctx);
    net.backwardHidden (ctx, dh, &d[t - 1]);
    net.applyOutput (H, ws, o[t - 1]);
    net.applyOutputBackward (H, ws, g);
    (t == 1 ? g1 : g2) = net.grads ();
  }
  EXPECT_EQ (g1, g2);
  EXPECT_TRUE (o[0] == o[1]);
  EXPECT_TRUE (d[0] == d[1]);
}
