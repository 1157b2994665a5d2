// The evaluation of a run's labels against the ground truth.
#include "stages.h"

#include <pcl/spnerf/eval/metrics.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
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
  // Points without a prediction (−1) are kept as "no feature": each protocol scores them its own
  // way (OpenNeRF: wrong; eval::computeMetrics), here and when pcl_spnerf_batch report pools.
  cm.setNoFeatureLabels ({-1});
  cm.add (in.gt, labels, in.gt_source);
  EvaluationReport r{eval::computeMetrics (cm, eval::Protocol::OpenNeRF), cm};
  job.log << formatMetricsTable (r.metrics, in.class_names, job.spec.simulatedFeatures ());
  job.report.evaluation = std::move (r);
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
