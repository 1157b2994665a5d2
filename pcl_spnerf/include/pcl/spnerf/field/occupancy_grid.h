/*
 * pcl_spnerf — occupancy grid over the unit cube and empty-space-skipping ray marching.
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>
#include <pcl/spnerf/field/rays.h>
#include <pcl/spnerf/field/volume_rendering.h>

#include <cstdint>
#include <functional>
#include <istream>
#include <ostream>
#include <random>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Ray-marching parameters (unit-cube distances). */
struct MarchConfig
{
  float step = 1.7320508f / 512.f; ///< base step dt (sqrt(3)/512: 512 steps along the diagonal)
  float cone_angle = 0.f;          ///< > 0: exponential stepping dt = clamp(t * cone_angle, step, max_step)
  float max_step = 1.7320508f / 64.f;
  float near = 0.f; ///< smallest t
  int max_samples_per_ray = 1024;
  /** \brief Depth-guided sampling (when a ray has a depth t_d > 0): samples stop at t_d + band and the
    * band [t_d - band, t_d + band] is sampled with fine steps of 2 band / fine_samples regardless
    * of occupancy; occupied space before it is marched as usual. */
  float depth_band = 0.02f;
  int depth_fine_samples = 16;

  /** \brief The JSON keys, listed once (read, written, documented). */
  static const config::Table<MarchConfig>& table ();
  static MarchConfig fromJson (const nlohmann::json& j);
  nlohmann::json toJson () const;
  /** \brief Throws InputError("march config", ...) on out-of-range values. */
  void validate () const;
};

/** \brief Binary occupancy over an R^3 grid of cells covering [0,1]^3, with a float value per cell
  * (an EMA of the opacity of one step, as in instant-ngp / nerfacc). A cell is occupied when its
  * value exceeds the threshold; ray marching only emits samples in occupied cells.
  */
class OccupancyGrid
{
public:
  explicit OccupancyGrid (int resolution = 128);

  int resolution () const { return res_; }
  std::size_t numCells () const { return values_.size (); }
  /** \brief Cell index of a unit-cube point (clamped to the grid). */
  std::size_t cellIndex (const Eigen::Vector3f& p) const;
  bool occupiedCell (std::size_t idx) const { return bits_[idx] != 0; }
  bool occupied (const Eigen::Vector3f& p) const { return bits_[cellIndex (p)] != 0; }
  float value (std::size_t idx) const { return values_[idx]; }
  /** \brief Fraction of occupied cells. */
  double occupancyFraction () const;

  /** \brief Marks every cell occupied with value 1 (no prior knowledge). */
  void setAll ();
  /** \brief Occupies exactly the cells containing a point (unit coordinates; points outside the cube
    * are ignored), dilated by `dilation` cells in every direction (a (2 dilation + 1)^3 cube). The
    * occupied cells get value 1, the others 0. */
  void initFromPoints (const Eigen::Ref<const Mat3X<float>>& points, int dilation);
  /** \brief Confines every later update() to the cells occupied now (for a grid initialised
    * from the scene's point cloud: space far from the reconstruction stays empty). Without it,
    * cells that no training ray reaches (behind walls) take whatever density the hash grid's
    * collisions give them, become occupied, and the march crosses them: on ICL-NUIM the grid
    * went from 3 % to 95 % occupied in 900 steps, 32 -> 162 samples per ray. Not saved with the
    * grid (a resumed trainer sets it again from the cloud). */
  void restrictToOccupied ();

  /** \brief EMA update from the density field: for every cell (or, with fraction < 1, a random subset
    * drawn from rng), sample one uniformly random point p in the cell and set
    *   value = max(decay * value, 1 - exp(-density(p) * dt)),
    * then occupied = value > min(threshold, mean value) (nerfacc's rule, so a grid never empties).
    * After restrictToOccupied(), cells outside the mask are neither sampled nor occupied and the
    * mean is over the mask (nerfacc likewise leaves out cells no camera sees).
    * \param[in] density batched density function (3 x B unit points -> B densities)
    * \param[in] dt the step the opacity refers to (normally MarchConfig::step) */
  void update (const std::function<void (const Mat3X<float>&, VecX<float>&)>& density, float decay, float threshold,
               float dt, std::mt19937_64& rng, float fraction = 1.f);

  /** \brief Marches rays through [t_near, t_far] (from intersectUnitCube), skipping unoccupied cells:
    * from t = t_near + jitter * dt, a sample at t (dt = current step) is emitted when its cell is
    * occupied, otherwise t jumps to the first step past the cell's exit. Samples carry the interval
    * [t, t + dt); positions are o + (t + dt/2) d and PackedSamples::t is the interval midpoint.
    * \param[in] jitter per-ray offsets in [0,1) (null: 0) for stratified sampling
    * \param[in] depth_t per-ray depth as unit-cube distance (null or <= 0: none), see MarchConfig
    * Deterministic and thread-count independent (two passes: count, then fill). */
  void march (const RayBatch& rays, const VecX<float>& t_near, const VecX<float>& t_far, const MarchConfig& cfg,
              const float* jitter, const float* depth_t, PackedSamples& out) const;

  void save (std::ostream& os) const;
  void load (std::istream& is, const std::string& source);

private:
  template <typename Emit>
  int marchRay (const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t0, float t1, const MarchConfig& cfg,
                float jitter, float depth_t, Emit&& emit) const;

  int res_;
  std::vector<float> values_;
  std::vector<std::uint8_t> bits_;
  std::vector<std::uint8_t> mask_; ///< empty: no restriction
};

} // namespace field
} // namespace spnerf
} // namespace pcl
