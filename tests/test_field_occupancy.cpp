/*
 * Tests of the occupancy grid: point initialization, EMA update, empty-space skipping, depth guide.
 */
#include <pcl/spnerf/field/occupancy_grid.h>
#include <pcl/spnerf/common/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
RayBatch
oneRay (const Eigen::Vector3f& o, const Eigen::Vector3f& d)
{
  RayBatch r;
  r.resize (1);
  r.origins.col (0) = o;
  r.dirs.col (0) = d.normalized ();
  r.t_to_depth (0) = 1.f;
  return r;
}
} // namespace

TEST (FieldOccupancy, InitFromPointsWithDilation)
{
  OccupancyGrid g (32);
  Mat3X<float> p (3, 2);
  p.col (0) << (10.5f / 32), (20.5f / 32), (5.5f / 32);
  p.col (1) << 2.f, 0.5f, 0.5f; // outside: ignored
  g.initFromPoints (p, 0);
  EXPECT_NEAR (g.occupancyFraction () * 32 * 32 * 32, 1.0, 1e-9);
  EXPECT_TRUE (g.occupied (p.col (0)));
  g.initFromPoints (p, 2);
  EXPECT_NEAR (g.occupancyFraction () * 32 * 32 * 32, 125.0, 1e-9);
  EXPECT_TRUE (g.occupied (p.col (0) + Eigen::Vector3f (2.f, -2.f, 2.f) / 32));
  EXPECT_FALSE (g.occupied (p.col (0) + Eigen::Vector3f (3.f, 0.f, 0.f) / 32));
  // Near the border the dilation is clipped.
  Mat3X<float> q (3, 1);
  q << 0.01f, 0.01f, 0.01f;
  g.initFromPoints (q, 1);
  EXPECT_NEAR (g.occupancyFraction () * 32 * 32 * 32, 8.0, 1e-9);
}

TEST (FieldOccupancy, UpdateFollowsDensity)
{
  OccupancyGrid g (32);
  std::mt19937_64 rng (1);
  // Density 1e3 inside a ball of radius 0.25 around the centre, 0 outside.
  auto density = [] (const Mat3X<float>& p, VecX<float>& s) {
    s.resize (p.cols ());
    for (Eigen::Index i = 0; i < p.cols (); ++i)
      s (i) = (p.col (i) - Eigen::Vector3f::Constant (0.5f)).norm () < 0.25f ? 1e3f : 0.f;
  };
  g.update (density, 0.f, 0.01f, 1.f / 64, rng);
  const double ball = 4.0 / 3.0 * M_PI * 0.25 * 0.25 * 0.25;
  EXPECT_NEAR (g.occupancyFraction (), ball, 0.02);
  EXPECT_TRUE (g.occupied (Eigen::Vector3f::Constant (0.5f)));
  EXPECT_FALSE (g.occupied (Eigen::Vector3f (0.05f, 0.05f, 0.05f)));
  // EMA: with decay 0.5, a cell that became empty keeps its value for a while.
  const std::size_t c = g.cellIndex (Eigen::Vector3f::Constant (0.5f));
  auto zero = [] (const Mat3X<float>& p, VecX<float>& s) { s.setZero (p.cols ()); };
  const float v0 = g.value (c);
  g.update (zero, 0.5f, 0.01f, 1.f / 64, rng);
  EXPECT_FLOAT_EQ (g.value (c), 0.5f * v0);
}

TEST (FieldOccupancy, RestrictedUpdateStaysInsideTheCloudCells)
{
  // A cloud occupying a slab z in [0.4, 0.6]; a density that is high everywhere.
  Mat3X<float> p (3, 8000);
  std::mt19937 r (2);
  std::uniform_real_distribution<float> u (0.f, 1.f);
  for (Eigen::Index i = 0; i < p.cols (); ++i)
    p.col (i) = Eigen::Vector3f (u (r), u (r), 0.4f + 0.2f * u (r));
  auto dense = [] (const Mat3X<float>& q, VecX<float>& s) { s.setConstant (q.cols (), 1e3f); };
  std::mt19937_64 rng (1);
  OccupancyGrid free (16), masked (16);
  free.initFromPoints (p, 0);
  masked.initFromPoints (p, 0);
  const double cloud = masked.occupancyFraction ();
  ASSERT_GT (cloud, 0.1);
  ASSERT_LT (cloud, 0.5);
  masked.restrictToOccupied ();
  free.update (dense, 0.95f, 0.01f, 1.f / 64, rng);
  masked.update (dense, 0.95f, 0.01f, 1.f / 64, rng);
  EXPECT_DOUBLE_EQ (free.occupancyFraction (), 1.0); // instant-ngp's rule: everything fills up
  EXPECT_DOUBLE_EQ (masked.occupancyFraction (), cloud);
  EXPECT_FALSE (masked.occupied (Eigen::Vector3f (0.5f, 0.5f, 0.1f)));
  EXPECT_TRUE (masked.occupied (Eigen::Vector3f (0.5f, 0.5f, 0.5f)));
  // Inside the mask the grid still follows the density: zero density empties it.
  auto zero = [] (const Mat3X<float>& q, VecX<float>& s) { s.setZero (q.cols ()); };
  for (int k = 0; k < 200; ++k)
    masked.update (zero, 0.5f, 0.01f, 1.f / 64, rng);
  EXPECT_LT (masked.occupancyFraction (), 0.01 * cloud + 1e-12);
}

TEST (FieldOccupancy, MarchAllOccupiedIsUniform)
{
  OccupancyGrid g (16);
  g.setAll ();
  RayBatch r = oneRay ({-0.5f, 0.5f, 0.5f}, {1.f, 0.f, 0.f});
  VecX<float> tn, tf;
  intersectUnitCube (r, 0.f, tn, tf);
  MarchConfig cfg;
  cfg.step = 0.01f;
  PackedSamples s;
  g.march (r, tn, tf, cfg, nullptr, nullptr, s);
  ASSERT_EQ (s.numRays (), 1);
  EXPECT_NEAR (s.numSamples (), 100, 1);
  double sum = 0;
  for (int i = 0; i < s.numSamples (); ++i) {
    sum += s.dt[i];
    if (i) {
      EXPECT_GT (s.t[i], s.t[i - 1]);
    }
    EXPECT_NEAR (s.positions (0, i), -0.5f + s.t[i], 1e-5f);
  }
  EXPECT_NEAR (sum, 1.0, 1e-4);
  cfg.max_samples_per_ray = 10;
  g.march (r, tn, tf, cfg, nullptr, nullptr, s);
  EXPECT_EQ (s.numSamples (), 10);
}

TEST (FieldOccupancy, SkippingKeepsEveryOccupiedSample)
{
  OccupancyGrid g (32);
  Mat3X<float> pts (3, 3);
  pts << 0.3f, 0.6f, 0.8f, 0.45f, 0.5f, 0.55f, 0.5f, 0.52f, 0.4f;
  g.initFromPoints (pts, 1);
  RayBatch rays;
  rays.resize (50);
  std::mt19937 rng (4);
  std::uniform_real_distribution<float> u (0.f, 1.f);
  for (int i = 0; i < 50; ++i) {
    rays.origins.col (i) << -0.2f, 0.4f + 0.2f * u (rng), 0.4f + 0.2f * u (rng);
    rays.dirs.col (i) = Eigen::Vector3f (1.f, 0.2f * (u (rng) - 0.5f), 0.2f * (u (rng) - 0.5f)).normalized ();
  }
  rays.t_to_depth.setOnes ();
  VecX<float> tn, tf;
  intersectUnitCube (rays, 0.f, tn, tf);
  MarchConfig cfg;
  cfg.step = 1.f / 256;
  PackedSamples s;
  g.march (rays, tn, tf, cfg, nullptr, nullptr, s);
  // Reference: plain fixed-step march over the whole interval, keeping occupied midpoints.
  int ref_total = 0;
  for (int r = 0; r < 50; ++r) {
    int ref = 0;
    for (float t = tn (r); t < tf (r); t += cfg.step)
      ref += g.occupied (rays.origins.col (r) + (t + 0.5f * cfg.step) * rays.dirs.col (r));
    const int got = s.offsets[r + 1] - s.offsets[r];
    EXPECT_NEAR (got, ref, 2) << "ray " << r;
    ref_total += ref;
  }
  EXPECT_GT (ref_total, 100);
  for (int i = 0; i < s.numSamples (); ++i)
    EXPECT_TRUE (g.occupied (s.positions.col (i)));
  EXPECT_LT (s.numSamples (), 50 * 256 / 4); // most of the ray is skipped
}

TEST (FieldOccupancy, DepthGuidedSampling)
{
  OccupancyGrid g (16);
  g.setAll ();
  RayBatch r = oneRay ({0.5f, 0.5f, 0.f}, {0.f, 0.f, 1.f});
  VecX<float> tn, tf;
  intersectUnitCube (r, 0.f, tn, tf);
  MarchConfig cfg;
  cfg.step = 0.05f;
  cfg.depth_band = 0.02f;
  cfg.depth_fine_samples = 8;
  const float depth = 0.6f;
  PackedSamples s;
  g.march (r, tn, tf, cfg, nullptr, &depth, s);
  int fine = 0;
  for (int i = 0; i < s.numSamples (); ++i) {
    EXPECT_LE (s.t[i] + 0.5f * s.dt[i], depth + cfg.depth_band + 1e-5f);
    if (s.t[i] > depth - cfg.depth_band) {
      ++fine;
      EXPECT_NEAR (s.dt[i], 0.005f, 1e-5f);
    }
    if (i) {
      EXPECT_NEAR (s.t[i] - 0.5f * s.dt[i], s.t[i - 1] + 0.5f * s.dt[i - 1], 1e-5f); // contiguous intervals
    }
  }
  EXPECT_EQ (fine, 8);
}

TEST (FieldOccupancy, SaveLoadRoundTrip)
{
  OccupancyGrid g (8), h (4);
  Mat3X<float> p (3, 1);
  p << 0.2f, 0.3f, 0.9f;
  g.initFromPoints (p, 1);
  std::stringstream ss;
  g.save (ss);
  h.load (ss, "mem");
  EXPECT_EQ (h.resolution (), 8);
  EXPECT_DOUBLE_EQ (h.occupancyFraction (), g.occupancyFraction ());
  std::stringstream bad ("garbage");
  EXPECT_THROW (h.load (bad, "mem"), InputError);
}

TEST (FieldOccupancy, ExponentialSteppingGrowsWithDistance)
{
  OccupancyGrid g (16);
  g.setAll ();
  RayBatch r = oneRay ({0.f, 0.5f, 0.5f}, {1.f, 0.f, 0.f});
  VecX<float> tn, tf;
  intersectUnitCube (r, 0.f, tn, tf);
  MarchConfig cfg;
  cfg.step = 0.002f;
  cfg.max_step = 0.02f;
  cfg.cone_angle = 1.f / 64;
  PackedSamples s;
  g.march (r, tn, tf, cfg, nullptr, nullptr, s);
  ASSERT_GT (s.numSamples (), 10);
  for (int i = 0; i < s.numSamples (); ++i) {
    const float t0 = s.t[i] - 0.5f * s.dt[i];
    const float expect = std::min (std::max (t0 * cfg.cone_angle, cfg.step), cfg.max_step);
    if (i + 1 < s.numSamples ()) {
      EXPECT_NEAR (s.dt[i], expect, 1e-6f) << i;
    }
  }
  EXPECT_LE (s.dt.back (), cfg.max_step + 1e-6f);
  EXPECT_GT (s.dt[s.numSamples () - 2], 4 * s.dt[0]);
}

TEST (FieldOccupancy, MarchIsThreadCountIndependent)
{
  OccupancyGrid g (32);
  Mat3X<float> pts = Mat3X<float>::Random (3, 200) * 0.4f + Mat3X<float>::Constant (3, 200, 0.5f);
  g.initFromPoints (pts, 1);
  RayBatch rays;
  rays.resize (500);
  rays.origins = Mat3X<float>::Random (3, 500) * 0.5f + Mat3X<float>::Constant (3, 500, 0.5f);
  rays.dirs = Mat3X<float>::Random (3, 500);
  rays.dirs.colwise ().normalize ();
  rays.t_to_depth.setOnes ();
  std::vector<float> jitter (500);
  for (int i = 0; i < 500; ++i)
    jitter[i] = float (i % 17) / 17.f;
  VecX<float> tn, tf;
  intersectUnitCube (rays, 0.f, tn, tf);
  PackedSamples a, b;
  MarchConfig cfg;
  g.march (rays, tn, tf, cfg, jitter.data (), nullptr, a);
#ifdef _OPENMP
  const int saved = omp_get_max_threads ();
  omp_set_num_threads (1);
#endif
  g.march (rays, tn, tf, cfg, jitter.data (), nullptr, b);
#ifdef _OPENMP
  omp_set_num_threads (saved);
#endif
  EXPECT_EQ (a.offsets, b.offsets);
  EXPECT_EQ (a.t, b.t);
  EXPECT_TRUE (a.positions == b.positions);
  EXPECT_GT (a.numSamples (), 1000);
}
