/*
 * Tests of the Adam optimizer: update rule, decay, schedules, resumable state.
 */
#include <pcl/spnerf/field/adam.h>
#include <pcl/spnerf/common/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
ParamView<double>
view (std::vector<double>& p, std::vector<double>& g, const std::string& name, bool weight)
{
  ParamView<double> v;
  v.name = name;
  v.params = p.data ();
  v.grads = g.data ();
  v.size = p.size ();
  v.is_weight_matrix = weight;
  return v;
}
} // namespace

TEST (FieldAdam, FirstStepIsLrTimesSign)
{
  std::vector<double> p{1.0, -2.0, 0.5}, g{0.3, -4.0, 1e-3};
  Adam<double> opt;
  opt.addGroup ("a", {view (p, g, "a", false)}, 0.1);
  opt.step ();
  EXPECT_NEAR (p[0], 0.9, 1e-12);
  EXPECT_NEAR (p[1], -1.9, 1e-12);
  EXPECT_NEAR (p[2], 0.4, 1e-9);
  // Second step with the same gradient: bias-corrected moments equal g and g^2 again.
  opt.step ();
  EXPECT_NEAR (p[0], 0.8, 1e-12);
}

TEST (FieldAdam, MinimizesQuadraticWithGroupLrs)
{
  std::vector<double> a{5.0, -3.0}, ga (2), b{10.0}, gb (1);
  Adam<double> opt;
  LrSchedule decay; // constant-lr Adam keeps oscillating at the lr scale; decay it
  decay.type = LrSchedule::Type::kExponential;
  decay.rate = 0.1;
  decay.interval = 500;
  opt.addGroup ("fast", {view (a, ga, "a", false)}, 0.1, 0.0, 1e-15, decay);
  opt.addGroup ("slow", {view (b, gb, "b", false)}, 0.0);
  for (int s = 0; s < 2000; ++s) {
    ga[0] = 2 * (a[0] - 1.0);
    ga[1] = 2 * (a[1] + 2.0);
    gb[0] = 2 * (b[0] - 1.0);
    opt.step ();
  }
  EXPECT_NEAR (a[0], 1.0, 1e-3);
  EXPECT_NEAR (a[1], -2.0, 1e-3);
  EXPECT_EQ (b[0], 10.0); // lr 0 group untouched
}

TEST (FieldAdam, WeightDecayOnlyOnWeightMatrices)
{
  std::vector<double> w{1.0}, gw{0.0}, bias{1.0}, gbias{0.0};
  Adam<double> opt;
  opt.addGroup ("net", {view (w, gw, "W", true), view (bias, gbias, "b", false)}, 0.01, 0.1);
  opt.step ();
  EXPECT_NEAR (w[0], 0.99, 1e-9);
  EXPECT_EQ (bias[0], 1.0);
}

TEST (FieldAdam, Schedules)
{
  LrSchedule e;
  e.type = LrSchedule::Type::kExponential;
  e.rate = 0.5;
  e.interval = 100;
  EXPECT_NEAR (e.factor (50), std::sqrt (0.5), 1e-12);
  LrSchedule s = LrSchedule::fromJson ({{"type", "step"}, {"rate", 0.1}, {"interval", 10}, {"warmup_steps", 4}});
  EXPECT_NEAR (s.factor (2), 0.5, 1e-12);
  EXPECT_NEAR (s.factor (9), 1.0, 1e-12);
  EXPECT_NEAR (s.factor (10), 0.1, 1e-12);
  EXPECT_NEAR (s.factor (25), 0.01, 1e-12);
  EXPECT_THROW (LrSchedule::fromJson ({{"type", "cosine"}}), InputError);
  // hold_after: nerfstudio's exponential decay to lr_final over max_steps, then held (LERF's
  // language-field schedule): 1e-2 → 1e-3 over 4000 steps.
  LrSchedule h =
      LrSchedule::fromJson ({{"type", "exponential"}, {"rate", 0.1}, {"interval", 4000}, {"hold_after", 4000}});
  EXPECT_NEAR (h.factor (2000), std::sqrt (0.1), 1e-12);
  EXPECT_NEAR (h.factor (4000), 0.1, 1e-12);
  EXPECT_NEAR (h.factor (30000), 0.1, 1e-12);
  EXPECT_EQ (h.toJson ()["hold_after"], 4000);
  EXPECT_FALSE (e.toJson ().contains ("hold_after")); // 0: not written, the old behaviour
  EXPECT_THROW (LrSchedule::fromJson ({{"type", "exponential"}, {"hold_after", -1}}), InputError);
  std::vector<double> p{0.0}, g{1.0};
  Adam<double> opt;
  opt.addGroup ("x", {view (p, g, "x", false)}, 1.0, 0.0, 1e-15, e);
  EXPECT_NEAR (opt.currentLr (0), std::pow (0.5, 0.01), 1e-12);
}

TEST (FieldAdam, SaveLoadResumesBitIdentically)
{
  auto grad = [] (const std::vector<double>& p, std::vector<double>& g) {
    for (std::size_t i = 0; i < p.size (); ++i)
      g[i] = std::sin (3.0 * p[i]) + 0.1 * double (i);
  };
  std::vector<double> p1{0.3, 0.7, -1.1}, g1 (3);
  Adam<double> a;
  a.addGroup ("p", {view (p1, g1, "p", true)}, 0.05, 0.01);
  for (int s = 0; s < 5; ++s) {
    grad (p1, g1);
    a.step ();
  }
  std::stringstream state;
  a.save (state);
  std::vector<double> p2 = p1, g2 (3);
  for (int s = 0; s < 5; ++s) {
    grad (p1, g1);
    a.step ();
  }
  Adam<double> b;
  b.addGroup ("p", {view (p2, g2, "p", true)}, 0.05, 0.01);
  b.load (state, "state");
  EXPECT_EQ (b.stepCount (), 5);
  for (int s = 0; s < 5; ++s) {
    grad (p2, g2);
    b.step ();
  }
  EXPECT_EQ (p1, p2);
  Adam<double> c;
  std::vector<double> q (4), gq (4);
  c.addGroup ("p", {view (q, gq, "p", true)}, 0.05);
  std::stringstream again;
  a.save (again);
  EXPECT_THROW (c.load (again, "state"), InputError); // size mismatch
}
