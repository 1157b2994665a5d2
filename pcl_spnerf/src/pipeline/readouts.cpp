// The readouts of the methods: SPNeRF's merging block and the baselines of doc/baselines.md.
#include "readouts.h"

#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/progress.h>
#include <pcl/spnerf/language/lerf_recipe.h>
#include <pcl/spnerf/merging/baselines.h>

#include <algorithm>
#include <optional>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

namespace
{
const std::string&
scalingName (merging::AffinityScaling s)
{
  static const std::string paper = "paper", weighted = "weighted";
  return s == merging::AffinityScaling::Weighted ? weighted : paper;
}

const LanguageField&
field (const ReadoutContext& ctx)
{
  require (ctx.trained != nullptr, ctx.method.name, "needs a trained field");
  return ctx.trained->field;
}

/** The baseline's labels as a readout result; points without evidence are counted in the log. */
ReadoutResult
result (const ReadoutContext& ctx, merging::baselines::BaselineResult r, json params)
{
  ReadoutResult out;
  out.labels = std::move (r.labels);
  out.relevancy = std::move (r.relevancy);
  const auto unseen = std::count (out.labels.begin (), out.labels.end (), -1);
  if (unseen > 0)
    ctx.job.log << "[" << ctx.method.name << "] " << unseen
                << " points got no evidence (label -1; wrong in the OpenNeRF protocol)\n";
  params["unlabelled_points"] = unseen;
  out.params_name = "baseline_params";
  out.params = std::move (params);
  return out;
}

merging::baselines::Fusion2DParams
fusion2dParams (const BaselineConfig& pj)
{
  merging::baselines::Fusion2DParams p;
  p.scale_index = pj.scale_index;
  setIf (p.view_stride, pj.view_stride);
  setIf (p.depth_tol_abs, pj.depth_tol_abs);
  setIf (p.depth_tol_rel, pj.depth_tol_rel);
  p.temperature = pj.temperature;
  require (p.view_stride >= 1, "config baseline.view_stride", "must be >= 1");
  return p;
}

json
fusion2dParamsJson (const merging::baselines::Fusion2DParams& p)
{
  return {{"scale_index", p.scale_index},
          {"view_stride", p.view_stride},
          {"depth_tol_abs", p.depth_tol_abs},
          {"depth_tol_rel", p.depth_tol_rel},
          {"temperature", p.temperature}};
}

merging::baselines::SuperpointVoteParams
voteParams (const RunSpec& cfg)
{
  merging::baselines::SuperpointVoteParams v;
  v.temperature = cfg.baseline.temperature;
  v.use_affinity = cfg.baseline.superpoint_affinity;
  v.calibrated = cfg.baseline.calibrated;
  v.affinity_count = cfg.merge.affinity_count;
  v.affinity_weight = cfg.merge.affinity_weight;
  v.scaling = cfg.merge.toParams ().scaling;
  require (v.affinity_count >= 1, "config merge.affinity_count", "must be >= 1");
  return v;
}

json
voteParamsJson (const merging::baselines::SuperpointVoteParams& v)
{
  json params = {{"superpoint_affinity", v.use_affinity}, {"calibrated", v.calibrated}};
  if (v.use_affinity)
    params["affinity"] = {{"affinity_count", v.affinity_count},
                          {"affinity_weight", v.affinity_weight},
                          {"affinity_scaling", scalingName (v.scaling)}};
  return params;
}
} // namespace

StageInputs
embeddingInputs (const RunSpec& spec, const std::string& superpoints_key, const std::string& train_key)
{
  StageInputs s;
  s.upstream = {{"superpoints", superpoints_key}, {"train", train_key}}; // the field and its query scales
  s.settings = {{"samples_per_superpoint", spec.merge.samples_per_superpoint}};
  return s;
}

ReadoutResult
mergeReadout (const ReadoutContext& ctx)
{
  Job& job = ctx.job;
  const Inputs& in = ctx.in;
  const Superpoints& sp = ctx.sp;
  const LanguageField& f = field (ctx);
  const std::vector<float>& scales = ctx.trained->query_scales;
  const int samples = job.spec.merge.samples_per_superpoint;
  const merging::MergeParams mp = job.spec.merge.toParams (!ctx.ablation.no_affinity);
  AffinityMerger<PointT> merger;
  merger.setInputCloud (in.pcl_cloud);
  merger.setSuperpoints (sp.clusters);
  merger.setEmbeddingFunction (f.embedFunction ());
  merger.setSamplesPerSuperpoint (samples);
  merger.setScales (scales);
  merger.setParams (mp);
  merger.setQueries (ctx.feats.text.classes);
  merger.setNegatives (ctx.feats.text.negatives);

  // The superpoint embeddings (the field queried at N_p samples per superpoint): cached.
  Stage<merging::SuperpointEmbeddings> embeddings;
  embeddings.name = "embeddings";
  embeddings.inputs = embeddingInputs (job.spec, sp.key, ctx.trained->key);
  embeddings.outputs = {job.path (RunFolder::kEmbeddings)};
  embeddings.load = [&] (const json&) -> std::optional<merging::SuperpointEmbeddings> {
    return merging::SuperpointEmbeddings::load (job.path (RunFolder::kEmbeddings));
  };
  embeddings.run = [&] (json&) {
    merger.computeEmbeddings ();
    merging::SuperpointEmbeddings e = merger.getEmbeddings ();
    e.save (job.path (RunFolder::kEmbeddings));
    return e;
  };
  merger.setEmbeddings (runStage (job, embeddings));

  const auto t0 = Clock::now ();
  ReadoutResult out;
  merger.segment (out.labels);
  const Eigen::MatrixXf& scaled = merger.getScaledRelevancy ();
  out.relevancy = Eigen::MatrixXf::Zero (Eigen::Index (in.cloud.size ()), scaled.cols ());
  for (std::size_t i = 0; i < in.cloud.size (); ++i)
    if (sp.labels[i] >= 0 && sp.labels[i] < scaled.rows ())
      out.relevancy.row (Eigen::Index (i)) = scaled.row (sp.labels[i]);
  out.params_name = "merge_params";
  out.params = {{"samples_per_superpoint", samples},
                {"affinity", mp.use_affinity},
                {"affinity_count", mp.affinity_count},
                {"affinity_weight", mp.affinity_weight},
                {"affinity_scaling", scalingName (mp.scaling)},
                {"temperature", mp.temperature},
                {"scale_selection", mp.scale_selection == merging::ScaleSelection::Mean ? "mean" : "best"},
                {"calibrated", mp.calibrated},
                {"query_scales", scales}};
  job.log << "[merge] " << sp.clusters.size () << " superpoints x " << in.class_names.size () << " classes ("
          << (mp.use_affinity ? "with" : "without") << " affinity) in " << ProgressBar::formatDuration (since (t0))
          << "\n";
  return out;
}

ReadoutResult
pointwiseReadout (const ReadoutContext& ctx)
{
  const BaselineConfig& pj = ctx.job.spec.baseline;
  merging::baselines::PointwiseParams p;
  p.scales = ctx.trained ? ctx.trained->query_scales : std::vector<float> ();
  p.temperature = pj.temperature;
  p.scale_selection =
      pj.scale_selection == "mean" ? merging::ScaleSelection::Mean : merging::ScaleSelection::BestPerQuery;
  if (ctx.method.recipe == "lerf") {
    // LERF's readout (lerf.py get_max_across): its 30 network scale inputs in [0, 1.5], per
    // query the best.
    p.scales = language::lerfReadoutInputs ();
    const LanguageField& f = field (ctx);
    const auto r = merging::baselines::pointwise (
        ctx.in.cloud.positions,
        [&f] (const std::vector<Eigen::Vector3f>& pts, float input) { return f.embedInput (pts, input); },
        ctx.feats.text.classes, ctx.feats.text.negatives, p);
    return result (
        ctx, r, {{"scale_inputs", p.scales}, {"scale_selection", pj.scale_selection}, {"temperature", p.temperature}});
  }
  const auto r = merging::baselines::pointwise (ctx.in.cloud.positions, field (ctx), ctx.feats.text.classes,
                                                ctx.feats.text.negatives, p);
  return result (ctx, r,
                 {{"scales", p.scales}, {"scale_selection", pj.scale_selection}, {"temperature", p.temperature}});
}

ReadoutResult
pointwiseSuperpointsReadout (const ReadoutContext& ctx)
{
  const LanguageField& f = field (ctx);
  const std::vector<float>& scales = ctx.trained->query_scales;
  require (!scales.empty (), ctx.method.name, "the field has no query scales");
  const merging::baselines::SuperpointVoteParams v = voteParams (ctx.job.spec);
  const std::vector<Eigen::Vector3f>& points = ctx.in.cloud.positions;
  const std::vector<int> evidence (points.size (), 1); // the field answers everywhere
  merging::baselines::BaselineResult best;
  std::vector<int> chosen (std::size_t (ctx.feats.text.classes.rows ()), 0);
  Eigen::VectorXf best_peak;
  for (std::size_t s = 0; s < scales.size (); ++s) {
    merging::baselines::BaselineResult r = merging::baselines::superpointVote (
        f.embed (points, scales[s]), evidence, ctx.sp.labels, ctx.feats.text.classes, ctx.feats.text.negatives, v);
    const Eigen::VectorXf peak = r.relevancy.colwise ().maxCoeff ();
    if (s == 0) {
      best = std::move (r);
      best_peak = peak;
      continue;
    }
    for (Eigen::Index c = 0; c < peak.size (); ++c)
      if (peak[c] > best_peak[c]) {
        best_peak[c] = peak[c];
        best.relevancy.col (c) = r.relevancy.col (c);
        chosen[std::size_t (c)] = int (s);
      }
  }
  best.labels = merging::baselines::argmaxLabels (best.relevancy, best.views);
  json params = voteParamsJson (v);
  params["scales"] = scales;
  params["chosen_scale"] = chosen;
  params["temperature"] = v.temperature;
  return result (ctx, std::move (best), params);
}

ReadoutResult
renderProjectReadout (const ReadoutContext& ctx)
{
  const BaselineConfig& pj = ctx.job.spec.baseline;
  const io::PosedImageSet& images = ctx.in.scene.images;
  merging::baselines::RenderProjectParams p;
  // ~20 views by default: OpenNeRF renders every view, the CPU budget of a demo does not.
  p.view_stride = pj.view_stride.value_or (std::max (1, int (images.size ()) / 20));
  p.resolution = pj.resolution;
  p.crop = pj.crop;
  setIf (p.depth_tol_abs, pj.depth_tol_abs);
  setIf (p.depth_tol_rel, pj.depth_tol_rel);
  p.temperature = pj.temperature;
  require (p.view_stride >= 1 && p.resolution > 0 && p.resolution <= 1, "config baseline",
           "view_stride must be >= 1 and resolution in (0, 1]");
  if (ctx.method.recipe == "lerf")
    p.inputs = language::lerfReadoutInputs (); // LERF's readout: per view and query the best of 30 scales
  const auto r = merging::baselines::renderProject (ctx.in.cloud.positions, images, field (ctx), ctx.feats.text.classes,
                                                    ctx.feats.text.negatives, p);
  json params = {
      {"view_stride", p.view_stride},     {"resolution", p.resolution},       {"crop", p.crop},
      {"depth_tol_abs", p.depth_tol_abs}, {"depth_tol_rel", p.depth_tol_rel}, {"temperature", p.temperature}};
  if (!p.inputs.empty ()) {
    params.erase ("crop");
    params["scale_inputs"] = p.inputs;
  }
  return result (ctx, r, params);
}

ReadoutResult
fusion2dReadout (const ReadoutContext& ctx)
{
  const merging::baselines::Fusion2DParams p = fusion2dParams (ctx.job.spec.baseline);
  const auto r = merging::baselines::fusion2d (ctx.in.cloud.positions, ctx.in.scene.images, *ctx.feats.extractor,
                                               ctx.feats.text.classes, ctx.feats.text.negatives, p);
  return result (ctx, r, fusion2dParamsJson (p));
}

ReadoutResult
fusion2dSuperpointsReadout (const ReadoutContext& ctx)
{
  const RunSpec& cfg = ctx.job.spec;
  const merging::baselines::Fusion2DParams p = fusion2dParams (cfg.baseline);
  const merging::baselines::SuperpointVoteParams v = voteParams (cfg);
  const auto r = merging::baselines::fusion2dSuperpoints (ctx.in.cloud.positions, ctx.sp.labels, ctx.in.scene.images,
                                                          *ctx.feats.extractor, ctx.feats.text.classes,
                                                          ctx.feats.text.negatives, p, v);
  json params = fusion2dParamsJson (p);
  params.update (voteParamsJson (v));
  return result (ctx, r, params);
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
