/*
 * pcl_spnerf — SIMULATED CLIP-like features from ground-truth label images.
 *
 * Real CLIP weights cannot be obtained on the development machines, so benchmarks of the
 * pipeline use this extractor. It is never used unless asked for by name ("simulated"), and
 * results obtained with it are simulation results, not CLIP results.
 */
#pragma once

#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/features/feature_extractor.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{

namespace simulation
{
/** \brief Parameters of the simulated extractor (model, presets and their reasons in
  * doc/simulated_features.md). The member defaults are preset `v1`, the model before the error
  * modes of simulation v2 (instance / part fields, confusions, generic small crops are off),
  * the model before v2 (tests/tools/simulated_v1_reference.py re-implements it), so C++ callers
  * keep their behaviour;
  * fromPreset ("realistic") / ("hard") turn them on, and the `simulated` config object
  * (fromJson, used by pcl_spnerf_segment and the demo) defaults to `realistic`. The lengths,
  * strength and crop scale below are realistic's; they act only with their amplitude > 0. */
struct SimulatedFeatureParams
{
  std::string preset = "v1";    ///< the preset these values started from (recorded; the v1 model keeps the v1 identity)
  int dim = 512;                ///< D (ViT-B/16's joint space)
  std::uint64_t seed = 1;       ///< class directions, text noise, view noise, fields, confusions
  float generic_share = 0.8f;   ///< cosine of every class image embedding with the shared generic direction
                                ///< (→ inter-class image similarity generic_share², 0.64: CLIP image
                                ///< embeddings of different indoor objects are similar)
  float center_weight = 2.f;    ///< crop mixture: the central half of the crop counts 1 + center_weight times
  float view_noise = 0.15f;     ///< per (view, class) perturbation of the class embedding (norm ratio)
  float pixel_noise = 0.05f;    ///< per grid-cell noise (norm ratio)
  float text_alignment = 0.30f; ///< weight of the class image embedding in its text embedding
  float text_modality = 0.90f;  ///< weight of the shared text-modality direction (CLIP's modality gap)
  float text_noise = 0.12f;     ///< per class text noise (norm ratio) — "a chair" ≠ the mean chair crop
  std::vector<float> scales = features::lerfScales (); ///< crop sizes (fraction of the image height)
  float grid_stride = 8.f;                             ///< pixels between stored cells
  // --- simulation v2 (amplitudes 0 in preset v1; realistic values in comments) ---
  float instance_noise = 0.f;   ///< (realistic 0.15) std of the instance field's weight on each class direction
  float instance_length = 1.0f; ///< its correlation length (m): corr(d) = exp(-d² / 2 L²)
  float part_noise = 0.f;       ///< (realistic 0.2) std of the part field's weight on each class direction
  float part_length = 0.25f;    ///< its correlation length (m)
  float confusion_rate = 0.f; ///< (realistic 0.1) probability that a (class, view) pair is pulled towards a near class
  float confusion_strength = 0.6f; ///< how far: e ← normalize((1 − s) e + s e_near); > 0.5 flips the pure crop
  float small_crop_generic =
      0.f; ///< (realistic 1.0) generic weight added at the smallest crops (× the crop's class mass)
  float small_crop_scale = 0.2f; ///< crop size (fraction of the image height) where that extra vanishes (linear ramp)

  /** \brief A named preset: "v1" (the member defaults), "realistic" or "hard"; InputError(context)
    * for another name. */
  static SimulatedFeatureParams fromPreset (const std::string& name, const std::string& context = "simulated.preset");
  /** \brief Parses a `simulated` config object strictly: "preset" first (default "realistic"),
    * then every other key overrides it; an unknown key or a value of the wrong type or range
    * is an InputError naming "<context>.<key>". `seed` falls back to default_seed. */
  static SimulatedFeatureParams fromJson (const nlohmann::json& j, std::uint64_t default_seed,
                                          const std::string& context = "config simulated");
  /** \brief The same, errors naming where.source and the key path below where.path
    * ("run.json: simulated.part_nosie: unknown key, did you mean simulated.part_noise?"). */
  static SimulatedFeatureParams fromJson (const nlohmann::json& j, std::uint64_t default_seed,
                                          const config::Where& where);
  /** \brief Every parameter (what report.json records as "simulated_params"). */
  nlohmann::json toJson () const;
  /** \brief The fields, listed once (fromJson, toJson and the documented keys). */
  static const config::Table<SimulatedFeatureParams>& table ();
  /** \brief True when none of the v2 error modes is on (the features are v1's). */
  bool isV1Model () const;
  /** \brief InputError(context) for a value out of range. */
  void validate (const std::string& context = "simulated features") const;
};

/** \brief The fixed similarity structure of simulation v2: the semantic groups ("furniture",
  * "soft furnishings", "structure", "small objects") a class name belongs to (lower case,
  * exact names, a name may be in two groups; empty when in none). */
std::vector<std::string>
simulatedClassGroups (const std::string& class_name);

/** \brief For every class, its near classes (sharing a group). A class in no group, or alone
  * in its groups, has every other class as near (a confusion then goes anywhere). */
std::vector<std::vector<int>>
simulatedNearClasses (const std::vector<std::string>& class_names);

/** \brief A smooth random scalar field over world space: a sum of F random Fourier features,
  * f(x) = sqrt(2/F) Σ_j cos(ω_j·x + φ_j), ω_j ~ N(0, I / L²), φ_j ~ U(0, 2π), so that over the
  * draws E f = 0, E f² = 1 and corr(f(x), f(y)) = exp(-|x − y|² / 2 L²). Deterministic in the
  * key. */
class SmoothWorldField
{
public:
  static constexpr int kFeatures = 32;
  SmoothWorldField () = default;
  SmoothWorldField (std::uint64_t key, float length);
  float operator() (const Eigen::Vector3f& x) const;

private:
  Eigen::Matrix<float, 3, kFeatures> omega_ = Eigen::Matrix<float, 3, kFeatures>::Zero ();
  Eigen::Matrix<float, 1, kFeatures> phase_ = Eigen::Matrix<float, 1, kFeatures>::Zero ();
};

/** \brief The mixture behind one frame's simulated features, for tests and inspection: the
  * per-view basis (rows: C view class embeddings, the generic direction, kNoiseBasis noise
  * directions, then — v2 with fields — the C clean class directions carrying the instance and
  * part offsets) and per scale a grid of weights over those rows. A cell's feature is
  * normalize(weights · basis). */
struct SimulatedMixture
{
  static constexpr int kNoiseBasis = 8;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> basis;
  std::vector<features::GridImageFeatures::Grid> grids;
  int num_classes = 0;
  bool has_offsets = false;     ///< the last C basis rows carry the instance + part offsets
  std::vector<int> confused_to; ///< per class: the near class it is pulled towards in this view, −1 = none
  /** per grid cell (row-major over the grid), only with the fields on (else empty): the world
    * point the offsets were evaluated at and the class of the centre pixel (−1: unlabelled
    * centre or no pixel of its class with depth within half a stride; no offsets) */
  std::vector<Eigen::Vector3f> cell_points;
  std::vector<int> cell_class;
};

/** \brief Turns per-pixel labels into CLIP-like features: one embedding direction per class
  * sharing a generic component (unlabelled pixels are pure generic "stuff"), crop features
  * as a centre-weighted mixture of the classes inside the crop (so large crops bleed across
  * object boundaries), per-view and per-cell noise, and text embeddings that are noisy copies
  * of the class directions pushed into a shared text subspace; the canonical negatives
  * ("object", "things", "stuff", "texture") are text embeddings of the generic direction. */
class SimulatedFeatureExtractor : public features::FeatureExtractor
{
public:
  /** \param[in] num_classes classes of the label images (ids 0..num_classes-1); without their
    *            names a confusion goes to any other class */
  SimulatedFeatureExtractor (int num_classes, const SimulatedFeatureParams& params = SimulatedFeatureParams ());
  /** \param[in] class_names the scene's classes (ids = index): their names give the near classes
    *            of the confusions (simulatedNearClasses) */
  SimulatedFeatureExtractor (const std::vector<std::string>& class_names,
                             const SimulatedFeatureParams& params = SimulatedFeatureParams ());

  std::string name () const override { return "simulated"; }
  std::string identity () const override;
  int dim () const override { return params_.dim; }
  std::vector<float> scales () const override { return params_.scales; }
  /** \brief Needs the frame's label image (PosedImageSet::loadLabels) and, with the instance or
    * part field on, its depth and pose (each cell's world point); the per-view noise and the
    * confusions depend on the frame index i. Thread-safe. */
  features::ImageFeatures::ConstPtr extract (const io::PosedImageSet& images, std::size_t i) const override;
  /** \brief The mixture extract() turns into features (for tests). */
  SimulatedMixture mixture (const io::PosedImageSet& images, std::size_t i) const;
  /** \brief The near class class c is pulled towards in view i, −1 when none (rate confusion_rate). */
  int confusion (std::size_t view, int c) const;
  /** \brief The instance and part offsets at world point x of an object of class c: per class
    * c', instance_noise · f_inst(c, c')(x) + part_noise · f_part(c, c')(x). */
  Eigen::VectorXf offsets (int c, const Eigen::Vector3f& x) const;
  /** \brief The two fields separately (unit variance), for tests: kind 0 instance, 1 part. */
  float field (int kind, int c, int c2, const Eigen::Vector3f& x) const;
  /** \brief The frame's label image (not its colour) and the frame index; with the fields on,
    * also its depth image and pose. */
  std::string frameIdentity (const io::PosedImageSet& images, std::size_t i) const override;
  features::ImageFeatures::ConstPtr deserialize (BinaryReader& in) const override;

  /** \brief Text embeddings of the classes (num_classes × D, unit rows). */
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> textEmbeddings () const;
  /** \brief The K canonical negatives (K × D, unit rows). */
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> negativeEmbeddings (int k = 4) const;
  /** \brief The clean image-side class directions (num_classes × D), for tests. */
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& classDirections () const
  {
    return class_dirs_;
  }

  const SimulatedFeatureParams& params () const { return params_; }

  const std::vector<std::vector<int>>& nearClasses () const { return near_; }

private:
  void init ();
  bool hasFields () const { return params_.instance_noise != 0.f || params_.part_noise != 0.f; }
  Eigen::VectorXf randomUnit (std::uint64_t stream) const;
  int num_classes_;
  std::vector<std::string> class_names_;
  std::vector<std::vector<int>> near_;
  std::vector<SmoothWorldField> inst_fields_, part_fields_; ///< C × C each, index c * C + c2
  SimulatedFeatureParams params_;
  Eigen::VectorXf generic_, text_modality_;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> class_dirs_;
};

} // namespace simulation
} // namespace spnerf
} // namespace pcl
