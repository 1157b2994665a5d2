/*
 * pcl_spnerf — the rows of Tables 1-2 (doc/baselines.md) as a registry: one MethodSpec per
 * `--method`, naming its training recipe, its readout and what each ablation means for it.
 *
 * Everything that lists methods reads this registry: pcl_spnerf_segment's --method choices, the
 * run specification's check of run.method (and so pcl_spnerf_batch manifests), the table of
 * doc/baselines.md (checked by test_pipeline), the report. A new row is one entry in
 * src/pipeline/methods.cpp (and its readout function beside the others in readouts.cpp).
 */
#pragma once

#include <pcl/spnerf/language/language_trainer.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <set>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** \brief How a row's language field is trained: a preset over the run's "train" section. */
struct TrainingRecipe
{
  /** \brief One key the recipe sets in "train". */
  struct Key
  {
    std::string path; ///< key path below "train" ("language_loss", "trainer.lr")
    bool forced;      ///< set whatever "train" says (else only when "train" does not set it)
    /** \brief The value, from the configuration before the recipe (some follow train.steps). */
    std::function<nlohmann::json (const language::LanguageTrainerConfig&)> value;
  };
  std::string name;    ///< "spnerf", "lerf", "none" (report.json "recipe")
  std::string summary; ///< one line for logs and docs
  bool trains = true;  ///< false: no field is trained (the fusion rows)
  std::vector<Key> keys;

  /** \brief Applies the keys to c, in order. \param[in] given the "train.*" key paths the
    * run's configuration set (a key that is not forced keeps a given value). */
  void apply (language::LanguageTrainerConfig& c, const std::set<std::string>& given) const;
};

/** \brief The recipes, in doc order: "spnerf" (the paper's progressive schedule), "lerf" (LERF's
  * own training, doc/baselines.md), "none". */
const std::vector<TrainingRecipe>&
trainingRecipes ();
/** \brief The recipe called name; InputError for an unknown one. */
const TrainingRecipe&
trainingRecipe (const std::string& name);

/** \brief Paper Table 2 ablations of SPNeRF. */
struct Ablation
{
  bool no_affinity = false;    ///< merging without eq. 8-10 (a readout setting)
  bool no_consistency = false; ///< training without L_c_batch (eq. 3-4; a training setting)
};
/** \brief "none", "no-affinity", "no-consistency", "no-both". */
const std::vector<std::string>&
ablationNames ();
/** \brief One of ablationNames () (InputError "--ablation" otherwise). */
Ablation
parseAblation (const std::string& name);
std::string
ablationName (const Ablation& a);

struct ReadoutContext; ///< what a readout reads (src/pipeline/readouts.h)
struct ReadoutResult;  ///< labels, relevancy and parameters (src/pipeline/readouts.h)

/** \brief One `--method`: a row of doc/baselines.md or an extra readout. */
struct MethodSpec
{
  /** \brief An ablation the method takes. */
  struct AblationRow
  {
    std::string ablation; ///< "no-affinity", "no-consistency", "no-both"
    std::string row;      ///< its row in doc/baselines.md's table ("" when it has none)
    std::string meaning;  ///< what it changes for this method
  };
  std::string name;    ///< the --method value
  std::string row;     ///< its row in doc/baselines.md's table ("" for the extra readouts)
  std::string recipe;  ///< TrainingRecipe name
  std::string readout; ///< how its labels come out (one line)
  std::vector<AblationRow> ablations;
  std::string no_ablation; ///< why the other ablations do not apply
  /** \brief The merge.* / baseline.* keys its readout reads (the others are reported as unused,
    * RunSpec::warnings). */
  std::vector<std::string> reads;
  /** \brief Computes the labels (src/pipeline/readouts.cpp). */
  std::function<ReadoutResult (const ReadoutContext&)> labels;
};

/** \brief Every method, in doc/baselines.md's order. */
const std::vector<MethodSpec>&
methods ();
/** \brief The names of methods (): the --method choices. */
std::vector<std::string>
methodNames ();
/** \brief The method called name; InputError ("--method", listing the names) otherwise. */
const MethodSpec&
method (const std::string& name);
/** \brief InputError ("--ablation") when the method does not take the ablation, with why. */
void
checkAblation (const MethodSpec& m, const Ablation& a);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
