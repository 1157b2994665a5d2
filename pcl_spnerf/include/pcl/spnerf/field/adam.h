/*
 * pcl_spnerf — Adam optimizer with parameter groups, learning-rate schedules and L2 weight decay.
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Learning-rate multiplier as a function of the step count s (1-based):
  * constant: 1;  exponential: rate^(s / interval);  step: rate^floor(s / interval);
  * times a linear warm-up min(1, s / warmup_steps) when warmup_steps > 0. */
struct LrSchedule
{
  enum class Type
  {
    kConstant,
    kExponential,
    kStep
  };
  Type type = Type::kConstant;
  double rate = 1.0;         ///< decay factor per interval
  std::int64_t interval = 1; ///< steps per decay interval
  std::int64_t warmup_steps = 0;
  /** \brief > 0: the decay stops at this step and the factor is held from then on (nerfstudio's
    * ExponentialDecayScheduler clamps at its max_steps); 0: it goes on. */
  std::int64_t hold_after = 0;

  double factor (std::int64_t step) const;
  /** \brief {"type": "constant"|"exponential"|"step", "rate", "interval", "warmup_steps",
    * "hold_after"}. */
  static LrSchedule fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
};

/** \brief Adam hyper-parameters (defaults as instant-ngp: beta2 0.99, epsilon 1e-15). */
struct AdamConfig
{
  double beta1 = 0.9;
  double beta2 = 0.99;
  static AdamConfig fromJson (const nlohmann::json& j);
};

/** \brief Adam (Kingma & Ba) over named groups of parameter arrays. Per step s, for every scalar:
  *   g' = g + wd * p  (L2 decay, only on arrays flagged is_weight_matrix),
  *   m = b1 m + (1 - b1) g',  v = b2 v + (1 - b2) g'^2,
  *   p -= lr * schedule(s) * (m / (1 - b1^s)) / (sqrt(v / (1 - b2^s)) + eps).
  * Element-wise and order-free, so deterministic for any thread count. The moment state and the
  * step count are serializable (save / load) so training resumes bit-identically.
  */
template <typename Scalar>
class Adam
{
public:
  struct Group
  {
    std::string name;
    std::vector<ParamView<Scalar>> views;
    double lr = 1e-2;
    double weight_decay = 0.0;
    double eps = 1e-15;
    LrSchedule schedule;
    std::vector<std::vector<Scalar>> m, v; ///< one per view
  };

  explicit Adam (const AdamConfig& config = AdamConfig ()) : config_ (config) {}

  /** \brief Adds a group; returns its index. */
  int addGroup (const std::string& name, const std::vector<ParamView<Scalar>>& views, double lr,
                double weight_decay = 0.0, double eps = 1e-15, const LrSchedule& schedule = LrSchedule ());
  Group& group (int i) { return groups_.at (i); }
  int numGroups () const { return static_cast<int> (groups_.size ()); }
  std::int64_t stepCount () const { return step_; }
  /** \brief Learning rate of group i at the next step. */
  double currentLr (int i) const;

  /** \brief One update from the current gradients (does not clear them). */
  void step ();
  /** \brief Sets every gradient of every group to zero. */
  void zeroGrad ();

  /** \brief Binary state: magic, version, step, per group its name, sizes and moments. */
  void save (std::ostream& os) const;
  /** \brief Restores a state saved from an optimizer with the same groups (names and sizes);
    * throws InputError(source, ...) otherwise. */
  void load (std::istream& is, const std::string& source);

private:
  AdamConfig config_;
  std::vector<Group> groups_;
  std::int64_t step_ = 0;
};

extern template class Adam<float>;
extern template class Adam<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
