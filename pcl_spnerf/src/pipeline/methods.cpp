// The pipeline's feature-extractor factory and the dispatch to the baselines.
#include "pipeline_internal.h"

#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/baselines.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

FeatureExtractor::ConstPtr
makeClipExtractor (const std::string& name, std::shared_ptr<const clip::ClipModel> model, const std::string& model_id,
                   const json& params)
{
  require (params.is_object (), "config clip", "expected a JSON object");
  if (name == "pyramid") {
    clip::PyramidExtractorParams p;
    p.scales = params.value ("scales", p.scales);
    p.min_ratio = params.value ("min_ratio", p.min_ratio);
    p.max_ratio = params.value ("max_ratio", p.max_ratio);
    p.stride_ratio = params.value ("stride_ratio", p.stride_ratio);
    p.batch = params.value ("batch", p.batch);
    return std::make_shared<clip::PyramidFeatureExtractor> (std::move (model), model_id, p);
  }
  if (name == "maskclip" || name == "clearclip" || name == "sclip" || name == "naclip") {
    // The training-free dense family: each original's procedure, PAMR off unless asked for
    // (doc/clip.md), LERF's crop scales pooled from the dense map.
    clip::DenseClipExtractorParams p = clip::DenseClipExtractorParams::defaults (clip::parseDenseMethod (name, "--features"));
    p.dense.short_side = params.value ("short_side", p.dense.short_side);
    p.dense.long_side = params.value ("long_side", p.dense.long_side);
    p.dense.window = params.value ("window", p.dense.window);
    p.dense.stride = params.value ("stride", p.dense.stride);
    p.dense.pamr = params.value ("pamr", p.dense.pamr);
    p.dense.pamr_steps = params.value ("pamr_steps", p.dense.pamr_steps);
    p.dense.pamr_dilations = params.value ("pamr_dilations", p.dense.pamr_dilations);
    p.dense.gaussian_std = params.value ("gaussian_std", p.dense.gaussian_std);
    p.scales = params.value ("scales", p.scales);
    p.min_ratio = params.value ("min_ratio", p.min_ratio);
    p.max_ratio = params.value ("max_ratio", p.max_ratio);
    p.stride_ratio = params.value ("stride_ratio", p.stride_ratio);
    p.pamr_stride = params.value ("pamr_stride", p.pamr_stride);
    p.pamr_chunk = params.value ("pamr_chunk", p.pamr_chunk);
    return std::make_shared<clip::DenseClipFeatureExtractor> (std::move (model), model_id, p);
  }
  throw InputError ("--features", "unknown CLIP extractor \"" + name + "\" (pyramid, maskclip, clearclip, sclip, naclip)");
}

merging::AffinityScaling
parseAffinityScaling (const json& merge)
{
  const std::string sc = merge.value ("affinity_scaling", std::string ("paper"));
  require (sc == "paper" || sc == "weighted", "config merge.affinity_scaling", "must be \"paper\" or \"weighted\"");
  return sc == "weighted" ? merging::AffinityScaling::Weighted : merging::AffinityScaling::Paper;
}

namespace
{
baselines::Fusion2DParams
fusion2dParams (const json& pj, float temperature)
{
  baselines::Fusion2DParams p;
  p.scale_index = pj.value ("scale_index", p.scale_index);
  p.view_stride = pj.value ("view_stride", p.view_stride);
  p.depth_tol_abs = pj.value ("depth_tol_abs", p.depth_tol_abs);
  p.depth_tol_rel = pj.value ("depth_tol_rel", p.depth_tol_rel);
  p.temperature = temperature;
  require (p.view_stride >= 1, "config baseline.view_stride", "must be >= 1");
  return p;
}

json
fusion2dParamsJson (const baselines::Fusion2DParams& p)
{
  return {{"scale_index", p.scale_index}, {"view_stride", p.view_stride}, {"depth_tol_abs", p.depth_tol_abs},
          {"depth_tol_rel", p.depth_tol_rel}, {"temperature", p.temperature}};
}
} // namespace

BaselineOutput
runBaseline (Method method, const BaselineInputs& in, std::ostream& log)
{
  const json& pj = in.params;
  require (pj.is_object (), "config baseline", "expected a JSON object");
  BaselineOutput out;
  baselines::BaselineResult r;
  const float temperature = pj.value ("temperature", 10.f);
  if (method == Method::Pointwise || method == Method::LerfPointwise) {
    require (in.field != nullptr, "pointwise", "needs a trained field");
    baselines::PointwiseParams p;
    p.scales = in.query_scales;
    p.temperature = temperature;
    const std::string sel = pj.value ("scale_selection", std::string ("best"));
    require (sel == "best" || sel == "mean", "config baseline.scale_selection", "must be \"best\" or \"mean\"");
    p.scale_selection = sel == "mean" ? merging::ScaleSelection::Mean : merging::ScaleSelection::BestPerQuery;
    r = baselines::pointwise (in.points, *in.field, in.queries, in.negatives, p);
    out.params = {{"scales", p.scales}, {"scale_selection", sel}, {"temperature", temperature}};
  }
  else if (method == Method::RenderProject || method == Method::LerfRenderProject) {
    require (in.field != nullptr, "render-project", "needs a trained field");
    baselines::RenderProjectParams p;
    // ~20 views by default: OpenNeRF renders every view, the CPU budget of a demo does not.
    p.view_stride = pj.value ("view_stride", std::max (1, int (in.images.size ()) / 20));
    p.resolution = pj.value ("resolution", 0.5f);
    p.crop = pj.value ("crop", p.crop);
    p.depth_tol_abs = pj.value ("depth_tol_abs", p.depth_tol_abs);
    p.depth_tol_rel = pj.value ("depth_tol_rel", p.depth_tol_rel);
    p.temperature = temperature;
    require (p.view_stride >= 1 && p.resolution > 0 && p.resolution <= 1, "config baseline",
             "view_stride must be >= 1 and resolution in (0, 1]");
    r = baselines::renderProject (in.points, in.images, *in.field, in.queries, in.negatives, p);
    out.params = {{"view_stride", p.view_stride}, {"resolution", p.resolution}, {"crop", p.crop},
                  {"depth_tol_abs", p.depth_tol_abs}, {"depth_tol_rel", p.depth_tol_rel}, {"temperature", temperature}};
  }
  else if (method == Method::Fusion2D) {
    require (in.extractor != nullptr, "fusion2d", "needs a feature extractor");
    const baselines::Fusion2DParams p = fusion2dParams (pj, temperature);
    r = baselines::fusion2d (in.points, in.images, *in.extractor, in.queries, in.negatives, p);
    out.params = fusion2dParamsJson (p);
  }
  else if (method == Method::Fusion2DSuperpoints) {
    require (in.extractor != nullptr, "fusion2d-superpoints", "needs a feature extractor");
    require (in.superpoints != nullptr, "fusion2d-superpoints", "needs the superpoints");
    const baselines::Fusion2DParams p = fusion2dParams (pj, temperature);
    baselines::SuperpointVoteParams v;
    v.temperature = temperature;
    v.use_affinity = pj.value ("superpoint_affinity", false);
    v.affinity_count = in.merge.value ("affinity_count", v.affinity_count);
    v.affinity_weight = in.merge.value ("affinity_weight", v.affinity_weight);
    v.scaling = parseAffinityScaling (in.merge);
    require (v.affinity_count >= 1, "config merge.affinity_count", "must be >= 1");
    r = baselines::fusion2dSuperpoints (in.points, *in.superpoints, in.images, *in.extractor, in.queries, in.negatives,
                                        p, v);
    out.params = fusion2dParamsJson (p);
    out.params["superpoint_affinity"] = v.use_affinity;
    if (v.use_affinity)
      out.params["affinity"] = {{"affinity_count", v.affinity_count}, {"affinity_weight", v.affinity_weight},
                                {"affinity_scaling", v.scaling == merging::AffinityScaling::Weighted ? "weighted" : "paper"}};
  }
  else
    throw InputError ("--method", "not a baseline");
  out.labels = std::move (r.labels);
  out.relevancy = std::move (r.relevancy);
  const auto unseen = std::count (out.labels.begin (), out.labels.end (), -1);
  if (unseen > 0)
    log << "[" << methodName (method) << "] " << unseen << " points got no evidence (label -1; wrong in the OpenNeRF protocol)\n";
  out.params["unlabelled_points"] = unseen;
  return out;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
