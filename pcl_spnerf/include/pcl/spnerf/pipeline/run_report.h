/*
 * pcl_spnerf — what a run of pcl_spnerf_segment reports, typed: one struct per stage's results,
 * filled by the stages and written once at the end (report.json, report.md; the key names are in
 * src/pipeline/run_report.cpp, beside their reader RunSummary). A new figure of a stage is a
 * member of its struct and a line in toJson / toMarkdown.
 */
#pragma once

#include <pcl/spnerf/eval/metrics.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** \brief One stage's time (report.json stages.<name>). */
struct StageRecord
{
  double seconds = 0;
  std::optional<bool> skipped; ///< cached stages: found up to date and loaded
  std::string key;             ///< cached stages: the key of what it read
  /** Peak resident memory of the process when the stage ended (VmHWM, MiB): the run's peak up
    * to and including this stage, so the first stage whose figure jumps is the one that set it. */
  double peak_memory_mib = 0;
};

/** \brief The scene as loaded. */
struct InputsReport
{
  std::string scene, format, cloud;
  std::size_t points = 0, frames = 0;
  std::optional<std::size_t> heldout_views; ///< --holdout-every
  std::vector<std::string> classes;
};

/** \brief The superpoints. */
struct SuperpointsReport
{
  std::size_t count = 0;
  int max_segment_size = 0; ///< the cap the graph cut applied (points; 0 = none)
};

/** \brief The image features. */
struct FeaturesReport
{
  std::string name;     ///< the extractor ("simulated", "naclip", ...)
  std::string identity; ///< FeatureExtractor::identity ()
  bool simulated = false;
  std::string simulated_preset;
  nlohmann::json simulated_params; ///< null unless simulated
};

/** \brief The training of the language field. */
struct TrainReport
{
  std::string recipe;
  nlohmann::json config; ///< the trainer configuration as trained (report.json train_config)
  std::int64_t steps = 0;
  std::optional<std::int64_t> steps_this_run, resumed_from; ///< when it trained in this run
  std::optional<double> feature_seconds;
  nlohmann::json per_stage =
      nlohmann::json::object (); ///< {rgb|language|consistency_density: {steps, seconds_per_step}}
  std::optional<double> memory_estimate_mib;
  std::optional<double> heldout_psnr; ///< --holdout-every: the radiance field on the held-out views (dB)
  std::vector<float> query_scales;
};

/** \brief How the labels came out (the method's readout). */
struct ReadoutReport
{
  std::string params_name; ///< "merge_params" (SPNeRF's merging) or "baseline_params"
  nlohmann::json params;   ///< the parameters used
};

/** \brief The evaluation against the ground truth (OpenNeRF's protocol). */
struct EvaluationReport
{
  eval::Metrics metrics;
  std::optional<eval::ConfusionMatrix> confusion; ///< points without a prediction as "no feature"
};

/** \brief Everything report.json and report.md hold. */
struct RunReport
{
  std::string method, recipe, ablation;
  std::uint64_t seed = 0;
  bool demo = false;
  nlohmann::json config = nlohmann::json::object (); ///< the stage sections as given
  nlohmann::json demo_scene;                         ///< the demo scene's parameters (null otherwise)
  nlohmann::json effective_config;                   ///< every key as used (train: as trained)
  std::vector<std::string> warnings;                 ///< keys that do nothing in this run (RunSpec::warnings)
  std::vector<std::string> notes;
  InputsReport inputs;
  std::map<std::string, StageRecord> stages;
  std::optional<SuperpointsReport> superpoints;
  std::optional<FeaturesReport> features;
  std::optional<double> memory_estimate_mib; ///< --estimate-memory, or the training's check: the sum of the parts
  using MemoryParts = std::map<std::string, double>;
  MemoryParts memory_estimate_parts_mib; ///< its parts ("training", "renders")
  std::optional<TrainReport> train;
  nlohmann::json fidelity; ///< the field against its 2D features (merging::Fidelity::toJson; null without a field)
  std::optional<ReadoutReport> readout;
  std::optional<EvaluationReport> evaluation;
  std::vector<std::string> outputs;
  nlohmann::json renders = nlohmann::json::object (); ///< {caption: path relative to the run folder}
  double seconds_total = 0, peak_memory_mib = 0;

  nlohmann::json toJson () const;
  std::string toMarkdown () const;
};

/** \brief What the readers of a finished run use of its report.json (RunFolder::summary). */
struct RunSummary
{
  std::string method, features;
  bool simulated = false;
  std::vector<std::string> classes;
  double seconds_total = 0, peak_memory_mib = 0;
  std::optional<float> merge_temperature;           ///< SPNeRF's merging: τ
  std::optional<std::string> merge_scale_selection; ///< "best" | "mean"
  std::optional<bool> merge_calibrated;             ///< merge.calibrated (the shared component removed)
  std::optional<eval::ConfusionMatrix> confusion;   ///< with ground truth: metrics.confusion
};

/** \brief Reads a report.json's summary; InputError naming source for a malformed one. */
RunSummary
readRunSummary (const nlohmann::json& report, const std::string& source);

/** \brief The metrics as report.json holds them (also the pooled ones of pcl_spnerf_batch). */
nlohmann::json
metricsToJson (const eval::Metrics& m, const std::vector<std::string>& names);
/** \brief A confusion matrix as report.json holds it: {num_classes, counts (row-major, rows =
  * ground truth), no_feature, ignored}. */
nlohmann::json
confusionToJson (const eval::ConfusionMatrix& cm);
/** \brief Reads what confusionToJson wrote; InputError naming source when it is malformed. */
eval::ConfusionMatrix
confusionFromJson (const nlohmann::json& j, const std::string& source);
/** \brief The per-class table printed at the end of a run. */
std::string
formatMetricsTable (const eval::Metrics& m, const std::vector<std::string>& names, bool simulated);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
