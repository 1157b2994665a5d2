/*
 * Tests of rays, ray-box intersection and volume rendering (closed forms and finite differences).
 */
#include <pcl/spnerf/field/rays.h>
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/common/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
/// Central differences (h = 1e-6) of loss() w.r.t. every density s[i] and value v(d, i),
/// compared with the analytic dsig / dv.
template <typename Loss>
void
expectFiniteDifferences (Loss loss, std::vector<double>& s, MatX<double>& v, const VecX<double>& dsig,
                         const MatX<double>& dv, const std::string& what)
{
  const double h = 1e-6;
  for (std::size_t i = 0; i < s.size (); ++i) {
    const double s0 = s[i];
    s[i] = s0 + h;
    const double lp = loss ();
    s[i] = s0 - h;
    const double lm = loss ();
    s[i] = s0;
    EXPECT_NEAR (dsig (Eigen::Index (i)), (lp - lm) / (2 * h), 1e-7) << "sigma " << i << " " << what;
    for (Eigen::Index d = 0; d < v.rows (); ++d) {
      const double v0 = v (d, Eigen::Index (i));
      v (d, Eigen::Index (i)) = v0 + h;
      const double vp = loss ();
      v (d, Eigen::Index (i)) = v0 - h;
      const double vm = loss ();
      v (d, Eigen::Index (i)) = v0;
      EXPECT_NEAR (dv (d, Eigen::Index (i)), (vp - vm) / (2 * h), 1e-7) << "value " << d << ", " << i << " " << what;
    }
  }
}
} // namespace

TEST (FieldRays, PixelRayHitsBackprojectedPoint)
{
  io::PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = 500.f;
  cam.fy = 510.f;
  cam.cx = 319.5f;
  cam.cy = 239.5f;
  io::Pose c2w = io::Pose::Identity ();
  c2w.topLeftCorner<3, 3> () =
      Eigen::AngleAxisf (0.7f, Eigen::Vector3f (0.3f, -1.f, 0.2f).normalized ()).toRotationMatrix ();
  c2w.topRightCorner<3, 1> () << 0.4f, -1.2f, 2.f;
  const UnitCubeTransform tf = UnitCubeTransform::fromBounds ({-3.f, -2.f, -1.f}, {3.f, 4.f, 5.f}, 0.1f);
  EXPECT_NEAR (tf.scale, 0.8f / 6.f, 1e-6f);
  EXPECT_TRUE (tf.toUnit ({0.f, 1.f, 2.f}).isApprox (Eigen::Vector3f::Constant (0.5f), 1e-6f));
  for (auto uv : {Eigen::Vector2f (319.5f, 239.5f), Eigen::Vector2f (0.f, 0.f), Eigen::Vector2f (639.f, 100.f)}) {
    const float z = 2.5f;
    const Eigen::Vector3f pc = cam.backproject (uv.x (), uv.y (), z);
    const Eigen::Vector3f pu = tf.toUnit ((c2w * pc.homogeneous ()).head<3> ());
    Eigen::Vector3f o, d;
    float k;
    pixelRay (cam, c2w, tf, uv.x (), uv.y (), o, d, k);
    EXPECT_NEAR (d.norm (), 1.f, 1e-6f);
    const float t = (pu - o).dot (d);
    EXPECT_LE ((o + t * d - pu).norm (), 1e-5f);
    EXPECT_NEAR (t * k, z, 1e-4f);
  }
  Eigen::Vector3f o, d;
  float k;
  pixelRay (cam, io::Pose::Identity (), UnitCubeTransform (), 319.5f, 239.5f, o, d, k);
  EXPECT_TRUE (d.isApprox (Eigen::Vector3f::UnitZ ()));
  EXPECT_FLOAT_EQ (k, 1.f);
  EXPECT_THROW (UnitCubeTransform::fromBounds ({0, 0, 0}, {0, 0, 0}), InputError);
  const UnitCubeTransform back = UnitCubeTransform::fromJson (tf.toJson ());
  EXPECT_FLOAT_EQ (back.scale, tf.scale);
}

TEST (FieldRays, AabbIntersection)
{
  float a, b;
  const Eigen::Vector3f lo (0, 0, 0), hi (1, 1, 1);
  ASSERT_TRUE (intersectAabb ({-1.f, 0.5f, 0.5f}, {1.f, 0.f, 0.f}, lo, hi, a, b));
  EXPECT_FLOAT_EQ (a, 1.f);
  EXPECT_FLOAT_EQ (b, 2.f);
  EXPECT_FALSE (intersectAabb ({-1.f, 1.5f, 0.5f}, {1.f, 0.f, 0.f}, lo, hi, a, b)); // parallel, outside
  EXPECT_FALSE (intersectAabb ({2.f, 0.5f, 0.5f}, {1.f, 0.f, 0.f}, lo, hi, a, b));  // box behind
  ASSERT_TRUE (intersectAabb ({0.5f, 0.5f, 0.5f}, Eigen::Vector3f (1, 1, 1).normalized (), lo, hi, a, b));
  EXPECT_FLOAT_EQ (a, 0.f);
  EXPECT_NEAR (b, std::sqrt (3.f) / 2.f, 1e-6f);
  ASSERT_TRUE (intersectAabb ({-1.f, -1.f, -1.f}, Eigen::Vector3f (1, 1, 1).normalized (), lo, hi, a, b));
  EXPECT_NEAR (a, std::sqrt (3.f), 1e-5f);
  EXPECT_NEAR (b, 2 * std::sqrt (3.f), 1e-5f);
  RayBatch rays;
  rays.resize (2);
  rays.origins << -1.f, 2.f, 0.5f, 0.5f, 0.5f, 0.5f;
  rays.dirs << 1.f, 1.f, 0.f, 0.f, 0.f, 0.f;
  VecX<float> tn, tf;
  intersectUnitCube (rays, 0.f, tn, tf);
  EXPECT_FLOAT_EQ (tn (0), 1.f);
  EXPECT_FLOAT_EQ (tf (0), 2.f);
  EXPECT_FLOAT_EQ (tn (1), tf (1)); // miss
}

TEST (FieldRendering, ConstantDensitySlabClosedForm)
{
  // Empty space, then a slab of thickness L and density sigma, then empty space again.
  const double sigma = 3.7, L = 0.4, t0 = 0.25;
  const int n_before = 5, n_slab = 13, n_after = 7;
  std::vector<int> off{0, n_before + n_slab + n_after};
  std::vector<double> s, dt, t;
  double tt = 0;
  auto add = [&] (int n, double len, double dens) {
    for (int i = 0; i < n; ++i) {
      s.push_back (dens);
      dt.push_back (len / n);
      t.push_back (tt + 0.5 * len / n);
      tt += len / n;
    }
  };
  add (n_before, t0, 0.0);
  add (n_slab, L, sigma);
  add (n_after, 0.3, 0.0);
  MatX<double> color (3, off.back ());
  color.colwise () = Eigen::Vector3d (0.2, 0.5, 0.9);
  VecX<double> bg (3);
  bg << 1.0, 0.0, 0.25;
  RenderResult<double> r;
  renderForward (off, s.data (), dt.data (), t.data (), color, bg, 0.0, r);
  const double T = std::exp (-sigma * L);
  EXPECT_NEAR (r.opacity (0), 1 - T, 1e-12);
  EXPECT_NEAR (r.transmittance (off.back () - 1), T, 1e-12);
  const Eigen::Vector3d expect = (1 - T) * Eigen::Vector3d (0.2, 0.5, 0.9) + T * Eigen::Vector3d (1.0, 0.0, 0.25);
  EXPECT_LE ((r.values.col (0) - expect).norm (), 1e-12);
  // Expected depth of the slab, discrete quadrature: each slab sample k (midpoint t_k) has
  // w_k = e^{-sigma k h}(1 - e^{-sigma h}); for n -> inf it tends to the continuous
  // t0 + 1/sigma - (L + 1/sigma) e^{-sigma L} - ... check the exact discrete sum instead.
  double dep = 0;
  const double h = L / n_slab;
  for (int k = 0; k < n_slab; ++k)
    dep += std::exp (-sigma * k * h) * (1 - std::exp (-sigma * h)) * (t0 + (k + 0.5) * h);
  EXPECT_NEAR (r.depth (0), dep, 1e-12);
  // Splitting the slab in finer samples does not change the transmittance (exact quadrature).
  std::vector<int> off2{0, 1};
  std::vector<double> s2{sigma}, dt2{L}, t2{t0 + L / 2};
  RenderResult<double> r2;
  renderForward (off2, s2.data (), dt2.data (), t2.data (), MatX<double> (color.leftCols (1)), bg, 0.0, r2);
  EXPECT_NEAR (r2.opacity (0), r.opacity (0), 1e-12);
}

TEST (FieldRendering, HandComputedTwoSamples)
{
  std::vector<int> off{0, 2};
  std::vector<double> s{1.0, 2.0}, dt{0.5, 0.25}, t{1.0, 2.0};
  MatX<double> v (1, 2);
  v << 10.0, 20.0;
  RenderResult<double> r;
  renderForward (off, s.data (), dt.data (), t.data (), v, VecX<double> (), 0.0, r);
  const double a0 = 1 - std::exp (-0.5), w1 = std::exp (-0.5) * (1 - std::exp (-0.5));
  EXPECT_NEAR (r.weights (0), a0, 1e-15);
  EXPECT_NEAR (r.weights (1), w1, 1e-15);
  EXPECT_NEAR (r.values (0, 0), 10 * a0 + 20 * w1, 1e-13);
  EXPECT_NEAR (r.depth (0), a0 + 2 * w1, 1e-13);
  EXPECT_NEAR (r.opacity (0), 1 - std::exp (-1.0), 1e-15);
}

TEST (FieldRendering, FiniteDifferenceBackward)
{
  std::mt19937 rng (3);
  std::uniform_real_distribution<double> u (0.0, 1.0);
  std::vector<int> off{0, 6, 6, 7, 17}; // includes an empty ray and a single-sample ray
  const int S = off.back (), R = 4, D = 3;
  std::vector<double> s (S), dt (S), t (S);
  for (int i = 0; i < S; ++i) {
    s[i] = 3.0 * u (rng);
    dt[i] = 0.05 + 0.2 * u (rng);
    t[i] = 0.1 * i + u (rng) * 0.05;
  }
  MatX<double> v = MatX<double>::Random (D, S);
  VecX<double> bg = VecX<double>::Random (D);
  const MatX<double> gV = MatX<double>::Random (D, R);
  const VecX<double> gA = VecX<double>::Random (R), gD = VecX<double>::Random (R);
  for (double thr : {0.0, 0.3}) {
    auto loss = [&] () {
      RenderResult<double> r;
      renderForward (off, s.data (), dt.data (), t.data (), v, bg, thr, r);
      return (r.values.array () * gV.array ()).sum () + r.opacity.dot (gA) + r.depth.dot (gD);
    };
    RenderResult<double> r;
    renderForward (off, s.data (), dt.data (), t.data (), v, bg, thr, r);
    VecX<double> dsig;
    MatX<double> dv;
    renderBackward (off, s.data (), dt.data (), t.data (), v, bg, r, gV, &gA, &gD, dsig, &dv);
    expectFiniteDifferences (loss, s, v, dsig, dv, "thr " + std::to_string (thr));
    if (thr > 0) {
      EXPECT_LT (r.n_used[3], 10); // termination actually happened on the long ray
    }
  }
}

TEST (FieldRendering, PerRayBackgroundFiniteDifference)
{
  // V = V0 + (1 - A) bg_r (compositeBackground), backward through renderBackward's opacity input.
  std::mt19937 rng (5);
  std::uniform_real_distribution<double> u (0.0, 1.0);
  std::vector<int> off{0, 5, 5, 6, 14};
  const int S = off.back (), R = 4, D = 3;
  std::vector<double> s (S), dt (S), t (S);
  for (int i = 0; i < S; ++i) {
    s[i] = 3.0 * u (rng);
    dt[i] = 0.05 + 0.2 * u (rng);
    t[i] = 0.1 * i;
  }
  MatX<double> v = MatX<double>::Random (D, S);
  const MatX<double> bg = (MatX<double>::Random (D, R).array () + 1.0) / 2.0, gV = MatX<double>::Random (D, R);
  const VecX<double> zero = VecX<double>::Zero (D);
  auto loss = [&] () {
    RenderResult<double> r;
    renderForward (off, s.data (), dt.data (), t.data (), v, zero, 0.0, r);
    return (compositeBackground (r, bg).array () * gV.array ()).sum ();
  };
  RenderResult<double> r;
  renderForward (off, s.data (), dt.data (), t.data (), v, zero, 0.0, r);
  // One ray at a time, the composite equals rendering over that ray's background.
  for (int k = 0; k < R; ++k) {
    std::vector<int> o1{0, off[k + 1] - off[k]};
    RenderResult<double> r1;
    renderForward (o1, s.data () + off[k], dt.data () + off[k], t.data () + off[k],
                   MatX<double> (v.middleCols (off[k], o1[1])), VecX<double> (bg.col (k)), 0.0, r1);
    EXPECT_LT ((r1.values.col (0) - compositeBackground (r, bg).col (k)).cwiseAbs ().maxCoeff (), 1e-12) << k;
  }
  const VecX<double> gA = compositeBackgroundOpacityGrad (gV, bg);
  VecX<double> dsig;
  MatX<double> dv;
  renderBackward (off, s.data (), dt.data (), t.data (), v, zero, r, gV, &gA,
                  static_cast<const VecX<double>*> (nullptr), dsig, &dv);
  expectFiniteDifferences (loss, s, v, dsig, dv, "per-ray background");
}

TEST (FieldRendering, FeaturesUseTheSameWeights)
{
  std::vector<int> off{0, 3, 5};
  std::vector<float> s{0.5f, 4.f, 1.f, 2.f, 2.f}, dt (5, 0.3f), t{0.1f, 0.2f, 0.3f, 0.4f, 0.5f};
  MatX<float> v = MatX<float>::Random (7, 5);
  RenderResult<float> r;
  renderForward (off, s.data (), dt.data (), t.data (), v, VecX<float> (), 0.f, r);
  MatX<float> f;
  renderFeatures (off, r.weights, v, f);
  EXPECT_LE ((f - r.values).cwiseAbs ().maxCoeff (), 1e-6f);
}

// LERF's language samples (torch.topk of the weights per ray), against a brute-force twin:
// for every sample, count the samples of its ray that beat it (larger weight, or equal and earlier).
TEST (VolumeRendering, HeaviestSamplesAreTheTopKOfEachRayInRayOrder)
{
  PackedSamples s;
  s.offsets = {0, 5, 5, 8, 20};
  const int S = 20;
  s.t.resize (S);
  s.dt.resize (S);
  s.positions.resize (3, S);
  s.dirs.resize (3, S);
  s.ray_index.resize (S);
  VecX<float> w (S);
  std::mt19937 rng (4);
  std::uniform_int_distribution<int> u (0, 6); // few distinct values: ties happen
  for (int i = 0; i < S; ++i) {
    s.t[std::size_t (i)] = 0.1f * float (i);
    s.dt[std::size_t (i)] = 0.01f * float (i + 1);
    s.positions.col (i) << float (i), float (2 * i), float (3 * i);
    s.dirs.col (i) << 0.f, 0.f, float (i);
    w[i] = 0.1f * float (u (rng));
  }
  for (int r = 0; r < 4; ++r)
    for (int i = s.offsets[std::size_t (r)]; i < s.offsets[std::size_t (r) + 1]; ++i)
      s.ray_index[std::size_t (i)] = r;
  for (int k : {1, 3, 24}) {
    SCOPED_TRACE (k);
    std::vector<int> kept;
    const PackedSamples h = heaviestSamples (s, w, k, kept);
    std::vector<int> expect;
    for (int r = 0; r < 4; ++r)
      for (int i = s.offsets[std::size_t (r)]; i < s.offsets[std::size_t (r) + 1]; ++i) {
        int better = 0;
        for (int j = s.offsets[std::size_t (r)]; j < s.offsets[std::size_t (r) + 1]; ++j)
          better += w[j] > w[i] || (w[j] == w[i] && j < i);
        if (better < k)
          expect.push_back (i);
      }
    ASSERT_EQ (kept, expect);
    ASSERT_EQ (h.offsets.size (), 5u);
    for (int r = 0; r < 4; ++r)
      EXPECT_EQ (h.offsets[std::size_t (r) + 1] - h.offsets[std::size_t (r)],
                 std::min (k, s.offsets[std::size_t (r) + 1] - s.offsets[std::size_t (r)]));
    for (std::size_t j = 0; j < kept.size (); ++j) {
      const int i = kept[j];
      EXPECT_EQ (h.t[j], s.t[std::size_t (i)]);
      EXPECT_EQ (h.dt[j], s.dt[std::size_t (i)]);
      EXPECT_EQ (h.positions.col (Eigen::Index (j)), s.positions.col (i));
      EXPECT_EQ (h.dirs.col (Eigen::Index (j)), s.dirs.col (i));
      EXPECT_EQ (h.ray_index[j], s.ray_index[std::size_t (i)]);
    }
  }
  std::vector<int> kept;
  EXPECT_THROW (heaviestSamples (s, w, 0, kept), std::exception);
  EXPECT_THROW (heaviestSamples (s, VecX<float> (3), 2, kept), std::exception);
}
