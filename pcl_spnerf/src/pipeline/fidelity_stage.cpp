// How well the trained field reproduces the 2D features it was trained on (merging/fidelity.h):
// report["fidelity"], whatever the features are.
#include "pipeline_internal.h"
#include "stages.h"

#include <pcl/spnerf/merging/fidelity.h>

#include <cstdio>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
void
fidelityStage (Job& job, const Inputs& in, const Features& feats, const Trained& trained)
{
  const auto t0 = Clock::now ();
  merging::FidelityParams p;
  p.seed = job.run ().seed + 1;
  const merging::Fidelity f =
      merging::measureFidelity (in.cloud.positions, in.scene.images, *feats.extractor, trained.field.embedFunction (),
                                trained.query_scales, feats.text.classes, in.gt.empty () ? nullptr : &in.gt, p);
  nlohmann::json j = f.toJson ();
  j["seconds"] = since (t0);
  job.report.fidelity = j;
  for (const merging::ScaleFidelity& s : f.scales) {
    char line[256];
    std::snprintf (line, sizeof line,
                   "[fidelity] scale %.3f m, %zu points: cos(f,t) %.3f  cone |mean f| %.3f vs |mean t| %.3f  "
                   "arg-max agreement %.3f (2D leave-one-view-out %.3f)\n",
                   s.scale, s.points, s.mean_cos, s.field_cone, s.target_cone, s.agreement, s.loo_agreement);
    job.log << line;
  }
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
