// The stages of pcl_spnerf_segment, one file each: inputs.cpp (the scene), superpoint_stage.cpp
// (SupervoxelGraphCut), feature_stage.cpp (the feature extractor and the text embeddings),
// train_stage.cpp (LanguageFieldEstimator → LanguageField), readouts.cpp (the methods' labels:
// AffinityMerger or a baseline), evaluate.cpp. segment_pipeline.cpp composes them. Not installed.
#pragma once

#include "stage.h"

#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/pipeline/methods.h>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** x = *v when a config key was given (the std::optional members of the run specification). */
template <typename T>
void
setIf (T& x, const std::optional<T>& v)
{
  if (v)
    x = *v;
}

using PointT = pcl::PointXYZRGBNormal;
using Cloud = pcl::PointCloud<PointT>;

/** The demo scene's parameters as recorded (its stamp, report.json "demo_scene"). */
nlohmann::json
demoSceneJson (const simulation::SyntheticSceneConfig& cfg);
/** Writes the demo scene into dir unless the same scene (its stamp) is already there. */
void
ensureDemoScene (const std::string& dir, const simulation::SyntheticSceneConfig& cfg, std::ostream& log);

/** Everything about the loaded scene the stages need. */
struct Inputs
{
  io::Scene scene;
  std::string cloud_path;
  io::PlyMesh cloud;
  std::vector<std::string> class_names;
  std::vector<int> gt; ///< per point, empty when there is no ground truth
  std::string gt_source;
  Cloud::Ptr pcl_cloud{new Cloud};
  io::PosedImageSet heldout; ///< --holdout-every: views no stage sees, for the radiance field's held-out PSNR
};

/** The scene, its cloud, class names and ground truth; --holdout-every's split (nothing is
  * written). */
Inputs
readInputs (const RunSpec& spec, std::ostream& log);
/** readInputs, and the report's account of them. */
Inputs
loadInputs (Job& job);

/** The superpoints of the cloud. */
struct Superpoints
{
  std::vector<int> labels;                 ///< per point (−1 for skipped points)
  std::vector<pcl::PointIndices> clusters; ///< per superpoint
  std::string key;                         ///< the stage key (the training's key depends on it)
};

/** What the superpoint stage reads: the cloud and the graph cut's parameters as it holds them. */
StageInputs
superpointInputs (const RunSpec& spec, const Inputs& in);
/** SupervoxelGraphCut over the cloud (its mesh graph when it has faces); cache/superpoints.txt. */
Superpoints
superpointStage (Job& job, const Inputs& in);

/** The image features and the text embeddings of the classes. */
struct Features
{
  features::FeatureExtractor::ConstPtr extractor;
  merging::TextEmbeddings text;
  bool simulated = false;
};

/** The extractor of --features (CLIP ones cached in --feature-cache) and the text embeddings
  * (nothing is written). */
Features
makeFeatures (const RunSpec& spec, const Inputs& in, std::ostream& log);
/** makeFeatures, the text embeddings written to text_embeddings.bin, the report's account. */
Features
featureStage (Job& job, const Inputs& in);

/** The run's "train" section with the method's recipe, the ablation and the feature dimension
  * applied: the configuration the field is trained with. */
language::LanguageTrainerConfig
trainerConfig (const RunSpec& spec, int dim);

/** What the training reads: the superpoints (their key), the cloud, every frame's images,
  * intrinsics and pose (the held-out ones too), the features and the trainer configuration. */
StageInputs
trainInputs (const RunSpec& spec, const Inputs& in, const Features& feats, const std::string& superpoints_key);

/** What the superpoint embeddings read: the superpoints and the field (their keys), N_p. */
StageInputs
embeddingInputs (const RunSpec& spec, const std::string& superpoints_key, const std::string& train_key);

/** The run's memory estimate (pcl_spnerf_segment --estimate-memory, the training's check, the
  * Slurm request of pcl_spnerf_batch), by part; the run's peak is at most their sum. */
struct MemoryEstimate
{
  double training_mib = 0; ///< the training's peak (from the size of the first frame's features)
  double renders_mib = 0;  ///< what the pictures add (0 with run.no_renders)
  double total () const { return training_mib + renders_mib; }
  RunReport::MemoryParts parts () const { return {{"training", training_mib}, {"renders", renders_mib}}; }
};
MemoryEstimate
runMemoryEstimate (const RunSpec& spec, const Inputs& in, const Features& feats,
                   const language::LanguageTrainerConfig& tc);

/** The trained field handed to the merging. */
struct Trained
{
  LanguageField field;
  std::vector<float> query_scales;
  nlohmann::json curve = nlohmann::json::array ();
  std::string key;
};

/** LanguageFieldEstimator over the superpoints and the images → field.bin (resumable). */
Trained
trainStage (Job& job, const Inputs& in, const Features& feats, const Superpoints& sp);

/** report.fidelity: the field against the 2D features it distils (merging::measureFidelity)
  * at the query scales, on a subsample of the cloud. */
void
fidelityStage (Job& job, const Inputs& in, const Features& feats, const Trained& trained);

/** OpenNeRF's protocol over the ground truth (report.evaluation); nothing without one. */
void
evaluate (Job& job, const Inputs& in, const std::vector<int>& labels);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
