// The pipeline's feature-extractor factory and the dispatch to the baselines.
#include "pipeline_internal.h"

#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/language/lerf_recipe.h>
#include <pcl/spnerf/merging/baselines.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

namespace
{
template <typename T>
void
setIf (T& x, const std::optional<T>& v)
{
  if (v)
    x = *v;
}
} // namespace

features::FeatureExtractor::ConstPtr
makeClipExtractor (const std::string& name, std::shared_ptr<const clip::ClipModel> model, const std::string& model_id,
                   const ClipConfig& c)
{
  if (name == "pyramid") {
    clip::PyramidExtractorParams p;
    setIf (p.scales, c.scales);
    setIf (p.min_ratio, c.min_ratio);
    setIf (p.max_ratio, c.max_ratio);
    setIf (p.stride_ratio, c.stride_ratio);
    setIf (p.batch, c.batch);
    return std::make_shared<clip::PyramidFeatureExtractor> (std::move (model), model_id, p);
  }
  if (name == "maskclip" || name == "clearclip" || name == "sclip" || name == "naclip") {
    // The training-free dense family: each original's procedure, PAMR off unless asked for
    // (doc/clip.md), LERF's crop scales pooled from the dense map.
    clip::DenseClipExtractorParams p =
        clip::DenseClipExtractorParams::defaults (clip::parseDenseMethod (name, "--features"));
    setIf (p.dense.short_side, c.short_side);
    setIf (p.dense.long_side, c.long_side);
    setIf (p.dense.window, c.window);
    setIf (p.dense.stride, c.stride);
    setIf (p.dense.pamr, c.pamr);
    setIf (p.dense.pamr_steps, c.pamr_steps);
    setIf (p.dense.pamr_dilations, c.pamr_dilations);
    setIf (p.dense.gaussian_std, c.gaussian_std);
    setIf (p.scales, c.scales);
    setIf (p.min_ratio, c.min_ratio);
    setIf (p.max_ratio, c.max_ratio);
    setIf (p.stride_ratio, c.stride_ratio);
    setIf (p.pamr_stride, c.pamr_stride);
    setIf (p.pamr_chunk, c.pamr_chunk);
    return std::make_shared<clip::DenseClipFeatureExtractor> (std::move (model), model_id, p);
  }
  throw InputError ("--features",
                    "unknown CLIP extractor \"" + name + "\" (pyramid, maskclip, clearclip, sclip, naclip)");
}

namespace
{
merging::baselines::Fusion2DParams
fusion2dParams (const BaselineConfig& pj, float temperature)
{
  merging::baselines::Fusion2DParams p;
  setIf (p.scale_index, pj.scale_index);
  setIf (p.view_stride, pj.view_stride);
  setIf (p.depth_tol_abs, pj.depth_tol_abs);
  setIf (p.depth_tol_rel, pj.depth_tol_rel);
  p.temperature = temperature;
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
} // namespace

BaselineOutput
runBaseline (Method method, const BaselineInputs& in, std::ostream& log)
{
  const BaselineConfig& pj = in.params;
  BaselineOutput out;
  merging::baselines::BaselineResult r;
  const float temperature = pj.temperature;
  if (method == Method::Pointwise || method == Method::LerfPointwise) {
    require (in.field != nullptr, "pointwise", "needs a trained field");
    merging::baselines::PointwiseParams p;
    p.scales = in.query_scales;
    p.temperature = temperature;
    const std::string sel = pj.scale_selection;
    require (sel == "best" || sel == "mean", "config baseline.scale_selection", "must be \"best\" or \"mean\"");
    p.scale_selection = sel == "mean" ? merging::ScaleSelection::Mean : merging::ScaleSelection::BestPerQuery;
    if (method == Method::LerfPointwise) {
      // LERF's readout: its 30 network scale inputs in [0, 1.5], the best per query.
      p.scales = language::lerfReadoutInputs ();
      const LanguageField& f = *in.field;
      r = merging::baselines::pointwise (
          in.points, [&f] (const std::vector<Eigen::Vector3f>& pts, float input) { return f.embedInput (pts, input); },
          in.queries, in.negatives, p);
      out.params = {{"scale_inputs", p.scales}, {"scale_selection", sel}, {"temperature", temperature}};
    }
    else {
      r = merging::baselines::pointwise (in.points, *in.field, in.queries, in.negatives, p);
      out.params = {{"scales", p.scales}, {"scale_selection", sel}, {"temperature", temperature}};
    }
  }
  else if (method == Method::RenderProject || method == Method::LerfRenderProject) {
    require (in.field != nullptr, "render-project", "needs a trained field");
    merging::baselines::RenderProjectParams p;
    // ~20 views by default: OpenNeRF renders every view, the CPU budget of a demo does not.
    p.view_stride = pj.view_stride.value_or (std::max (1, int (in.images.size ()) / 20));
    p.resolution = pj.resolution;
    setIf (p.crop, pj.crop);
    setIf (p.depth_tol_abs, pj.depth_tol_abs);
    setIf (p.depth_tol_rel, pj.depth_tol_rel);
    p.temperature = temperature;
    require (p.view_stride >= 1 && p.resolution > 0 && p.resolution <= 1, "config baseline",
             "view_stride must be >= 1 and resolution in (0, 1]");
    if (method == Method::LerfRenderProject)
      p.inputs = language::lerfReadoutInputs (); // LERF's readout: per view and query the best of 30 scales
    r = merging::baselines::renderProject (in.points, in.images, *in.field, in.queries, in.negatives, p);
    out.params = {{"view_stride", p.view_stride},     {"resolution", p.resolution},       {"crop", p.crop},
                  {"depth_tol_abs", p.depth_tol_abs}, {"depth_tol_rel", p.depth_tol_rel}, {"temperature", temperature}};
    if (!p.inputs.empty ()) {
      out.params.erase ("crop");
      out.params["scale_inputs"] = p.inputs;
    }
  }
  else if (method == Method::Fusion2D) {
    require (in.extractor != nullptr, "fusion2d", "needs a feature extractor");
    const merging::baselines::Fusion2DParams p = fusion2dParams (pj, temperature);
    r = merging::baselines::fusion2d (in.points, in.images, *in.extractor, in.queries, in.negatives, p);
    out.params = fusion2dParamsJson (p);
  }
  else if (method == Method::Fusion2DSuperpoints) {
    require (in.extractor != nullptr, "fusion2d-superpoints", "needs a feature extractor");
    require (in.superpoints != nullptr, "fusion2d-superpoints", "needs the superpoints");
    const merging::baselines::Fusion2DParams p = fusion2dParams (pj, temperature);
    merging::baselines::SuperpointVoteParams v;
    v.temperature = temperature;
    v.use_affinity = pj.superpoint_affinity;
    v.calibrated = pj.calibrated;
    v.affinity_count = in.merge.affinity_count;
    v.affinity_weight = in.merge.affinity_weight;
    v.scaling = in.merge.toParams ().scaling;
    require (v.affinity_count >= 1, "config merge.affinity_count", "must be >= 1");
    r = merging::baselines::fusion2dSuperpoints (in.points, *in.superpoints, in.images, *in.extractor, in.queries,
                                                 in.negatives, p, v);
    out.params = fusion2dParamsJson (p);
    out.params["superpoint_affinity"] = v.use_affinity;
    out.params["calibrated"] = v.calibrated;
    if (v.use_affinity)
      out.params["affinity"] = {
          {"affinity_count", v.affinity_count},
          {"affinity_weight", v.affinity_weight},
          {"affinity_scaling", v.scaling == merging::AffinityScaling::Weighted ? "weighted" : "paper"}};
  }
  else
    throw InputError ("--method", "not a baseline");
  out.labels = std::move (r.labels);
  out.relevancy = std::move (r.relevancy);
  const auto unseen = std::count (out.labels.begin (), out.labels.end (), -1);
  if (unseen > 0)
    log << "[" << methodName (method) << "] " << unseen
        << " points got no evidence (label -1; wrong in the OpenNeRF protocol)\n";
  out.params["unlabelled_points"] = unseen;
  return out;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
