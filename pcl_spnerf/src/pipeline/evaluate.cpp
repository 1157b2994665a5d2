// The evaluation of a run's labels against the ground truth.
#include "pipeline_internal.h"
#include "stages.h"

#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/merging/baselines.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

void
evaluate (Job& job, const Inputs& in, const std::vector<int>& labels)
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
  const std::vector<int> pred = merging::baselines::labelsForEvaluation (labels, in.gt, int (in.class_names.size ()),
                                                                         merging::baselines::Unlabelled::AsWrong);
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
