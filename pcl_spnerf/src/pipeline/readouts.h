// The readouts of the methods (pipeline/methods.h): labels from the superpoints and the trained
// field (AffinityMerger, paper §3.3) or from a baseline (doc/baselines.md). Not installed.
#pragma once

#include "stages.h"

#include <pcl/spnerf/pipeline/methods.h>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** What a readout reads. */
struct ReadoutContext
{
  Job& job;
  const MethodSpec& method;
  const Ablation& ablation;
  const Inputs& in;
  const Features& feats;
  const Superpoints& sp;
  const Trained* trained; ///< null when the recipe trains no field
};

/** Labels of the cloud's points. */
struct ReadoutResult
{
  std::vector<int> labels;   ///< per point, −1 = no evidence
  Eigen::MatrixXf relevancy; ///< points × classes (empty when the method has none)
  std::string params_name;   ///< report.json key of the parameters ("merge_params", "baseline_params")
  nlohmann::json params;     ///< the parameters used
};

/** spnerf: AffinityMerger over the superpoints with the trained field (embeddings.bin cached). */
ReadoutResult
mergeReadout (const ReadoutContext& ctx);
/** Every point queried on its own (merging::baselines::pointwise). */
ReadoutResult
pointwiseReadout (const ReadoutContext& ctx);
/** Rendered relevancy projected on the cloud (merging::baselines::renderProject). */
ReadoutResult
renderProjectReadout (const ReadoutContext& ctx);

/** The SPNeRF-trained field queried at every point, its unit features voted per superpoint as
  * `fusion2d superpoints` votes the fused 2D features (merging::baselines::superpointVote), at
  * each query scale, per query the scale whose best superpoint relevancy is highest (the rule
  * of mergeSuperpoints). A diagnostic: the same aggregation as the fusion row over the field's
  * features, so the gap between the two rows is the field's and the gap to `spnerf` is the
  * merging block's (N_p samples, median, affinity). */
ReadoutResult
pointwiseSuperpointsReadout (const ReadoutContext& ctx);
/** 2D fusion of the image features, no field (merging::baselines::fusion2d). */
ReadoutResult
fusion2dReadout (const ReadoutContext& ctx);
/** The fused point features voted per superpoint (merging::baselines::fusion2dSuperpoints). */
ReadoutResult
fusion2dSuperpointsReadout (const ReadoutContext& ctx);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
