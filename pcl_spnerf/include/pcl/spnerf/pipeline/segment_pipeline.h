/*
 * pcl_spnerf — the whole SPNeRF job over a scene folder, as pcl_spnerf_segment runs it:
 * superpoints → features (cached) → training (resumable) → merging → outputs and evaluation.
 *
 * This is a composition of the PCL-style stages (SupervoxelGraphCut, LanguageFieldEstimator's
 * trainer, AffinityMerger) plus the bookkeeping a long job needs: an output folder lock, a
 * manifest of stage keys so finished stages are skipped when their inputs did not change,
 * atomic outputs, a checkpoint for --resume and a memory estimate before loading. A user
 * composing their own pipeline does not need it (see examples/full_pipeline).
 */
#pragma once

#include <pcl/spnerf/io/dataset.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** \brief How labels are assigned (paper Table 1 rows). */
enum class Method
{
  SPNeRF,        ///< superpoints + affinity merging over the trained field (the paper)
  Pointwise,     ///< LERF-like: every point queried on its own, no superpoints
  RenderProject, ///< OpenNeRF's LERF evaluation: rendered relevancy maps projected on the cloud
  Fusion2D       ///< OpenScene-style 2D fusion of the image features, no NeRF
};
Method parseMethod (const std::string& name);
std::string methodName (Method m);

/** \brief Paper Table 2 ablations of SPNeRF. */
struct Ablation
{
  bool no_affinity = false;    ///< merging without eq. 8-10
  bool no_consistency = false; ///< training without L_c_batch (eq. 3-4)
};
/** \brief "none", "no-affinity", "no-consistency" or "no-both". */
Ablation parseAblation (const std::string& name);
std::string ablationName (const Ablation& a);

struct SegmentOptions
{
  std::string scene_dir;                  ///< the dataset folder
  io::DatasetFormat format = io::DatasetFormat::Replica;
  io::SceneLoadOptions load;              ///< frame stride / count
  std::string out_dir;                    ///< output folder (created)
  std::string classes_path;               ///< class names, one per line (default: the scene's class_names.txt)
  std::string cloud_path;                 ///< point cloud or mesh (default: the scene's cloud, else its mesh)
  std::string gt_path;                    ///< per-point labels for evaluation (default: the cloud's `label`, else the scene's label file)
  std::string clip_weights, clip_config;  ///< open_clip .safetensors and its config (pyramid / dense)
  std::string features = "naclip";        ///< pyramid | maskclip | clearclip | sclip | naclip | simulated (dense = maskclip); default: clip::kDefaultDenseMethod
  int feature_views = 0;                  ///< features (and language supervision) from this many evenly spaced views only; 0 = all (train.feature_views)
  std::string feature_cache;              ///< CLIP feature cache folder (default OUT_DIR/cache/features; share it between runs of a scene)
  Method method = Method::SPNeRF;
  Ablation ablation;
  /** \brief Overrides: {"superpoints": {k_threshold, min_segment_size}, "train": LanguageTrainerConfig
    * JSON, "merge": {samples_per_superpoint, affinity_count, affinity_weight, temperature,
    * scale_selection}, "simulated": {dim, seed, ...}, "renders": {views}}. */
  nlohmann::json config = nlohmann::json::object ();
  bool resume = false;                    ///< continue an interrupted training from its checkpoint
  bool force = false;                     ///< recompute every stage
  std::uint64_t seed = 0;                 ///< training / sampling seed
  double max_memory_mib = 0;              ///< refuse to run when the estimate exceeds this (0 = available RAM)
  int checkpoint_every = 200;             ///< training steps between checkpoints
  bool renders = true;                    ///< write renders/ (PNG pictures)
  bool demo = false;                      ///< the scene is the built-in demo (report wording)
  /** \brief Called once the output folder is locked, before the scene is read (the demo
    * writes its generated scene here, so two runs never write it at once). */
  std::function<void ()> prepare;
};

struct SegmentResult
{
  std::vector<int> labels;              ///< class per cloud point (−1 = none)
  std::vector<std::string> class_names;
  nlohmann::json report;                ///< what report.json holds
};

/** \brief Runs the job and writes OUT_DIR (see doc/tutorial.md for the files). Progress goes
  * to log. Throws InputError for bad inputs (naming the file), std::runtime_error otherwise;
  * outputs are written atomically, so an interrupted run never leaves a half-written file. */
SegmentResult
runSegmentation (const SegmentOptions& options, std::ostream& log);

/** \brief The folder names and files of a finished run. */
struct OutputLayout
{
  static constexpr const char* kLabels = "labels.txt";
  static constexpr const char* kLabeledPly = "labeled.ply";
  static constexpr const char* kSuperpointsPly = "superpoints.ply";
  static constexpr const char* kField = "field.bin";
  static constexpr const char* kEmbeddings = "embeddings.bin";   ///< superpoint embeddings (queries)
  static constexpr const char* kText = "text_embeddings.bin";    ///< class + negative embeddings
  static constexpr const char* kClasses = "classes.txt";
  static constexpr const char* kReportJson = "report.json";
  static constexpr const char* kReportMd = "report.md";
  static constexpr const char* kRenders = "renders";
  static constexpr const char* kManifest = "stages.json";
  static constexpr const char* kLock = ".lock";
};

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
