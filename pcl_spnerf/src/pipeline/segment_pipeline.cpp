#include <pcl/spnerf/pipeline/segment_pipeline.h>

#include "pipeline_internal.h"
#include "readouts.h"
#include "stages.h"

#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/resources.h>
#include <pcl/spnerf/pipeline/progress.h>

#include <filesystem>
#include <ostream>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
namespace
{
/** The run's identity in report.json (before anything is computed). */
nlohmann::json
reportHeader (const SegmentOptions& o)
{
  nlohmann::json report;
  report["tool"] = "pcl_spnerf_segment";
  report["scene"] = o.scene_dir;
  report["format"] = io::toString (o.format);
  report["method"] = o.method;
  report["recipe"] = method (o.method).recipe;
  report["ablation"] = ablationName (o.ablation);
  report["features"] = o.features;
  report["seed"] = o.seed;
  report["config"] = o.config;
  report["simulated"] = o.features == "simulated";
  report["demo"] = o.demo;
  if (!o.demo_scene.is_null ())
    report["demo_scene"] = o.demo_scene;
  return report;
}

/** labels.txt, the PLYs, renders/ and the reports, with the effective configuration. */
void
writeResults (Job& job, const Inputs& in, const Features& feats, const Superpoints& sp, const Trained* trained,
              const ReadoutResult& labels, Clock::time_point t_all)
{
  static const nlohmann::json no_curve = nlohmann::json::array ();
  const auto t0 = Clock::now ();
  OutputContext ctx{job.options,
                    job.config,
                    in.cloud,
                    in.class_names,
                    in.gt,
                    sp.labels,
                    labels.labels,
                    feats.text,
                    trained ? &trained->field : nullptr,
                    &in.scene.images,
                    trained ? trained->curve : no_curve,
                    labels.relevancy};
  nlohmann::json& report = job.report;
  writeOutputs (ctx, report, job.log);
  report["stages"]["outputs"] = {{"seconds", since (t0)}};
  // Every key with the value this run used (the training's as trained: the recipe's and the
  // feature dimension's settings applied).
  report["effective_config"] = job.config.toJson ();
  if (report.contains ("train_config"))
    report["effective_config"]["train"] = report["train_config"];
  report["seconds_total"] = since (t_all);
  report["peak_memory_mib"] = peakMemoryMiB ();
  writeReports (ctx, report);
  job.log << "done in " << ProgressBar::formatDuration (since (t_all)) << ", peak memory " << int (peakMemoryMiB ())
          << " MiB; outputs in " << job.options.out_dir << "\n";
}
} // namespace

SegmentResult
runSegmentation (const SegmentOptions& o, std::ostream& log)
{
  require (!o.out_dir.empty (), "--out", "an output folder is required");
  const MethodSpec& m = method (o.method);
  const TrainingRecipe& recipe = trainingRecipe (m.recipe);
  checkAblation (m, o.ablation);
  // Parsed once, strictly: a bad config fails before anything is written.
  const SegmentConfig cfg =
      SegmentConfig::fromJson (o.config, o.config_source.empty () ? "config" : o.config_source, o.seed);
  const auto t_all = Clock::now ();
  DirectoryLock lock (o.out_dir);
  removeStaleTemporaries (o.out_dir, log);
  if (o.prepare)
    o.prepare ();
  fs::create_directories (fs::path (o.out_dir) / "cache");
  Job job{o, cfg, Manifest ((fs::path (o.out_dir) / OutputLayout::kManifest).string ()), reportHeader (o), log};

  // The composition: SupervoxelGraphCut -> LanguageFieldEstimator -> LanguageField ->
  // AffinityMerger (or a baseline); each stage skipped when its key and outputs are there.
  const Inputs in = loadInputs (job);
  const Superpoints sp = superpointStage (job, in); // SupervoxelGraphCut
  const Features feats = featureStage (job, in);    // image features, text embeddings
  SegmentResult result;
  result.class_names = in.class_names;
  if (o.estimate_only) { // pcl_spnerf_segment --estimate-memory: the training's estimate, nothing trained
    job.report["memory_estimate_mib"] = trainingMemoryMiB (in, feats, trainerConfig (job, feats.extractor->dim ()));
    result.report = job.report;
    return result;
  }
  std::optional<Trained> trained; // LanguageFieldEstimator -> LanguageField
  if (recipe.trains)
    trained = trainStage (job, in, feats, sp);
  const auto t_labels = Clock::now (); // the method's readout: AffinityMerger or a baseline
  const ReadoutResult labels = m.labels ({job, m, o.ablation, in, feats, sp, trained ? &*trained : nullptr});
  job.report[labels.params_name] = labels.params;
  job.report["stages"]["merge"] = {{"seconds", since (t_labels)}};
  if (m.name != "spnerf")
    job.log << "[" << m.name << "] labels in " << ProgressBar::formatDuration (since (t_labels)) << "\n";
  evaluate (job, in, labels.labels);
  writeResults (job, in, feats, sp, trained ? &*trained : nullptr, labels, t_all);
  result.labels = labels.labels;
  result.report = job.report;
  return result;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
