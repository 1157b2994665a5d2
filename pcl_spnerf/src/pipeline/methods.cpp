// The registry of methods (the rows of doc/baselines.md), their training recipes and ablations.
#include <pcl/spnerf/pipeline/methods.h>

#include "readouts.h"

#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

void
TrainingRecipe::apply (language::LanguageTrainerConfig& c, const std::set<std::string>& given) const
{
  // Every value from the configuration before the recipe, then all of them set at once.
  json patch = json::object ();
  for (const Key& k : keys) {
    if (!k.forced && given.count ("train." + k.path))
      continue;
    json* at = &patch;
    std::size_t b = 0;
    for (std::size_t e; (e = k.path.find ('.', b)) != std::string::npos; b = e + 1)
      at = &(*at)[k.path.substr (b, e - b)];
    (*at)[k.path.substr (b)] = k.value (c);
  }
  language::LanguageTrainerConfig::table ().read (c, patch, config::Where{"training recipe " + name, "train"});
}

namespace
{
TrainingRecipe::Key
forced (std::string path, json v)
{
  return {std::move (path), true, [v] (const language::LanguageTrainerConfig&) { return v; }};
}
TrainingRecipe::Key
byDefault (std::string path, json v)
{
  return {std::move (path), false, [v] (const language::LanguageTrainerConfig&) { return v; }};
}
} // namespace

const std::vector<TrainingRecipe>&
trainingRecipes ()
{
  using C = language::LanguageTrainerConfig;
  static const std::vector<TrainingRecipe> r = {
      {"spnerf", "L_rgb, then + L_lang, then + L_c_batch and L_density (paper 3.1-3.2)", true, {}},
      // LERF's training (kerrj/lerf, doc/baselines.md): the radiance and language fields from
      // step 0, the language loss only (forced: these keys define the recipe); LERF's loss and
      // language-field schedule unless "train" sets them: Huber (delta 1.25) weighted 0.1, the lr
      // decaying x0.1 over the first 4000 of 30000 steps and then held.
      {"lerf",
       "L_rgb + L_lang jointly from step 0, no consistency, no density (LERF's own training)",
       true,
       {forced ("language_start", 0),
        {"consistency_start", true, [] (const C& c) { return json (c.steps); }},
        forced ("use_consistency", false),
        forced ("consistency_weight", 0.0),
        forced ("density_weight", 0.0),
        byDefault ("language_loss", "huber"),
        byDefault ("language_weight", 0.1),
        byDefault ("language_huber_delta", 1.25),
        {"language_lr_decay_steps", false,
         [] (const C& c) {
           return json (std::max<std::int64_t> (1, (std::int64_t (c.steps) * 4000 + 15000) / 30000));
         }}}},
      {"none", "no field is trained", false, {}},
  };
  return r;
}

const TrainingRecipe&
trainingRecipe (const std::string& name)
{
  for (const auto& r : trainingRecipes ())
    if (r.name == name)
      return r;
  throw InputError ("training recipe", "unknown recipe \"" + name + "\"");
}

const std::vector<std::string>&
ablationNames ()
{
  static const std::vector<std::string> n = {"none", "no-affinity", "no-consistency", "no-both"};
  return n;
}

Ablation
parseAblation (const std::string& name)
{
  Ablation a;
  if (name == "none" || name.empty ())
    return a;
  if (name == "no-affinity")
    a.no_affinity = true;
  else if (name == "no-consistency")
    a.no_consistency = true;
  else if (name == "no-both")
    a.no_affinity = a.no_consistency = true;
  else
    throw InputError ("--ablation", "unknown ablation \"" + name + "\" (none, no-affinity, no-consistency, no-both)");
  return a;
}

std::string
ablationName (const Ablation& a)
{
  if (a.no_affinity && a.no_consistency)
    return "no-both";
  if (a.no_affinity)
    return "no-affinity";
  if (a.no_consistency)
    return "no-consistency";
  return "none";
}

const std::vector<MethodSpec>&
methods ()
{
  static const char* kFieldNoConsistency = "the field trained without L_c_batch (use_consistency false)";
  static const std::vector<std::string> kMerge = {
      "merge.samples_per_superpoint", "merge.affinity_count", "merge.affinity_weight",
      "merge.affinity_scaling",       "merge.temperature",    "merge.scale_selection"};
  static const std::vector<std::string> kPointwise = {"baseline.temperature", "baseline.scale_selection"};
  static const std::vector<std::string> kRenderProject = {"baseline.temperature",   "baseline.view_stride",
                                                          "baseline.resolution",    "baseline.crop",
                                                          "baseline.depth_tol_abs", "baseline.depth_tol_rel"};
  static const std::vector<std::string> kFusion = {"baseline.temperature", "baseline.scale_index",
                                                   "baseline.view_stride", "baseline.depth_tol_abs",
                                                   "baseline.depth_tol_rel"};
  static const std::vector<std::string> kFusionSuperpoints = {
      "baseline.temperature",   "baseline.scale_index",   "baseline.view_stride",
      "baseline.depth_tol_abs", "baseline.depth_tol_rel", "baseline.superpoint_affinity",
      "merge.affinity_count",   "merge.affinity_weight",  "merge.affinity_scaling"};
  static const std::vector<MethodSpec> m = {
      {"spnerf",
       "spnerf",
       "spnerf",
       "superpoints, N_p FPS samples each, median relevancy, affinity refinement (eq. 6-10), AffinityMerger",
       {{"no-affinity", "spnerf w/o affinity", "the same field, merged without eq. 8-10"},
        {"no-consistency", "spnerf w/o consistency", kFieldNoConsistency},
        {"no-both", "spnerf w/o both", "the field without L_c_batch, merged without eq. 8-10"}},
       "",
       kMerge,
       mergeReadout},
      {"lerf-render-project",
       "lerf render-project",
       "lerf",
       "rendered relevancy maps projected on the cloud (OpenNeRF's evaluation of LERF)",
       {},
       "the LERF recipe has no consistency loss and no affinity step",
       kRenderProject,
       renderProjectReadout},
      {"lerf-pointwise",
       "lerf pointwise",
       "lerf",
       "every point queried on its own, per query the best scale (LERF's scale search)",
       {},
       "the LERF recipe has no consistency loss and no affinity step",
       kPointwise,
       pointwiseReadout},
      {"fusion2d",
       "fusion2d",
       "none",
       "OpenScene-style 2D fusion: the 2D features averaged per point over the views that see it",
       {},
       "no field is trained; the superpoint vote's affinity is the config key baseline.superpoint_affinity",
       kFusion,
       fusion2dReadout},
      {"fusion2d-superpoints",
       "fusion2d superpoints",
       "none",
       "the fusion2d point features averaged per superpoint, arg-max per superpoint",
       {},
       "no field is trained; the superpoint vote's affinity is the config key baseline.superpoint_affinity",
       kFusionSuperpoints,
       fusion2dSuperpointsReadout},
      {"pointwise",
       "",
       "spnerf",
       "the SPNeRF-trained field queried per point (not LERF)",
       {{"no-consistency", "", kFieldNoConsistency}},
       "it has no affinity step (no-consistency selects the field without L_c_batch)",
       kPointwise,
       pointwiseReadout},
      {"render-project",
       "",
       "spnerf",
       "rendered relevancy maps of the SPNeRF-trained field projected on the cloud (not LERF)",
       {{"no-consistency", "", kFieldNoConsistency}},
       "it has no affinity step (no-consistency selects the field without L_c_batch)",
       kRenderProject,
       renderProjectReadout},
  };
  return m;
}

std::vector<std::string>
methodNames ()
{
  std::vector<std::string> out;
  for (const auto& m : methods ())
    out.push_back (m.name);
  return out;
}

const MethodSpec&
method (const std::string& name)
{
  std::string all;
  for (const auto& m : methods ()) {
    if (m.name == name)
      return m;
    all += (all.empty () ? "" : ", ") + m.name;
  }
  throw InputError ("--method", "unknown method \"" + name + "\" (" + all + ")");
}

void
checkAblation (const MethodSpec& m, const Ablation& a)
{
  const std::string name = ablationName (a);
  if (name == "none")
    return;
  for (const auto& r : m.ablations)
    if (r.ablation == name)
      return;
  throw InputError ("--ablation", name + " does not apply to --method " + m.name + ": " + m.no_ablation);
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
