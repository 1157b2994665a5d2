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
#include <pcl/spnerf/pipeline/text_embeddings.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using PointT = pcl::PointXYZRGBNormal;
using Cloud = pcl::PointCloud<PointT>;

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

/** The scene, its cloud, class names and ground truth; --holdout-every's split. */
Inputs
loadInputs (Job& job);

/** The superpoints of the cloud. */
struct Superpoints
{
  std::vector<int> labels;                 ///< per point (−1 for skipped points)
  std::vector<pcl::PointIndices> clusters; ///< per superpoint
  std::string key;                         ///< the stage key (the training's key depends on it)
};

/** SupervoxelGraphCut over the cloud (its mesh graph when it has faces); cache/superpoints.txt. */
Superpoints
superpointStage (Job& job, const Inputs& in);

/** The image features and the text embeddings of the classes. */
struct Features
{
  features::FeatureExtractor::ConstPtr extractor;
  TextEmbeddings text;
  bool simulated = false;
};

/** The extractor of --features (CLIP ones cached in --feature-cache) and the text embeddings
  * (written to text_embeddings.bin). */
Features
featureStage (Job& job, const Inputs& in);

/** The demo / default training schedule with the config's "train" on top, the recipe's and
  * the feature dimension's settings applied. */
language::LanguageTrainerConfig
trainerConfig (const Job& job, int dim);

/** The training's memory estimate (MiB), from the size of the first frame's features. */
double
trainingMemoryMiB (const Inputs& in, const Features& feats, const language::LanguageTrainerConfig& tc);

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

/** OpenNeRF's protocol over the ground truth (report["metrics"]); nothing without one. */
void
evaluate (Job& job, const Inputs& in, const std::vector<int>& labels);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
