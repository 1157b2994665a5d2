/*
 * pcl_spnerf — Adam optimizer.
 */
#include <pcl/spnerf/field/adam.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>

namespace pcl
{
namespace spnerf
{
namespace field
{
double
LrSchedule::factor (std::int64_t step) const
{
  double f = 1.0;
  const double iv = double (std::max<std::int64_t> (1, interval));
  const double t = double (hold_after > 0 ? std::min (step, hold_after) : step);
  switch (type) {
    case Type::kExponential:
      f = std::pow (rate, t / iv);
      break;
    case Type::kStep:
      f = std::pow (rate, std::floor (t / iv));
      break;
    case Type::kConstant:
    default:
      break;
  }
  if (warmup_steps > 0)
    f *= std::min (1.0, double (step) / double (warmup_steps));
  return f;
}

LrSchedule
LrSchedule::fromJson (const nlohmann::json& j)
{
  const std::string ctx = "lr schedule";
  LrSchedule s;
  const std::string t = jsonGet<std::string> (j, "type", "constant", ctx);
  if (t == "constant")
    s.type = Type::kConstant;
  else if (t == "exponential")
    s.type = Type::kExponential;
  else if (t == "step")
    s.type = Type::kStep;
  else
    throw InputError (ctx, "unknown type \"" + t + "\" (constant, exponential, step)");
  s.rate = jsonGet (j, "rate", s.rate, ctx);
  s.interval = jsonGet (j, "interval", int (s.interval), ctx);
  s.warmup_steps = jsonGet (j, "warmup_steps", int (s.warmup_steps), ctx);
  s.hold_after = jsonGet (j, "hold_after", int (s.hold_after), ctx);
  require (s.rate > 0 && s.rate <= 1.0, ctx, "rate must be in (0, 1]");
  require (s.interval >= 1 && s.warmup_steps >= 0 && s.hold_after >= 0, ctx,
           "interval must be >= 1, warmup_steps and hold_after >= 0");
  return s;
}

nlohmann::json
LrSchedule::toJson () const
{
  const char* t = type == Type::kExponential ? "exponential" : type == Type::kStep ? "step" : "constant";
  nlohmann::json j = {{"type", t}, {"rate", rate}, {"interval", interval}, {"warmup_steps", warmup_steps}};
  if (hold_after > 0)
    j["hold_after"] = hold_after;
  return j;
}

AdamConfig
AdamConfig::fromJson (const nlohmann::json& j)
{
  AdamConfig c;
  c.beta1 = jsonGet (j, "beta1", c.beta1, "adam");
  c.beta2 = jsonGet (j, "beta2", c.beta2, "adam");
  require (c.beta1 >= 0 && c.beta1 < 1 && c.beta2 >= 0 && c.beta2 < 1, "adam", "betas must be in [0, 1)");
  return c;
}

template <typename Scalar>
int
Adam<Scalar>::addGroup (const std::string& name, const std::vector<ParamView<Scalar>>& views, double lr,
                        double weight_decay, double eps, const LrSchedule& schedule)
{
  require (lr >= 0 && std::isfinite (lr), "adam", "learning rate of group " + name + " must be finite and >= 0");
  require (weight_decay >= 0 && eps > 0, "adam", "weight_decay must be >= 0 and eps > 0 (group " + name + ")");
  Group g;
  g.name = name;
  g.views = views;
  g.lr = lr;
  g.weight_decay = weight_decay;
  g.eps = eps;
  g.schedule = schedule;
  for (const auto& v : views) {
    g.m.emplace_back (v.size, Scalar (0));
    g.v.emplace_back (v.size, Scalar (0));
  }
  groups_.push_back (std::move (g));
  return static_cast<int> (groups_.size ()) - 1;
}

template <typename Scalar>
double
Adam<Scalar>::currentLr (int i) const
{
  return groups_.at (i).lr * groups_.at (i).schedule.factor (step_ + 1);
}

template <typename Scalar>
void
Adam<Scalar>::step ()
{
  ++step_;
  const double b1 = config_.beta1, b2 = config_.beta2;
  const double c1 = 1.0 - std::pow (b1, double (step_)), c2 = 1.0 - std::pow (b2, double (step_));
  for (auto& g : groups_) {
    const Scalar lr = Scalar (g.lr * g.schedule.factor (step_));
    const Scalar eps = Scalar (g.eps);
    for (std::size_t k = 0; k < g.views.size (); ++k) {
      const ParamView<Scalar>& v = g.views[k];
      const Scalar wd = v.is_weight_matrix ? Scalar (g.weight_decay) : Scalar (0);
      Scalar* m = g.m[k].data ();
      Scalar* s = g.v[k].data ();
      const std::ptrdiff_t n = static_cast<std::ptrdiff_t> (v.size);
      const Scalar sb1 = Scalar (b1), sb2 = Scalar (b2), ic1 = Scalar (1.0 / c1), ic2 = Scalar (1.0 / c2);
#pragma omp parallel for schedule(static) if (n > 65536)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        const Scalar gr = v.grads[i] + wd * v.params[i];
        m[i] = sb1 * m[i] + (Scalar (1) - sb1) * gr;
        s[i] = sb2 * s[i] + (Scalar (1) - sb2) * gr * gr;
        v.params[i] -= lr * (m[i] * ic1) / (std::sqrt (s[i] * ic2) + eps);
      }
    }
  }
}

template <typename Scalar>
void
Adam<Scalar>::zeroGrad ()
{
  for (auto& g : groups_)
    for (auto& v : g.views)
      std::fill (v.grads, v.grads + v.size, Scalar (0));
}

namespace
{
constexpr std::uint32_t kAdamMagic = 0x4d414441; // "ADAM"
constexpr std::uint32_t kAdamVersion = 1;
} // namespace

template <typename Scalar>
void
Adam<Scalar>::save (std::ostream& os) const
{
  bin::writeU32 (os, kAdamMagic);
  bin::writeU32 (os, kAdamVersion);
  bin::writeU32 (os, sizeof (Scalar));
  bin::writeU64 (os, static_cast<std::uint64_t> (step_));
  bin::writeU64 (os, groups_.size ());
  for (const auto& g : groups_) {
    bin::writeString (os, g.name);
    bin::writeU64 (os, g.views.size ());
    for (std::size_t k = 0; k < g.views.size (); ++k) {
      bin::writeU64 (os, g.views[k].size);
      for (const auto* vec : {&g.m[k], &g.v[k]}) {
        if (sizeof (Scalar) == 4)
          bin::writeFloats (os, reinterpret_cast<const float*> (vec->data ()), vec->size ());
        else
          bin::writeDoubles (os, reinterpret_cast<const double*> (vec->data ()), vec->size ());
      }
    }
  }
}

template <typename Scalar>
void
Adam<Scalar>::load (std::istream& is, const std::string& source)
{
  require (bin::readU32 (is, source) == kAdamMagic, source, "not an optimizer state (bad magic)");
  const std::uint32_t ver = bin::readU32 (is, source);
  require (ver == kAdamVersion, source, "unsupported optimizer state version " + std::to_string (ver));
  require (bin::readU32 (is, source) == sizeof (Scalar), source, "optimizer state has another scalar type");
  const std::int64_t step = static_cast<std::int64_t> (bin::readU64 (is, source));
  require (bin::readU64 (is, source) == groups_.size (), source, "optimizer state has a different number of groups");
  for (auto& g : groups_) {
    require (bin::readString (is, source, 4096) == g.name, source, "optimizer group name mismatch (" + g.name + ")");
    require (bin::readU64 (is, source) == g.views.size (), source, "optimizer group " + g.name + " layout mismatch");
    for (std::size_t k = 0; k < g.views.size (); ++k) {
      require (bin::readU64 (is, source) == g.views[k].size, source, "optimizer group " + g.name + " size mismatch");
      for (auto* vec : {&g.m[k], &g.v[k]}) {
        if (sizeof (Scalar) == 4)
          bin::readFloats (is, reinterpret_cast<float*> (vec->data ()), vec->size (), source);
        else
          bin::readDoubles (is, reinterpret_cast<double*> (vec->data ()), vec->size (), source);
      }
    }
  }
  step_ = step;
}

template class Adam<float>;
template class Adam<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
