// The Table 1 baselines (merging/baselines.h): fusion2d on hand-made two-plane scenes with a
// stub extractor (left/right halves, occlusion in depth-image and z-buffer modes, unseen
// points), render-project against a naive per-point reference, pointwise against relevancy()
// of embed() rows, the superpoint vote of fused features against hand-computed means (and
// with the affinity block), fusion2d / fusion2d-superpoints end to end on a small generated
// demo scene, and pointwise / render-project on a briefly trained demo field against
// brute-force twins (double precision, any list of query scales).
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/merging/baselines.h>
#include <pcl/spnerf/superpoints/cloud_graph.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include "util/language_test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>

using namespace pcl::spnerf;
using merging::EmbeddingMatrix;
using merging::baselines::BaselineResult;

namespace
{
constexpr int kW = 64, kH = 48;
constexpr int kD = 8;

io::PinholeCamera
camera ()
{
  io::PinholeCamera c;
  c.width = kW;
  c.height = kH;
  c.fx = c.fy = 40.f;
  c.cx = (kW - 1) * 0.5f;
  c.cy = (kH - 1) * 0.5f;
  return c;
}

io::Pose
poseAt (const Eigen::Vector3f& t, float yaw_deg = 0.f)
{
  io::Pose p = io::Pose::Identity ();
  p.topLeftCorner<3, 3> () =
      Eigen::AngleAxisf (yaw_deg * float (M_PI) / 180.f, Eigen::Vector3f::UnitY ()).toRotationMatrix ();
  p.topRightCorner<3, 1> () = t;
  return p;
}

// Two square planes facing the cameras: front z = 2, |x|,|y| ≤ 0.6; back z = 4, |x|,|y| ≤ 3.
struct Plane
{
  float z, half;
};
const Plane kPlanes[2] = {{2.f, 0.6f}, {4.f, 3.f}};

/** Depth along the optical axis of the first plane hit through pixel (u, v), 0 for none. */
float
analyticDepth (const io::PinholeCamera& cam, const io::Pose& c2w, float u, float v)
{
  const Eigen::Vector3f dw = c2w.topLeftCorner<3, 3> () * cam.direction (u, v);
  const Eigen::Vector3f o = c2w.topRightCorner<3, 1> ();
  float best = 0.f;
  for (const Plane& pl : kPlanes) {
    if (std::abs (dw.z ()) < 1e-9f)
      continue;
    const float t = (pl.z - o.z ()) / dw.z (); // = depth, the camera-frame direction has z = 1
    if (t <= 0.f)
      continue;
    const Eigen::Vector3f h = o + t * dw;
    if (std::abs (h.x ()) <= pl.half && std::abs (h.y ()) <= pl.half && (best == 0.f || t < best))
      best = t;
  }
  return best;
}

io::DepthImage
depthImage (const io::PinholeCamera& cam, const io::Pose& c2w)
{
  io::DepthImage d (cam.width, cam.height, 0.f);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      d.at (x, y) = analyticDepth (cam, c2w, float (x), float (y));
  return d;
}

/** The cloud: both planes sampled on grids (front 0.02 m, back 0.05 m), offset by a quarter
  * step so no point sits on a pixel boundary, plus one point far outside every view. */
std::vector<Eigen::Vector3f>
twoPlaneCloud ()
{
  std::vector<Eigen::Vector3f> pts;
  for (const Plane& pl : kPlanes) {
    const float step = pl.z < 3.f ? 0.02f : 0.05f;
    const int n = int (std::lround (2.f * pl.half / step));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        pts.emplace_back (-pl.half + (float (i) + 0.25f) * step, -pl.half + (float (j) + 0.3f) * step, pl.z);
  }
  pts.emplace_back (100.f, 0.f, 4.f);
  return pts;
}

Eigen::RowVectorXf
basis (int k)
{
  Eigen::RowVectorXf e = Eigen::RowVectorXf::Zero (kD);
  e[k] = 1.f;
  return e;
}

/** Class A = e0, class B = e1; negatives e2, e3 (orthogonal to both). */
EmbeddingMatrix
queriesAB ()
{
  EmbeddingMatrix q (2, kD);
  q.row (0) = basis (0);
  q.row (1) = basis (1);
  return q;
}
EmbeddingMatrix
negativesStub ()
{
  EmbeddingMatrix n (2, kD);
  n.row (0) = basis (2);
  n.row (1) = basis (3);
  return n;
}

/** Stub features: which basis vector pixel (u, v) of frame i holds. */
using Chooser = std::function<int (std::size_t frame, float u, float v)>;

class StubFeatures : public features::ImageFeatures
{
public:
  StubFeatures (Chooser c, std::size_t frame) : choose_ (std::move (c)), frame_ (frame) {}
  int dim () const override { return kD; }
  const std::vector<float>& scales () const override { return scales_; }
  void lookup (float u, float v, float, float* out) const override
  {
    const Eigen::RowVectorXf e = basis (choose_ (frame_, u, v));
    for (int d = 0; d < kD; ++d)
      out[d] = e[d];
  }

private:
  Chooser choose_;
  std::size_t frame_;
  std::vector<float> scales_{0.1f, 0.3f};
};

class StubExtractor : public features::FeatureExtractor
{
public:
  explicit StubExtractor (Chooser c) : choose_ (std::move (c)) {}
  std::string identity () const override { return "stub"; }
  int dim () const override { return kD; }
  std::vector<float> scales () const override { return {0.1f, 0.3f}; }
  features::ImageFeatures::ConstPtr extract (const io::PosedImageSet&, std::size_t i) const override
  {
    return std::make_shared<StubFeatures> (choose_, i);
  }

private:
  Chooser choose_;
};

io::PosedImageSet
views (const std::vector<io::Pose>& poses, bool with_depth)
{
  io::PosedImageSet set;
  for (std::size_t i = 0; i < poses.size (); ++i) {
    io::Frame f;
    f.camera = camera ();
    f.c2w = poses[i];
    f.name = "v" + std::to_string (i);
    if (with_depth)
      f.depth = std::make_shared<io::DepthImage> (depthImage (f.camera, f.c2w));
    set.add (f);
  }
  return set;
}

/** Relevancy row of a single feature, through relevancy(). */
Eigen::RowVectorXf
relevancyOf (const Eigen::RowVectorXf& f, const EmbeddingMatrix& q, const EmbeddingMatrix& n)
{
  EmbeddingMatrix m (1, f.size ());
  m.row (0) = f;
  return merging::relevancy (m, q, n, 10.f, true).row (0);
}

struct ModeCase
{
  const char* name;
  bool with_depth;
  merging::baselines::Visibility vis;
};
const ModeCase kModes[] = {{"depth image", true, merging::baselines::Visibility::DepthImage},
                           {"auto (depth)", true, merging::baselines::Visibility::Auto},
                           {"z-buffer", false, merging::baselines::Visibility::ZBuffer},
                           {"auto (z-buffer)", false, merging::baselines::Visibility::Auto}};
} // namespace

// ---------------------------------------------------------------------------------------
// fusion2d on hand-made scenes
// ---------------------------------------------------------------------------------------

TEST (baselines, Fusion2DLeftRightHalvesAndOcclusion)
{
  const auto pts = twoPlaneCloud ();
  // Frame 0 at the origin: class A on the left half of the image, class B on the right.
  StubExtractor ex ([] (std::size_t, float u, float) { return u < kW * 0.5f ? 0 : 1; });
  for (const ModeCase& m : kModes) {
    SCOPED_TRACE (m.name);
    const io::PosedImageSet set = views ({poseAt ({0, 0, 0})}, m.with_depth);
    merging::baselines::Fusion2DParams p;
    p.visibility = m.vis;
    const BaselineResult r = merging::baselines::fusion2d (pts, set, ex, queriesAB (), negativesStub (), p);
    ASSERT_EQ (r.labels.size (), pts.size ());
    ASSERT_EQ (r.relevancy.rows (), Eigen::Index (pts.size ()));
    ASSERT_EQ (r.relevancy.cols (), 2);
    int front_checked = 0, hidden_checked = 0, back_visible = 0;
    for (std::size_t i = 0; i < pts.size (); ++i) {
      const Eigen::Vector3f& x = pts[i];
      if (x.z () < 3.f) { // front plane: fully visible, left → A, right → B
        if (std::abs (x.x ()) < 0.05f)
          continue;
        ASSERT_EQ (r.views[i], 1) << i;
        ASSERT_EQ (r.labels[i], x.x () < 0.f ? 0 : 1) << i;
        ++front_checked;
      }
      else if (x.x () > 50.f) { // outside every view
        EXPECT_EQ (r.labels[i], -1);
        EXPECT_EQ (r.views[i], 0);
        EXPECT_EQ (r.relevancy.row (Eigen::Index (i)).squaredNorm (), 0.f);
      }
      else if (std::abs (x.x ()) < 1.1f && std::abs (x.y ()) < 1.1f) { // in the front plane's shadow
        ASSERT_EQ (r.views[i], 0) << i << " (" << x.transpose () << ") received features through the front plane";
        ASSERT_EQ (r.labels[i], -1);
        ++hidden_checked;
      }
      else if (std::abs (x.x ()) > 1.4f && std::abs (x.y ()) > 1.4f && std::abs (x.y ()) < 2.3f) {
        ASSERT_EQ (r.views[i], 1) << i;
        ASSERT_EQ (r.labels[i], x.x () < 0.f ? 0 : 1) << i;
        ++back_visible;
      }
    }
    EXPECT_GT (front_checked, 3000);
    EXPECT_GT (hidden_checked, 1500);
    EXPECT_GT (back_visible, 500);
  }
}

TEST (baselines, Fusion2DOccludedPointGetsOnlyTheViewThatSeesIt)
{
  const auto pts0 = twoPlaneCloud ();
  // Frame 0 (origin) holds class A everywhere, frame 1 (between the planes, at x = 1.5) class B.
  StubExtractor ex ([] (std::size_t frame, float, float) { return frame == 0 ? 0 : 1; });
  std::vector<Eigen::Vector3f> pts = pts0;
  const std::size_t hidden = pts.size (); // behind the front plane in frame 0, seen by frame 1
  pts.emplace_back (1.0f, 0.013f, 4.f);
  const std::size_t both = pts.size (); // seen by both
  pts.emplace_back (2.0f, 0.013f, 4.f);
  const std::size_t front = pts.size (); // front plane: behind frame 1's camera
  pts.emplace_back (0.31f, 0.29f, 2.f);
  const std::size_t far = pts0.size () - 1; // the far point
  const Eigen::RowVectorXf rA = relevancyOf (basis (0), queriesAB (), negativesStub ());
  const Eigen::RowVectorXf rB = relevancyOf (basis (1), queriesAB (), negativesStub ());
  for (const ModeCase& m : kModes) {
    SCOPED_TRACE (m.name);
    const io::PosedImageSet set = views ({poseAt ({0, 0, 0}), poseAt ({1.5f, 0, 3})}, m.with_depth);
    merging::baselines::Fusion2DParams p;
    p.visibility = m.vis;
    const BaselineResult r = merging::baselines::fusion2d (pts, set, ex, queriesAB (), negativesStub (), p);
    EXPECT_EQ (r.views[hidden], 1);
    EXPECT_EQ (r.labels[hidden], 1);
    EXPECT_TRUE (r.relevancy.row (Eigen::Index (hidden)).isApprox (rB, 1e-6f))
        << r.relevancy.row (Eigen::Index (hidden));
    EXPECT_EQ (r.views[both], 2);
    EXPECT_TRUE (r.relevancy.row (Eigen::Index (both))
                     .isApprox (relevancyOf (basis (0) + basis (1), queriesAB (), negativesStub ()), 1e-6f));
    EXPECT_EQ (r.views[front], 1);
    EXPECT_EQ (r.labels[front], 0);
    EXPECT_TRUE (r.relevancy.row (Eigen::Index (front)).isApprox (rA, 1e-6f));
    EXPECT_EQ (r.views[far], 0);
    EXPECT_EQ (r.labels[far], -1);
  }
}

TEST (baselines, Fusion2DBadInput)
{
  const auto pts = twoPlaneCloud ();
  StubExtractor ex ([] (std::size_t, float, float) { return 0; });
  merging::baselines::Fusion2DParams p;
  p.visibility = merging::baselines::Visibility::DepthImage;
  EXPECT_THROW (
      merging::baselines::fusion2d (pts, views ({poseAt ({0, 0, 0})}, false), ex, queriesAB (), negativesStub (), p),
      InputError);
  EXPECT_THROW (merging::baselines::fusion2d (pts, views ({poseAt ({0, 0, 0})}, true), ex, EmbeddingMatrix (2, 5),
                                              negativesStub (), merging::baselines::Fusion2DParams ()),
                InputError);
  // No views: nothing is labelled.
  const BaselineResult r =
      merging::baselines::fusion2d (pts, io::PosedImageSet (), ex, queriesAB (), negativesStub (), {});
  for (int l : r.labels)
    ASSERT_EQ (l, -1);
}

TEST (baselines, SuperpointVoteMatchesHandComputedMeans)
{
  // D = 3; queries e0, e1; one negative e2.
  EmbeddingMatrix q (2, 3), n (1, 3);
  q << 1, 0, 0, 0, 1, 0;
  n << 0, 0, 1;
  // sp 0: three points towards e0 (norms 1, 5, 0.1) and one towards e1 of norm 100: every
  // point counts once (unit features), so e0 wins; a sum of raw features would pick e1.
  // sp 1: towards e1, plus a point without views (ignored) towards e0.
  // sp 2: only points without views → −1. Point 9: no superpoint → −1.
  EmbeddingMatrix f (10, 3);
  f << 1, 0.2f, 0.1f, 5, 1, 0.5f, 0.1f, 0.02f, 0.01f, 0, 100, 1, // sp 0
      0.1f, 1, 0.2f, 0.3f, 2, 0.1f, 9, 0, 0,                     // sp 1 (the last: no views)
      1, 0, 0, 0, 1, 0,                                          // sp 2 (no views)
      1, 0, 0;                                                   // no superpoint
  const std::vector<int> views = {1, 2, 3, 4, 1, 2, 0, 0, 0, 5};
  const std::vector<int> sp = {0, 0, 0, 0, 1, 1, 1, 2, 2, -1};
  merging::baselines::SuperpointVoteParams p;
  const BaselineResult r = merging::baselines::superpointVote (f, views, sp, q, n, p);
  ASSERT_EQ (r.labels.size (), 10u);
  EXPECT_EQ (r.labels, (std::vector<int>{0, 0, 0, 0, 1, 1, 1, -1, -1, -1}));
  EXPECT_EQ (r.views, (std::vector<int>{10, 10, 10, 10, 3, 3, 3, 0, 0, 0}));
  // Reference: the normalised mean of the unit features, through relevancy().
  auto unitMean = [&] (std::initializer_list<int> rows) {
    Eigen::RowVectorXf m = Eigen::RowVectorXf::Zero (3);
    for (int i : rows)
      m += f.row (i) / f.row (i).norm ();
    return Eigen::RowVectorXf (m / m.norm ());
  };
  const Eigen::RowVectorXf r0 = relevancyOf (unitMean ({0, 1, 2, 3}), q, n), r1 = relevancyOf (unitMean ({4, 5}), q, n);
  for (int i = 0; i < 4; ++i)
    EXPECT_LT ((r.relevancy.row (i) - r0).cwiseAbs ().maxCoeff (), 1e-6f) << i;
  for (int i = 4; i < 7; ++i)
    EXPECT_LT ((r.relevancy.row (i) - r1).cwiseAbs ().maxCoeff (), 1e-6f) << i;
  for (int i = 7; i < 10; ++i)
    EXPECT_EQ (r.relevancy.row (i).cwiseAbs ().maxCoeff (), 0.f) << i;
  // The raw-sum alternative would label superpoint 0 as class 1: the test tells them apart.
  EXPECT_EQ (merging::baselines::argmaxLabels (relevancyOf (f.topRows (4).colwise ().sum (), q, n), {}),
             std::vector<int> (1, 1));

  // With the affinity block: per class, merging::affinity over the two superpoints with evidence.
  p.use_affinity = true;
  p.affinity_count = 1;
  p.affinity_weight = 2.f;
  p.scaling = merging::AffinityScaling::Weighted;
  const BaselineResult ra = merging::baselines::superpointVote (f, views, sp, q, n, p);
  EmbeddingMatrix e (2, 3);
  e.row (0) = unitMean ({0, 1, 2, 3});
  e.row (1) = unitMean ({4, 5});
  for (int c = 0; c < 2; ++c) {
    const Eigen::VectorXf rc = Eigen::Vector2f (r0[c], r1[c]);
    const Eigen::VectorXf ref = merging::affinity (rc, e, 1, 2.f, 10.f, merging::AffinityScaling::Weighted).scaled;
    EXPECT_NEAR (ra.relevancy (0, c), ref[0], 1e-6f) << c;
    EXPECT_NEAR (ra.relevancy (5, c), ref[1], 1e-6f) << c;
  }
  EXPECT_EQ (ra.labels[9], -1);

  // Bad input.
  EXPECT_THROW (merging::baselines::superpointVote (f, std::vector<int> (3, 1), sp, q, n, p), InputError);
  EXPECT_THROW (merging::baselines::superpointVote (f, views, sp, q.leftCols (2), n, p), InputError);
}

TEST (baselines, Fusion2DIsItsFeaturesScoredAndTheVoteUsesThem)
{
  // fusion2d() = relevancy of fusion2dFeatures() rows, bit for bit; fusion2dSuperpoints() =
  // superpointVote() of the same features.
  const auto pts = twoPlaneCloud ();
  const io::PosedImageSet set = views ({poseAt ({0, 0, 0}), poseAt ({0.3f, 0, 0}, 10.f)}, true);
  const StubExtractor ex ([] (std::size_t i, float u, float) { return u < kW * (i == 0 ? 0.5f : 0.3f) ? 0 : 1; });
  const EmbeddingMatrix q = queriesAB (), n = negativesStub ();
  merging::baselines::Fusion2DParams p;
  const BaselineResult a = merging::baselines::fusion2d (pts, set, ex, q, n, p);
  std::vector<int> v;
  const EmbeddingMatrix sum = merging::baselines::fusion2dFeatures (pts, set, ex, p, v);
  EXPECT_EQ (v, a.views);
  Eigen::MatrixXf rel = merging::relevancy (sum, q, n, p.temperature, true);
  for (std::size_t i = 0; i < pts.size (); ++i)
    if (v[i] == 0)
      rel.row (Eigen::Index (i)).setZero ();
  EXPECT_TRUE (rel == a.relevancy);
  std::vector<int> sp (pts.size ());
  for (std::size_t i = 0; i < pts.size (); ++i)
    sp[i] = int (i % 7);
  merging::baselines::SuperpointVoteParams vp;
  const BaselineResult b = merging::baselines::fusion2dSuperpoints (pts, sp, set, ex, q, n, p, vp);
  const BaselineResult c = merging::baselines::superpointVote (sum, v, sp, q, n, vp);
  EXPECT_EQ (b.labels, c.labels);
  EXPECT_TRUE (b.relevancy == c.relevancy);
  EXPECT_THROW (merging::baselines::fusion2dSuperpoints (pts, std::vector<int> (3, 0), set, ex, q, n, p, vp),
                InputError);
}

// ---------------------------------------------------------------------------------------
// render-project against a naive reference
// ---------------------------------------------------------------------------------------

namespace
{
/** A stub renderer: the two planes' analytic depth and a pseudo-random unit feature per pixel. */
LanguageField::View
stubRender (const io::PinholeCamera& cam, const io::Pose& c2w, std::vector<io::PinholeCamera>* seen)
{
  if (seen)
    seen->push_back (cam);
  LanguageField::View v;
  v.width = cam.width;
  v.height = cam.height;
  const std::size_t P = std::size_t (cam.width) * cam.height;
  v.depth.assign (P, 0.f);
  v.opacity.assign (P, 1.f);
  v.rgb.assign (3 * P, 0.f);
  v.features.assign (P * kD, 0.f);
  std::mt19937 rng (unsigned (P) + unsigned (std::lround (c2w (0, 3) * 1000.f)));
  std::normal_distribution<float> g;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const std::size_t p = std::size_t (y) * cam.width + x;
      v.depth[p] = analyticDepth (cam, c2w, float (x), float (y));
      Eigen::VectorXf f (kD);
      for (int d = 0; d < kD; ++d)
        f[d] = g (rng);
      f.normalize ();
      for (int d = 0; d < kD; ++d)
        v.features[p * kD + std::size_t (d)] = f[d];
    }
  return v;
}
} // namespace

TEST (baselines, RenderProjectMatchesNaiveReference)
{
  const std::vector<io::Pose> poses{poseAt ({0.1f, -0.05f, 0}, 8.f), poseAt ({1.5f, 0, 3}),
                                    poseAt ({-0.4f, 0.2f, 0.3f}, -12.f)};
  const io::PosedImageSet set = views (poses, false);
  // Points: on the surfaces seen by view 0 (back-projected random sub-pixel positions, jittered
  // in depth), and random points in the room (most fail the depth test).
  std::mt19937 rng (3);
  std::uniform_real_distribution<float> uni (0.f, 1.f);
  std::vector<Eigen::Vector3f> pts;
  const io::PinholeCamera cam = camera ();
  for (int i = 0; i < 1500; ++i) {
    const float u = uni (rng) * (kW - 1), v = uni (rng) * (kH - 1);
    const float z = analyticDepth (cam, poses[0], u, v);
    if (z <= 0.f)
      continue;
    const Eigen::Vector3f pc = cam.backproject (u, v, z + 0.04f * (uni (rng) - 0.5f));
    pts.push_back (poses[0].topLeftCorner<3, 3> () * pc + poses[0].topRightCorner<3, 1> ());
  }
  for (int i = 0; i < 500; ++i)
    pts.emplace_back (6.f * uni (rng) - 3.f, 4.f * uni (rng) - 2.f, 5.f * uni (rng));

  EmbeddingMatrix q (3, kD), n (2, kD);
  std::normal_distribution<float> g;
  for (int r = 0; r < 3; ++r)
    for (int d = 0; d < kD; ++d)
      q (r, d) = g (rng);
  for (int r = 0; r < 2; ++r)
    for (int d = 0; d < kD; ++d)
      n (r, d) = g (rng);

  merging::baselines::RenderProjectParams p;
  p.view_stride = 2;
  p.resolution = 0.5f;
  std::vector<io::PinholeCamera> seen;
  const BaselineResult r = merging::baselines::renderProject (
      pts, set, [&] (const io::PinholeCamera& c, const io::Pose& T) { return stubRender (c, T, &seen); }, q, n, p);
  ASSERT_EQ (seen.size (), 2u); // views 0 and 2
  EXPECT_EQ (seen[0].width, kW / 2);
  EXPECT_EQ (seen[0].height, kH / 2);

  // The naive reference: by hand, per view, per point, in double precision.
  const std::size_t N = pts.size ();
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero (Eigen::Index (N), 3);
  ASSERT_EQ (r.views.size (), N);
  std::vector<int> count (r.views);
  std::fill (count.begin (), count.end (), 0);
  Eigen::MatrixXd qn = q.cast<double> (), nn = n.cast<double> ();
  qn.rowwise ().normalize ();
  nn.rowwise ().normalize ();
  for (std::size_t vi = 0; vi < poses.size (); vi += 2) {
    const io::PinholeCamera c = cam.scaled (kW / 2, kH / 2);
    const LanguageField::View view = stubRender (c, poses[vi], nullptr);
    const Eigen::Matrix4d w2c = poses[vi].cast<double> ().inverse ();
    for (std::size_t i = 0; i < N; ++i) {
      const Eigen::Vector4d X = w2c * pts[i].cast<double> ().homogeneous ();
      if (X.z () <= 0)
        continue;
      const double u = c.fx * X.x () / X.z () + c.cx, v = c.fy * X.y () / X.z () + c.cy;
      const int px = int (std::floor (u + 0.5)), py = int (std::floor (v + 0.5));
      if (px < 0 || py < 0 || px >= c.width || py >= c.height)
        continue;
      const double d = view.depth[std::size_t (py) * c.width + px];
      if (!(d > 0) || std::abs (X.z () - d) >= p.depth_tol_abs + p.depth_tol_rel * d)
        continue;
      Eigen::VectorXd f (kD);
      for (int k = 0; k < kD; ++k)
        f[k] = view.features[(std::size_t (py) * c.width + px) * kD + std::size_t (k)];
      f.normalize ();
      for (int cl = 0; cl < 3; ++cl) {
        double rel = 1.0;
        for (int k = 0; k < 2; ++k)
          rel = std::min (rel, 1.0 / (1.0 + std::exp (10.0 * (f.dot (nn.row (k)) - f.dot (qn.row (cl))))));
        sum (Eigen::Index (i), cl) += rel;
      }
      ++count[i];
    }
  }
  int kept = 0, both = 0;
  for (std::size_t i = 0; i < N; ++i) {
    ASSERT_EQ (r.views[i], count[i]) << "point " << i;
    if (count[i] == 0) {
      EXPECT_EQ (r.labels[i], -1);
      continue;
    }
    ++kept;
    both += count[i] == 2;
    Eigen::Index arg;
    const Eigen::RowVectorXd ref = sum.row (Eigen::Index (i)) / double (count[i]);
    ref.maxCoeff (&arg);
    for (int cl = 0; cl < 3; ++cl)
      ASSERT_NEAR (r.relevancy (Eigen::Index (i), cl), ref[cl], 1e-5) << i;
    EXPECT_EQ (r.labels[i], int (arg));
  }
  EXPECT_GT (kept, 1000);
  EXPECT_GT (both, 100);
  std::printf ("render-project reference: %zu points, %d kept, %d seen by both views\n", N, kept, both);
}

// ---------------------------------------------------------------------------------------
// pointwise
// ---------------------------------------------------------------------------------------

TEST (baselines, PointwiseEqualsRelevancyOfEmbedRows)
{
  std::mt19937 rng (5);
  std::uniform_real_distribution<float> uni (-1.f, 1.f);
  std::vector<Eigen::Vector3f> pts (50);
  for (auto& x : pts)
    x = Eigen::Vector3f (uni (rng), uni (rng), uni (rng));
  // A deterministic stub field with rows of any norm.
  merging::EmbedFunction embed = [] (const std::vector<Eigen::Vector3f>& p, float s) {
    EmbeddingMatrix m (Eigen::Index (p.size ()), kD);
    for (std::size_t i = 0; i < p.size (); ++i)
      for (int d = 0; d < kD; ++d)
        m (Eigen::Index (i), d) =
            (1.f + float (d)) *
            std::sin (p[i].dot (Eigen::Vector3f (float (d), 1.f - float (d), 0.5f * float (d))) + 3.f * s * d);
    return m;
  };
  EmbeddingMatrix q (3, kD), n (2, kD);
  for (int r = 0; r < 3; ++r)
    for (int d = 0; d < kD; ++d)
      q (r, d) = uni (rng);
  for (int r = 0; r < 2; ++r)
    for (int d = 0; d < kD; ++d)
      n (r, d) = uni (rng);
  const std::vector<float> scales{0.1f, 0.3f, 0.7f};
  std::vector<Eigen::MatrixXf> R;
  for (float s : scales)
    R.push_back (merging::relevancy (embed (pts, s), q, n, 10.f, true));

  merging::baselines::PointwiseParams p;
  p.scales = scales;
  p.chunk = 7; // batches of 7: the result must not depend on the batching
  p.scale_selection = merging::ScaleSelection::Mean;
  BaselineResult r = merging::baselines::pointwise (pts, embed, q, n, p);
  const Eigen::MatrixXf mean = (R[0] + R[1] + R[2]) / 3.f;
  EXPECT_TRUE (r.relevancy.isApprox (mean, 1e-6f));
  EXPECT_EQ (r.chosen_scale, (std::vector<int>{-1, -1, -1}));
  for (std::size_t i = 0; i < pts.size (); ++i) {
    Eigen::Index arg;
    r.relevancy.row (Eigen::Index (i)).maxCoeff (&arg);
    EXPECT_EQ (r.labels[i], int (arg));
    EXPECT_EQ (r.views[i], 1);
  }

  p.scale_selection = merging::ScaleSelection::BestPerQuery;
  r = merging::baselines::pointwise (pts, embed, q, n, p);
  for (int c = 0; c < 3; ++c) {
    int best = 0;
    for (int s = 1; s < 3; ++s)
      if (R[s].col (c).maxCoeff () > R[best].col (c).maxCoeff ())
        best = s;
    EXPECT_EQ (r.chosen_scale[std::size_t (c)], best);
    EXPECT_TRUE (r.relevancy.col (c).isApprox (R[best].col (c), 1e-6f));
  }
  p.scales.clear ();
  EXPECT_THROW (merging::baselines::pointwise (pts, embed, q, n, p), InputError);
}

namespace
{
LanguageField
untrainedField (int dim)
{
  field::RadianceFieldConfig rc;
  rc.encoding.n_levels = 4;
  rc.encoding.log2_hashmap_size = 10;
  rc.encoding.max_resolution = 64;
  field::UnitCubeTransform tf;
  tf.scale = 0.2f;
  tf.offset = Eigen::Vector3f (0.5f, 0.5f, 0.5f);
  LanguageFieldInfo info;
  info.crop_scales = {0.05f, 0.5f};
  info.clip_model = "test";
  return LanguageField (tf, field::RadianceField<float> (rc), field::OccupancyGrid (16),
                        field::LanguageNetwork<float> (test::tinyLanguageConfig (dim, 16)), info);
}
} // namespace

TEST (baselines, PointwiseAndRenderProjectOnALanguageField)
{
  const LanguageField f = untrainedField (kD);
  std::mt19937 rng (9);
  std::uniform_real_distribution<float> uni (-2.f, 2.f);
  std::vector<Eigen::Vector3f> pts (300);
  for (auto& x : pts)
    x = Eigen::Vector3f (uni (rng), uni (rng), uni (rng));
  EmbeddingMatrix q (2, kD), n (3, kD);
  q.setRandom ();
  n.setRandom ();
  merging::baselines::PointwiseParams p;
  p.scales = {0.3f};
  p.scale_selection = merging::ScaleSelection::Mean;
  const BaselineResult r = merging::baselines::pointwise (pts, f, q, n, p);
  const Eigen::MatrixXf ref = merging::relevancy (f.embed (pts, 0.3f), q, n, 10.f, true);
  EXPECT_TRUE (r.relevancy == ref) << "pointwise must equal relevancy() of embed() rows exactly";
  EXPECT_THROW (merging::baselines::pointwise (pts, f, EmbeddingMatrix (2, kD + 1), EmbeddingMatrix (1, kD + 1), p),
                InputError);

  // render-project through the field equals render-project through its own render().
  std::vector<io::Pose> poses{poseAt ({0, 0, -1.5f})};
  const io::PosedImageSet set = views (poses, false);
  merging::baselines::RenderProjectParams rp;
  rp.resolution = 0.25f;
  rp.crop = 0.2f;
  rp.min_opacity = 0.f;
  rp.depth_tol_abs = 10.f; // keep everything the field renders in front of
  const BaselineResult a = merging::baselines::renderProject (pts, set, f, q, n, rp);
  const BaselineResult b = merging::baselines::renderProject (
      pts, set, [&] (const io::PinholeCamera& c, const io::Pose& T) { return f.render (c, T, true, 0.2f); }, q, n, rp);
  ASSERT_EQ (a.labels.size (), pts.size ());
  int kept = 0;
  for (int v : a.views)
    kept += v;
  std::printf ("render-project through an untrained field: %d of %zu points kept\n", kept, pts.size ());
  EXPECT_EQ (a.views, b.views);
  EXPECT_TRUE (a.relevancy == b.relevancy);
}

// ---------------------------------------------------------------------------------------
// end to end: fusion2d on a small generated demo scene with simulated features
// ---------------------------------------------------------------------------------------

TEST (baselines, Fusion2DOnDemoSceneBeatsChance)
{
  const auto t0 = std::chrono::steady_clock::now ();
  simulation::SyntheticSceneConfig cfg;
  cfg.width = 96;
  cfg.height = 72;
  cfg.views = 24;
  cfg.points = 6000;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (cfg);
  const io::PosedImageSet set = simulation::toPosedImageSet (scene);
  const int C = int (scene.class_names.size ());
  simulation::SimulatedFeatureParams sp;
  sp.dim = 64;
  const simulation::SimulatedFeatureExtractor ex (C, sp);
  const std::vector<int> gt (scene.cloud.labels.begin (), scene.cloud.labels.end ());

  auto miou = [&] (const std::vector<int>& pred, bool unseen_as_wrong = true) {
    eval::ConfusionMatrix cm (C);
    cm.setIgnoreLabels ({-1});
    cm.setNoFeatureLabels ({-1});
    cm.add (gt, pred);
    // OpenScene means (classes absent from this small scene's GT contribute 0; the OpenNeRF
    // protocol is undefined for them), rescaled to the classes present; unseen points as wrong
    // (OpenNeRF's handling) or as "no feature" (OpenScene's).
    const eval::Metrics m =
        eval::computeMetrics (unseen_as_wrong ? cm.withNoFeatureAsWrong () : cm, eval::Protocol::OpenScene);
    const int present = C - int (m.absent_from_gt.size ());
    return m.miou * double (C) / double (present);
  };
  // Chance: uniformly random labels, and everything the majority class.
  std::mt19937 rng (1);
  std::vector<int> random (gt.size ()), majority (gt.size ());
  std::vector<int> counts (std::size_t (C), 0);
  for (int l : gt)
    if (l >= 0)
      ++counts[std::size_t (l)];
  const int maj = int (std::max_element (counts.begin (), counts.end ()) - counts.begin ());
  for (std::size_t i = 0; i < gt.size (); ++i) {
    random[i] = int (rng () % unsigned (C));
    majority[i] = maj;
  }
  const double chance = std::max (miou (random), miou (majority));

  merging::baselines::Fusion2DParams p;
  p.visibility = merging::baselines::Visibility::DepthImage;
  const BaselineResult rd =
      merging::baselines::fusion2d (scene.cloud.positions, set, ex, ex.textEmbeddings (), ex.negativeEmbeddings (), p);
  p.visibility = merging::baselines::Visibility::ZBuffer;
  p.splat_radius = 1;
  const BaselineResult rz =
      merging::baselines::fusion2d (scene.cloud.positions, set, ex, ex.textEmbeddings (), ex.negativeEmbeddings (), p);
  // fusion2d-superpoints: the same fused features (depth-image visibility) voted per superpoint.
  std::vector<float> xyz, nrm;
  for (std::size_t i = 0; i < scene.cloud.size (); ++i)
    for (int k = 0; k < 3; ++k) {
      xyz.push_back (scene.cloud.positions[i][k]);
      nrm.push_back (scene.cloud.normals[i][k]);
    }
  const auto seg = superpoints::segmentCloud (xyz.data (), scene.cloud.size (), nrm.data (), {},
                                              superpoints::CloudGraphOptions (), superpoints::GraphCutOptions ());
  std::vector<std::int32_t> roots;
  superpoints::relabelContiguous (seg.roots, roots);
  const std::vector<int> spl (roots.begin (), roots.end ());
  p.visibility = merging::baselines::Visibility::DepthImage;
  merging::baselines::SuperpointVoteParams vote;
  const BaselineResult rs = merging::baselines::fusion2dSuperpoints (
      scene.cloud.positions, spl, set, ex, ex.textEmbeddings (), ex.negativeEmbeddings (), p, vote);
  vote.use_affinity = true;
  const BaselineResult ra = merging::baselines::fusion2dSuperpoints (
      scene.cloud.positions, spl, set, ex, ex.textEmbeddings (), ex.negativeEmbeddings (), p, vote);
  const double ms = miou (rs.labels), ma = miou (ra.labels);
  int nsp = 0;
  for (int s : spl)
    nsp = std::max (nsp, s + 1);
  std::printf ("fusion2d-superpoints (%d superpoints): mIoU %.4f, with affinity %.4f\n", nsp, ms, ma);
  // One label per superpoint.
  std::map<int, int> label_of;
  for (std::size_t i = 0; i < spl.size (); ++i)
    if (rs.labels[i] >= 0) {
      EXPECT_EQ (label_of.emplace (spl[i], rs.labels[i]).first->second, rs.labels[i]);
    }
  EXPECT_GT (ms, 0.30);
  EXPECT_GT (ms, 5 * chance);
  EXPECT_GT (ma, 5 * chance);

  int unseen_d = 0, unseen_z = 0;
  for (std::size_t i = 0; i < gt.size (); ++i) {
    unseen_d += rd.labels[i] < 0;
    unseen_z += rz.labels[i] < 0;
  }
  const double md = miou (rd.labels), mz = miou (rz.labels);
  const double secs = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  std::printf ("demo scene (%d classes, %zu points, %zu views): fusion2d mIoU depth-image %.4f (unseen %d), "
               "z-buffer %.4f (unseen %d), chance %.4f; unseen as no-feature: %.4f / %.4f; %.2f s\n",
               C, gt.size (), set.size (), md, unseen_d, mz, unseen_z, chance, miou (rd.labels, false),
               miou (rz.labels, false), secs);
  // Measured (Release, this configuration): depth image 0.454, z-buffer 0.431, chance 0.028
  // (unseen points counted as wrong; 821 of the 6000 points lie outside every view).
  EXPECT_GT (md, 0.30);
  EXPECT_GT (mz, 0.30);
  EXPECT_GT (md, 5 * chance);
  EXPECT_GT (mz, 5 * chance);
  EXPECT_LT (unseen_d, int (gt.size ()) / 2);
}

// ---------------------------------------------------------------------------------------
// end to end: pointwise and render-project on a field trained briefly on the demo scene
// ---------------------------------------------------------------------------------------

namespace
{
/** A baseline's output computed by a brute-force twin (double precision, no library readout
  * code): relevancies, views, labels, and which points / queries sit on a decision boundary. */
struct TwinResult
{
  Eigen::MatrixXd relevancy;
  std::vector<int> views, labels;
  std::vector<char> ambiguous_point; ///< a pixel / depth decision within 1e-4 of its boundary
  int ambiguous = 0;
  std::vector<int> chosen_scale;    ///< pointwise: per query
  std::vector<double> scale_margin; ///< pointwise: best minus second-best scale maximum
};

/** eq. 6-7 by hand: per row f (normalised) and class c, min_k 1 / (1 + exp(τ (f·n̂_k − f·q̂_c))). */
Eigen::MatrixXd
twinRelevancy (const EmbeddingMatrix& F, const EmbeddingMatrix& q, const EmbeddingMatrix& n, double tau)
{
  Eigen::MatrixXd qn = q.cast<double> (), nn = n.cast<double> ();
  qn.rowwise ().normalize ();
  nn.rowwise ().normalize ();
  Eigen::MatrixXd R (F.rows (), q.rows ());
  for (Eigen::Index i = 0; i < F.rows (); ++i) {
    const Eigen::RowVectorXd f = F.row (i).cast<double> ().normalized ();
    for (Eigen::Index c = 0; c < q.rows (); ++c) {
      double r = 1.0;
      for (Eigen::Index k = 0; k < n.rows (); ++k)
        r = std::min (r, 1.0 / (1.0 + std::exp (tau * (f.dot (nn.row (k)) - f.dot (qn.row (c))))));
      R (i, c) = r;
    }
  }
  return R;
}

/** Arg-max labels (−1 without views) of a twin; a point whose two best classes are within
  * 1e-5 is marked ambiguous. */
void
twinLabels (TwinResult& t)
{
  t.labels.assign (t.views.size (), -1);
  t.ambiguous_point.resize (t.views.size (), 0);
  for (std::size_t i = 0; i < t.views.size (); ++i) {
    if (t.views[i] == 0)
      continue;
    const Eigen::RowVectorXd r = t.relevancy.row (Eigen::Index (i));
    Eigen::Index a;
    const double best = r.maxCoeff (&a);
    t.labels[i] = int (a);
    for (Eigen::Index c = 0; c < r.size (); ++c)
      if (c != a && best - r[c] < 1e-5)
        t.ambiguous_point[i] = 1;
  }
}

/** pointwise() by hand for any list of scales: per scale the relevancy of the field's rows at
  * every point; per query the scale whose best point is highest (BestPerQuery). */
TwinResult
twinPointwise (const std::vector<Eigen::Vector3f>& pts, const LanguageField& field, const std::vector<float>& scales,
               const EmbeddingMatrix& q, const EmbeddingMatrix& n, double tau)
{
  std::vector<Eigen::MatrixXd> R;
  for (float s : scales)
    R.push_back (twinRelevancy (field.embed (pts, s), q, n, tau));
  TwinResult t;
  t.relevancy.resize (Eigen::Index (pts.size ()), q.rows ());
  for (Eigen::Index c = 0; c < q.rows (); ++c) {
    std::vector<double> top;
    for (const auto& r : R)
      top.push_back (r.col (c).maxCoeff ());
    const int best = int (std::max_element (top.begin (), top.end ()) - top.begin ());
    double second = -1e30;
    for (std::size_t s = 0; s < top.size (); ++s)
      if (int (s) != best)
        second = std::max (second, top[s]);
    t.chosen_scale.push_back (best);
    t.scale_margin.push_back (top.size () > 1 ? top[std::size_t (best)] - second : 1.0);
    t.relevancy.col (c) = R[std::size_t (best)].col (c);
  }
  t.views.assign (pts.size (), 1);
  twinLabels (t);
  return t;
}

/** renderProject() through a LanguageField by hand: every view_stride-th view rendered at the
  * lowered resolution with features at the middle training crop (crop <= 0), depth cleared below
  * min_opacity; each point projected in double (x_cam = Rᵀ (X − t), nearest pixel), kept when
  * inside, in front and |z − d| < abs + rel·d; relevancy averaged over the keeping views. */
TwinResult
twinRenderProject (const std::vector<Eigen::Vector3f>& pts, const io::PosedImageSet& set, const LanguageField& field,
                   const EmbeddingMatrix& q, const EmbeddingMatrix& n, const merging::baselines::RenderProjectParams& p)
{
  const std::size_t N = pts.size ();
  const int D = int (q.cols ());
  const float crop =
      p.crop > 0.f ? p.crop : 0.5f * (field.info ().crop_scales.front () + field.info ().crop_scales.back ());
  TwinResult t;
  t.relevancy = Eigen::MatrixXd::Zero (Eigen::Index (N), q.rows ());
  t.views.assign (N, 0);
  t.ambiguous_point.assign (N, 0);
  for (std::size_t vi = 0; vi < set.size (); vi += std::size_t (p.view_stride)) {
    const io::Frame& fr = set.frame (vi);
    const int w = std::max (1, int (std::lround (fr.camera.width * p.resolution)));
    const int h = std::max (1, int (std::lround (fr.camera.height * p.resolution)));
    const io::PinholeCamera c = fr.camera.scaled (w, h);
    const LanguageField::View view = field.render (c, fr.c2w, true, crop);
    const Eigen::Matrix3d R = fr.c2w.topLeftCorner<3, 3> ().cast<double> ();
    const Eigen::Vector3d T = fr.c2w.topRightCorner<3, 1> ().cast<double> ();
    for (std::size_t i = 0; i < N; ++i) {
      const Eigen::Vector3d X = R.transpose () * (pts[i].cast<double> () - T);
      if (X.z () <= 0)
        continue;
      const double u = c.fx * X.x () / X.z () + c.cx, v = c.fy * X.y () / X.z () + c.cy;
      const double fu = u + 0.5 - std::floor (u + 0.5), fv = v + 0.5 - std::floor (v + 0.5);
      bool amb = std::min (fu, 1 - fu) < 1e-4 || std::min (fv, 1 - fv) < 1e-4;
      const int px = int (std::floor (u + 0.5)), py = int (std::floor (v + 0.5));
      if (px < 0 || py < 0 || px >= c.width || py >= c.height) {
        t.ambiguous_point[i] |= amb;
        continue;
      }
      const std::size_t pix = std::size_t (py) * std::size_t (c.width) + std::size_t (px);
      const double d = view.opacity[pix] < p.min_opacity ? 0.0 : view.depth[pix];
      amb = amb || std::abs (view.opacity[pix] - p.min_opacity) < 1e-4;
      if (d > 0)
        amb = amb || std::abs (std::abs (X.z () - d) - (p.depth_tol_abs + p.depth_tol_rel * d)) < 1e-4;
      t.ambiguous_point[i] |= amb;
      if (!(d > 0) || std::abs (X.z () - d) >= p.depth_tol_abs + p.depth_tol_rel * d)
        continue;
      EmbeddingMatrix f (1, D);
      for (int k = 0; k < D; ++k)
        f (0, k) = view.features[pix * std::size_t (D) + std::size_t (k)];
      t.relevancy.row (Eigen::Index (i)) += twinRelevancy (f, q, n, p.temperature).row (0);
      ++t.views[i];
    }
  }
  for (std::size_t i = 0; i < N; ++i)
    if (t.views[i] > 0)
      t.relevancy.row (Eigen::Index (i)) /= double (t.views[i]);
  std::vector<char> geo = t.ambiguous_point;
  twinLabels (t);
  for (std::size_t i = 0; i < N; ++i)
    t.ambiguous_point[i] |= geo[i];
  return t;
}

/** A baseline's result equals its twin at every point not on a decision boundary: the number of
  * views exactly, the relevancies to 1e-5, the label. */
void
expectMatchesTwin (const BaselineResult& r, TwinResult& t, const char* what)
{
  ASSERT_EQ (r.views.size (), t.views.size ()) << what;
  int bad = 0;
  t.ambiguous = 0;
  for (std::size_t i = 0; i < t.views.size (); ++i) {
    if (t.ambiguous_point[i]) {
      ++t.ambiguous;
      continue;
    }
    bool ok = r.views[i] == t.views[i] && r.labels[i] == t.labels[i];
    for (Eigen::Index c = 0; c < t.relevancy.cols (); ++c)
      ok = ok && std::abs (double (r.relevancy (Eigen::Index (i), c)) - t.relevancy (Eigen::Index (i), c)) < 1e-5;
    if (!ok && ++bad <= 3)
      ADD_FAILURE () << what << ": point " << i << ": views " << r.views[i] << " (twin " << t.views[i] << "), label "
                     << r.labels[i] << " (twin " << t.labels[i] << "), relevancy " << r.relevancy.row (Eigen::Index (i))
                     << " (twin " << t.relevancy.row (Eigen::Index (i)) << ")";
  }
  EXPECT_EQ (bad, 0) << what << ": points that differ from the twin";
}
} // namespace

TEST (baselines, PointwiseAndRenderProjectOnTrainedDemoField)
{
  const auto t0 = std::chrono::steady_clock::now ();
  simulation::SyntheticSceneConfig cfg;
  cfg.width = 64;
  cfg.height = 48;
  cfg.views = 8;
  cfg.points = 4000;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (cfg);
  const io::PosedImageSet set = simulation::toPosedImageSet (scene);
  const int C = int (scene.class_names.size ());
  simulation::SimulatedFeatureParams sp;
  sp.dim = 16;
  auto ex = std::make_shared<simulation::SimulatedFeatureExtractor> (C, sp);
  language::LanguageTrainerConfig config;
  config.language.out_dim = 16;
  config.trainer.rays_per_batch = 256;
  config.language_rays_per_batch = 256;
  config.radiance.encoding.log2_hashmap_size = 14;
  for (auto& g : config.language.grids)
    g.log2_hashmap_size = 12;
  config.steps = 25; // a smoke test of the LanguageField overloads, not a quality measurement
  config.language_start = 5;
  config.consistency_start = 1000; // no stage 3 (no superpoints here)
  const std::vector<int> no_sp (scene.cloud.positions.size (), -1);
  language::LanguageTrainer trainer (set, scene.cloud.positions, no_sp, ex, config);
  trainer.train ([] (const language::LanguageTrainStats&) { return true; });
  const LanguageField field = trainer.result ();
  const auto t1 = std::chrono::steady_clock::now ();

  const std::vector<int> gt (scene.cloud.labels.begin (), scene.cloud.labels.end ());
  auto miou = [&] (const std::vector<int>& pred) {
    eval::ConfusionMatrix cm (C);
    cm.setIgnoreLabels ({-1});
    cm.setNoFeatureLabels ({-1});
    cm.add (gt, pred);
    const eval::Metrics m = eval::computeMetrics (cm.withNoFeatureAsWrong (), eval::Protocol::OpenScene);
    return m.miou * double (C) / double (C - int (m.absent_from_gt.size ()));
  };
  // pointwise against its brute-force twin, over whatever scale list the trainer queries
  merging::baselines::PointwiseParams pp;
  pp.scales = trainer.queryScales ();
  ASSERT_FALSE (pp.scales.empty ());
  const BaselineResult pw = merging::baselines::pointwise (scene.cloud.positions, field, ex->textEmbeddings (),
                                                           ex->negativeEmbeddings (), pp);
  TwinResult tw = twinPointwise (scene.cloud.positions, field, pp.scales, ex->textEmbeddings (),
                                 ex->negativeEmbeddings (), pp.temperature);
  ASSERT_EQ (pw.chosen_scale.size (), std::size_t (C));
  for (int c = 0; c < C; ++c)
    if (tw.scale_margin[std::size_t (c)] > 1e-6)
      EXPECT_EQ (pw.chosen_scale[std::size_t (c)], tw.chosen_scale[std::size_t (c)]) << "class " << c;
  expectMatchesTwin (pw, tw, "pointwise");

  // render-project against its brute-force twin (OpenNeRF's evaluation, by hand in double)
  merging::baselines::RenderProjectParams rp;
  rp.resolution = 0.5f;
  rp.crop = 0.f; // middle of the field's training crops
  rp.view_stride = 2;
  const BaselineResult rpj = merging::baselines::renderProject (scene.cloud.positions, set, field,
                                                                ex->textEmbeddings (), ex->negativeEmbeddings (), rp);
  TwinResult tr =
      twinRenderProject (scene.cloud.positions, set, field, ex->textEmbeddings (), ex->negativeEmbeddings (), rp);
  expectMatchesTwin (rpj, tr, "render-project");
  int unseen = 0, kept_views = 0;
  for (std::size_t i = 0; i < rpj.labels.size (); ++i) {
    unseen += rpj.labels[i] < 0;
    kept_views += rpj.views[i];
  }
  const double secs_train = std::chrono::duration<double> (t1 - t0).count ();
  const double secs = std::chrono::duration<double> (std::chrono::steady_clock::now () - t1).count ();
  std::printf ("trained demo field (%d classes, %zu points, 25 steps, %.2f s): pointwise mIoU %.4f, "
               "render-project mIoU %.4f (unseen %d, %d point-views, %d ambiguous); baselines + twins %.2f s\n",
               C, gt.size (), secs_train, miou (pw.labels), miou (rpj.labels), unseen, kept_views, tr.ambiguous, secs);
  EXPECT_EQ (pw.labels.size (), gt.size ());
  // the comparison is not vacuous: measured 1471 point-views kept (the field has had 25 steps), 10 ambiguous
  EXPECT_GT (kept_views, 1000);
  EXPECT_LT (tr.ambiguous, int (gt.size ()) / 100);
}

// LERF's readout (get_max_across): per view and query the render whose relevancy peaks highest
// over the non-empty pixels is the one projected. Scale 0 shows class B (e1) on the left half
// and a weak A on the right, scale 1 a strong A on the left and a weak B on the right: A's peak
// is at scale 1, B's at scale 0, so every point gets A from scale 1 and B from scale 0.
TEST (baselines, RenderProjectPicksEachQuerysBestScalePerView)
{
  const auto pts = twoPlaneCloud ();
  const io::PosedImageSet set = views ({poseAt ({0, 0, 0})}, false);
  const auto feature = [] (std::size_t k, float u) {
    Eigen::RowVectorXf f = Eigen::RowVectorXf::Zero (kD);
    const bool left = u < kW * 0.5f;
    if (k == 0)
      f = left ? basis (1) : Eigen::RowVectorXf (0.4f * basis (0) + basis (2));
    else
      f = left ? basis (0) : Eigen::RowVectorXf (0.4f * basis (1) + basis (3));
    return Eigen::RowVectorXf (f.normalized ());
  };
  const merging::baselines::ScaledRenderFunction render = [&] (const io::PinholeCamera& cam, const io::Pose& c2w,
                                                               std::size_t k) {
    LanguageField::View v;
    v.width = cam.width;
    v.height = cam.height;
    const std::size_t P = std::size_t (cam.width) * cam.height;
    v.depth.resize (P);
    v.opacity.assign (P, 1.f);
    v.rgb.assign (3 * P, 0.f);
    v.features.resize (P * kD);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const std::size_t p = std::size_t (y) * cam.width + x;
        v.depth[p] = analyticDepth (cam, c2w, float (x), float (y));
        const Eigen::RowVectorXf f = feature (k, float (x));
        for (int d = 0; d < kD; ++d)
          v.features[p * kD + std::size_t (d)] = f[d];
      }
    return v;
  };
  merging::baselines::RenderProjectParams p;
  const auto q = queriesAB (), n = negativesStub ();
  const BaselineResult r = merging::baselines::renderProject (pts, set, render, 2, q, n, p);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < pts.size (); ++i) {
    if (r.views[i] == 0)
      continue;
    const Eigen::Vector3f& X = pts[i];
    const float u = camera ().fx * X.x () / X.z () + camera ().cx;
    if (std::abs (u - kW * 0.5f) < 1.f)
      continue; // the pixel boundary between the halves
    const float A = relevancyOf (feature (1, u), q, n)[0], B = relevancyOf (feature (0, u), q, n)[1];
    ASSERT_NEAR (r.relevancy (Eigen::Index (i), 0), A, 1e-6) << i;
    ASSERT_NEAR (r.relevancy (Eigen::Index (i), 1), B, 1e-6) << i;
    ++checked;
  }
  EXPECT_GT (checked, 1000u);
  // One scale: the plain render-project of the first render.
  const BaselineResult one = merging::baselines::renderProject (pts, set, render, 1, q, n, p);
  for (std::size_t i = 0; i < pts.size (); ++i)
    if (one.views[i] > 0) {
      const float u = camera ().fx * pts[i].x () / pts[i].z () + camera ().cx;
      if (std::abs (u - kW * 0.5f) >= 1.f)
        ASSERT_NEAR (one.relevancy (Eigen::Index (i), 0), relevancyOf (feature (0, u), q, n)[0], 1e-6);
    }
}

// The calibrated superpoint vote: the same as the plain vote of the point features with their
// scene mean (over the points with evidence, unit rows) removed by hand.
TEST (baselines, CalibratedSuperpointVoteIsThePlainVoteOfCentredFeatures)
{
  std::mt19937 rng (12);
  std::normal_distribution<float> g;
  const int N = 40;
  EmbeddingMatrix f (N, kD);
  std::vector<int> views (N), sp (N);
  for (int i = 0; i < N; ++i) {
    for (int d = 0; d < kD; ++d)
      f (i, d) = 0.4f * g (rng) + (d == 0 ? 3.f : 0.f);  // a large shared component along e0 = class A
    views[std::size_t (i)] = i % 7 == 3 ? 0 : 1 + i % 3; // some points without evidence
    sp[std::size_t (i)] = i % 9 == 8 ? -1 : i / 5;
  }
  merging::baselines::SuperpointVoteParams p;
  p.calibrated = true;
  const BaselineResult cal = merging::baselines::superpointVote (f, views, sp, queriesAB (), negativesStub (), p);
  EmbeddingMatrix c = f;
  Eigen::RowVectorXf mean = Eigen::RowVectorXf::Zero (kD);
  int n = 0;
  for (int i = 0; i < N; ++i)
    if (views[std::size_t (i)] > 0) {
      mean += f.row (i).normalized ();
      ++n;
    }
  mean /= float (n);
  for (int i = 0; i < N; ++i)
    c.row (i) = views[std::size_t (i)] > 0 ? Eigen::RowVectorXf ((f.row (i).normalized () - mean).normalized ())
                                           : Eigen::RowVectorXf (Eigen::RowVectorXf::Zero (kD));
  p.calibrated = false;
  const BaselineResult hand = merging::baselines::superpointVote (c, views, sp, queriesAB (), negativesStub (), p);
  EXPECT_EQ (cal.labels, hand.labels);
  EXPECT_LT ((cal.relevancy - hand.relevancy).cwiseAbs ().maxCoeff (), 1e-5f);
  const BaselineResult plain = merging::baselines::superpointVote (f, views, sp, queriesAB (), negativesStub (), p);
  EXPECT_NE (plain.labels, cal.labels);
}
