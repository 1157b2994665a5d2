/*
 * pcl_spnerf — rendering a trained radiance field (inference): march, density first, colour
 * only where it counts.
 */
#pragma once

#include <pcl/spnerf/field/occupancy_grid.h>
#include <pcl/spnerf/field/radiance_field.h>
#include <pcl/spnerf/field/rays.h>
#include <pcl/spnerf/field/volume_rendering.h>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Renders rays of a trained field in two passes, without gradients:
  *   1. march through the occupied cells (no jitter), density network at every sample,
  *      volume rendering of the densities alone: n_r = samples of ray r before T_i < t_threshold;
  *   2. colour network (and SH) only at those samples; V_r = sum_{i < n_r} w_i c_i + (1 - A_r) bg.
  * The result equals evaluating every marched sample (the later ones have weight 0) while the
  * colour network runs on the n_r samples only.
  * \param[in] bg background colour (3, or empty for black)
  * \param[out] res the rendered rays (values 3 x R, opacity, depth as unit-cube distance)
  * \param[out] used when non-null, the samples before termination (res.weights refers to them):
  *   for rendering more features with the same weights (renderFeatures, language fields) */
void
renderTrainedField (const RadianceField<float>& field, const OccupancyGrid& grid, const RayBatch& rays,
                    const MarchConfig& march, float t_threshold, const VecX<float>& bg, RenderResult<float>& res,
                    PackedSamples* used = nullptr);

} // namespace field
} // namespace spnerf
} // namespace pcl
