// Stage 4: labels from the superpoints and the trained field (AffinityMerger, paper §3.3) or from
// a baseline (doc/baselines.md); the evaluation against the ground truth.
#include "pipeline_internal.h"
#include "stages.h"

#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/merging/baselines.h>
#include <pcl/spnerf/pipeline/progress.h>

#include <algorithm>
#include <optional>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

Labels
mergeStage (Job& job, const Inputs& in, const Features& feats, const Superpoints& sp, const Trained& trained)
{
  const int samples = job.config.merge.samples_per_superpoint;
  const merging::MergeParams mp = job.config.merge.toParams (!job.options.ablation.no_affinity);
  AffinityMerger<PointT> merger;
  merger.setInputCloud (in.pcl_cloud);
  merger.setSuperpoints (sp.clusters);
  merger.setEmbeddingFunction (trained.field.embedFunction ());
  merger.setSamplesPerSuperpoint (samples);
  merger.setScales (trained.query_scales);
  merger.setParams (mp);
  merger.setQueries (feats.text.classes);
  merger.setNegatives (feats.text.negatives);

  // The superpoint embeddings (the field queried at N_p samples per superpoint): cached.
  Stage<merging::SuperpointEmbeddings> embeddings;
  embeddings.name = "embeddings";
  embeddings.inputs.upstream = {{"superpoints", sp.key}, {"train", trained.key}};
  embeddings.inputs.settings = {{"samples_per_superpoint", samples}, {"query_scales", trained.query_scales}};
  embeddings.outputs = {job.path (OutputLayout::kEmbeddings)};
  embeddings.load = [&] (const json&) -> std::optional<merging::SuperpointEmbeddings> {
    return merging::SuperpointEmbeddings::load (job.path (OutputLayout::kEmbeddings));
  };
  embeddings.run = [&] (json&) {
    merger.computeEmbeddings ();
    merging::SuperpointEmbeddings e = merger.getEmbeddings ();
    e.save (job.path (OutputLayout::kEmbeddings));
    return e;
  };
  merger.setEmbeddings (runStage (job, embeddings));

  const auto t0 = Clock::now ();
  Labels out;
  merger.segment (out.labels);
  const Eigen::MatrixXf& scaled = merger.getScaledRelevancy ();
  out.relevancy = Eigen::MatrixXf::Zero (Eigen::Index (in.cloud.size ()), scaled.cols ());
  for (std::size_t i = 0; i < in.cloud.size (); ++i)
    if (sp.labels[i] >= 0 && sp.labels[i] < scaled.rows ())
      out.relevancy.row (Eigen::Index (i)) = scaled.row (sp.labels[i]);
  job.report["merge_params"] = {
      {"samples_per_superpoint", samples},
      {"affinity", mp.use_affinity},
      {"affinity_count", mp.affinity_count},
      {"affinity_weight", mp.affinity_weight},
      {"affinity_scaling", mp.scaling == merging::AffinityScaling::Weighted ? "weighted" : "paper"},
      {"temperature", mp.temperature},
      {"scale_selection", mp.scale_selection == merging::ScaleSelection::Mean ? "mean" : "best"},
      {"query_scales", trained.query_scales}};
  if (mp.use_affinity && mp.scaling == merging::AffinityScaling::Paper && mp.affinity_weight != 1.f)
    job.log << "note: merge.affinity_weight multiplies every class alike in the paper's scaling and changes no label; "
               "merge.affinity_scaling \"weighted\" makes it set how strongly affinity re-ranks\n";
  job.log << "[merge] " << sp.clusters.size () << " superpoints x " << in.class_names.size () << " classes ("
          << (mp.use_affinity ? "with" : "without") << " affinity) in " << ProgressBar::formatDuration (since (t0))
          << "\n";
  job.report["stages"]["merge"] = {{"seconds", since (t0)}};
  return out;
}

Labels
baselineStage (Job& job, const Inputs& in, const Features& feats, const Superpoints& sp, const Trained* trained)
{
  const auto t0 = Clock::now ();
  static const std::vector<float> no_scales;
  BaselineInputs bi{in.cloud.positions,
                    in.scene.images,
                    feats.extractor.get (),
                    trained ? &trained->field : nullptr,
                    trained ? trained->query_scales : no_scales,
                    feats.text.classes,
                    feats.text.negatives,
                    job.config.baseline,
                    &sp.labels,
                    job.config.merge};
  const BaselineOutput bo = runBaseline (job.options.method, bi, job.log);
  Labels out{bo.labels, bo.relevancy};
  job.report["baseline_params"] = bo.params;
  job.log << "[" << methodName (job.options.method) << "] labels in " << ProgressBar::formatDuration (since (t0))
          << "\n";
  job.report["stages"]["merge"] = {{"seconds", since (t0)}};
  return out;
}

void
evaluate (Job& job, const Inputs& in, const Labels& labels)
{
  if (in.gt.empty ())
    return;
  eval::ConfusionMatrix cm (int (in.class_names.size ()));
  std::vector<int> ignore = {-1};
  for (int g : in.gt)
    if ((g < 0 || g >= int (in.class_names.size ())) && std::find (ignore.begin (), ignore.end (), g) == ignore.end ())
      ignore.push_back (g);
  cm.setIgnoreLabels (ignore);
  // Points without a prediction (−1) count as wrong, as in OpenNeRF's protocol.
  const std::vector<int> pred = merging::baselines::labelsForEvaluation (
      labels.labels, in.gt, int (in.class_names.size ()), merging::baselines::Unlabelled::AsWrong);
  cm.add (in.gt, pred, in.gt_source);
  const eval::Metrics met = eval::computeMetrics (cm, eval::Protocol::OpenNeRF);
  json metrics = metricsToJson (met, in.class_names);
  metrics["confusion"] = confusionToJson (cm); // pooled over scenes by pcl_spnerf_batch report
  job.report["metrics"] = metrics;
  job.log << formatMetricsTable (met, in.class_names, job.options.features == "simulated");
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
