/*
 * pcl_spnerf — the SPNeRF training procedure (§3.1-3.2): radiance field + language field,
 * L_rgb, L_lang (eq. 2), L_c_batch (eq. 3-4), L_density (eq. 5), progressive schedule.
 */
#pragma once

#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/field/adam.h>
#include <pcl/spnerf/field/language_network.h>
#include <pcl/spnerf/field/trainer.h>
#include <pcl/spnerf/language/consistency_loss.h>
#include <pcl/spnerf/language/language_loss.h>
#include <pcl/spnerf/language/ray_sampler.h>
#include <pcl/spnerf/language_field.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace language
{
/** \brief Everything the SPNeRF training procedure takes (JSON: the member names; the nested
  * "radiance", "trainer" and "language" objects use their own classes' keys). The default is
  * the paper's structure: RGB only → + L_lang → + L_c_batch and L_density. */
struct LanguageTrainerConfig
{
  field::RadianceFieldConfig radiance;
  field::TrainerConfig trainer; ///< the RGB / occupancy part
  field::LanguageNetworkConfig language;
  std::int64_t steps = 3000;             ///< total steps
  std::int64_t language_start = 600;     ///< stage 2 starts (L_lang joins)
  std::int64_t consistency_start = 1800; ///< stage 3 starts (L_c_batch and L_density join)
  int language_rays_per_batch = 1024;
  double language_lr = 1e-2;
  /** \brief 0: the language lr decays like the radiance field's (x trainer.lr_decay_to per
    * trainer.steps_for_decay, on); > 0: it reaches language_lr x trainer.lr_decay_to after this
    * many language steps and stays there (LERF's schedule, doc/baselines.md). */
  std::int64_t language_lr_decay_steps = 0;
  LanguageLossParams language_loss;
  /// Language samples per ray: the k of largest weight (LERF: 24, lerf.py num_lerf_samples);
  /// 0 = every marched sample
  int language_samples_per_ray = 0;
  /** \brief What the network's scale input is and what a ray is supervised with, per ray with a
    * continuous crop index k drawn uniformly in [0, n − 1] (n crop scales):
    *  - Spnerf: input = the world size of the crop at the sample, crop(k) · H/f_y · t (unit-cube
    *    units; language::sampleScale), target = the features at index k (normalised);
    *  - Lerf (kerrj/lerf: lerf.py, pyramid_embedding_dataloader.py): input = (k / (n − 1)) ·
    *    W/f_x · distance in LERF's scene units (lerfSceneUnit), target = the two neighbouring
    *    crops' features mixed linearly, not renormalised. */
  enum class ScaleConvention
  {
    Spnerf,
    Lerf
  };
  ScaleConvention scale_convention = ScaleConvention::Spnerf;
  bool use_consistency = true; ///< the "w/o consistency" ablation turns it off
  float consistency_weight = 0.1f;
  float consistency_delta = 0.2f; ///< δ of eq. 3, a distance between unit embeddings
  /// eq. 3 on the embeddings with the batch mean removed (consistencyLoss `centered`): the
  /// plain form squeezes the whole field into a cone (doc/field.md); false = the plain form
  bool consistency_centered = true;
  int consistency_pairs = 1024;
  int consistency_scales = 3;   ///< S of eq. 4: crop scales spread over the training range
  float density_weight = 0.01f; ///< λ of eq. 5 (0 disables it)
  /** \brief Where the language rays go: Uniform over the pixels of the feature views (LERF; the
    * default), or Balanced (not the paper's: BalancedPixelSampler, label-free, rare features get
    * as many rays as common ones with power 1; doc/field.md "Where the field loses its own
    * features"). */
  enum class RaySampling
  {
    Uniform,
    Balanced
  };
  RaySampling ray_sampling = RaySampling::Uniform;
  BalancedSamplingParams balanced; ///< with Balanced (its seed is this config's seed)
  int feature_views =
      0; ///< language rays from this many evenly spaced views only (featureViews; 0 = all): the feature cost scales with it, the RGB field still sees every view
  std::uint64_t seed = 0;

  /** \brief The JSON keys ("train" of doc/parameters.md), listed once: read, written and
    * documented from here and from the tables of the sections (radiance, trainer, language). */
  static const config::Table<LanguageTrainerConfig>& table ();
  /** \brief Strict read (unknown keys and wrong types are InputErrors naming where.source and
    * the key path, with the closest key for a near miss), then validate(). */
  static LanguageTrainerConfig fromJson (const nlohmann::json& j, const config::Where& where);
  static LanguageTrainerConfig fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
  /** \brief Throws InputError on out-of-range values (the sections included). */
  void validate () const;
};

/** \brief Statistics of one step. */
struct LanguageTrainStats
{
  std::int64_t step = 0;
  int stage = 1;
  /// loss_rgb: the photometric loss alone (L_rgb, + the depth loss when it is on); loss_density
  /// the weighted L_density of stage 3, which the RGB trainer adds to its own step
  double loss_rgb = 0, psnr = 0, loss_language = 0, loss_consistency = 0, loss_density = 0;
  double seconds = 0;    ///< wall time of the step
  std::int64_t rays = 0; ///< rays rendered in the step (RGB + language)
  /// What the step evaluated (for FLOP counts, bench/bench_step): RGB samples marched (all of
  /// them go through the radiance field), language samples through the language network
  /// (after language_samples_per_ray) and marched for their weights, consistency points
  /// (pairs x 2 x scales) and density-loss points
  std::int64_t samples_rgb = 0, samples_language = 0, samples_language_marched = 0;
  std::int64_t consistency_points = 0, density_points = 0;
};

/** \brief Trains the radiance field (through field::RadianceFieldTrainer) and, from stage 2 on,
  * the language network: each step renders language_rays_per_batch rays with the radiance
  * field's weights (detached), each ray supervised at a random crop scale by the image
  * features, and from stage 3 on adds the consistency loss on pairs of cloud points inside
  * the same superpoint at consistency_scales scales and the density loss at cloud points. */
class LanguageTrainer
{
public:
  /** \param[in] images training views \param[in] cloud world points of the scene (density loss,
    * occupancy, consistency pairs) \param[in] superpoint_labels superpoint id per cloud point (−1 none)
    * \param[in] extractor the supervision \param[in] config the schedule */
  LanguageTrainer (const io::PosedImageSet& images, const std::vector<Eigen::Vector3f>& cloud,
                   const std::vector<int>& superpoint_labels, features::FeatureExtractor::ConstPtr extractor,
                   const LanguageTrainerConfig& config);

  /** \brief One step of the schedule. */
  LanguageTrainStats step ();
  /** \brief Runs to config.steps (or until the callback returns false / max_seconds pass). */
  void train (const std::function<bool (const LanguageTrainStats&)>& callback, double max_seconds = 0);

  std::int64_t stepCount () const { return step_; }
  int stage () const;
  /** \brief The world scales (metres) used by the consistency loss and suggested for queries. */
  const std::vector<float>& queryScales () const { return query_scales_; }
  /** \brief The trained field (a copy; the trainer can go on). */
  LanguageField result () const;
  /** \brief What result()'s field records about its training (LanguageFieldInfo). */
  LanguageFieldInfo fieldInfo () const;

  field::RadianceFieldTrainer& radianceTrainer () { return *rgb_; }
  field::LanguageNetwork<float>& languageNetwork () { return net_; }

  /** \brief Checkpoint of the whole state (radiance trainer, language network, its optimizer,
    * RNG, step); resuming continues bit-identically on one thread. */
  void saveCheckpoint (const std::string& path) const;
  void loadCheckpoint (const std::string& path);

private:
  LanguageTrainerConfig config_;
  io::PosedImageSet images_;
  field::UnitCubeTransform tf_;
  features::FeatureExtractor::ConstPtr extractor_;
  std::vector<features::ImageFeatures::ConstPtr> features_; ///< null for views without features (feature_views)
  BalancedPixelSampler sampler_;                            ///< with RaySampling::Balanced
  std::vector<std::size_t> feature_frames_;                 ///< the views that have features
  std::unique_ptr<field::RadianceFieldTrainer> rgb_;
  field::LanguageNetwork<float> net_;
  std::unique_ptr<field::Adam<float>> opt_;
  field::Mat3X<float> cloud_unit_;
  SuperpointPairSampler pairs_;
  std::vector<float> crop_scales_;
  std::vector<float> query_scales_; ///< metres
  float height_over_fy_ = 1.f;
  float width_over_fx_ = 1.f;
  float distance_typ_ = 1.f; ///< metres
  float lerf_unit_ = 1.f;    ///< metres
  std::mt19937_64 rng_;
  std::int64_t step_ = 0;
};

/** \brief The views that supervise the language field: k evenly spaced of n
  * (round(j·(n-1)/(k-1)), the first and the last included), all n when k <= 0 or k >= n. */
std::vector<std::size_t>
featureViews (std::size_t n, int k);

/** \brief Metres per LERF scene unit: nerfstudio's dataparser scales the camera centres, once
  * centred on their mean, so that the largest coordinate is 1 (auto_scale_poses; its rotation
  * to an "up" axis is not applied here, so the unit can differ by up to √3). */
float
lerfSceneUnit (const io::PosedImageSet& images);

/** \brief The unit-cube transform SPNeRF uses: the cloud's bounds with a 5 % margin, grown to
  * include the camera centres (rays start inside the cube). */
field::UnitCubeTransform
sceneTransform (const std::vector<Eigen::Vector3f>& cloud, const io::PosedImageSet& images);

} // namespace language
} // namespace spnerf
} // namespace pcl
