// Stage 3: the language field (LanguageFieldEstimator) → field.bin, resumable from its checkpoint.
#include "stages.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/resources.h>
#include <pcl/spnerf/language_field_estimator.h>
#include <pcl/spnerf/common/progress.h>

#include <algorithm>
#include <cstdio>
#include <optional>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

language::LanguageTrainerConfig
trainerConfig (const RunSpec& spec, int dim)
{
  const RunOptions& o = spec.run;
  language::LanguageTrainerConfig c = spec.train;
  if (!spec.isSet ("train.language.out_dim"))
    c.language.out_dim = dim;
  require (c.language.out_dim == dim, "config train.language.out_dim",
           "must equal the feature dimension " + std::to_string (dim));
  if (!spec.isSet ("train.seed"))
    c.seed = o.seed;
  if (parseAblation (o.ablation).no_consistency)
    c.use_consistency = false;
  trainingRecipe (method (o.method).recipe).apply (c, spec.given); // LERF's forces its keys (doc/baselines.md)
  if (o.feature_views > 0)
    c.feature_views = o.feature_views;
  return c;
}

StageInputs
trainInputs (const RunSpec& spec, const Inputs& in, const Features& feats, const std::string& superpoints_key)
{
  StageInputs s;
  s.upstream = {{"superpoints", superpoints_key}};
  s.settings = {{"train", trainerConfig (spec, feats.extractor->dim ()).toJson ()},
                {"features", feats.extractor->identity ()}};
  s.files = {in.cloud_path};
  addFrames (s, "frames", in.scene.images);
  addFrames (s, "heldout", in.heldout);
  return s;
}

namespace
{
using Estimator = LanguageFieldEstimator<PointT>;

/** The memory check before the feature maps of every frame are loaded: the whole run's estimate
  * (the training and, unless --no-renders, the pictures after it). */
void
checkMemory (Job& job, const Inputs& in, const Features& feats, const language::LanguageTrainerConfig& tc,
             double& estimate)
{
  const RunOptions& o = job.run ();
  const MemoryEstimate e = runMemoryEstimate (job.spec, in, feats, tc);
  estimate = e.total ();
  const double avail = availableMemoryMiB ();
  const double limit = o.max_memory > 0 ? o.max_memory : avail;
  job.report.memory_estimate_mib = estimate;
  job.report.memory_estimate_parts_mib = e.parts ();
  if (limit > 0 && estimate > limit)
    throw InputError (
        o.scene_dir, "the run needs about " + std::to_string (int (estimate)) + " MiB (training " +
                         std::to_string (int (e.training_mib)) + " with " + std::to_string (in.scene.images.size ()) +
                         " frames of features, pictures " + std::to_string (int (e.renders_mib)) + "), more than " +
                         (o.max_memory > 0 ? "--max-memory " : "the available ") + std::to_string (int (limit)) +
                         " MiB; use fewer frames (--stride / --max-frames)" + (o.no_renders ? "" : " or --no-renders"));
}

/** Trains with the estimator: a progress bar, the checkpoint's fate in the log. */
Trained
train (Job& job, const Inputs& in, const Features& feats, Estimator& est, json& entry)
{
  const RunOptions& o = job.run ();
  std::ostream& log = job.log;
  const language::LanguageTrainerConfig& tc = est.getConfig ();
  double estimate = 0;
  checkMemory (job, in, feats, tc, estimate);
  const std::string& recipe = method (o.method).recipe;
  TrainReport& report = *job.report.train;
  log << "[train] " << in.scene.images.size () << " views, " << tc.steps << " steps, recipe " << recipe;
  if (recipe == "lerf")
    log << " (RGB + language from step 0, no consistency, no density)";
  else
    log << " (RGB to " << tc.language_start << ", + language to " << tc.consistency_start << ", then + consistency"
        << (tc.use_consistency ? "" : " [off: ablation]") << " and density)";
  log << "; features: " << feats.extractor->identity () << (feats.simulated ? "  [SIMULATED, not CLIP]" : "")
      << "; memory estimate " << int (estimate) << " MiB\n";

  const std::string ckpt = job.path ("cache/train_checkpoint.bin");
  est.setCheckpoint (ckpt, o.checkpoint_every);
  est.setResume (o.resume);
  if (!o.resume && isRegularFile (ckpt))
    log << "[train] a checkpoint exists; starting over (pass --resume to continue it)\n";
  std::optional<ProgressBar> bar;
  std::size_t shown = 0;
  double acc_sec = 0;
  std::int64_t acc_rays = 0;
  est.setProgressCallback ([&] (const language::LanguageTrainStats& s) {
    if (!bar) { // the features are ready and the checkpoint is resumed or not
      log << "[train] features of " << in.scene.images.size () << " views ready in "
          << ProgressBar::formatDuration (est.getFeatureSeconds ()) << "\n";
      if (est.getCheckpointState () == Estimator::CheckpointState::Resumed)
        log << "[train] resumed from " << ckpt << " at step " << est.getResumedFrom () << "\n";
      else if (est.getCheckpointState () == Estimator::CheckpointState::Mismatched)
        log << "[train] the checkpoint belongs to other inputs or settings; starting over\n";
      bar.emplace (log, "[train]", tc.steps, isTerminal (2));
      shown = est.getTrainingCurve ().size ();
    }
    acc_sec += s.seconds;
    acc_rays += s.rays;
    const auto& curve = est.getTrainingCurve ();
    if (curve.size () > shown) {
      const auto& c = curve.back ();
      char info[160];
      std::snprintf (info, sizeof info, "stage %d  psnr %.1f  lang %.3f  cons %.4f  %.0fk rays/s", c.stage, c.psnr,
                     c.loss_language, c.loss_consistency, acc_rays / std::max (acc_sec, 1e-9) / 1000.0);
      bar->update (s.step, info);
      shown = curve.size ();
      acc_sec = 0;
      acc_rays = 0;
    }
    return true;
  });
  Trained t;
  est.compute (t.field);
  if (bar)
    bar->finish ();
  t.query_scales = est.getQueryScales ();
  t.curve = Estimator::curveToJson (est.getTrainingCurve ());
  t.field.save (job.path (RunFolder::kField));
  entry["query_scales"] = t.query_scales;
  entry["curve"] = t.curve;
  entry["steps"] = tc.steps;
  if (!in.heldout.empty ()) { // the radiance field on views no stage trained on
    entry["heldout_psnr"] = est.getHeldoutPsnr ();
    report.heldout_psnr = est.getHeldoutPsnr ();
    log << "[train] held-out PSNR " << est.getHeldoutPsnr () << " dB over " << in.heldout.size () << " views\n";
  }
  report.feature_seconds = est.getFeatureSeconds ();
  report.steps = std::int64_t (tc.steps);
  report.steps_this_run = std::int64_t (tc.steps) - est.getResumedFrom ();
  report.resumed_from = est.getResumedFrom ();
  json per_step = json::object ();
  const char* stage_names[3] = {"rgb", "language", "consistency_density"};
  for (int k = 0; k < 3; ++k) {
    const auto& st = est.getStageStats ()[std::size_t (k)];
    if (st.steps > 0)
      per_step[stage_names[k]] = {{"steps", st.steps}, {"seconds_per_step", st.seconds / double (st.steps)}};
  }
  report.per_stage = per_step;
  return t;
}
} // namespace

Trained
trainStage (Job& job, const Inputs& in, const Features& feats, const Superpoints& sp)
{
  const language::LanguageTrainerConfig tc = trainerConfig (job.spec, feats.extractor->dim ());
  Estimator est;
  est.setInputCloud (in.pcl_cloud);
  est.setSuperpoints (sp.clusters);
  est.setPosedImages (in.scene.images);
  est.setHeldoutImages (in.heldout);
  est.setFeatureExtractor (feats.extractor);
  est.setConfig (tc);
  TrainReport& report = job.report.train.emplace ();
  report.recipe = method (job.run ().method).recipe;
  report.config = tc.toJson (); // the key covers it: a reused field was trained with it

  Stage<Trained> stage;
  stage.name = "train";
  stage.inputs = trainInputs (job.spec, in, feats, sp.key);
  est.setInputIdentity (stage.inputs.key ()); // the checkpoint belongs to these inputs
  stage.outputs = {job.path (RunFolder::kField)};
  stage.load = [&] (const json& e) -> std::optional<Trained> {
    Trained t;
    t.field = LanguageField::load (job.path (RunFolder::kField));
    t.query_scales = e.value ("query_scales", std::vector<float>{});
    t.curve = e.value ("curve", json::array ());
    job.log << "[train] up to date (" << t.field.info ().steps << " steps)\n";
    report.steps = t.field.info ().steps;
    if (e.contains ("heldout_psnr") && e["heldout_psnr"].is_number ())
      report.heldout_psnr = e["heldout_psnr"].get<double> ();
    return t;
  };
  stage.run = [&] (json& entry) { return train (job, in, feats, est, entry); };
  bool skipped = false;
  Trained t = runStage (job, stage, &skipped);
  t.key = stage.inputs.key ();
  report.query_scales = t.query_scales;
  if (!skipped) {
    job.manifest.erase ("train_checkpoint"); // the entry of older versions
    job.manifest.save ();
    est.removeCheckpoint ();
  }
  return t;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
