/*
 * pcl_spnerf — training loop of the radiance field over a set of posed images.
 */
#pragma once

#include <pcl/spnerf/field/adam.h>
#include <pcl/spnerf/field/losses.h>
#include <pcl/spnerf/field/occupancy_grid.h>
#include <pcl/spnerf/field/radiance_field.h>
#include <pcl/spnerf/field/rays.h>
#include <pcl/spnerf/io/posed_image_set.h>

#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Training hyper-parameters (JSON keys = member names; `march` and `field` nested). */
struct TrainerConfig
{
  int rays_per_batch = 4096;
  double lr = 1e-2;         ///< all groups (instant-ngp), Adam betas 0.9 / 0.99
  double lr_decay_to = 0.1; ///< exponential decay: lr * lr_decay_to^(step / steps_for_decay)
  int steps_for_decay = 5000;
  double weight_decay = 1e-6; ///< L2 on MLP weights
  double eps_encoding = 1e-15;
  double eps_network = 1e-15;
  Eigen::Vector3f background =
      Eigen::Vector3f::Zero (); ///< renders and evaluation (and training without random_background)
  /// Training composites every ray over its own uniform random colour (instant-ngp): with a
  /// fixed black background a field can darken a white surface through opacity instead of
  /// colour (seen on ICL-NUIM: grey renders), a random one makes opacity carry no colour.
  bool random_background = true;
  bool huber_rgb = false;     ///< Huber (delta 0.1) instead of MSE on colour
  float depth_weight = 0.f;   ///< > 0 and the set has depth: + w * depth L1 (metres)
  float density_weight = 0.f; ///< > 0 with cloud points: + w * density loss (eq. 5)
  int density_points_per_batch = 4096;
  DensityLossMode density_mode = DensityLossMode::kOccupancy;
  int occupancy_resolution = 128;
  int occupancy_dilation = 2; ///< cells around cloud points marked occupied at start
  /// With a cloud: occupancy stays inside those cells (OccupancyGrid::restrictToOccupied);
  /// false: instant-ngp's rule anywhere in the cube
  bool occupancy_within_cloud = true;
  int occupancy_update_every = 16;
  float occupancy_update_fraction = 0.125f; ///< cells re-sampled per update (random subset)
  bool pixel_jitter = false;                ///< jitter rays within the pixel (targets are still the pixel's value)
  bool depth_guided = false;                ///< with depth: depth-guided sampling (MarchConfig::depth_band)
  int occupancy_warmup = 256; ///< first update at this step (the grid starts from the cloud or all-occupied)
  float occupancy_decay = 0.95f;
  float occupancy_threshold = 0.01f;
  MarchConfig march;
  float transmittance_threshold = 1e-4f;
  /// In (0, 1): before the first step the density network's output bias is set so that the
  /// median training ray starts with this opacity (initDensity); 0: left at 0 (density 1
  /// everywhere). With the cloud's occupancy or depth-guided sampling a ray marches only a
  /// few centimetres of occupied space, and at density 1 it starts almost transparent: to
  /// match its pixel the colour network then saturates in the first steps (the sigmoid's
  /// gradient vanishes), and the field sat at the mean colour for ~250 steps (doc/field.md).
  float initial_opacity = 0.5f;
  std::uint64_t seed = 0;

  /** \brief The JSON keys, listed once (read, written, documented). */
  static const config::Table<TrainerConfig>& table ();
  static TrainerConfig fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
  /** \brief Throws InputError("trainer config", ...) on out-of-range values (march included). */
  void validate () const;
};

/** \brief Per-step statistics. */
struct TrainStats
{
  std::int64_t step = 0;
  double loss = 0;         ///< total loss of the step
  double loss_density = 0; ///< of it, the weighted density loss (eq. 5)
  double rgb_mse = 0;      ///< colour MSE of the batch (PSNR = -10 log10)
  double psnr = 0;
  std::int64_t samples = 0;      ///< samples marched through occupied cells
  std::int64_t samples_used = 0; ///< of those, samples before early termination (the rest get no gradient)
  double occupancy = 0;          ///< fraction of occupied grid cells
};

/** \brief Image rendered from the field. */
struct RenderedView
{
  int width = 0, height = 0;
  std::vector<float> rgb;   ///< width * height * 3, row-major, [0,1]
  std::vector<float> depth; ///< width * height, metres along the optical axis (expected depth)
  std::vector<float> opacity;
};

/** \brief Trains a RadianceField<float> on random ray batches drawn across all training images
  * (image and pixel uniform, jittered within the pixel), rendered through an occupancy grid
  * (initialised from the point cloud when given) with the volume renderer; Adam with exponential
  * decay. Deterministic given the seed and the thread count; checkpoints (field, optimizer,
  * occupancy, RNG, step) resume bit-identically on one thread.
  * Images are decoded once at construction and kept as float RGB.
  */
class RadianceFieldTrainer
{
public:
  /** \param[in] images the training views \param[in] tf world -> unit cube
    * \param[in] field_config architecture \param[in] config training parameters */
  RadianceFieldTrainer (const io::PosedImageSet& images, const UnitCubeTransform& tf,
                        const RadianceFieldConfig& field_config, const TrainerConfig& config);

  /** \brief World-coordinate points of the scene's cloud: initialise the occupancy grid and supply
    * the density-loss points. */
  void setCloud (const std::vector<Eigen::Vector3f>& world_points);

  /** \brief One optimisation step. */
  TrainStats step ();
  /** \brief Runs until `steps` total steps or `max_seconds` wall time (0 = no limit); the callback
    * (nullable) sees every step's stats and may return false to stop. */
  void train (std::int64_t steps, double max_seconds, const std::function<bool (const TrainStats&)>& callback);

  /** \brief Renders a full view (all pixel centres). */
  RenderedView render (const io::PinholeCamera& cam, const io::Pose& c2w) const;
  /** \brief Mean PSNR (dB) of the rendered views against the images of `set`.
    * \param[out] per_view PSNR of each view (nullable)
    * \param[in] on_view called with (index, ground truth, render) of each view, e.g. to save the
    * pictures without rendering twice (empty: not called) */
  double
  evaluatePsnr (const io::PosedImageSet& set, std::vector<double>* per_view = nullptr,
                const std::function<void (std::size_t, const io::ImageRGB8&, const RenderedView&)>& on_view = {}) const;

  /** \brief Changes the weight of the density loss (eq. 5) from the next step on (SPNeRF's
    * progressive schedule turns it on in its last stage). */
  void setDensityWeight (float w) { config_.density_weight = w; }
  const TrainerConfig& config () const { return config_; }

  RadianceField<float>& field () { return *field_; }
  const OccupancyGrid& occupancy () const { return grid_; }
  std::int64_t stepCount () const { return step_; }
  const UnitCubeTransform& transform () const { return tf_; }

  /** \brief Checkpoint: field, optimizer state, occupancy grid, RNG, step (atomic write). */
  void saveCheckpoint (const std::string& path) const;
  /** \brief Restores a checkpoint written by a trainer with the same architecture. The cloud is an
    * input, not part of the checkpoint: call setCloud() first (the checkpoint's grid then replaces
    * the one setCloud() made). */
  void loadCheckpoint (const std::string& path);
  /** \brief The checkpoint's content as a stream (for checkpoints that embed it, e.g. the
    * language trainer's single-file checkpoint). */
  void saveState (std::ostream& os) const;
  /** \brief Reads what saveState() wrote; name is used in error messages. */
  void loadState (std::istream& is, const std::string& name);

private:
  /** Renders rays: march, field forward, volume render; keeps what backward needs when train. */
  struct Batch;
  /** Training rays: march, field forward with the backward context kept in b, render. */
  void renderRays (const RayBatch& rays, const float* jitter, const float* depth_t, Batch& b,
                   const VecX<float>& background) const;
  /** Sets the density network's output bias to log(σ0), σ0 = −ln(1 − initial_opacity) / L with L
    * the median over 4096 training rays (a fixed seed, the trainer's own sampling and marching)
    * of the length of occupied space each ray marches (Σ dt). */
  void initDensity ();

  TrainerConfig config_;
  UnitCubeTransform tf_;
  std::vector<io::PinholeCamera> cams_;
  std::vector<io::Pose> poses_;
  std::vector<std::vector<float>> rgb_;   ///< per image, HxWx3 in [0,1]
  std::vector<std::vector<float>> depth_; ///< per image, empty when none
  std::unique_ptr<RadianceField<float>> field_;
  std::unique_ptr<Adam<float>> opt_;
  OccupancyGrid grid_;
  Mat3X<float> cloud_unit_;
  std::mt19937_64 rng_;
  std::int64_t step_ = 0;
};

} // namespace field
} // namespace spnerf
} // namespace pcl
