// Feature maps: grid lookup (bilinear / across scales) against a direct evaluation, and the
// simulated extractor's properties on a small demo scene.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

using namespace pcl::spnerf;

TEST (GridImageFeatures, BilinearAndAcrossScales)
{
  // Two scales, 3x2 grid, D = 2; scale 0 feature = (x, 1), scale 1 = (1, y).
  std::vector<features::GridImageFeatures::Grid> g (2);
  for (int s = 0; s < 2; ++s) {
    g[s].width = 3;
    g[s].height = 2;
    g[s].stride = 10.f;
    g[s].origin_x = g[s].origin_y = 4.5f;
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) {
        g[s].data.push_back (s == 0 ? float (x) : 1.f);
        g[s].data.push_back (s == 0 ? 1.f : float (y));
      }
  }
  const features::GridImageFeatures f (2, {0.1f, 0.2f}, g);
  float o[2];
  f.lookup (9.5f, 4.5f, 0.f, o); // gx = 0.5 → (0.5, 1) normalised
  EXPECT_NEAR (o[0], 0.5f / std::sqrt (1.25f), 1e-6);
  f.lookup (4.5f, 9.5f, 1.f, o); // gy = 0.5 → (1, 0.5)
  EXPECT_NEAR (o[1], 0.5f / std::sqrt (1.25f), 1e-6);
  f.lookup (4.5f, 4.5f, 0.5f, o); // mean of (0,1) and (1,0)
  EXPECT_NEAR (o[0], o[1], 1e-6);
  f.lookup (-100.f, 1000.f, 7.f, o); // clamped to the grid and to the last scale: (1, 1)
  EXPECT_NEAR (o[0], std::sqrt (0.5f), 1e-6);
}

TEST (SimulatedFeatures, ClassStructureOnDemoScene)
{
  simulation::SyntheticSceneConfig cfg;
  cfg.width = 160;
  cfg.height = 120;
  cfg.views = 6;
  cfg.points = 5000;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (cfg);
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  const int C = int (scene.class_names.size ());
  simulation::SimulatedFeatureParams p = simulation::SimulatedFeatureParams::fromPreset ("v1");
  p.dim = 128;
  simulation::SimulatedFeatureExtractor ex (C, p);
  EXPECT_NE (ex.identity (),
             simulation::SimulatedFeatureExtractor (C, simulation::SimulatedFeatureParams ()).identity ());

  const auto dirs = ex.classDirections ();
  // Inter-class image similarity ≈ generic_share².
  EXPECT_NEAR (dirs.row (0).dot (dirs.row (1)), p.generic_share * p.generic_share, 0.1);
  const auto text = ex.textEmbeddings ();
  const auto neg = ex.negativeEmbeddings ();
  ASSERT_EQ (text.rows (), C);
  ASSERT_EQ (neg.rows (), 4);

  // Small-crop features of labelled pixels are nearest (by text cosine) to their own class
  // far more often than chance; large crops are more mixed.
  int correct_small = 0, correct_large = 0, total = 0;
  std::vector<float> feat (p.dim);
  const auto f = ex.extract (images, 2);
  const io::LabelImage lab = images.loadLabels (2);
  for (int y = 4; y < cfg.height; y += 7)
    for (int x = 4; x < cfg.width; x += 7) {
      const int l = lab.at (x, y);
      if (l < 0)
        continue;
      ++total;
      for (int pass = 0; pass < 2; ++pass) {
        f->lookup (float (x), float (y), pass == 0 ? 0.f : 6.f, feat.data ());
        const Eigen::Map<const Eigen::VectorXf> v (feat.data (), p.dim);
        EXPECT_NEAR (v.norm (), 1.f, 1e-4);
        Eigen::Index best;
        (text * v).maxCoeff (&best);
        (pass == 0 ? correct_small : correct_large) += int (best) == l;
      }
    }
  ASSERT_GT (total, 100);
  EXPECT_GT (double (correct_small) / total, 0.6);
  EXPECT_GT (correct_small, correct_large);
  // Deterministic.
  const auto f2 = ex.extract (images, 2);
  std::vector<float> a (p.dim), b (p.dim);
  f->lookup (50.3f, 40.7f, 2.5f, a.data ());
  f2->lookup (50.3f, 40.7f, 2.5f, b.data ());
  EXPECT_EQ (a, b);
}

TEST (FeatureScales, LerfScalesAndScaleIndex)
{
  const auto s = features::lerfScales ();
  ASSERT_EQ (s.size (), 7u);
  EXPECT_EQ (s.front (), 0.05f);
  EXPECT_EQ (s.back (), 0.5f); // exactly: the crop sizes int(H * r) depend on it
  EXPECT_EQ (features::lerfScales (3, 0.25f, 0.5f), std::vector<float> ({0.25f, 0.375f, 0.5f}));
  EXPECT_EQ (features::lerfScales (1, 0.3f, 0.5f), std::vector<float> ({0.3f}));
  EXPECT_FLOAT_EQ (features::scaleIndex (s, 0.05f), 0.f);
  EXPECT_FLOAT_EQ (features::scaleIndex (s, 0.01f), 0.f);
  EXPECT_FLOAT_EQ (features::scaleIndex (s, 0.9f), 6.f);
  EXPECT_NEAR (features::scaleIndex (s, 0.5f * (s[2] + s[3])), 2.5f, 1e-5);
  EXPECT_FLOAT_EQ (features::scaleIndex ({1.f}, 0.3f), 0.f);
}

/** A small demo scene shared by the simulator tests. */
const simulation::SyntheticScene&
smallScene ()
{
  static const simulation::SyntheticScene scene = [] {
    simulation::SyntheticSceneConfig cfg;
    cfg.width = 96;
    cfg.height = 72;
    cfg.views = 4;
    cfg.points = 500;
    cfg.seed = 3;
    cfg.layout = "office";
    return simulation::generateSyntheticScene (cfg);
  }();
  return scene;
}

namespace
{
/** The frames of tests/data/simulated_v1_reference.json: in-memory label images, one per view. */
io::PosedImageSet
referenceFrames (const nlohmann::json& ref)
{
  io::PosedImageSet images;
  for (const auto& rows : ref["labels"]) {
    const int H = int (rows.size ()), W = int (rows[0].size ());
    auto lab = std::make_shared<io::LabelImage> (W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        lab->at (x, y) = rows[std::size_t (y)][std::size_t (x)].get<int> ();
    io::Frame f;
    f.camera.width = W;
    f.camera.height = H;
    f.camera.fx = f.camera.fy = 30.f;
    f.camera.cx = W / 2.f;
    f.camera.cy = H / 2.f;
    f.labels = lab;
    images.add (f);
  }
  return images;
}

/** Max abs difference between a C++ feature table and the reference's rows. */
float
maxDiff (const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& m, const nlohmann::json& rows)
{
  EXPECT_EQ (std::size_t (m.rows ()), rows.size ());
  float e = 0.f;
  for (Eigen::Index r = 0; r < m.rows () && std::size_t (r) < rows.size (); ++r)
    for (Eigen::Index c = 0; c < m.cols (); ++c)
      e = std::max (e, std::fabs (m (r, c) - rows[std::size_t (r)][std::size_t (c)].get<float> ()));
  return e;
}

/** Max abs difference of the features at every grid-cell centre, scale and view. */
float
featureDiff (const simulation::SimulatedFeatureExtractor& ex, const io::PosedImageSet& images,
             const nlohmann::json& ref)
{
  const int gw = ref["grid"][0].get<int> (), D = ex.dim ();
  std::vector<float> f (std::size_t (D), 0.f);
  float e = 0.f;
  for (std::size_t v = 0; v < images.size (); ++v) {
    const auto feat = ex.extract (images, v);
    const auto& per_scale = ref["features"][v];
    for (std::size_t s = 0; s < per_scale.size (); ++s)
      for (std::size_t c = 0; c < per_scale[s].size (); ++c) {
        const float u = 3.5f + 8.f * float (int (c) % gw), w = 3.5f + 8.f * float (int (c) / gw); // cell centres
        feat->lookup (u, w, float (s), f.data ());
        for (int k = 0; k < D; ++k)
          e = std::max (e, std::fabs (f[std::size_t (k)] - per_scale[s][c][std::size_t (k)].get<float> ()));
      }
  }
  return e;
}
} // namespace

TEST (SimulatedFeatures, PresetV1MatchesAnIndependentReimplementation)
{
  // tests/tools/simulated_v1_reference.py re-implements doc/simulated_features.md's model v1 in
  // plain Python (its own splitmix64 / Box-Muller streams, box counts, per-view basis, mixture):
  // the features at every cell centre of two hand-made 40 x 30 label images (3 classes and
  // unlabelled pixels), 7 scales, the text embeddings and the negatives must agree (float32 vs
  // double: measured 1.2e-7).
  const auto ref = nlohmann::json::parse (readFile (test::testDataPath ("simulated_v1_reference.json")));
  const io::PosedImageSet images = referenceFrames (ref);
  simulation::SimulatedFeatureParams p = simulation::SimulatedFeatureParams::fromPreset ("v1");
  // the v1 preset's values are the ones the reference was written from
  const auto& rp = ref["params"];
  EXPECT_EQ (p.generic_share, rp["generic_share"].get<float> ());
  EXPECT_EQ (p.center_weight, rp["center_weight"].get<float> ());
  EXPECT_EQ (p.view_noise, rp["view_noise"].get<float> ());
  EXPECT_EQ (p.pixel_noise, rp["pixel_noise"].get<float> ());
  EXPECT_EQ (p.text_alignment, rp["text_alignment"].get<float> ());
  EXPECT_EQ (p.text_modality, rp["text_modality"].get<float> ());
  EXPECT_EQ (p.text_noise, rp["text_noise"].get<float> ());
  EXPECT_EQ (p.grid_stride, rp["grid_stride"].get<float> ());
  EXPECT_EQ (p.scales, ref["scales"].get<std::vector<float>> ());
  p.dim = rp["dim"].get<int> ();
  p.seed = rp["seed"].get<std::uint64_t> ();
  EXPECT_TRUE (p.isV1Model ());
  const simulation::SimulatedFeatureExtractor ex (ref["num_classes"].get<int> (), p);
  constexpr float kTol = 2e-6f;
  const float e_text = maxDiff (ex.textEmbeddings (), ref["text"]);
  const float e_neg = maxDiff (ex.negativeEmbeddings (4), ref["negatives"]);
  const float e_feat = featureDiff (ex, images, ref);
  EXPECT_LE (e_text, kTol);
  EXPECT_LE (e_neg, kTol);
  EXPECT_LE (e_feat, kTol);
  std::printf ("v1 vs the Python reference: text %.2g, negatives %.2g, features %.2g\n", e_text, e_neg, e_feat);
  // the class names change nothing in v1 (no confusions)
  const simulation::SimulatedFeatureExtractor named ({"a", "b", "c"}, p);
  EXPECT_LE (featureDiff (named, images, ref), kTol);
  // the identity names the model and every v1 parameter (the pre-v2 string)
  EXPECT_EQ (ex.identity (),
             "simulated-v1 classes=3 dim=16 seed=5 generic=0.8 center=2 view_noise=0.15 pixel_noise=0.05 "
             "text=0.3/0.9/0.12 stride=8 scales=0.05,0.125,0.2,0.275,0.35,0.425,0.5,");
  // a frame's identity follows its label image and index
  io::PosedImageSet changed = images;
  auto lab = std::make_shared<io::LabelImage> (*images.frame (1).labels);
  lab->at (20, 15) = 2;
  changed.frame (1).labels = lab;
  EXPECT_EQ (ex.frameIdentity (images, 1).rfind ("view=1 labels=", 0), 0u) << ex.frameIdentity (images, 1);
  EXPECT_NE (ex.frameIdentity (images, 1), ex.frameIdentity (changed, 1));
  EXPECT_EQ (ex.frameIdentity (images, 0), ex.frameIdentity (changed, 0));
  // The realistic preset's error modes (here without the depth-based fields) do change them.
  simulation::SimulatedFeatureParams r = simulation::SimulatedFeatureParams::fromPreset ("realistic");
  r.dim = p.dim;
  r.seed = p.seed;
  r.instance_noise = r.part_noise = 0.f;
  EXPECT_FALSE (r.isV1Model ());
  EXPECT_GT (featureDiff (simulation::SimulatedFeatureExtractor (3, r), images, ref), 0.05f);
}

TEST (SimulatedFeatures, ConfigParsingIsStrict)
{
  using nlohmann::json;
  // defaults: realistic, the seed from the caller
  const simulation::SimulatedFeatureParams d = simulation::SimulatedFeatureParams::fromJson (json::object (), 9);
  EXPECT_EQ (d.preset, "realistic");
  EXPECT_EQ (d.seed, 9u);
  EXPECT_EQ (d.toJson (), [] {
    simulation::SimulatedFeatureParams x = simulation::SimulatedFeatureParams::fromPreset ("realistic");
    x.seed = 9;
    return x.toJson ();
  }());
  // the C++ default is v1 (callers keep their behaviour)
  EXPECT_TRUE (simulation::SimulatedFeatureParams ().isV1Model ());
  EXPECT_EQ (simulation::SimulatedFeatureParams ().toJson (),
             simulation::SimulatedFeatureParams::fromPreset ("v1").toJson ());
  // a preset, then individual keys override it
  const simulation::SimulatedFeatureParams h =
      simulation::SimulatedFeatureParams::fromJson (json{{"preset", "hard"}, {"part_noise", 0.05}, {"seed", 4}}, 9);
  const simulation::SimulatedFeatureParams hard = simulation::SimulatedFeatureParams::fromPreset ("hard");
  EXPECT_EQ (h.preset, "hard");
  EXPECT_FLOAT_EQ (h.part_noise, 0.05f);
  EXPECT_FLOAT_EQ (h.confusion_rate, hard.confusion_rate);
  EXPECT_FLOAT_EQ (h.instance_noise, hard.instance_noise);
  EXPECT_EQ (h.seed, 4u);
  const simulation::SimulatedFeatureParams v1 =
      simulation::SimulatedFeatureParams::fromJson (json{{"preset", "v1"}}, 1);
  EXPECT_TRUE (v1.isV1Model ());
  EXPECT_FALSE (d.isV1Model ());
  EXPECT_FALSE (hard.isV1Model ());
  // round trip of every key
  EXPECT_EQ (simulation::SimulatedFeatureParams::fromJson (h.toJson (), 1).toJson (), h.toJson ());
  auto error = [] (const json& j) -> std::string {
    try {
      simulation::SimulatedFeatureParams::fromJson (j, 1);
    }
    catch (const InputError& e) {
      return e.what ();
    }
    return "";
  };
  EXPECT_NE (error (json{{"part_nosie", 0.1}}).find ("config simulated.part_nosie: unknown key"), std::string::npos)
      << error (json{{"part_nosie", 0.1}});
  EXPECT_NE (error (json{{"part_noise", "0.1"}}).find ("config simulated.part_noise"), std::string::npos);
  EXPECT_NE (error (json{{"dim", 64.5}}).find ("config simulated.dim"), std::string::npos);
  EXPECT_NE (error (json{{"seed", -1}}).find ("config simulated.seed"), std::string::npos);
  EXPECT_NE (error (json{{"preset", "easy"}}).find ("config simulated.preset"), std::string::npos);
  EXPECT_NE (error (json{{"preset", 1}}).find ("config simulated.preset"), std::string::npos);
  EXPECT_NE (error (json{{"confusion_rate", 1.5}}).find ("config simulated.confusion_rate"), std::string::npos);
  EXPECT_NE (error (json{{"part_length", 0}}).find ("part_length"), std::string::npos);
  EXPECT_NE (error (json{{"scales", json::array ({0.1, "x"})}}).find ("config simulated.scales[1]"), std::string::npos);
  EXPECT_NE (error (json::array ()).find ("config simulated"), std::string::npos);
}

TEST (SimulatedFeatures, IdentityChangesWithEveryParameter)
{
  using nlohmann::json;
  const std::vector<std::string> names = simulation::syntheticClassNames ();
  const simulation::SimulatedFeatureParams base = simulation::SimulatedFeatureParams::fromPreset ("realistic");
  const json bj = base.toJson ();
  std::set<std::string> ids = {simulation::SimulatedFeatureExtractor (names, base).identity ()};
  int changed = 0;
  for (const auto& kv : bj.items ()) {
    json j = bj;
    const std::string& k = kv.key ();
    if (k == "preset")
      j[k] = "hard";
    else if (k == "scales")
      j[k] = json::array ({0.1, 0.3});
    else if (kv.value ().is_number_integer ())
      j[k] = kv.value ().get<std::int64_t> () + 8;
    else
      j[k] = kv.value ().get<double> () * 0.5 + 0.01;
    const simulation::SimulatedFeatureParams p = simulation::SimulatedFeatureParams::fromJson (j, 1);
    const std::string id = simulation::SimulatedFeatureExtractor (names, p).identity ();
    EXPECT_TRUE (ids.insert (id).second) << "identity unchanged by " << k << ": " << id;
    ++changed;
  }
  EXPECT_EQ (changed, int (bj.size ()));
  EXPECT_GE (changed, 20);
  // the class names (they give the near classes) are part of a v2 identity
  std::vector<std::string> other = names;
  std::swap (other[3], other[4]);
  EXPECT_NE (simulation::SimulatedFeatureExtractor (other, base).identity (),
             simulation::SimulatedFeatureExtractor (names, base).identity ());
  // with the fields on, the frame identity includes depth and pose
  const simulation::SyntheticScene& scene = smallScene ();
  io::PosedImageSet images = simulation::toPosedImageSet (scene);
  const simulation::SimulatedFeatureExtractor ex (names, base);
  const std::string id0 = ex.frameIdentity (images, 0);
  images.frame (0).c2w (0, 3) += 0.01f;
  EXPECT_NE (ex.frameIdentity (images, 0), id0);
}

TEST (SimulatedFeatures, SimilarityStructure)
{
  const std::vector<std::string> names = simulation::syntheticClassNames ();
  auto id = [&] (const std::string& n) { return int (std::find (names.begin (), names.end (), n) - names.begin ()); };
  const auto near = simulation::simulatedNearClasses (names);
  auto isNear = [&] (const std::string& a, const std::string& b) {
    const auto& v = near[std::size_t (id (a))];
    return std::find (v.begin (), v.end (), id (b)) != v.end ();
  };
  EXPECT_TRUE (isNear ("chair", "table"));
  EXPECT_TRUE (isNear ("chair", "sofa"));
  EXPECT_TRUE (isNear ("sofa", "rug")); // soft furnishings
  EXPECT_TRUE (isNear ("wall", "ceiling"));
  EXPECT_TRUE (isNear ("floor", "rug"));
  EXPECT_TRUE (isNear ("ball", "box"));
  EXPECT_FALSE (isNear ("chair", "ceiling"));
  EXPECT_FALSE (isNear ("wall", "ball"));
  for (std::size_t c = 0; c < near.size (); ++c) {
    EXPECT_FALSE (near[c].empty ()) << names[c];
    for (int d : near[c])
      EXPECT_TRUE (isNear (names[std::size_t (d)], names[c])) << "symmetric";
  }
  EXPECT_EQ (simulation::simulatedClassGroups ("Sofa"), (std::vector<std::string>{"furniture", "soft furnishings"}));
  // a name in no group may be confused with any class
  const auto n2 = simulation::simulatedNearClasses ({"wall", "floor", "zebra"});
  EXPECT_EQ (n2[2], (std::vector<int>{0, 1}));
}

TEST (SimulatedFeatures, SmoothWorldFieldStatistics)
{
  // Over many draws: mean 0, variance 1, corr(d) = exp(-d² / 2 L²).
  const float L = 0.4f;
  const int fields = 400, points = 50;
  double s = 0, s2 = 0, c1 = 0, c3 = 0;
  long n = 0;
  for (int k = 0; k < fields; ++k) {
    const simulation::SmoothWorldField f (0x1234u + 977u * std::uint64_t (k), L);
    for (int q = 0; q < points; ++q) {
      const Eigen::Vector3f x (0.37f * q, -0.21f * q + 1.f, 0.11f * q * q * 0.01f);
      const Eigen::Vector3f dir = Eigen::Vector3f (std::cos (0.7f * q), std::sin (0.7f * q), 0.3f).normalized ();
      const float a = f (x);
      s += a;
      s2 += a * a;
      c1 += a * f (x + L * dir);
      c3 += a * f (x + 3.f * L * dir);
      ++n;
    }
  }
  const double mean = s / n, var = s2 / n;
  EXPECT_NEAR (mean, 0.0, 0.06);
  EXPECT_NEAR (var, 1.0, 0.08);
  EXPECT_NEAR (c1 / n, std::exp (-0.5), 0.06);
  EXPECT_NEAR (c3 / n, std::exp (-4.5), 0.05);
  // deterministic, and different keys differ
  EXPECT_EQ (simulation::SmoothWorldField (5, L) (Eigen::Vector3f (1, 2, 3)),
             simulation::SmoothWorldField (5, L) (Eigen::Vector3f (1, 2, 3)));
  EXPECT_NE (simulation::SmoothWorldField (5, L) (Eigen::Vector3f (1, 2, 3)),
             simulation::SmoothWorldField (6, L) (Eigen::Vector3f (1, 2, 3)));
}

namespace
{
/** Projects a world point into frame f: pixel (u, v) and depth z. */
Eigen::Vector3f
project (const io::Frame& f, const Eigen::Vector3f& xw)
{
  const Eigen::Matrix3f R = f.c2w.block<3, 3> (0, 0);
  const Eigen::Vector3f pc = R.transpose () * (xw - f.c2w.block<3, 1> (0, 3));
  return {f.camera.fx * pc.x () / pc.z () + f.camera.cx, f.camera.fy * pc.y () / pc.z () + f.camera.cy, pc.z ()};
}
} // namespace

TEST (SimulatedFeatures, OffsetsMatchTheParametersAndTheWorldPoint)
{
  const simulation::SyntheticScene& scene = smallScene ();
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  const int C = int (scene.class_names.size ());
  for (int kind = 0; kind < 2; ++kind) {
    simulation::SimulatedFeatureParams p;
    p.dim = 32;
    p.seed = 11;
    p.instance_noise = kind == 0 ? 0.3f : 0.f;
    p.part_noise = kind == 1 ? 0.3f : 0.f;
    const simulation::SimulatedFeatureExtractor ex (scene.class_names, p);
    double s2 = 0;
    long n = 0, cells = 0;
    for (std::size_t i = 0; i < images.size (); ++i) {
      const simulation::SimulatedMixture m = ex.mixture (images, i);
      ASSERT_TRUE (m.has_offsets);
      const int K = C + 1, R = K + simulation::SimulatedMixture::kNoiseBasis + C;
      ASSERT_EQ (m.basis.rows (), R);
      const auto& g0 = m.grids[0];
      const io::LabelImage lab = images.loadLabels (i);
      for (int y = 0; y < g0.height; ++y)
        for (int x = 0; x < g0.width; ++x) {
          const std::size_t ci = std::size_t (y) * g0.width + x;
          const int c = m.cell_class[ci];
          if (c < 0)
            continue;
          ++cells;
          // the world point lies on a pixel of class c within half a stride of the cell centre,
          // at that pixel's depth
          const Eigen::Vector3f uvz = project (images.frame (i), m.cell_points[ci]);
          const float cx = g0.origin_x + x * g0.stride, cy = g0.origin_y + y * g0.stride;
          ASSERT_LE (std::abs (uvz.x () - cx), 0.5f * g0.stride + 1.f);
          ASSERT_LE (std::abs (uvz.y () - cy), 0.5f * g0.stride + 1.f);
          const int u = int (std::lround (uvz.x ())), v = int (std::lround (uvz.y ()));
          ASSERT_EQ (lab.at (u, v), c);
          ASSERT_NEAR (uvz.z (), scene.depth[i].at (u, v), 1e-3f);
          const Eigen::VectorXf off = ex.offsets (c, m.cell_points[ci]);
          for (std::size_t s = 0; s < m.grids.size (); ++s) {
            const float* w = &m.grids[s].data[ci * std::size_t (R)];
            for (int d = 0; d < C; ++d)
              ASSERT_NEAR (w[K + simulation::SimulatedMixture::kNoiseBasis + d], w[c] * off[d], 1e-6f);
          }
          for (int d = 0; d < C; ++d) {
            const float f = ex.field (kind, c, d, m.cell_points[ci]);
            ASSERT_NEAR (off[d], 0.3f * f, 1e-5f);
            s2 += double (off[d]) * off[d];
            ++n;
          }
        }
    }
    ASSERT_GT (cells, 200);
    // measured std of the offsets = the parameter (the part field decorrelates within the
    // room; the instance field over ~1 m has fewer independent samples, a wider tolerance)
    EXPECT_NEAR (std::sqrt (s2 / n), 0.3, kind == 1 ? 0.03 : 0.06) << (kind ? "part" : "instance");
  }
}

TEST (SimulatedFeatures, PartFieldIsConsistentAcrossViews)
{
  // The same world point seen from two views gets the same part offset; distant points differ.
  simulation::SyntheticSceneConfig cfg;
  cfg.width = 128;
  cfg.height = 96;
  cfg.views = 12;
  cfg.points = 500;
  cfg.seed = 5;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (cfg);
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  simulation::SimulatedFeatureParams p = simulation::SimulatedFeatureParams::fromPreset ("realistic");
  p.dim = 32;
  p.instance_noise = 0.f;
  p.part_noise = 0.3f;
  p.grid_stride = 4.f;
  const simulation::SimulatedFeatureExtractor ex (scene.class_names, p);
  const int C = int (scene.class_names.size ()), R = C + 1 + simulation::SimulatedMixture::kNoiseBasis + C;
  std::vector<simulation::SimulatedMixture> mx;
  for (std::size_t i = 0; i < images.size (); ++i)
    mx.push_back (ex.mixture (images, i));
  // the stored offsets of a cell, divided by its class share at the smallest crop
  auto stored = [&] (const simulation::SimulatedMixture& m, std::size_t ci) {
    const float* w = &m.grids[0].data[ci * std::size_t (R)];
    Eigen::VectorXf o (C);
    for (int d = 0; d < C; ++d)
      o[d] = w[C + 1 + simulation::SimulatedMixture::kNoiseBasis + d] / w[m.cell_class[ci]];
    return o;
  };
  double near_diff = 0, far_diff = 0;
  long near_n = 0, far_n = 0;
  for (std::size_t a = 0; a < mx.size (); ++a)
    for (std::size_t b = a + 1; b < mx.size (); ++b) {
      const auto& A = mx[a];
      const auto& B = mx[b];
      for (std::size_t i = 0; i < A.cell_class.size (); i += 3)
        for (std::size_t j = 0; j < B.cell_class.size (); j += 1) {
          if (A.cell_class[i] < 0 || A.cell_class[i] != B.cell_class[j])
            continue;
          const float d = (A.cell_points[i] - B.cell_points[j]).norm ();
          if (d < 0.01f) {
            near_diff += (stored (A, i) - stored (B, j)).norm ();
            ++near_n;
          }
          else if (d > 4.f * p.part_length && far_n < 20000 && (i + j) % 7 == 0) {
            far_diff += (stored (A, i) - stored (B, j)).norm ();
            ++far_n;
          }
        }
    }
  ASSERT_GT (near_n, 30);
  ASSERT_GT (far_n, 1000);
  near_diff /= near_n;
  far_diff /= far_n;
  // far: two independent offset vectors, |a - b| ≈ sqrt(2 C) · 0.3
  EXPECT_GT (far_diff, 0.7 * std::sqrt (2.0 * C) * 0.3);
  // near (< 1 cm apart, seen from different views): the field's gradient ~ 1 / L moves it little
  EXPECT_LT (near_diff, 0.1 * far_diff);
  std::printf ("part offsets: %ld pairs < 1 cm apart differ by %.4f, %ld pairs > 4 L apart by %.3f\n", near_n,
               near_diff, far_n, far_diff);
}

TEST (SimulatedFeatures, ConfusionRateAndEffect)
{
  const std::vector<std::string> names = simulation::syntheticClassNames ();
  const int C = int (names.size ());
  for (float rate : {0.1f, 0.3f}) {
    simulation::SimulatedFeatureParams p;
    p.dim = 64;
    p.confusion_rate = rate;
    const simulation::SimulatedFeatureExtractor ex (names, p);
    long confused = 0, n = 0;
    std::vector<long> per_target (std::size_t (C * C), 0);
    for (std::size_t v = 0; v < 4000; ++v)
      for (int c = 0; c < C; ++c) {
        const int to = ex.confusion (v, c);
        ++n;
        if (to < 0)
          continue;
        ++confused;
        const auto& near = ex.nearClasses ()[std::size_t (c)];
        ASSERT_NE (std::find (near.begin (), near.end (), to), near.end ())
            << names[std::size_t (c)] << " -> " << names[std::size_t (to)];
        ++per_target[std::size_t (c * C + to)];
      }
    // within 4 binomial standard deviations of the set rate
    const double sd = std::sqrt (double (rate) * (1.0 - rate) / double (n));
    EXPECT_NEAR (double (confused) / double (n), rate, 4.0 * sd) << "rate " << rate;
    // the near class is drawn uniformly: chair's targets each get about their share
    const int chair = 4;
    const auto& nc = ex.nearClasses ()[chair];
    long tot = 0;
    for (int d : nc)
      tot += per_target[std::size_t (chair * C + d)];
    for (int d : nc)
      EXPECT_NEAR (double (per_target[std::size_t (chair * C + d)]) / double (tot), 1.0 / double (nc.size ()),
                   4.0 * std::sqrt (1.0 / double (tot)))
          << names[std::size_t (d)];
  }
  // Effect on the features: a confused class row moves towards its target.
  const simulation::SyntheticScene& scene = smallScene ();
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  simulation::SimulatedFeatureParams p;
  p.dim = 64;
  p.confusion_rate = 0.5f;
  const simulation::SimulatedFeatureExtractor ex (scene.class_names, p);
  int checked = 0;
  for (std::size_t i = 0; i < images.size (); ++i) {
    const simulation::SimulatedMixture m = ex.mixture (images, i);
    for (int c = 0; c < C; ++c) {
      ASSERT_EQ (m.confused_to[std::size_t (c)], ex.confusion (i, c));
      const int to = m.confused_to[std::size_t (c)];
      if (to < 0)
        continue;
      const Eigen::VectorXf e = m.basis.row (c).transpose ();
      // strength 0.6 > 1/2: the row is closer to the near class than to its own
      EXPECT_GT (e.dot (ex.classDirections ().row (to).transpose ()),
                 e.dot (ex.classDirections ().row (c).transpose ()));
      ++checked;
    }
  }
  EXPECT_GT (checked, 10);
}

TEST (SimulatedFeatures, SmallCropsAreMoreGeneric)
{
  const simulation::SyntheticScene& scene = smallScene ();
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  simulation::SimulatedFeatureParams p = simulation::SimulatedFeatureParams::fromPreset ("v1");
  p.dim = 32;
  p.small_crop_generic = 1.5f;
  p.small_crop_scale = 0.2f;
  const simulation::SimulatedFeatureExtractor ex (scene.class_names, p);
  const simulation::SimulatedMixture m = ex.mixture (images, 1);
  ASSERT_FALSE (m.has_offsets);
  const int C = int (scene.class_names.size ()), R = C + 1 + simulation::SimulatedMixture::kNoiseBasis;
  long pure = 0;
  for (std::size_t s = 0; s < p.scales.size (); ++s) {
    const float extra = 1.5f * std::max (0.f, 1.f - p.scales[s] / 0.2f);
    const auto& g = m.grids[s];
    for (std::size_t ci = 0; ci < std::size_t (g.width) * g.height; ++ci) {
      const float* w = &g.data[ci * std::size_t (R)];
      float mass = 0.f;
      for (int c = 0; c < C; ++c)
        mass += w[c];
      // the labelled mass shares its weight with the generic extra: labelled : generic extra = 1 : extra
      if (w[C] < 1e-6f || mass > 0.f) {
        const float unlabelled = w[C] - extra * mass; // the crop's own unlabelled pixels
        EXPECT_NEAR (mass + w[C], 1.f, 1e-5f);
        EXPECT_GE (unlabelled, -1e-5f);
        if (s == 0 && std::abs (unlabelled) < 1e-6f) {
          EXPECT_NEAR (w[C], extra / (1.f + extra), 1e-5f); // a fully labelled small crop
          ++pure;
        }
      }
    }
  }
  EXPECT_GT (pure, 20);
}

TEST (SimulatedFeatures, PresetsOrderTheDifficulty)
{
  // Share of labelled small-crop cells whose nearest text embedding is their own class: v1
  // > realistic > hard (the figures are quoted in doc/simulated_features.md).
  simulation::SyntheticSceneConfig cfg;
  cfg.width = 160;
  cfg.height = 120;
  cfg.views = 8;
  cfg.points = 500;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (cfg);
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  double acc[3][2] = {};
  const char* presets[3] = {"v1", "realistic", "hard"};
  for (int k = 0; k < 3; ++k) {
    simulation::SimulatedFeatureParams p = simulation::SimulatedFeatureParams::fromPreset (presets[k]);
    p.dim = 128;
    const simulation::SimulatedFeatureExtractor ex (scene.class_names, p);
    const auto text = ex.textEmbeddings ();
    std::vector<float> feat (std::size_t (p.dim));
    for (int pass = 0; pass < 2; ++pass) {
      long ok = 0, n = 0;
      for (std::size_t i = 0; i < images.size (); ++i) {
        const auto f = ex.extract (images, i);
        const io::LabelImage& lab = scene.labels[i];
        for (int y = 2; y < cfg.height; y += 4)
          for (int x = 2; x < cfg.width; x += 4) {
            const int l = lab.at (x, y);
            if (l < 0)
              continue;
            f->lookup (float (x), float (y), pass == 0 ? 0.f : 3.f, feat.data ());
            Eigen::Index best;
            (text * Eigen::Map<const Eigen::VectorXf> (feat.data (), p.dim)).maxCoeff (&best);
            ok += int (best) == l;
            ++n;
          }
      }
      acc[k][pass] = double (ok) / double (n);
    }
    std::printf (
        "preset %-9s nearest text = own class: %.1f %% of cells at the smallest crop, %.1f %% at the middle one\n",
        presets[k], 100.0 * acc[k][0], 100.0 * acc[k][1]);
  }
  EXPECT_GT (acc[0][0], acc[1][0] + 0.05);
  EXPECT_GT (acc[1][0], acc[2][0] + 0.05);
  EXPECT_GT (acc[2][0], 1.5 / 14.0); // still far better than chance
}
