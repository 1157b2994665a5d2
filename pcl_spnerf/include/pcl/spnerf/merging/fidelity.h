/*
 * pcl_spnerf — how well a trained language field reproduces the 2D features it distils.
 */
#pragma once

#include <pcl/spnerf/merging/baselines.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief Parameters of measureFidelity(). */
struct FidelityParams
{
  std::size_t max_points = 4000; ///< points drawn at random from the cloud (0 = every point)
  std::uint64_t seed = 1;        ///< the draw
  /** \brief Projection and depth test of the targets (fusion2d's; scale_index is not used:
    * each observation is read at the crop that matches the world scale, see measureFidelity). */
  baselines::Fusion2DParams visibility;
};

/** \brief The fidelity figures at one world scale. Unit vectors throughout: f̂ the field's
  * feature at the point, t̂ its target (below), q_c the class texts. */
struct ScaleFidelity
{
  float scale = 0.f;        ///< world scale (metres) the field was queried at
  std::size_t points = 0;   ///< sampled points seen by at least one view
  double mean_cos = 0;      ///< mean over the points of cos(f, t)
  double field_cone = 0;    ///< ‖mean f̂‖: 1 = every feature the same direction, ~0 = spread out
  double target_cone = 0;   ///< ‖mean t̂‖
  double agreement = 0;     ///< share of points with arg-max_c f̂·q_c = arg-max_c t̂·q_c
  double loo_agreement = 0; ///< the ceiling: share of observations (point, view) of points seen
                            ///< twice or more whose own feature's arg-max equals that of the mean
                            ///< of the point's other views
  std::size_t loo_observations = 0;
  /// with ground truth: share of the labelled points whose arg-max is their class (NaN without)
  double field_accuracy = std::numeric_limits<double>::quiet_NaN ();
  double target_accuracy = std::numeric_limits<double>::quiet_NaN ();
  /// with ground truth, per class c (the rows of the texts): the labelled points of class c
  /// among the seen ones, and the share of them whose arg-max of f (of t) is c (NaN for none) —
  /// where the overall accuracy, dominated by the large classes, hides a class the field loses
  std::vector<std::size_t> class_points;
  std::vector<double> class_field_accuracy, class_target_accuracy;
  /// with ground truth, per class c: the mean over its points of the margin q̂_c·x − max_{c' ≠ c}
  /// q̂_c'·x for x = f̂ (field) and x = t̂ (target): how far the class wins (> 0) or loses, a finer
  /// figure than the accuracy where the margins are a few hundredths (NaN for no points)
  std::vector<double> class_field_margin, class_target_margin;
};

/** \brief measureFidelity()'s result: one entry per scale. */
struct Fidelity
{
  std::size_t sampled = 0; ///< points drawn
  std::vector<ScaleFidelity> scales;
  /** \brief {"sampled", "scales": [{"scale", "points", "mean_cos", "field_cone", "target_cone",
    * "agreement", "loo_agreement", "loo_observations", "field_accuracy", "target_accuracy",
    * "per_class": {"points", "field_accuracy", "target_accuracy", "field_margin", "target_margin":
    * [...]}}]} (the
    * accuracies only with ground truth; per class in the texts' order, null for a class without
    * points). */
  nlohmann::json toJson () const;
};

/** \brief How well a field reproduces what it was trained on, whatever the features are.
  *
  * On a random subsample of the points and at each world scale s:
  *  - the **target** t of a point is the normalised mean of its 2D features over the views that
  *    see it (baselines::forEachVisibleView: the projection and depth test of fusion2d). Each
  *    observation is read at the crop whose world size at the point's distance d is s — crop
  *    fraction c = s · f_y / (H · d), the inverse of the training rays' scale s(t) = c · H · t / f_y
  *    (language::sampleScale) — as a continuous index into the extractor's crop scales
  *    (features::cropIndex);
  *  - f is the field at the point and scale (embed);
  *  - reported: mean cos(f, t), the cone widths ‖mean f̂‖ and ‖mean t̂‖, how often the arg-max
  *    over the class texts agrees between f and t, and as a ceiling the leave-one-view-out
  *    agreement of the 2D features themselves (the arg-max of one view's feature against that of
  *    the sum of the point's other views; linear in the features, so it is exact).
  * Points no view sees are left out. With gt (one label per point, < 0 or >= C ignored) the
  * arg-max accuracy of f and t against it is added.
  * \param[in] points world points (metres) \param[in] images posed frames (depth where the
  * visibility rule needs it) \param[in] extractor the 2D features the field was trained on
  * \param[in] embed the field (LanguageField::embedFunction) \param[in] world_scales metres
  * \param[in] texts C × D class text embeddings (any norm) \param[in] gt nullable */
Fidelity
measureFidelity (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
                 const features::FeatureExtractor& extractor, const EmbedFunction& embed,
                 const std::vector<float>& world_scales, const EmbeddingMatrix& texts, const std::vector<int>* gt,
                 const FidelityParams& params = FidelityParams ());

} // namespace merging
} // namespace spnerf
} // namespace pcl
