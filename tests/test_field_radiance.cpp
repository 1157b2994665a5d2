/*
 * Tests of the composed radiance field: finite differences through all parts, serialization.
 */
#include <pcl/spnerf/field/radiance_field.h>
#include <pcl/spnerf/field/render.h>
#include <pcl/spnerf/common/error.h>

#include <gtest/gtest.h>
#include <util/test_util.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
RadianceFieldConfig
tinyConfig ()
{
  RadianceFieldConfig c;
  c.encoding.n_levels = 4;
  c.encoding.log2_hashmap_size = 10;
  c.encoding.base_resolution = 4;
  c.encoding.max_resolution = 32;
  c.encoding.init_scale = 0.5f;
  c.n_geo_features = 3;
  c.density_neurons = 8;
  c.color_neurons = 8;
  c.color_hidden_layers = 1;
  return c;
}
} // namespace

TEST (FieldRadiance, FiniteDifferenceThroughEveryPart)
{
#ifdef _OPENMP
  const int saved = omp_get_max_threads ();
  omp_set_num_threads (1);
#endif
  RadianceField<double> f (tinyConfig ());
  const int n = 5;
  Mat3X<double> x = Mat3X<double>::Random (3, n) * 0.45 + Mat3X<double>::Constant (3, n, 0.5);
  Mat3X<double> d = Mat3X<double>::Random (3, n);
  d.colwise ().normalize ();
  const VecX<double> rs = VecX<double>::Random (n);
  const MatX<double> rc = MatX<double>::Random (3, n);
  auto loss = [&] (const Mat3X<double>& p) {
    VecX<double> s;
    MatX<double> c;
    f.forward (p, d, s, c);
    return s.dot (rs) + (c.array () * rc.array ()).sum ();
  };
  RadianceFieldContext<double> ctx;
  VecX<double> s;
  MatX<double> c;
  f.forward (x, d, s, c, &ctx);
  f.zeroGrad ();
  Mat3X<double> dx;
  f.backward (ctx, rs, rc, &dx);
  const double h = 1e-6;
  auto views = f.paramViews ();
  int checked = 0;
  for (auto& v : views) {
    const std::size_t stride = v.name == "encoding" ? 1 : 3;
    int zeros = 0;
    for (std::size_t i = 0; i < v.size; i += stride) {
      if (v.grads[i] == 0.0 && (zeros++ % 40) != 0)
        continue;
      const double p0 = v.params[i];
      v.params[i] = p0 + h;
      const double lp = loss (x);
      v.params[i] = p0 - h;
      const double lm = loss (x);
      v.params[i] = p0;
      const double fd = (lp - lm) / (2 * h);
      ASSERT_NEAR (v.grads[i], fd, 1e-6 * (1 + std::abs (fd))) << v.name << "[" << i << "]";
      ++checked;
    }
  }
  EXPECT_GT (checked, 200);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      Mat3X<double> xp = x, xm = x;
      xp (a, i) += 1e-7;
      xm (a, i) -= 1e-7;
      const double fd = (loss (xp) - loss (xm)) / 2e-7;
      EXPECT_NEAR (dx (a, i), fd, 1e-4 * (1 + std::abs (fd)));
    }
  // Density-only path (density loss): only sigma contributes.
  f.zeroGrad ();
  RadianceFieldContext<double> dctx;
  f.density (x, s, &dctx);
  f.backward (dctx, rs, MatX<double> ());
  std::vector<double> g1 (f.encoding ().grads ());
  f.zeroGrad ();
  f.forward (x, d, s, c, &ctx);
  f.backward (ctx, rs, MatX<double>::Zero (3, n));
  for (std::size_t i = 0; i < g1.size (); ++i)
    ASSERT_NEAR (g1[i], f.encoding ().grads ()[i], 1e-12);
#ifdef _OPENMP
  omp_set_num_threads (saved);
#endif
}

TEST (FieldRadiance, DefaultsAndSerialization)
{
  const RadianceFieldConfig def;
  EXPECT_EQ (def.encoding.n_levels, 16);
  EXPECT_EQ (def.encoding.log2_hashmap_size, 19);
  RadianceFieldConfig c = RadianceFieldConfig::fromJson (
      {{"encoding", {{"n_levels", 4}, {"log2_hashmap_size", 12}, {"base_resolution", 4}, {"max_resolution", 64}}},
       {"density_network", {{"n_neurons", 16}}},
       {"color_network", {{"n_neurons", 16}, {"n_hidden_layers", 1}}}});
  RadianceField<float> f (c);
  EXPECT_EQ (f.colorNet ().config ().n_input, 16 + 16);
  for (auto& p : f.densityNet ().params ())
    p *= 1.5f; // something not reproducible from the seed
  const std::string dir = test::makeTempDir ("field_radiance");
  const std::string path = dir + "/field.bin";
  f.saveFile (path);
  RadianceField<float> g (tinyConfig ());
  g.loadFile (path);
  EXPECT_EQ (g.config ().encoding.log2_hashmap_size, 12);
  EXPECT_EQ (g.densityNet ().params (), f.densityNet ().params ());
  Mat3X<float> x = Mat3X<float>::Random (3, 64) * 0.5f + Mat3X<float>::Constant (3, 64, 0.5f);
  Mat3X<float> d = Mat3X<float>::Random (3, 64);
  d.colwise ().normalize ();
  VecX<float> s1, s2;
  MatX<float> c1, c2;
  f.forward (x, d, s1, c1);
  g.forward (x, d, s2, c2);
  EXPECT_TRUE (s1 == s2);
  EXPECT_TRUE (c1 == c2);
  // Truncated and foreign files are rejected with the file name.
  std::string bytes;
  {
    std::ifstream is (path, std::ios::binary);
    bytes.assign (std::istreambuf_iterator<char> (is), {});
  }
  std::stringstream cut (bytes.substr (0, bytes.size () / 2));
  EXPECT_THROW (g.load (cut, "cut.bin"), InputError);
  std::stringstream junk ("not a field at all");
  try {
    g.load (junk, "junk.bin");
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("junk.bin"), std::string::npos);
  }
  EXPECT_THROW (RadianceFieldConfig::fromJson ({{"sh_degree", 7}}), InputError);
}

TEST (FieldRadiance, GradientsIndependentOfThreadCount)
{
#ifdef _OPENMP
  const int saved = omp_get_max_threads ();
  RadianceFieldConfig c = tinyConfig ();
  Mat3X<float> x = Mat3X<float>::Random (3, 3000) * 0.5f + Mat3X<float>::Constant (3, 3000, 0.5f);
  Mat3X<float> d = Mat3X<float>::Random (3, 3000);
  d.colwise ().normalize ();
  const VecX<float> rs = VecX<float>::Random (3000);
  const MatX<float> rc = MatX<float>::Random (3, 3000);
  std::vector<std::vector<float>> g;
  for (int t : {1, 2}) {
    omp_set_num_threads (t);
    RadianceField<float> f (c);
    RadianceFieldContext<float> ctx;
    VecX<float> s;
    MatX<float> col;
    f.forward (x, d, s, col, &ctx);
    f.backward (ctx, rs, rc);
    std::vector<float> all = f.encoding ().grads ();
    all.insert (all.end (), f.densityNet ().grads ().begin (), f.densityNet ().grads ().end ());
    all.insert (all.end (), f.colorNet ().grads ().begin (), f.colorNet ().grads ().end ());
    g.push_back (all);
  }
  omp_set_num_threads (saved);
  EXPECT_EQ (g[0], g[1]);
#endif
}

// Naive twin of renderTrainedField: every marched sample through the full field, one render.
TEST (FieldRadiance, RenderTrainedFieldEqualsEvaluatingEverySample)
{
  RadianceField<float> f (tinyConfig ());
  // Make the density high enough that most rays terminate early: raw density bias + 5.
  bool found = false;
  for (auto& v : f.paramViews ())
    if (v.name == "density.b" + std::to_string (f.densityNet ().numLayers () - 1)) {
      v.params[0] += 5.f;
      found = true;
    }
  ASSERT_TRUE (found);
  OccupancyGrid grid (16);
  grid.setAll ();
  std::mt19937 rng (3);
  std::uniform_real_distribution<float> u (0.05f, 0.95f);
  std::normal_distribution<float> g;
  RayBatch rays;
  const int R = 300;
  rays.resize (R);
  for (int r = 0; r < R; ++r) {
    rays.origins.col (r) = Eigen::Vector3f (u (rng), u (rng), u (rng));
    rays.dirs.col (r) = Eigen::Vector3f (g (rng), g (rng), g (rng)).normalized ();
    rays.t_to_depth (r) = 1.f;
  }
  MarchConfig mc;
  const VecX<float> bg = Eigen::Vector3f (0.2f, 0.5f, 0.9f);
  for (const float threshold : {1e-4f, 0.f}) {
    VecX<float> tn, tf, sigma;
    intersectUnitCube (rays, mc.near, tn, tf);
    PackedSamples all;
    grid.march (rays, tn, tf, mc, nullptr, nullptr, all);
    MatX<float> rgb;
    f.forward (all.positions, all.dirs, sigma, rgb);
    RenderResult<float> ref;
    renderForward (all.offsets, sigma.data (), all.dt.data (), all.t.data (), rgb, bg, threshold, ref);
    int used_ref = 0;
    for (int n : ref.n_used)
      used_ref += n;

    RenderResult<float> res;
    PackedSamples used;
    renderTrainedField (f, grid, rays, mc, threshold, bg, res, &used);
    ASSERT_EQ (used.numSamples (), used_ref);
    if (threshold > 0.f)
      EXPECT_LT (used_ref, all.numSamples () / 2) << "the test should exercise early termination";
    else
      EXPECT_EQ (used_ref, all.numSamples ());
    EXPECT_LT ((res.values - ref.values).cwiseAbs ().maxCoeff (), 1e-6f);
    EXPECT_LT ((res.opacity - ref.opacity).cwiseAbs ().maxCoeff (), 1e-6f);
    EXPECT_LT ((res.depth - ref.depth).cwiseAbs ().maxCoeff (), 1e-6f);
    // The kept samples and their weights are the reference's first n_used of each ray.
    for (int r = 0; r < R; ++r)
      for (int k = 0; k < ref.n_used[r]; ++k) {
        const int i = all.offsets[r] + k, j = used.offsets[r] + k;
        ASSERT_EQ (used.t[j], all.t[i]);
        ASSERT_NEAR (res.weights (j), ref.weights (i), 1e-7f);
      }
  }
}
