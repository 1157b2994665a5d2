/*
 * pcl_spnerf — the one typed specification of a pcl_spnerf_segment run: what the command line
 * sets ("run", "demo") and the configuration of each stage ("superpoints", "train", "merge",
 * "baseline", "simulated", "clip", "renders"), one config::Table tree.
 *
 * Everything that describes a run reads it: pcl_spnerf_segment's options are generated from the
 * "run" and "demo" tables (apps/common/spec_options.h: one option per key), `--config FILE`
 * fills the stage sections, pcl_spnerf_batch checks a manifest's options against the same
 * tables in-process, report.json records every key as used ("effective_config"), and
 * doc/parameters.md documents the keys with their defaults (checked by test_segment_config).
 *
 * Parsed once and strictly (RunSpec::fromJson): an unknown key or a value of the wrong type or
 * range is an InputError naming the file, the key path and, for a near miss, the closest known
 * key ("run.json: train.languag_start: unknown key, did you mean train.language_start?");
 * pcl_spnerf_segment exits 2 on it before anything is written. A key that is set but does
 * nothing in this run is a warning naming it and why (RunSpec::warnings).
 */
#pragma once

#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/merging/baselines.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** \brief "run": what pcl_spnerf_segment's command line sets, one option per key (the key with
  * dashes: feature_views is --feature-views; scene_dir is the positional SCENE_DIR, and
  * `--demo OUT_DIR` sets demo and out). */
struct RunOptions
{
  std::string scene_dir;          ///< the dataset folder (with demo: OUT_DIR/scene)
  std::string format = "replica"; ///< io::parseDatasetFormat (with demo: synthetic)
  std::string scene;              ///< scene inside a dataset root (Replica: room0 ...)
  std::string out;                ///< output folder (locked while a run uses it)
  std::string classes;            ///< class names, one per line (default: the scene's class_names.txt)
  std::string cloud;              ///< point cloud or mesh (default: the scene's cloud, else its mesh)
  std::string gt; ///< per-point labels for evaluation (default: the cloud's `label`, else the scene's label file)
  std::string clip_weights, clip_config; ///< open_clip .safetensors and its config
  /** \brief The feature extractor; "" = the default: simulated for the demo without clip_weights,
    * else clip::kDefaultDenseMethod (effectiveFeatures). */
  std::string features;
  int feature_views = 0;         ///< language supervision from this many evenly spaced views (0 = all)
  std::string feature_cache;     ///< CLIP feature cache folder (default OUT_DIR/cache/features)
  std::string method = "spnerf"; ///< pipeline::methods ()
  std::string ablation = "none"; ///< pipeline::ablationNames ()
  std::string config;            ///< the JSON file of the stage sections (--config)
  bool resume = false;           ///< continue an interrupted training from its checkpoint
  bool force = false;            ///< recompute every stage
  int threads = 0;               ///< OpenMP threads (0 = all cores; the app sets them)
  std::uint64_t seed = 0;        ///< training / sampling seed (with demo also the scene's)
  int stride = 1;                ///< keep every stride-th frame
  int max_frames = 0;            ///< keep at most this many frames (0 = all)
  double max_memory = 0;         ///< MiB: refuse a run whose estimate exceeds it (0 = available RAM)
  int checkpoint_every = 200;    ///< training steps between checkpoints (0 = none)
  bool no_renders = false;       ///< do not write renders/
  int holdout_every = 0;         ///< hold out frame i when i % K == K / 2 and report its PSNR (0 = none)
  std::string estimate_memory;   ///< write the training's memory estimate here and stop
  bool demo = false;             ///< the built-in demo scene, generated into OUT_DIR/scene
  bool scene_only = false;       ///< with demo: write the scene and stop
  static const config::Table<RunOptions>& table ();
};

/** \brief "demo": the built-in demo scene (run.demo); defaults are SyntheticSceneConfig's. */
struct DemoOptions
{
  std::string layout = simulation::SyntheticSceneConfig ().layout;
  int views = simulation::SyntheticSceneConfig ().views;
  int points = simulation::SyntheticSceneConfig ().points;
  float depth_noise = 0.f;                     ///< depth std at 1 m (m), growing as depth²
  float depth_holes = 0.f;                     ///< fraction of each view's hit pixels without depth
  std::vector<float> pose_jitter = {0.f, 0.f}; ///< metres, degrees: std per axis of the poses handed out
  /** \brief The scene's parameters; the seed is the run's, or SyntheticSceneConfig's when 0. */
  simulation::SyntheticSceneConfig sceneConfig (std::uint64_t run_seed) const;
  static const config::Table<DemoOptions>& table ();
};

/** \brief "superpoints": SupervoxelGraphCut's parameters, the component's defaults (the
  * point-cloud cap superpoints::kDefaultMaxSegmentFraction included). */
struct SuperpointsConfig
{
  float k_threshold = superpoints::GraphCutOptions ().k_threshold;
  int min_segment_size = superpoints::GraphCutOptions ().min_segment_size;
  std::optional<int> max_segment_size; ///< when set, the cap in points (0 = none), every graph
  double max_segment_fraction = superpoints::kDefaultMaxSegmentFraction; ///< else: point clouds
  /** \brief Sets the parameters on a SupervoxelGraphCut. */
  template <typename Cut>
  void applyTo (Cut& cut) const
  {
    cut.setKThreshold (k_threshold);
    cut.setMinSegmentSize (min_segment_size);
    if (max_segment_size)
      cut.setMaxSegmentSize (*max_segment_size); // the granularity knob of doc/superpoints.md
    else
      cut.setMaxSegmentFraction (max_segment_fraction);
  }
  static const config::Table<SuperpointsConfig>& table ();
};

/** \brief "merge": AffinityMerger (paper §3.3). */
struct MergeConfig
{
  int samples_per_superpoint = 32; ///< AffinityMerger's default
  int affinity_count = merging::MergeParams ().affinity_count;
  float affinity_weight = merging::MergeParams ().affinity_weight;
  std::string affinity_scaling = "paper"; ///< "paper" | "weighted"
  float temperature = merging::MergeParams ().temperature;
  std::string scale_selection = "best"; ///< "best" | "mean"
  bool calibrated = false;              ///< the `spnerf calibrated` row (MergeParams::calibrated)
  /** \brief AffinityMerger's parameters (samples_per_superpoint is set apart, setSamplesPerSuperpoint). */
  merging::MergeParams toParams (bool use_affinity = true) const;
  static const config::Table<MergeConfig>& table ();
};

/** \brief "baseline": the other rows of doc/baselines.md; unset = the method's default. */
struct BaselineConfig
{
  float temperature = merging::kDefaultTemperature;
  std::string scale_selection = "best";
  std::optional<int> view_stride;
  float resolution = 0.5f;
  float crop = merging::baselines::RenderProjectParams ().crop;
  std::optional<float> depth_tol_abs;
  std::optional<float> depth_tol_rel;
  float scale_index = merging::baselines::Fusion2DParams ().scale_index;
  bool superpoint_affinity = false;
  bool calibrated = false; ///< fusion2d-superpoints: the `fusion2d superpoints calibrated` row
  static const config::Table<BaselineConfig>& table ();
};

/** \brief "clip": the CLIP extractors' parameters; unset = the extractor's default (the dense
  * methods' differ per method, doc/clip.md). */
struct ClipConfig
{
  std::optional<int> scales;
  std::optional<float> min_ratio, max_ratio, stride_ratio;
  std::optional<int> batch;
  std::optional<int> short_side, long_side, window, stride;
  std::optional<bool> pamr;
  std::optional<int> pamr_steps;
  std::optional<std::vector<int>> pamr_dilations;
  std::optional<float> gaussian_std;
  std::optional<int> pamr_stride, pamr_chunk;
  static const config::Table<ClipConfig>& table ();
};

/** \brief "renders": the pictures of renders/. */
struct RendersConfig
{
  std::optional<std::string>
      query; ///< class of relevancy.png (unset: the least frequent predicted class with >= 1 % of the points)
  float clip_top = 0.12f; ///< fraction of the scene's height cut from the top of the 3D pictures
  static const config::Table<RendersConfig>& table ();
};

/** \brief A whole run: the command line's sections and the stages' configuration. */
struct RunSpec
{
  RunOptions run;
  DemoOptions demo;
  SuperpointsConfig superpoints;
  /** "train": LanguageTrainerConfig, seed defaulting to run.seed. */
  language::LanguageTrainerConfig train;
  MergeConfig merge;
  BaselineConfig baseline;
  /** "simulated": SimulatedFeatureParams (preset first, seed defaulting to run.seed + 1). */
  simulation::SimulatedFeatureParams simulated;
  ClipConfig clip;
  RendersConfig renders;

  std::set<std::string> given;  ///< key paths that were set ("run.method", "train.seed", ...)
  std::set<std::string> preset; ///< those of them only the demo preset set (no warning names them)
  /** \brief The stage sections as given (the demo preset, the config file and the in-memory
    * sections merged; report.json "config"). */
  nlohmann::json config = nlohmann::json::object ();
  std::string config_source; ///< where the sections came from, for messages ("run.json")

  /** \brief Parses j = {"run": {...}, "demo": {...}, "train": {...}, ...} strictly. The stage
    * sections are, in increasing precedence: the demo preset (run.demo, pcl_spnerf/data/
    * demo_preset.json), the file run.config, the sections of j. source names j in errors
    * ("command line", a manifest); errors in the config file name the file. Checks the
    * combination (the method's ablation, demo keys without demo, ...) and resolves the
    * defaults that depend on others (features, the demo's format and scene folder). */
  static RunSpec fromJson (const nlohmann::json& j, const std::string& source = "config");
  /** \brief Every key with its value (defaults filled in; null = the stage's own default). */
  nlohmann::json toJson () const;
  /** \brief Whether this key path was set. */
  bool isSet (const std::string& path) const { return given.count (path) > 0; }
  /** \brief Every key path ("run.method", "train.trainer.lr", ...; arrays of objects as
    * "train.language.grids[].n_levels"). */
  static std::vector<std::string> keys ();
  static const config::Table<RunSpec>& table ();

  /** \brief The feature extractor this run uses (run.features, or its default). */
  std::string effectiveFeatures () const;
  bool simulatedFeatures () const { return effectiveFeatures () == "simulated"; }
  /** \brief The keys that are set but do nothing in this run, each as "key: why" (clip.* with
    * simulated features, clip.batch with a dense method, merge.affinity_weight under the paper's
    * scaling, a key the method's recipe forces, ...). pcl_spnerf_segment prints them as
    * warnings and report.json lists them. */
  std::vector<std::string> warnings () const;
};

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
