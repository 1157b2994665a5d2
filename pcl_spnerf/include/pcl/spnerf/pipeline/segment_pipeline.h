/*
 * pcl_spnerf — the whole SPNeRF job over a scene folder, as pcl_spnerf_segment runs it:
 * superpoints → features (cached) → training (resumable) → merging → outputs and evaluation.
 *
 * runSegmentation composes the PCL-style stages — SupervoxelGraphCut → LanguageFieldEstimator
 * → LanguageField → AffinityMerger (or a baseline) — in one short function
 * (src/pipeline/segment_pipeline.cpp; one file per stage beside it), plus the bookkeeping a
 * long job needs: an output folder lock, a manifest of stage keys so finished stages are
 * skipped when their inputs did not change (src/pipeline/stage.h), atomic outputs, the
 * estimator's checkpoint for --resume and a memory estimate before loading. The configuration
 * is SegmentConfig (segment_config.h). examples/full_pipeline makes the same stage calls without
 * the bookkeeping and writes the same labels.txt.
 */
#pragma once

#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/pipeline/methods.h>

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
/** \brief Default `superpoints.max_segment_fraction`: on a point cloud no superpoint may grow past
  * this fraction of the points (on a mesh there is no cap, the Segmentator's behaviour). Chosen
  * from the granularity sweep of doc/superpoints.md (SPNeRF's best measured cap: 600 of 20 000). */
constexpr double kDefaultMaxSegmentFraction = 0.03;

struct SegmentOptions
{
  std::string scene_dir; ///< the dataset folder
  io::DatasetFormat format = io::DatasetFormat::Replica;
  io::SceneLoadOptions load; ///< frame stride / count
  std::string out_dir;       ///< output folder (created)
  std::string classes_path;  ///< class names, one per line (default: the scene's class_names.txt)
  std::string cloud_path;    ///< point cloud or mesh (default: the scene's cloud, else its mesh)
  std::string gt_path; ///< per-point labels for evaluation (default: the cloud's `label`, else the scene's label file)
  std::string clip_weights, clip_config; ///< open_clip .safetensors and its config (pyramid / dense)
  std::string features =
      "naclip"; ///< pyramid | maskclip | clearclip | sclip | naclip | simulated (dense = maskclip); default: clip::kDefaultDenseMethod
  int feature_views =
      0; ///< features (and language supervision) from this many evenly spaced views only; 0 = all (train.feature_views)
  std::string
      feature_cache; ///< CLIP feature cache folder (default OUT_DIR/cache/features; share it between runs of a scene)
  std::string method = "spnerf"; ///< a name of methods () (pipeline/methods.h)
  Ablation ablation;
  /** \brief The run configuration JSON (doc/parameters.md; the keys of SegmentConfig:
    * "superpoints", "train", "merge", "baseline", "simulated", "clip", "renders"). */
  nlohmann::json config = nlohmann::json::object ();
  /** \brief The file config came from (named in its errors; "config" when empty). runSegmentation
    * parses config once, strictly, into a SegmentConfig (pipeline/segment_config.h). */
  std::string config_source;
  bool resume = false;        ///< continue an interrupted training from its checkpoint
  bool force = false;         ///< recompute every stage
  std::uint64_t seed = 0;     ///< training / sampling seed
  double max_memory_mib = 0;  ///< refuse to run when the estimate exceeds this (0 = available RAM)
  int checkpoint_every = 200; ///< training steps between checkpoints
  bool renders = true;        ///< write renders/ (PNG pictures)
  bool demo = false;          ///< the scene is the built-in demo (report wording)
  /** \brief Stop after the superpoints and the first frame's features and return the
    * training's memory estimate in report["memory_estimate_mib"] (pcl_spnerf_segment
    * --estimate-memory; pcl_spnerf_batch sizes Slurm tasks with it). Nothing is trained. */
  bool estimate_only = false;
  /** \brief Hold out every K-th frame (i % K == K / 2) from every stage and report the radiance
    * field's PSNR on them (report["heldout_psnr"]); 0 = use every frame. */
  int holdout_every = 0;
  nlohmann::json demo_scene; ///< the demo scene's parameters (recorded in report.json as "demo_scene")
  /** \brief Called once the output folder is locked, before the scene is read (the demo
    * writes its generated scene here, so two runs never write it at once). */
  std::function<void ()> prepare;
};

struct SegmentResult
{
  std::vector<int> labels; ///< class per cloud point (−1 = none)
  std::vector<std::string> class_names;
  nlohmann::json report; ///< what report.json holds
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
  static constexpr const char* kEmbeddings = "embeddings.bin"; ///< superpoint embeddings (queries)
  static constexpr const char* kText = "text_embeddings.bin";  ///< class + negative embeddings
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
