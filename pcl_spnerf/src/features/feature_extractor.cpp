#include <pcl/spnerf/features/feature_extractor.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
std::vector<float>
lerfScales (int n, float lo, float hi)
{
  std::vector<float> s;
  for (int i = 0; i < n; ++i)
    s.push_back (n == 1 ? lo : lo + (hi - lo) * float (i) / float (n - 1));
  return s;
}

GridImageFeatures::GridImageFeatures (int dim, std::vector<float> scales, std::vector<Grid> grids)
  : dim_ (dim), scales_ (std::move (scales)), grids_ (std::move (grids))
{
  if (scales_.empty () || scales_.size () != grids_.size ())
    throw std::invalid_argument ("GridImageFeatures: one grid per scale is needed");
  for (const auto& g : grids_)
    if (g.width <= 0 || g.height <= 0 || g.data.size () != std::size_t (g.width) * g.height * dim_)
      throw std::invalid_argument ("GridImageFeatures: grid size does not match its data");
}

void
GridImageFeatures::lookupScale (int s, float u, float v, float w, float* out) const
{
  const Grid& g = grids_[s];
  const float gx = std::clamp ((u - g.origin_x) / g.stride, 0.f, float (g.width - 1));
  const float gy = std::clamp ((v - g.origin_y) / g.stride, 0.f, float (g.height - 1));
  const int x0 = std::min (int (gx), g.width - 1), y0 = std::min (int (gy), g.height - 1);
  const int x1 = std::min (x0 + 1, g.width - 1), y1 = std::min (y0 + 1, g.height - 1);
  const float ax = gx - x0, ay = gy - y0;
  const float wts[4] = {(1 - ax) * (1 - ay) * w, ax * (1 - ay) * w, (1 - ax) * ay * w, ax * ay * w};
  const int cells[4] = {y0 * g.width + x0, y0 * g.width + x1, y1 * g.width + x0, y1 * g.width + x1};
  for (int k = 0; k < 4; ++k) {
    if (wts[k] == 0.f)
      continue;
    const float* src = g.data.data () + std::size_t (cells[k]) * dim_;
    for (int d = 0; d < dim_; ++d)
      out[d] += wts[k] * src[d];
  }
}

void
GridImageFeatures::lookup (float u, float v, float scale_index, float* out) const
{
  std::fill (out, out + dim_, 0.f);
  const int S = int (grids_.size ());
  const float si = std::clamp (scale_index, 0.f, float (S - 1));
  const int s0 = std::min (int (si), S - 1);
  const float w = si - float (s0);
  lookupScale (s0, u, v, 1.f - w, out);
  if (w > 0.f && s0 + 1 < S)
    lookupScale (s0 + 1, u, v, w, out);
  float n = 0.f;
  for (int d = 0; d < dim_; ++d)
    n += out[d] * out[d];
  n = std::sqrt (n);
  if (n > 1e-12f)
    for (int d = 0; d < dim_; ++d)
      out[d] /= n;
}

} // namespace spnerf
} // namespace pcl
