// merging::measureFidelity against a hand-written twin on a hand-made scene: two views of a
// plane, stub features that depend on the view, the pixel and the crop, a stub field.
#include <pcl/spnerf/merging/fidelity.h>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

using namespace pcl::spnerf;
using merging::EmbeddingMatrix;

namespace
{
constexpr int kD = 4, kW = 16, kH = 12;
const std::vector<float> kCrops = {0.1f, 0.3f, 0.5f};

io::PinholeCamera
camera ()
{
  io::PinholeCamera c;
  c.width = kW;
  c.height = kH;
  c.fx = 10.f;
  c.fy = 12.f;
  c.cx = 7.5f;
  c.cy = 5.5f;
  return c;
}

io::Pose
translated (float x)
{
  io::Pose p = io::Pose::Identity ();
  p (0, 3) = x;
  return p;
}

/** The raw (unnormalised) stub feature of view `view` at pixel (u, v) and crop index k. */
Eigen::Vector4d
rawFeature (std::size_t view, double u, double v, double k)
{
  const double w = std::min (std::max (k, 0.0), double (kCrops.size () - 1));
  Eigen::Vector4d a (1.0, 1.3 * double (view), 0.05 * u, 0.0), b (0.1, 1.0, 0.0, 0.03 * v);
  return (1.0 - w / 2.0) * a + (w / 2.0) * b + Eigen::Vector4d (0, 0, 0.3 * double (view), 0.1);
}

class StubFeatures : public features::ImageFeatures
{
public:
  explicit StubFeatures (std::size_t view) : view_ (view) {}
  int dim () const override { return kD; }
  const std::vector<float>& scales () const override { return kCrops; }
  void lookup (float u, float v, float k, float* out) const override
  {
    const Eigen::Vector4d f = rawFeature (view_, u, v, k).normalized ();
    for (int d = 0; d < kD; ++d)
      out[d] = float (f[d]);
  }

private:
  std::size_t view_;
};

class StubExtractor : public features::FeatureExtractor
{
public:
  std::string identity () const override { return "stub"; }
  int dim () const override { return kD; }
  std::vector<float> scales () const override { return kCrops; }
  features::ImageFeatures::ConstPtr extract (const io::PosedImageSet&, std::size_t i) const override
  {
    return std::make_shared<StubFeatures> (i);
  }
};

/** Two views at x = 0 and x = 0.5 looking down +z at the plane z = 2 (depth images of 2 m). */
io::PosedImageSet
twoViews ()
{
  io::PosedImageSet set;
  for (int i = 0; i < 2; ++i) {
    io::Frame f;
    f.camera = camera ();
    f.c2w = translated (0.5f * float (i));
    f.name = "v" + std::to_string (i);
    auto d = std::make_shared<io::DepthImage> ();
    d->width = kW;
    d->height = kH;
    d->data.assign (std::size_t (kW) * kH, 2.f);
    f.depth = d;
    set.add (f);
  }
  return set;
}

/** The crop index of world scale s at distance d, by hand (crops 0.1, 0.3, 0.5: steps of 0.2). */
double
handIndex (double s, double d)
{
  const double c = s * 12.0 / (12.0 * d); // s f_y / (H d)
  return std::min (2.0, std::max (0.0, (c - 0.1) / 0.2));
}
} // namespace

TEST (Fidelity, CropIndexIsPiecewiseLinearAndClamped)
{
  const std::vector<float> crops = {0.05f, 0.1f, 0.3f};
  EXPECT_FLOAT_EQ (features::cropIndex (crops, 0.01f), 0.f);
  EXPECT_FLOAT_EQ (features::cropIndex (crops, 0.05f), 0.f);
  EXPECT_FLOAT_EQ (features::cropIndex (crops, 0.075f), 0.5f);
  EXPECT_FLOAT_EQ (features::cropIndex (crops, 0.1f), 1.f);
  EXPECT_FLOAT_EQ (features::cropIndex (crops, 0.25f), 1.75f);
  EXPECT_FLOAT_EQ (features::cropIndex (crops, 0.9f), 2.f);
  EXPECT_FLOAT_EQ (features::cropIndex ({0.2f}, 0.9f), 0.f);
}

TEST (Fidelity, MatchesAHandComputedTwin)
{
  // Points on the plane z = 2: the first three seen by both views, the fourth only by view 0
  // (x = -0.65 projects left of view 1), the fifth by neither (behind the cameras).
  const std::vector<Eigen::Vector3f> pts = {
      {0.1f, 0.1f, 2.f}, {0.3f, -0.2f, 2.f}, {0.25f, 0.3f, 2.f}, {-0.65f, 0.f, 2.f}, {0.f, 0.f, -1.f}};
  const std::vector<int> gt = {0, 1, 2, 0, 1};
  const io::PosedImageSet set = twoViews ();
  StubExtractor ex;
  // The field: a fixed vector per point (found by position), the same at every scale but the
  // last, where point 2 turns towards the second axis.
  const merging::EmbedFunction field = [&] (const std::vector<Eigen::Vector3f>& p, float s) {
    EmbeddingMatrix m (Eigen::Index (p.size ()), kD);
    for (std::size_t i = 0; i < p.size (); ++i) {
      const Eigen::Vector3f& x = p[i];
      m.row (Eigen::Index (i)) << 1.f + x.x (), 0.5f + x.y (), 0.2f, s > 1.f && x.y () > 0.25f ? 3.f : 0.1f;
    }
    return m;
  };
  EmbeddingMatrix texts (3, kD);
  texts << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 2; // the norm must not matter
  const std::vector<float> scales = {0.15f, 0.7f, 1.5f};
  merging::FidelityParams params;
  params.max_points = 0;
  const merging::Fidelity f = merging::measureFidelity (pts, set, ex, field, scales, texts, &gt, params);
  ASSERT_EQ (f.sampled, pts.size ());
  ASSERT_EQ (f.scales.size (), scales.size ());

  // The twin: projection, distance, crop index, targets, figures, all in double by hand.
  const Eigen::Vector3d cam_x[2] = {{0, 0, 0}, {0.5, 0, 0}};
  const auto argmax3 = [] (const Eigen::Vector4d& x) {
    const double s[3] = {x[0], x[1], x[3]};
    return int (std::max_element (s, s + 3) - s);
  };
  for (std::size_t si = 0; si < scales.size (); ++si) {
    SCOPED_TRACE (scales[si]);
    std::vector<Eigen::Vector4d> sum (pts.size (), Eigen::Vector4d::Zero ());
    std::vector<std::vector<Eigen::Vector4d>> obs (pts.size ());
    for (int v = 0; v < 2; ++v)
      for (std::size_t i = 0; i < pts.size (); ++i) {
        const Eigen::Vector3d pc = pts[i].cast<double> () - cam_x[v];
        if (pc.z () <= 0)
          continue;
        const double u = 10.0 * pc.x () / pc.z () + 7.5, w = 12.0 * pc.y () / pc.z () + 5.5;
        if (!(u > -0.5 && w > -0.5 && u < kW - 0.5 && w < kH - 0.5))
          continue;
        const Eigen::Vector4d fv = rawFeature (std::size_t (v), u, w, handIndex (scales[si], pc.norm ())).normalized ();
        sum[i] += fv;
        obs[i].push_back (fv);
      }
    double cos_sum = 0;
    Eigen::Vector4d mf = Eigen::Vector4d::Zero (), mt = Eigen::Vector4d::Zero ();
    int seen = 0, agree = 0, f_ok = 0, t_ok = 0, loo_n = 0, loo_ok = 0;
    int c_n[3] = {0, 0, 0}, c_f[3] = {0, 0, 0}, c_t[3] = {0, 0, 0};
    double c_fm[3] = {0, 0, 0}, c_tm[3] = {0, 0, 0};
    // margin of class c: its score minus the best other class's, unit texts (text 2 has norm 2)
    const auto margin3 = [] (const Eigen::Vector4d& x, int c) {
      const double s[3] = {x[0], x[1], x[3]};
      double other = -1e30;
      for (int k = 0; k < 3; ++k)
        if (k != c)
          other = std::max (other, s[k]);
      return s[c] - other;
    };
    for (std::size_t i = 0; i < pts.size (); ++i) {
      if (obs[i].empty ())
        continue;
      ++seen;
      const Eigen::Vector4d t = sum[i].normalized ();
      const EmbeddingMatrix fm = field ({pts[i]}, scales[si]);
      const Eigen::Vector4d fi = fm.row (0).cast<double> ().transpose ().normalized ();
      cos_sum += fi.dot (t);
      mf += fi;
      mt += t;
      agree += argmax3 (fi) == argmax3 (t);
      f_ok += argmax3 (fi) == gt[i];
      t_ok += argmax3 (t) == gt[i];
      ++c_n[gt[i]];
      c_f[gt[i]] += argmax3 (fi) == gt[i];
      c_t[gt[i]] += argmax3 (t) == gt[i];
      c_fm[gt[i]] += margin3 (fi, gt[i]);
      c_tm[gt[i]] += margin3 (t, gt[i]);
      if (obs[i].size () >= 2)
        for (const Eigen::Vector4d& o : obs[i]) {
          ++loo_n;
          loo_ok += argmax3 (o) == argmax3 (sum[i] - o);
        }
    }
    ASSERT_EQ (seen, 4);
    const merging::ScaleFidelity& r = f.scales[si];
    EXPECT_EQ (r.points, std::size_t (seen));
    EXPECT_NEAR (r.mean_cos, cos_sum / seen, 1e-5);
    EXPECT_NEAR (r.field_cone, (mf / seen).norm (), 1e-5);
    EXPECT_NEAR (r.target_cone, (mt / seen).norm (), 1e-5);
    EXPECT_DOUBLE_EQ (r.agreement, double (agree) / seen);
    EXPECT_DOUBLE_EQ (r.field_accuracy, double (f_ok) / seen);
    EXPECT_DOUBLE_EQ (r.target_accuracy, double (t_ok) / seen);
    ASSERT_EQ (r.class_points.size (), 3u);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ (r.class_points[std::size_t (c)], std::size_t (c_n[c])) << "class " << c;
      if (c_n[c] == 0) {
        EXPECT_TRUE (std::isnan (r.class_field_accuracy[std::size_t (c)]));
        EXPECT_TRUE (f.toJson ()["scales"][si]["per_class"]["field_accuracy"][std::size_t (c)].is_null ());
      }
      else {
        EXPECT_DOUBLE_EQ (r.class_field_accuracy[std::size_t (c)], double (c_f[c]) / c_n[c]) << "class " << c;
        EXPECT_DOUBLE_EQ (r.class_target_accuracy[std::size_t (c)], double (c_t[c]) / c_n[c]) << "class " << c;
        EXPECT_NEAR (r.class_field_margin[std::size_t (c)], c_fm[c] / c_n[c], 1e-5) << "class " << c;
        EXPECT_NEAR (r.class_target_margin[std::size_t (c)], c_tm[c] / c_n[c], 1e-5) << "class " << c;
      }
    }
    EXPECT_EQ (r.loo_observations, std::size_t (loo_n));
    EXPECT_DOUBLE_EQ (r.loo_agreement, double (loo_ok) / loo_n);
  }
  // The figures must not be trivial on this scene: the scales differ, something disagrees.
  EXPECT_NE (f.scales[0].target_cone, f.scales[2].target_cone);
  EXPECT_LT (f.scales[2].agreement, 1.0);
  EXPECT_LT (f.scales[0].loo_agreement, 1.0); // the views disagree (view 1 leans to class 1)
}

TEST (Fidelity, SubsampleIsSeededAndBadInputIsRefused)
{
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 50; ++i)
    pts.push_back ({0.01f * float (i) - 0.25f, 0.f, 2.f});
  const io::PosedImageSet set = twoViews ();
  StubExtractor ex;
  const merging::EmbedFunction field = [] (const std::vector<Eigen::Vector3f>& p, float) {
    EmbeddingMatrix m (Eigen::Index (p.size ()), kD);
    for (std::size_t i = 0; i < p.size (); ++i)
      m.row (Eigen::Index (i)) << 1.f, p[i].x (), 0.f, 0.f;
    return m;
  };
  EmbeddingMatrix texts = EmbeddingMatrix::Identity (2, kD);
  merging::FidelityParams params;
  params.max_points = 10;
  const merging::Fidelity a = merging::measureFidelity (pts, set, ex, field, {0.2f}, texts, nullptr, params);
  const merging::Fidelity b = merging::measureFidelity (pts, set, ex, field, {0.2f}, texts, nullptr, params);
  EXPECT_EQ (a.sampled, 10u);
  EXPECT_EQ (a.scales[0].mean_cos, b.scales[0].mean_cos);
  EXPECT_TRUE (std::isnan (a.scales[0].field_accuracy));
  EXPECT_FALSE (a.toJson ()["scales"][0].contains ("field_accuracy"));
  params.seed = 2;
  const merging::Fidelity c = merging::measureFidelity (pts, set, ex, field, {0.2f}, texts, nullptr, params);
  EXPECT_NE (a.scales[0].mean_cos, c.scales[0].mean_cos);
  EXPECT_THROW (merging::measureFidelity (pts, set, ex, field, {}, texts, nullptr, params), std::exception);
  EXPECT_THROW (merging::measureFidelity (pts, set, ex, field, {0.2f}, EmbeddingMatrix (2, 3), nullptr, params),
                std::exception);
  const std::vector<int> short_gt = {0};
  EXPECT_THROW (merging::measureFidelity (pts, set, ex, field, {0.2f}, texts, &short_gt, params), std::exception);
}
