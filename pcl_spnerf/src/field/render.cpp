/*
 * pcl_spnerf — rendering a trained radiance field: density pass, then colour at the samples
 * before early termination.
 */
#include <pcl/spnerf/field/render.h>

namespace pcl
{
namespace spnerf
{
namespace field
{
void
renderTrainedField (const RadianceField<float>& field, const OccupancyGrid& grid, const RayBatch& rays,
                    const MarchConfig& march, float t_threshold, const VecX<float>& bg, RenderResult<float>& res,
                    PackedSamples* used)
{
  VecX<float> tn, tf;
  intersectUnitCube (rays, march.near, tn, tf);
  PackedSamples all;
  grid.march (rays, tn, tf, march, nullptr, nullptr, all);
  // Pass 1: densities of every sample and where each ray terminates.
  VecX<float> sigma_all;
  MatX<float> h_all;
  field.densityFeatures (all.positions, sigma_all, h_all);
  RenderResult<float> opacity_only;
  renderForward (all.offsets, sigma_all.data (), all.dt.data (), all.t.data (), MatX<float> (0, all.numSamples ()),
                 VecX<float> (), t_threshold, opacity_only);
  // Pass 2: colour only before termination.
  std::vector<int> kept;
  PackedSamples s = compactSamples (all, opacity_only.n_used, &kept);
  const Eigen::Index n = Eigen::Index (kept.size ());
  VecX<float> sigma (n);
  MatX<float> h (h_all.rows (), n);
  for (Eigen::Index j = 0; j < n; ++j) {
    sigma (j) = sigma_all (kept[std::size_t (j)]);
    h.col (j) = h_all.col (kept[std::size_t (j)]);
  }
  MatX<float> rgb;
  field.color (h, s.dirs, rgb);
  renderForward (s.offsets, sigma.data (), s.dt.data (), s.t.data (), rgb, bg, t_threshold, res);
  if (used)
    *used = std::move (s);
}

} // namespace field
} // namespace spnerf
} // namespace pcl
