/*
 * pcl_spnerf — occupancy grid and ray marching.
 */
#include <pcl/spnerf/field/occupancy_grid.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl
{
namespace spnerf
{
namespace field
{
const config::Table<MarchConfig>&
MarchConfig::table ()
{
  using S = MarchConfig;
  static const config::Table<S> t ({
      config::field ("step", &S::step, "base step dt"),
      config::field ("cone_angle", &S::cone_angle,
                     "> 0: exponential stepping dt = clamp(t * cone_angle, step, max_step)"),
      config::field ("max_step", &S::max_step, "largest step"),
      config::field ("near", &S::near, "smallest t"),
      config::field ("max_samples_per_ray", &S::max_samples_per_ray, "samples per ray at most"),
      config::field ("depth_band", &S::depth_band, "depth-guided sampling: half-width of the band around the depth"),
      config::field ("depth_fine_samples", &S::depth_fine_samples, "depth-guided sampling: samples in the band"),
  });
  return t;
}

MarchConfig
MarchConfig::fromJson (const nlohmann::json& j)
{
  MarchConfig c;
  table ().read (c, j, config::Where{"march config", ""});
  c.validate ();
  return c;
}

void
MarchConfig::validate () const
{
  const std::string ctx = "march config";
  require (step > 0 && max_step >= step && cone_angle >= 0, ctx, "need step > 0, max_step >= step, cone_angle >= 0");
  require (max_samples_per_ray >= 1 && depth_fine_samples >= 1 && depth_band > 0, ctx,
           "max_samples_per_ray, depth_fine_samples and depth_band must be positive");
}

nlohmann::json
MarchConfig::toJson () const
{
  return table ().write (*this);
}

OccupancyGrid::OccupancyGrid (int resolution) : res_ (resolution)
{
  require (resolution >= 1 && resolution <= 1024, "occupancy grid", "resolution must be in [1, 1024]");
  values_.assign (std::size_t (res_) * res_ * res_, 1.f);
  bits_.assign (values_.size (), 1);
}

std::size_t
OccupancyGrid::cellIndex (const Eigen::Vector3f& p) const
{
  std::size_t c[3];
  for (int a = 0; a < 3; ++a)
    c[a] = static_cast<std::size_t> (std::min (std::max (int (std::floor (p[a] * res_)), 0), res_ - 1));
  return c[0] + std::size_t (res_) * (c[1] + std::size_t (res_) * c[2]);
}

double
OccupancyGrid::occupancyFraction () const
{
  std::size_t n = 0;
  for (auto b : bits_)
    n += b;
  return double (n) / double (bits_.size ());
}

void
OccupancyGrid::setAll ()
{
  std::fill (values_.begin (), values_.end (), 1.f);
  std::fill (bits_.begin (), bits_.end (), 1);
}

void
OccupancyGrid::initFromPoints (const Eigen::Ref<const Mat3X<float>>& points, int dilation)
{
  require (dilation >= 0 && dilation <= res_, "occupancy grid", "dilation must be in [0, resolution]");
  std::vector<std::uint8_t> seed (bits_.size (), 0);
  for (Eigen::Index i = 0; i < points.cols (); ++i) {
    const Eigen::Vector3f p = points.col (i);
    if (!p.allFinite () || (p.array () < 0.f).any () || (p.array () > 1.f).any ())
      continue;
    seed[cellIndex (p)] = 1;
  }
  std::fill (bits_.begin (), bits_.end (), 0);
  const int R = res_;
  // Separable cube dilation: along x, then y, then z.
  std::vector<std::uint8_t> tmp = seed;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<std::uint8_t> out (tmp.size (), 0);
    const std::size_t stride = axis == 0 ? 1 : axis == 1 ? std::size_t (R) : std::size_t (R) * R;
#pragma omp parallel for schedule(static)
    for (int z = 0; z < R; ++z)
      for (int y = 0; y < R; ++y)
        for (int x = 0; x < R; ++x) {
          const std::size_t idx = x + std::size_t (R) * (y + std::size_t (R) * z);
          if (!tmp[idx])
            continue;
          const int c = axis == 0 ? x : axis == 1 ? y : z;
          for (int k = std::max (0, c - dilation); k <= std::min (R - 1, c + dilation); ++k)
            out[idx + (std::ptrdiff_t (k) - c) * std::ptrdiff_t (stride)] = 1;
        }
    tmp.swap (out);
  }
  bits_ = tmp;
  for (std::size_t i = 0; i < bits_.size (); ++i)
    values_[i] = bits_[i] ? 1.f : 0.f;
}

void
OccupancyGrid::restrictToOccupied ()
{
  mask_ = bits_;
}

void
OccupancyGrid::update (const std::function<void (const Mat3X<float>&, VecX<float>&)>& density, float decay,
                       float threshold, float dt, std::mt19937_64& rng, float fraction)
{
  require (decay >= 0.f && decay <= 1.f && dt > 0.f && fraction > 0.f && fraction <= 1.f, "occupancy grid",
           "update: need decay in [0,1], dt > 0, fraction in (0,1]");
  const std::size_t n = values_.size ();
  std::vector<std::size_t> cells;
  if (fraction >= 1.f) {
    cells.resize (n);
    for (std::size_t i = 0; i < n; ++i)
      cells[i] = i;
  }
  else {
    const std::size_t m = std::max<std::size_t> (1, std::size_t (double (n) * fraction));
    std::uniform_int_distribution<std::size_t> pick (0, n - 1);
    cells.resize (m);
    for (auto& c : cells)
      c = pick (rng);
  }
  if (!mask_.empty ())
    cells.erase (std::remove_if (cells.begin (), cells.end (), [this] (std::size_t c) { return !mask_[c]; }),
                 cells.end ());
  std::uniform_real_distribution<float> u (0.f, 1.f);
  const std::size_t batch = 1 << 16;
  Mat3X<float> pts;
  VecX<float> sig;
  for (std::size_t b0 = 0; b0 < cells.size (); b0 += batch) {
    const std::size_t nb = std::min (batch, cells.size () - b0);
    pts.resize (3, Eigen::Index (nb));
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t c = cells[b0 + k];
      const std::size_t x = c % res_, y = (c / res_) % res_, z = c / (std::size_t (res_) * res_);
      pts (0, k) = (float (x) + u (rng)) / res_;
      pts (1, k) = (float (y) + u (rng)) / res_;
      pts (2, k) = (float (z) + u (rng)) / res_;
    }
    density (pts, sig);
    require (sig.size () == Eigen::Index (nb), "occupancy grid", "density function returned the wrong size");
    // Cells are visited in order; duplicates (random subset) apply one after the other.
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t c = cells[b0 + k];
      const float a = 1.f - std::exp (-std::max (sig (k), 0.f) * dt);
      values_[c] = std::max (decay * values_[c], a);
    }
  }
  double mean = 0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (mask_.empty () || mask_[i]) {
      mean += values_[i];
      ++counted;
    }
  mean /= double (std::max<std::size_t> (counted, 1));
  const float thr = std::min (threshold, float (mean));
  for (std::size_t i = 0; i < n; ++i)
    bits_[i] = values_[i] > thr && (mask_.empty () || mask_[i]) ? 1 : 0;
}

template <typename Emit>
int
OccupancyGrid::marchRay (const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t0, float t1, const MarchConfig& cfg,
                         float jitter, float depth_t, Emit&& emit) const
{
  int count = 0;
  if (!(t1 > t0))
    return 0;
  const bool guided = depth_t > 0.f;
  const float band0 = depth_t - cfg.depth_band;
  const float fine = 2.f * cfg.depth_band / float (cfg.depth_fine_samples);
  const float t_end = guided ? std::min (t1, depth_t + cfg.depth_band) : t1;
  auto stepAt = [&] (float t) {
    return cfg.cone_angle > 0.f ? std::min (std::max (t * cfg.cone_angle, cfg.step), cfg.max_step) : cfg.step;
  };
  float t = t0 + jitter * stepAt (t0);
  if (guided && t0 >= band0)
    t = t0 + jitter * fine;
  const float inv_res = 1.f / float (res_);
  while (t < t_end && count < cfg.max_samples_per_ray) {
    if (guided && t >= band0) {
      const float dt = std::min (fine, t_end - t);
      if (dt <= 0.f)
        break;
      emit (t, dt);
      ++count;
      t += fine;
      continue;
    }
    float dt = stepAt (t);
    if (guided && t + dt > band0)
      dt = band0 - t; // shorten the last coarse step so it ends where the band starts
    const Eigen::Vector3f p = o + (t + 0.5f * dt) * d;
    const std::size_t idx = cellIndex (p);
    if (bits_[idx]) {
      emit (t, std::min (dt, t_end - t));
      ++count;
      t += dt;
      continue;
    }
    // Skip to the exit of this cell, in whole steps.
    float t_exit = std::numeric_limits<float>::infinity ();
    const std::size_t cx = idx % res_, cy = (idx / res_) % res_, cz = idx / (std::size_t (res_) * res_);
    const std::size_t c[3] = {cx, cy, cz};
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0.f)
        continue;
      const float bound = (float (c[a]) + (d[a] > 0.f ? 1.f : 0.f)) * inv_res;
      t_exit = std::min (t_exit, (bound - o[a]) / d[a]);
    }
    const float n_steps = std::max (1.f, std::ceil ((t_exit - t) / dt));
    float t_next = t + n_steps * dt;
    if (guided && t_next > band0 && t < band0)
      t_next = band0;
    t = t_next;
  }
  return count;
}

void
OccupancyGrid::march (const RayBatch& rays, const VecX<float>& t_near, const VecX<float>& t_far, const MarchConfig& cfg,
                      const float* jitter, const float* depth_t, PackedSamples& out) const
{
  const int R = static_cast<int> (rays.size ());
  require (t_near.size () == R && t_far.size () == R, "ray marching", "t_near / t_far must have one entry per ray");
  std::vector<int> counts (R, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (int r = 0; r < R; ++r)
    counts[r] = marchRay (rays.origins.col (r), rays.dirs.col (r), std::max (t_near (r), cfg.near), t_far (r), cfg,
                          jitter ? jitter[r] : 0.f, depth_t ? depth_t[r] : 0.f, [] (float, float) {});
  out.offsets.assign (R + 1, 0);
  for (int r = 0; r < R; ++r)
    out.offsets[r + 1] = out.offsets[r] + counts[r];
  const int S = out.offsets[R];
  out.t.resize (S);
  out.dt.resize (S);
  out.positions.resize (3, S);
  out.dirs.resize (3, S);
  out.ray_index.resize (S);
#pragma omp parallel for schedule(dynamic, 64)
  for (int r = 0; r < R; ++r) {
    int k = out.offsets[r];
    const Eigen::Vector3f o = rays.origins.col (r), d = rays.dirs.col (r);
    marchRay (o, d, std::max (t_near (r), cfg.near), t_far (r), cfg, jitter ? jitter[r] : 0.f,
              depth_t ? depth_t[r] : 0.f, [&] (float t, float dt) {
                const float tm = t + 0.5f * dt;
                out.t[k] = tm;
                out.dt[k] = dt;
                out.positions.col (k) = o + tm * d;
                out.dirs.col (k) = d;
                out.ray_index[k] = r;
                ++k;
              });
  }
}

namespace
{
constexpr std::uint32_t kGridMagic = 0x4449524f; // "ORID"
constexpr std::uint32_t kGridVersion = 1;
} // namespace

void
OccupancyGrid::save (std::ostream& os) const
{
  bin::writeU32 (os, kGridMagic);
  bin::writeU32 (os, kGridVersion);
  bin::writeU32 (os, static_cast<std::uint32_t> (res_));
  bin::writeFloats (os, values_.data (), values_.size ());
  bin::writeBytes (os, bits_.data (), bits_.size ());
}

void
OccupancyGrid::load (std::istream& is, const std::string& source)
{
  require (bin::readU32 (is, source) == kGridMagic, source, "not an occupancy grid (bad magic)");
  require (bin::readU32 (is, source) == kGridVersion, source, "unsupported occupancy grid version");
  const std::uint32_t r = bin::readU32 (is, source);
  require (r >= 1 && r <= 1024, source, "implausible occupancy grid resolution " + std::to_string (r));
  const std::uint64_t cells = std::uint64_t (r) * r * r;
  require (cells * (sizeof (float) + 1) <= bin::remaining (is), source,
           "truncated occupancy grid (resolution " + std::to_string (r) + " needs " +
               std::to_string (cells * (sizeof (float) + 1)) + " bytes)");
  res_ = static_cast<int> (r);
  values_.resize (std::size_t (r) * r * r);
  bits_.resize (values_.size ());
  bin::readFloats (is, values_.data (), values_.size (), source);
  bin::readBytes (is, bits_.data (), bits_.size (), source);
}

} // namespace field
} // namespace spnerf
} // namespace pcl
