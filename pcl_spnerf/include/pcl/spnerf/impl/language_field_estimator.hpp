#pragma once

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/hash_key.h>
#include <pcl/spnerf/language_field_estimator.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>

namespace pcl
{
namespace spnerf
{
template <typename PointT>
nlohmann::json
LanguageFieldEstimator<PointT>::curveToJson (const std::vector<CurvePoint>& curve)
{
  nlohmann::json a = nlohmann::json::array ();
  for (const CurvePoint& c : curve)
    a.push_back ({{"step", c.step},
                  {"stage", c.stage},
                  {"loss_rgb", c.loss_rgb},
                  {"psnr", c.psnr},
                  {"loss_language", c.loss_language},
                  {"loss_consistency", c.loss_consistency},
                  {"loss_density", c.loss_density}});
  return a;
}

template <typename PointT>
void
LanguageFieldEstimator<PointT>::trainingPoints (std::vector<Eigen::Vector3f>& pts, std::vector<int>& labels) const
{
  const std::size_t n = input_->size ();
  std::vector<int> map (n, -1);
  pts.clear ();
  for (int i : *indices_) {
    const auto p = (*input_)[i].getVector3fMap ();
    if (!p.allFinite ())
      continue;
    map[i] = int (pts.size ());
    pts.push_back (p);
  }
  if (pts.empty ())
    throw InputError ("LanguageFieldEstimator", "the input cloud has no finite points");
  labels.assign (pts.size (), -1);
  for (std::size_t s = 0; s < superpoints_.size (); ++s)
    for (int i : superpoints_[s].indices) {
      if (i < 0 || std::size_t (i) >= n)
        throw InputError ("LanguageFieldEstimator", "superpoint " + std::to_string (s) + " has point index " +
                                                        std::to_string (i) + " outside the cloud");
      if (map[i] >= 0)
        labels[map[i]] = int (s);
    }
}

template <typename PointT>
std::string
LanguageFieldEstimator<PointT>::getCheckpointKey ()
{
  if (!extractor_)
    throw InputError ("LanguageFieldEstimator", "no feature extractor");
  std::string inputs = input_identity_;
  if (inputs.empty ()) {
    if (!initCompute ())
      throw InputError ("LanguageFieldEstimator", "no input cloud");
    std::vector<Eigen::Vector3f> pts;
    std::vector<int> labels;
    trainingPoints (pts, labels);
    deinitCompute ();
    inputs = language::describeTrainingInputs (pts, labels, images_);
  }
  return hashKey (inputs + "|" + extractor_->identity () + "|" + config_.toJson ().dump ());
}

template <typename PointT>
void
LanguageFieldEstimator<PointT>::removeCheckpoint () const
{
  if (checkpoint_.empty ())
    return;
  std::remove (checkpoint_.c_str ());
  std::remove ((checkpoint_ + ".json").c_str ());
}

template <typename PointT>
void
LanguageFieldEstimator<PointT>::compute (LanguageField& field)
{
  using json = nlohmann::json;
  using Clock = std::chrono::steady_clock;
  if (!initCompute ())
    throw InputError ("LanguageFieldEstimator", "no input cloud");
  if (images_.empty ())
    throw InputError ("LanguageFieldEstimator", "no posed images");
  if (!extractor_)
    throw InputError ("LanguageFieldEstimator", "no feature extractor");
  // The cloud points the estimator uses (indices honoured), and a superpoint label for each.
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> labels;
  trainingPoints (pts, labels);
  const std::string key =
      hashKey ((input_identity_.empty () ? language::describeTrainingInputs (pts, labels, images_) : input_identity_) +
               "|" + extractor_->identity () + "|" + config_.toJson ().dump ());

  curve_.clear ();
  stage_stats_ = {};
  checkpoint_state_ = CheckpointState::None;
  resumed_from_ = 0;
  heldout_psnr_ = std::numeric_limits<double>::quiet_NaN ();

  const auto tf0 = Clock::now ();
  language::LanguageTrainer trainer (images_, pts, labels, extractor_, config_);
  feature_seconds_ = std::chrono::duration<double> (Clock::now () - tf0).count ();

  const std::string side = checkpoint_ + ".json";
  if (resume_ && !checkpoint_.empty () && isRegularFile (checkpoint_)) {
    checkpoint_state_ = CheckpointState::Mismatched;
    json s;
    try {
      s = json::parse (readFile (side, 1 << 26));
      if (!s.is_object () || !s.contains ("key") || s["key"] != key)
        s = json ();
    }
    catch (const std::exception&) { // no, or a damaged, side file: not this run's checkpoint
      s = json ();
    }
    if (!s.is_null ()) {
      trainer.loadCheckpoint (checkpoint_);
      // Entries up to the side file's step (a kill between the two writes leaves the side file
      // one checkpoint behind: the state is still this run's, the curve misses those steps).
      if (s.contains ("curve") && s["curve"].is_array ())
        for (const json& e : s["curve"])
          curve_.push_back ({e.value ("step", std::int64_t (0)), e.value ("stage", 0), e.value ("loss_rgb", 0.0),
                             e.value ("psnr", 0.0), e.value ("loss_language", 0.0), e.value ("loss_consistency", 0.0),
                             e.value ("loss_density", 0.0)});
      checkpoint_state_ = CheckpointState::Resumed;
      resumed_from_ = trainer.stepCount ();
    }
  }

  const std::int64_t steps = std::int64_t (config_.steps);
  const std::int64_t every = std::max<std::int64_t> (1, steps / 200);
  CurvePoint acc;
  double acc_n = 0;
  trainer.train ([&] (const language::LanguageTrainStats& s) {
    if (s.stage >= 1 && s.stage <= 3) {
      stage_stats_[std::size_t (s.stage - 1)].seconds += s.seconds;
      ++stage_stats_[std::size_t (s.stage - 1)].steps;
    }
    acc.loss_rgb += s.loss_rgb;
    acc.psnr += s.psnr;
    acc.loss_language += s.loss_language;
    acc.loss_consistency += s.loss_consistency;
    acc.loss_density += s.loss_density;
    ++acc_n;
    if (s.step % every == 0 || s.step == steps) {
      curve_.push_back ({s.step, s.stage, acc.loss_rgb / acc_n, acc.psnr / acc_n, acc.loss_language / acc_n,
                         acc.loss_consistency / acc_n, acc.loss_density / acc_n});
      acc = CurvePoint ();
      acc_n = 0;
    }
    if (checkpoint_every_ > 0 && !checkpoint_.empty () && s.step % checkpoint_every_ == 0 && s.step < steps) {
      trainer.saveCheckpoint (checkpoint_);
      writeTextFileAtomic (side,
                           json ({{"key", key}, {"step", s.step}, {"curve", curveToJson (curve_)}}).dump () + "\n");
    }
    return progress_ ? progress_ (s) : true;
  });
  query_scales_ = trainer.queryScales ();
  field = trainer.result ();
  if (!heldout_.empty ())
    heldout_psnr_ = trainer.radianceTrainer ().evaluatePsnr (heldout_);
  deinitCompute ();
}

} // namespace spnerf
} // namespace pcl

/** \brief Instantiates LanguageFieldEstimator<T> (src/language/language_field_estimator.cpp
  * expands it over PCL_SPNERF_POINT_TYPES). */
#define PCL_INSTANTIATE_LanguageFieldEstimator(T) template class pcl::spnerf::LanguageFieldEstimator<T>;
