/*
 * pcl_spnerf — the run configuration of pcl_spnerf_segment (`--config run.json`), typed.
 *
 * Parsed once and strictly (SegmentConfig::fromJson): an unknown key or a value of the wrong
 * type is an InputError naming the file, the key path and, for a near miss, the closest known
 * key ("run.json: train.languag_start: unknown key, did you mean train.language_start?");
 * pcl_spnerf_segment exits 2 on it before anything is written. Each struct lists its fields
 * once, in its table (segment_config.cpp), which reads, writes (report.json "effective_config")
 * and lists the keys that doc/parameters.md documents (checked by test_segment_config).
 */
#pragma once

#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/features/simulated_extractor.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/merging/affinity.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>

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
/** \brief "superpoints": SupervoxelGraphCut's parameters; unset = the library default, except
  * the size cap (effectiveMaxSegmentSize). */
struct SuperpointsConfig
{
  std::optional<float> k_threshold;
  std::optional<int> min_segment_size;
  std::optional<int> max_segment_size; ///< points; 0 = no cap; when set it wins over the fraction
  std::optional<double>
      max_segment_fraction; ///< point clouds: cap as a fraction of the points (unset: kDefaultMaxSegmentFraction)
  /** \brief The cap on a superpoint's size: max_segment_size when set (0 = none), else on a
    * point cloud max_segment_fraction (default kDefaultMaxSegmentFraction) of its points, at
    * least 1; none on a mesh (the Segmentator's behaviour). doc/superpoints.md, "Granularity". */
  int effectiveMaxSegmentSize (std::size_t points, bool mesh) const;
  /** \brief Sets the parameters on a SupervoxelGraphCut: the given ones and the effective cap
    * (the others keep the library defaults). */
  template <typename Cut>
  void applyTo (Cut& cut, std::size_t points, bool mesh) const
  {
    if (k_threshold)
      cut.setKThreshold (*k_threshold);
    if (min_segment_size)
      cut.setMinSegmentSize (*min_segment_size);
    cut.setMaxSegmentSize (effectiveMaxSegmentSize (points, mesh)); // the granularity knob of doc/superpoints.md
  }
  static const config::Table<SuperpointsConfig>& table ();
};

/** \brief "merge": AffinityMerger (paper §3.3). */
struct MergeConfig
{
  int samples_per_superpoint = 32;
  int affinity_count = 5;
  float affinity_weight = 1.f;
  std::string affinity_scaling = "paper"; ///< "paper" | "weighted"
  float temperature = 10.f;
  std::string scale_selection = "best"; ///< "best" | "mean"
  bool calibrated = false;              ///< the `spnerf calibrated` row (MergeParams::calibrated)
  /** \brief AffinityMerger's parameters (samples_per_superpoint is set apart, setSamplesPerSuperpoint). */
  merging::MergeParams toParams (bool use_affinity = true) const;
  static const config::Table<MergeConfig>& table ();
};

/** \brief "baseline": the other rows of doc/baselines.md; unset = the method's default. */
struct BaselineConfig
{
  float temperature = 10.f;
  std::string scale_selection = "best";
  std::optional<int> view_stride;
  float resolution = 0.5f;
  std::optional<float> crop;
  std::optional<float> depth_tol_abs;
  std::optional<float> depth_tol_rel;
  std::optional<float> scale_index;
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

/** \brief The whole run configuration. */
struct SegmentConfig
{
  SuperpointsConfig superpoints;
  /** "train": LanguageTrainerConfig (its keys: the leaves of LanguageTrainerConfig().toJson ()),
    * seed defaulting to the run's --seed. */
  language::LanguageTrainerConfig train;
  MergeConfig merge;
  BaselineConfig baseline;
  /** "simulated": SimulatedFeatureParams (preset first, seed defaulting to --seed + 1). */
  features::SimulatedFeatureParams simulated;
  ClipConfig clip;
  RendersConfig renders;

  std::uint64_t run_seed = 0;  ///< the run's --seed (the train and simulated seeds' defaults)
  std::set<std::string> given; ///< key paths the JSON set ("train.seed", "superpoints.k_threshold", ...)
  nlohmann::json raw = nlohmann::json::object (); ///< the JSON as given (report.json "config")

  /** \brief Parses j strictly; source names the file in errors ("run.json"; "config" when the
    * JSON did not come from one). */
  static SegmentConfig fromJson (const nlohmann::json& j, const std::string& source, std::uint64_t run_seed);
  /** \brief Every key with its value (defaults filled in; null = the stage's own default). */
  nlohmann::json toJson () const;
  /** \brief Whether the JSON set this key path. */
  bool isSet (const std::string& path) const { return given.count (path) > 0; }
  /** \brief Every key path ("train.trainer.lr", "merge.temperature", ...; arrays of objects
    * as "train.language.grids[].n_levels"). */
  static std::vector<std::string> keys ();
  static const config::Table<SegmentConfig>& table ();
};

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
