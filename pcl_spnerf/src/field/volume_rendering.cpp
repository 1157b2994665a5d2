/*
 * pcl_spnerf — volume rendering: forward and exact backward.
 */
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>

namespace pcl
{
namespace spnerf
{
namespace field
{
template <typename Scalar>
void
renderForward (const std::vector<int>& offsets, const Scalar* sigma, const Scalar* dt, const Scalar* t,
               const MatX<Scalar>& values, const VecX<Scalar>& bg, Scalar t_threshold, RenderResult<Scalar>& out)
{
  require (!offsets.empty (), "volume rendering", "offsets must have R + 1 entries");
  const int R = static_cast<int> (offsets.size ()) - 1;
  const int S = offsets.back ();
  const Eigen::Index D = values.rows ();
  require (values.cols () == S, "volume rendering", "values must have one column per sample");
  require (bg.size () == 0 || bg.size () == D, "volume rendering", "background must have D entries");
  out.values.setZero (D, R);
  out.opacity.setZero (R);
  out.depth.setZero (R);
  out.weights.setZero (S);
  out.transmittance.setZero (S);
  out.n_used.assign (R, 0);
#pragma omp parallel for schedule(static, 64)
  for (int r = 0; r < R; ++r) {
    Scalar T = 1, A = 0, dep = 0;
    int i = offsets[r];
    for (; i < offsets[r + 1]; ++i) {
      if (T < t_threshold)
        break;
      const Scalar decay = std::exp (-sigma[i] * dt[i]);
      const Scalar w = T * (Scalar (1) - decay);
      out.transmittance (i) = T;
      out.weights (i) = w;
      out.values.col (r) += w * values.col (i);
      A += w;
      if (t)
        dep += w * t[i];
      T *= decay;
    }
    out.n_used[r] = i - offsets[r];
    out.opacity (r) = A;
    out.depth (r) = dep;
    if (bg.size ())
      out.values.col (r) += (Scalar (1) - A) * bg;
  }
}

template <typename Scalar>
void
renderBackward (const std::vector<int>& offsets, const Scalar* sigma, const Scalar* dt, const Scalar* t,
                const MatX<Scalar>& values, const VecX<Scalar>& bg, const RenderResult<Scalar>& fwd,
                const MatX<Scalar>& dvalues, const VecX<Scalar>* dopacity, const VecX<Scalar>* ddepth,
                VecX<Scalar>& dsigma, MatX<Scalar>* dsample_values)
{
  const int R = static_cast<int> (offsets.size ()) - 1;
  const int S = offsets.back ();
  const Eigen::Index D = values.rows ();
  require (dvalues.rows () == D && dvalues.cols () == R, "volume rendering", "dvalues must be D x R");
  dsigma.setZero (S);
  if (dsample_values)
    dsample_values->setZero (D, S);
#pragma omp parallel for schedule(static, 64)
  for (int r = 0; r < R; ++r) {
    const int b = offsets[r], m = b + fwd.n_used[r];
    const auto g = dvalues.col (r);
    const Scalar gA = dopacity ? (*dopacity) (r) : Scalar (0);
    const Scalar gd = ddepth ? (*ddepth) (r) : Scalar (0);
    const Scalar c = gA - (bg.size () ? g.dot (bg) : Scalar (0));
    // Walk back to front keeping suffix = sum_{i>k} w_i s_i.
    Scalar suffix = 0;
    for (int k = m - 1; k >= b; --k) {
      const Scalar w = fwd.weights (k);
      const Scalar s = g.dot (values.col (k)) + (t ? gd * t[k] : Scalar (0)) + c;
      const Scalar T_next = fwd.transmittance (k) * std::exp (-sigma[k] * dt[k]);
      dsigma (k) = dt[k] * (T_next * s - suffix);
      suffix += w * s;
      if (dsample_values)
        dsample_values->col (k) = w * g;
    }
  }
}

template <typename Scalar>
void
renderFeatures (const std::vector<int>& offsets, const VecX<Scalar>& weights, const MatX<Scalar>& features,
                MatX<Scalar>& out)
{
  const int R = static_cast<int> (offsets.size ()) - 1;
  require (features.cols () == offsets.back () && weights.size () == offsets.back (), "volume rendering",
           "features / weights must have one entry per sample");
  out.setZero (features.rows (), R);
#pragma omp parallel for schedule(static, 64)
  for (int r = 0; r < R; ++r)
    for (int i = offsets[r]; i < offsets[r + 1]; ++i)
      if (weights (i) != Scalar (0))
        out.col (r) += weights (i) * features.col (i);
}

PackedSamples
compactSamples (const PackedSamples& s, const std::vector<int>& n_used, std::vector<int>* kept)
{
  const int R = s.numRays ();
  require (static_cast<int> (n_used.size ()) == R, "volume rendering", "compactSamples: one n_used entry per ray");
  PackedSamples c;
  c.offsets.assign (std::size_t (R) + 1, 0);
  for (int r = 0; r < R; ++r) {
    require (n_used[r] >= 0 && n_used[r] <= s.offsets[r + 1] - s.offsets[r], "volume rendering",
             "compactSamples: n_used exceeds the ray's samples");
    c.offsets[r + 1] = c.offsets[r] + n_used[r];
  }
  const int S = c.offsets.back ();
  c.t.resize (std::size_t (S));
  c.dt.resize (std::size_t (S));
  c.positions.resize (3, S);
  c.dirs.resize (3, S);
  const bool with_rays = s.ray_index.size () == std::size_t (s.numSamples ());
  if (with_rays)
    c.ray_index.resize (std::size_t (S));
  if (kept)
    kept->resize (std::size_t (S));
  for (int r = 0; r < R; ++r)
    for (int k = 0; k < n_used[r]; ++k) {
      const int i = s.offsets[r] + k, j = c.offsets[r] + k;
      c.t[j] = s.t[i];
      c.dt[j] = s.dt[i];
      c.positions.col (j) = s.positions.col (i);
      c.dirs.col (j) = s.dirs.col (i);
      if (with_rays)
        c.ray_index[j] = s.ray_index[i];
      if (kept)
        (*kept)[j] = i;
    }
  return c;
}

PackedSamples
heaviestSamples (const PackedSamples& s, const VecX<float>& weights, int k, std::vector<int>& kept)
{
  const int R = s.numRays ();
  require (k >= 1, "volume rendering", "heaviestSamples: k must be >= 1");
  require (weights.size () == s.numSamples (), "volume rendering", "heaviestSamples: one weight per sample");
  std::vector<std::vector<int>> chosen (static_cast<std::size_t> (R));
  for (int r = 0; r < R; ++r) {
    const int a = s.offsets[r], n = s.offsets[r + 1] - a;
    std::vector<int>& c = chosen[std::size_t (r)];
    c.resize (std::size_t (n));
    for (int i = 0; i < n; ++i)
      c[std::size_t (i)] = a + i;
    if (n > k) {
      std::partial_sort (c.begin (), c.begin () + k, c.end (), [&weights] (int x, int y) {
        return weights[x] > weights[y] || (weights[x] == weights[y] && x < y);
      });
      c.resize (std::size_t (k));
      std::sort (c.begin (), c.end ());
    }
  }
  PackedSamples out;
  out.offsets.assign (std::size_t (R) + 1, 0);
  for (int r = 0; r < R; ++r)
    out.offsets[std::size_t (r) + 1] = out.offsets[std::size_t (r)] + int (chosen[std::size_t (r)].size ());
  const int S = out.offsets.back ();
  out.t.resize (std::size_t (S));
  out.dt.resize (std::size_t (S));
  out.positions.resize (3, S);
  out.dirs.resize (3, S);
  const bool with_rays = s.ray_index.size () == std::size_t (s.numSamples ());
  if (with_rays)
    out.ray_index.resize (std::size_t (S));
  kept.resize (std::size_t (S));
  for (int r = 0; r < R; ++r)
    for (std::size_t q = 0; q < chosen[std::size_t (r)].size (); ++q) {
      const int i = chosen[std::size_t (r)][q], j = out.offsets[std::size_t (r)] + int (q);
      out.t[std::size_t (j)] = s.t[std::size_t (i)];
      out.dt[std::size_t (j)] = s.dt[std::size_t (i)];
      out.positions.col (j) = s.positions.col (i);
      out.dirs.col (j) = s.dirs.col (i);
      if (with_rays)
        out.ray_index[std::size_t (j)] = s.ray_index[std::size_t (i)];
      kept[std::size_t (j)] = i;
    }
  return out;
}

#define PCL_SPNERF_INSTANTIATE_RENDER(S)                                                                   \
  template void renderForward<S> (const std::vector<int>&, const S*, const S*, const S*, const MatX<S>&,   \
                                  const VecX<S>&, S, RenderResult<S>&);                                    \
  template void renderBackward<S> (const std::vector<int>&, const S*, const S*, const S*, const MatX<S>&,  \
                                   const VecX<S>&, const RenderResult<S>&, const MatX<S>&, const VecX<S>*, \
                                   const VecX<S>*, VecX<S>&, MatX<S>*);                                    \
  template void renderFeatures<S> (const std::vector<int>&, const VecX<S>&, const MatX<S>&, MatX<S>&);
PCL_SPNERF_INSTANTIATE_RENDER (float)
PCL_SPNERF_INSTANTIATE_RENDER (double)
#undef PCL_SPNERF_INSTANTIATE_RENDER

} // namespace field
} // namespace spnerf
} // namespace pcl
