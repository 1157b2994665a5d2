/*
 * Tests of the multi-resolution hash encoding: layout, hashing, interpolation, gradients.
 */
#include <pcl/spnerf/field/hash_grid.h>
#include <pcl/spnerf/common/error.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf::field;

namespace
{
HashGridConfig
smallConfig ()
{
  HashGridConfig c;
  c.n_levels = 4;
  c.n_features_per_level = 2;
  c.log2_hashmap_size = 10; // levels 0-1 dense, 2-3 hashed
  c.base_resolution = 4;
  c.max_resolution = 32;
  c.init_scale = 1.f; // large values so gradients w.r.t. x are not tiny
  return c;
}

template <typename Scalar>
Mat3X<Scalar>
randomPoints (int n, unsigned seed, double lo = 0.0, double hi = 1.0)
{
  std::mt19937 rng (seed);
  std::uniform_real_distribution<double> u (lo, hi);
  Mat3X<Scalar> x (3, n);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      x (a, i) = Scalar (u (rng));
  return x;
}
} // namespace

TEST (FieldHashGrid, LevelLayout)
{
  HashGridConfig c; // defaults: L=16, F=2, T=19, 16..1024
  HashGrid<float> g (c);
  EXPECT_EQ (g.levelResolution (0), 16);
  EXPECT_EQ (g.levelResolution (15), 1024);
  EXPECT_NEAR (c.growthFactor (), std::exp (std::log (64.0) / 15.0), 1e-12);
  for (int l = 0; l < 16; ++l) {
    const std::uint64_t verts =
        std::uint64_t (g.levelResolution (l) + 1) * (g.levelResolution (l) + 1) * (g.levelResolution (l) + 1);
    EXPECT_EQ (g.levelDense (l), verts <= (1u << 19)) << l;
    EXPECT_EQ (g.levelSize (l), std::min<std::uint64_t> (verts, 1u << 19)) << l;
    if (l > 0) {
      EXPECT_GE (g.levelResolution (l), g.levelResolution (l - 1));
      EXPECT_EQ (g.levelOffset (l), g.levelOffset (l - 1) + g.levelSize (l - 1));
    }
  }
  EXPECT_TRUE (g.levelDense (0)); // 17^3 = 4913
  EXPECT_FALSE (g.levelDense (15));
  for (float p : g.params ())
    ASSERT_LE (std::abs (p), 1e-4f);
}

TEST (FieldHashGrid, SpatialHashMatchesInstantNgpPrimes)
{
  HashGridConfig c = smallConfig ();
  HashGrid<float> g (c);
  const int l = 3;
  ASSERT_FALSE (g.levelDense (l));
  const std::uint32_t x = 7, y = 13, z = 29;
  const std::uint32_t expect = (x * 1u ^ y * 2654435761u ^ z * 805459861u) % (1u << 10);
  EXPECT_EQ (g.entryIndex (l, x, y, z), expect);
  ASSERT_TRUE (g.levelDense (0));
  EXPECT_EQ (g.entryIndex (0, 1, 2, 3), 1u + 5u * (2u + 5u * 3u));
}

TEST (FieldHashGrid, TrilinearReproducesLinearFunctionOnDenseLevel)
{
  HashGridConfig c = smallConfig ();
  c.n_levels = 1;
  c.max_resolution = 4;
  HashGrid<double> g (c);
  const int res = g.levelResolution (0);
  ASSERT_TRUE (g.levelDense (0));
  // theta(v) = (a . v / res + c0, b . v / res) so enc(x) is exactly linear in x.
  const Eigen::Vector3d a (0.3, -1.2, 2.0), b (1.0, 0.5, -0.25);
  for (int z = 0; z <= res; ++z)
    for (int y = 0; y <= res; ++y)
      for (int x = 0; x <= res; ++x) {
        const Eigen::Vector3d v (x, y, z);
        const std::uint32_t e = g.entryIndex (0, x, y, z);
        g.params ()[e * 2 + 0] = a.dot (v) / res + 0.7;
        g.params ()[e * 2 + 1] = b.dot (v) / res;
      }
  Mat3X<double> p = randomPoints<double> (100, 3);
  p.col (0) << 1.0, 1.0, 1.0; // upper boundary
  p.col (1) << 0.0, 0.0, 0.0;
  MatX<double> out;
  g.forward (p, out);
  for (int i = 0; i < p.cols (); ++i) {
    EXPECT_NEAR (out (0, i), a.dot (p.col (i)) + 0.7, 1e-12);
    EXPECT_NEAR (out (1, i), b.dot (p.col (i)), 1e-12);
  }
  // Position gradient of a linear field is its slope.
  MatX<double> dout = MatX<double>::Zero (2, p.cols ());
  dout.row (0).setOnes ();
  Mat3X<double> dx;
  g.backward (p.middleCols (2, 98), dout.middleCols (2, 98), &dx);
  for (int i = 0; i < dx.cols (); ++i)
    EXPECT_NEAR ((dx.col (i) - a).norm (), 0.0, 1e-9);
}

TEST (FieldHashGrid, FastMatchesNaiveReference)
{
  for (ScatterMode mode : {ScatterMode::kLevelPartition, ScatterMode::kAtomic, ScatterMode::kPerThreadBuffer}) {
    HashGridConfig c = smallConfig ();
    HashGrid<float> fast (c), ref (c);
    fast.scatter_mode = mode;
    const Mat3X<float> x = randomPoints<float> (3000, 5, -0.05, 1.05);
    MatX<float> a, b;
    fast.forward (x, a);
    ref.forwardReference (x, b);
    ASSERT_EQ (a.rows (), 8);
    EXPECT_LE ((a - b).cwiseAbs ().maxCoeff (), 1e-5f);
    MatX<float> dout = MatX<float>::Random (8, x.cols ());
    Mat3X<float> dxa, dxb;
    fast.backward (x, dout, &dxa);
    ref.backwardReference (x, dout, &dxb);
    double max_err = 0, max_g = 0;
    for (std::size_t i = 0; i < fast.numParams (); ++i) {
      max_err = std::max (max_err, double (std::abs (fast.grads ()[i] - ref.grads ()[i])));
      max_g = std::max (max_g, double (std::abs (ref.grads ()[i])));
    }
    EXPECT_GT (max_g, 1.0);
    EXPECT_LE (max_err, 1e-4 * max_g) << int (mode);
    EXPECT_LE ((dxa - dxb).cwiseAbs ().maxCoeff (), 1e-3f * (1 + dxb.cwiseAbs ().maxCoeff ()));
  }
}

TEST (FieldHashGrid, FiniteDifferenceGradients)
{
#ifdef _OPENMP
  const int saved_threads = omp_get_max_threads ();
  omp_set_num_threads (1); // thousands of tiny batches: thread start-up would dominate
#endif
  HashGridConfig c = smallConfig ();
  HashGrid<double> g (c);
  const int n = 20;
  Mat3X<double> x = randomPoints<double> (n, 11, 0.02, 0.98);
  MatX<double> r = MatX<double>::Random (g.outputDims (), n);
  auto loss = [&] (const Mat3X<double>& p) {
    MatX<double> o;
    g.forward (p, o);
    return (o.array () * r.array ()).sum ();
  };
  g.zeroGrad ();
  Mat3X<double> dx;
  g.backward (x, r, &dx);
  // Parameters: every entry with a non-zero gradient plus some untouched ones.
  const double h = 1e-6;
  int checked = 0, zeros = 0;
  for (std::size_t i = 0; i < g.numParams (); ++i) {
    if (g.grads ()[i] == 0.0 && (zeros++ % 50) != 0)
      continue;
    const double p0 = g.params ()[i];
    g.params ()[i] = p0 + h;
    const double lp = loss (x);
    g.params ()[i] = p0 - h;
    const double lm = loss (x);
    g.params ()[i] = p0;
    const double fd = (lp - lm) / (2 * h);
    ASSERT_NEAR (g.grads ()[i], fd, 1e-6 * (1 + std::abs (fd))) << "param " << i;
    checked += g.grads ()[i] != 0.0;
  }
  EXPECT_GT (checked, 50);
  // Positions (points away from cell boundaries at the finest level: h = 1e-7 << 1/32).
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      Mat3X<double> xp = x, xm = x;
      xp (a, i) += 1e-7;
      xm (a, i) -= 1e-7;
      const double fd = (loss (xp) - loss (xm)) / 2e-7;
      EXPECT_NEAR (dx (a, i), fd, 1e-4 * (1 + std::abs (fd))) << i << "," << a;
    }
  EXPECT_GT (dx.cwiseAbs ().maxCoeff (), 1.0);
#ifdef _OPENMP
  omp_set_num_threads (saved_threads);
#endif
}

TEST (FieldHashGrid, BackwardIndependentOfThreadCount)
{
#ifdef _OPENMP
  HashGridConfig c = smallConfig ();
  const Mat3X<float> x = randomPoints<float> (5000, 9);
  MatX<float> dout = MatX<float>::Random (8, x.cols ());
  const int saved = omp_get_max_threads ();
  HashGrid<float> a (c), b (c);
  omp_set_num_threads (1);
  a.backward (x, dout);
  omp_set_num_threads (2);
  b.backward (x, dout);
  omp_set_num_threads (saved);
  EXPECT_EQ (a.grads (), b.grads ());
#endif
}

TEST (FieldHashGrid, RejectsBadConfig)
{
  EXPECT_THROW (HashGridConfig::fromJson ({{"n_levels", 0}}), pcl::spnerf::InputError);
  EXPECT_THROW (HashGridConfig::fromJson ({{"log2_hashmap_size", "big"}}), pcl::spnerf::InputError);
  EXPECT_THROW (HashGridConfig::fromJson ({{"base_resolution", 64}, {"max_resolution", 32}}), pcl::spnerf::InputError);
  // One spelling per value: tiny-cuda-nn's per_level_scale is not a key (max_resolution is);
  // an unknown key is refused, a near miss with the closest key.
  try {
    HashGridConfig::fromJson ({{"n_levels", 8}, {"per_level_scale", 2.0}, {"base_resolution", 8}});
    ADD_FAILURE () << "per_level_scale accepted";
  }
  catch (const pcl::spnerf::InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("per_level_scale: unknown key"), std::string::npos) << e.what ();
  }
  try {
    HashGridConfig::fromJson ({{"max_resolutoin", 64}});
    ADD_FAILURE () << "misspelled key accepted";
  }
  catch (const pcl::spnerf::InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("did you mean max_resolution?"), std::string::npos) << e.what ();
  }
  EXPECT_THROW (HashGridConfig::fromJson ({{"otype", "Frequency"}}), pcl::spnerf::InputError);
  const HashGridConfig c =
      HashGridConfig::fromJson ({{"n_levels", 8}, {"max_resolution", 1024}, {"base_resolution", 8}});
  EXPECT_EQ (c.max_resolution, 8 * 128);
  EXPECT_NEAR (c.growthFactor (), 2.0, 1e-12);
  EXPECT_EQ (HashGridConfig::fromJson (c.toJson ()).toJson (), c.toJson ());
}
