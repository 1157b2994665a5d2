// Where the language rays go (language/ray_sampler.h): the spherical k-means on a set with a
// known answer, and the balanced sampler's distribution against its formula on a scene whose
// features are a large "wall" and a small "lamp" (power 1: equal rays per cluster; power 0:
// uniform over the pixels), drawn and counted.
#include <pcl/spnerf/language/ray_sampler.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace pcl::spnerf;

namespace
{
constexpr int kW = 40, kH = 30;
const std::vector<float> kCrops = {0.1f, 0.5f};

/** A view whose features are direction A everywhere but a 10 x 6 block (direction B) at
  * x in [x0, x0 + 10), y in [12, 18). */
class TwoRegionFeatures : public features::ImageFeatures
{
public:
  explicit TwoRegionFeatures (int x0) : x0_ (x0) {}
  int dim () const override { return 3; }
  const std::vector<float>& scales () const override { return kCrops; }
  void lookup (float u, float v, float, float* out) const override
  {
    const bool b = u >= float (x0_) - 0.5f && u < float (x0_ + 10) - 0.5f && v >= 11.5f && v < 17.5f;
    out[0] = b ? 0.f : 1.f;
    out[1] = b ? 1.f : 0.f;
    out[2] = 0.f;
  }
  bool inside (float u, float v) const
  {
    return u >= float (x0_) - 0.5f && u < float (x0_ + 10) - 0.5f && v >= 11.5f && v < 17.5f;
  }

private:
  int x0_;
};

io::PosedImageSet
views (int n)
{
  io::PosedImageSet set;
  for (int i = 0; i < n; ++i) {
    io::Frame f;
    f.camera.width = kW;
    f.camera.height = kH;
    f.camera.fx = f.camera.fy = 30.f;
    f.camera.cx = 19.5f;
    f.camera.cy = 14.5f;
    f.c2w = io::Pose::Identity ();
    f.name = "v" + std::to_string (i);
    set.add (f);
  }
  return set;
}
} // namespace

TEST (RaySampler, SphericalKMeansFindsTheDirections)
{
  // Three tight bundles around the axes, 50 / 30 / 20 rows, with norms that must not matter.
  std::mt19937 rng (3);
  std::normal_distribution<float> g (0.f, 0.05f);
  Eigen::MatrixXf X (100, 3);
  std::vector<int> truth;
  for (int i = 0; i < 100; ++i) {
    const int c = i < 50 ? 0 : i < 80 ? 1 : 2;
    truth.push_back (c);
    Eigen::RowVector3f v = Eigen::RowVector3f::Unit (c);
    v += Eigen::RowVector3f (g (rng), g (rng), g (rng));
    X.row (i) = v * (1.f + float (i % 7));
  }
  const std::vector<int> a = language::sphericalKMeans (X, 3, 10, 1);
  ASSERT_EQ (a.size (), 100u);
  // The same partition as the truth, up to the cluster numbering.
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j)
      ASSERT_EQ (a[i] == a[j], truth[i] == truth[j]) << i << " " << j;
  EXPECT_EQ (language::sphericalKMeans (X, 3, 10, 1), a);             // deterministic
  EXPECT_EQ (language::sphericalKMeans (X, 500, 3, 1).size (), 100u); // k > n is reduced
}

TEST (RaySampler, BalancedDrawsEveryClusterAlikeAndPowerZeroIsUniform)
{
  const io::PosedImageSet set = views (2);
  std::vector<features::ImageFeatures::ConstPtr> feats = {std::make_shared<TwoRegionFeatures> (6),
                                                          std::make_shared<TwoRegionFeatures> (22)};
  const auto inside = [&] (const language::BalancedPixelSampler::Pixel& p) {
    return static_cast<const TwoRegionFeatures&> (*feats[p.view]).inside (p.u, p.v);
  };
  // The small region: 2 x 60 of 2 x 1200 pixels (5 %); cells of 2 px tile it exactly.
  const double small_share = 120.0 / 2400.0;
  for (const float power : {1.f, 0.5f, 0.f}) {
    SCOPED_TRACE (power);
    language::BalancedSamplingParams p;
    p.stride = 2;
    p.clusters = 2;
    p.power = power;
    const language::BalancedPixelSampler s (set, feats, p);
    ASSERT_EQ (s.cells (), 2u * 20 * 15);
    ASSERT_EQ (s.clusterShares ().size (), 2u);
    const double a = std::min (s.clusterShares ()[0], s.clusterShares ()[1]);
    EXPECT_NEAR (a, small_share, 1e-12);
    // The formula: p(cell) ∝ share^-power, normalised.
    const double wa = std::pow (small_share, -double (power)), wb = std::pow (1.0 - small_share, -double (power));
    const double expect_small = small_share * wa / (small_share * wa + (1.0 - small_share) * wb);
    double prob_small = 0;
    for (std::size_t i = 0; i < s.cells (); ++i)
      if (s.clusterShares ()[std::size_t (s.cellCluster (i))] < 0.5)
        prob_small += s.cellProbability (i);
    EXPECT_NEAR (prob_small, expect_small, 1e-9);
    // Draw and count: the pixels land where the formula says, inside the images.
    std::mt19937_64 rng (7);
    const int n = 40000;
    int hits = 0, view1 = 0;
    for (int k = 0; k < n; ++k) {
      const auto px = s.sample (rng);
      ASSERT_TRUE (px.u >= -0.5f && px.u <= kW - 0.5f && px.v >= -0.5f && px.v <= kH - 0.5f);
      hits += inside (px);
      view1 += px.view == 1;
    }
    const double sd = std::sqrt (expect_small * (1 - expect_small) / n);
    EXPECT_NEAR (double (hits) / n, expect_small, 5 * sd);
    EXPECT_NEAR (double (view1) / n, 0.5, 0.02);
  }
}

TEST (RaySampler, BadParametersAreRefused)
{
  const io::PosedImageSet set = views (1);
  std::vector<features::ImageFeatures::ConstPtr> feats = {std::make_shared<TwoRegionFeatures> (5)};
  language::BalancedSamplingParams p;
  p.stride = 0;
  EXPECT_THROW (language::BalancedPixelSampler (set, feats, p), std::exception);
  p = language::BalancedSamplingParams ();
  p.power = -1.f;
  EXPECT_THROW (language::BalancedPixelSampler (set, feats, p), std::exception);
  std::vector<features::ImageFeatures::ConstPtr> none = {nullptr};
  EXPECT_THROW (language::BalancedPixelSampler (set, none, language::BalancedSamplingParams ()), std::exception);
}
