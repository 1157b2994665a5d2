// The registry of methods (the rows of doc/baselines.md), their training recipes and ablations.
#include <pcl/spnerf/pipeline/methods.h>

#include "readouts.h"

#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/language/lerf_recipe.h>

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
/** One key of LERF's recipe: its value is what language::applyLerfRecipe (the one place that
  * holds LERF's constants) gives the configuration, read back at the key's path. */
TrainingRecipe::Key
lerfKey (std::string path, bool is_forced)
{
  return {path, is_forced, [path] (const language::LanguageTrainerConfig& c) {
            language::LanguageTrainerConfig l = c;
            language::applyLerfRecipe (l, nullptr);
            json v = language::LanguageTrainerConfig::table ().write (l);
            std::size_t b = 0;
            for (std::size_t e; (e = path.find ('.', b)) != std::string::npos; b = e + 1)
              v = v.at (path.substr (b, e - b));
            return v.at (path.substr (b));
          }};
}
} // namespace

const std::vector<TrainingRecipe>&
trainingRecipes ()
{
  static const std::vector<TrainingRecipe> r = {
      {"spnerf", "L_rgb, then + L_lang, then + L_c_batch and L_density (paper 3.1-3.2)", true, {}},
      // LERF's training (kerrj/lerf, doc/baselines.md; the values: language::applyLerfRecipe):
      // the radiance and language fields from step 0, the language loss only (forced: these keys
      // define the recipe); unless "train" sets them, LERF's Huber loss, language-lr schedule,
      // per-sample normalisation, 24 samples per ray, scale input and target, grids and MLP.
      {"lerf",
       "L_rgb + L_lang jointly from step 0, no consistency, no density (LERF's own training)",
       true,
       {lerfKey ("language_start", true), lerfKey ("consistency_start", true), lerfKey ("use_consistency", true),
        lerfKey ("consistency_weight", true), lerfKey ("density_weight", true), lerfKey ("language_loss", false),
        lerfKey ("language_weight", false), lerfKey ("language_huber_delta", false),
        lerfKey ("language_lr_decay_steps", false), lerfKey ("language_per_sample_normalization", false),
        lerfKey ("language_samples_per_ray", false), lerfKey ("scale_convention", false),
        lerfKey ("language.grids", false), lerfKey ("language.network.n_neurons", false),
        lerfKey ("language.network.n_hidden_layers", false)}},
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
  static const std::vector<std::string> kMerge = {"merge.samples_per_superpoint",
                                                  "merge.affinity_count",
                                                  "merge.affinity_weight",
                                                  "merge.affinity_scaling",
                                                  "merge.temperature",
                                                  "merge.scale_selection",
                                                  "merge.calibrated"};
  static const std::vector<std::string> kPointwise = {"baseline.temperature", "baseline.scale_selection"};
  static const std::vector<std::string> kRenderProject = {"baseline.temperature",   "baseline.view_stride",
                                                          "baseline.resolution",    "baseline.crop",
                                                          "baseline.depth_tol_abs", "baseline.depth_tol_rel"};
  static const std::vector<std::string> kFusion = {"baseline.temperature", "baseline.scale_index",
                                                   "baseline.view_stride", "baseline.depth_tol_abs",
                                                   "baseline.depth_tol_rel"};
  static const std::vector<std::string> kFusionSuperpoints = {
      "baseline.temperature",   "baseline.scale_index",         "baseline.view_stride", "baseline.depth_tol_abs",
      "baseline.depth_tol_rel", "baseline.superpoint_affinity", "merge.affinity_count", "merge.affinity_weight",
      "merge.affinity_scaling", "baseline.calibrated"};
  static const std::vector<std::string> kPointwiseSuperpoints = {
      "baseline.temperature",  "baseline.superpoint_affinity", "merge.affinity_count",
      "merge.affinity_weight", "merge.affinity_scaling",       "baseline.calibrated"};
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
      {"pointwise-superpoints",
       "",
       "spnerf",
       "the SPNeRF-trained field queried per point, voted per superpoint as fusion2d superpoints votes (a "
       "diagnostic, not a paper's row)",
       {{"no-consistency", "", kFieldNoConsistency}},
       "it has SPNeRF's affinity only as baseline.superpoint_affinity (no-consistency selects the field without "
       "L_c_batch)",
       kPointwiseSuperpoints,
       pointwiseSuperpointsReadout},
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
