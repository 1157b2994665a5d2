#include <pcl/spnerf/pipeline/segment_pipeline.h>

#include "pipeline_internal.h"
#include "readouts.h"
#include "stages.h"

#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/progress.h>
#include <pcl/spnerf/common/resources.h>
#include <pcl/spnerf/pipeline/methods.h>

#include <filesystem>
#include <optional>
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
/** The run's identity in the report (before anything is computed). */
void
reportHeader (const RunSpec& spec, RunReport& r)
{
  r.method = spec.run.method;
  r.recipe = method (spec.run.method).recipe;
  r.ablation = spec.run.ablation;
  r.seed = spec.run.seed;
  r.config = spec.config;
  r.demo = spec.run.demo;
  if (spec.run.demo)
    r.demo_scene = demoSceneJson (spec.demo.sceneConfig (spec.run.seed));
  r.warnings = spec.warnings ();
}

/** labels.txt, the PLYs, renders/ and the reports, with the effective configuration. */
void
writeResults (Job& job, const Inputs& in, const Features& feats, const Superpoints& sp, const Trained* trained,
              const ReadoutResult& labels, Clock::time_point t_all)
{
  static const nlohmann::json no_curve = nlohmann::json::array ();
  OutputContext ctx{job.spec,
                    job.folder,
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
  RunReport& report = job.report;
  {
    const StageTimer timer (job, "outputs");
    writeOutputs (ctx, report, job.log);
  }
  // Every key with the value this run used (the training's as trained: the recipe's and the
  // feature dimension's settings applied).
  report.effective_config = job.spec.toJson ();
  if (report.train)
    report.effective_config["train"] = report.train->config;
  report.seconds_total = since (t_all);
  report.peak_memory_mib = peakMemoryMiB ();
  writeReports (job.folder, report);
  job.log << "done in " << ProgressBar::formatDuration (since (t_all)) << ", peak memory " << int (peakMemoryMiB ())
          << " MiB; outputs in " << job.run ().out << "\n";
}
} // namespace

SegmentResult
runSegmentation (const RunSpec& spec, std::ostream& log)
{
  const RunOptions& o = spec.run;
  require (!o.scene_dir.empty () || o.demo, "SCENE_DIR", "give the scene folder (or --demo OUT_DIR)");
  require (!o.out.empty (), o.demo ? "--demo" : "--out", "an output folder is required");
  const MethodSpec& m = method (o.method);
  const TrainingRecipe& recipe = trainingRecipe (m.recipe);
  const Ablation ablation = parseAblation (o.ablation);
  checkAblation (m, ablation);
  for (const std::string& w : spec.warnings ())
    log << "warning: " << w << "\n";
  const auto t_all = Clock::now ();
  DirectoryLock lock (o.out);
  removeStaleTemporaries (o.out, log);
  if (o.demo) // generated while the folder is locked, so two runs never write it at once
    ensureDemoScene (o.scene_dir, spec.demo.sceneConfig (o.seed), log);
  SegmentResult result;
  if (o.scene_only)
    return result;
  fs::create_directories (fs::path (o.out) / RunFolder::kCache);
  Job job{spec, RunFolder (o.out), Manifest ((fs::path (o.out) / RunFolder::kManifest).string ()), RunReport (), log};
  reportHeader (spec, job.report);

  // The composition: SupervoxelGraphCut -> LanguageFieldEstimator -> LanguageField ->
  // AffinityMerger (or a baseline); each stage skipped when its key and outputs are there.
  const Inputs in = loadInputs (job);
  const Superpoints sp = superpointStage (job, in); // SupervoxelGraphCut
  const Features feats = featureStage (job, in);    // image features, text embeddings
  result.class_names = in.class_names;
  if (!o.estimate_memory.empty ()) { // --estimate-memory: the run's estimate, nothing trained
    const MemoryEstimate e = runMemoryEstimate (spec, in, feats, trainerConfig (spec, feats.extractor->dim ()));
    job.report.memory_estimate_mib = e.total ();
    job.report.memory_estimate_parts_mib = e.parts ();
    result.report = std::move (job.report);
    return result;
  }
  std::optional<Trained> trained; // LanguageFieldEstimator -> LanguageField
  if (recipe.trains)
    trained = trainStage (job, in, feats, sp);
  if (trained)
    fidelityStage (job, in, feats, *trained);
  ReadoutResult labels;
  {
    const StageTimer timer (job, "merge"); // the method's readout: AffinityMerger or a baseline
    const auto t0 = Clock::now ();
    labels = m.labels ({job, m, ablation, in, feats, sp, trained ? &*trained : nullptr});
    if (m.name != "spnerf")
      job.log << "[" << m.name << "] labels in " << ProgressBar::formatDuration (since (t0)) << "\n";
  }
  job.report.readout = ReadoutReport{labels.params_name, labels.params};
  evaluate (job, in, labels.labels);
  writeResults (job, in, feats, sp, trained ? &*trained : nullptr, labels, t_all);
  result.labels = labels.labels;
  result.report = std::move (job.report);
  return result;
}

std::map<std::string, std::string>
stageKeys (const RunSpec& spec, std::ostream& log)
{
  const Inputs in = readInputs (spec, log);
  const Features feats = makeFeatures (spec, in, log);
  std::map<std::string, std::string> keys;
  keys["superpoints"] = superpointInputs (spec, in).key ();
  if (trainingRecipe (method (spec.run.method).recipe).trains) {
    keys["train"] = trainInputs (spec, in, feats, keys["superpoints"]).key ();
    if (spec.run.method == "spnerf")
      keys["embeddings"] = embeddingInputs (spec, keys["superpoints"], keys["train"]).key ();
  }
  return keys;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
