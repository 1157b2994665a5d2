// The SPNeRF training procedure on a small demo scene with the simulated extractor: the
// schedule, that trained embeddings pick the right class for most cloud points, that the
// consistency loss reduces the embedding variance inside superpoints, save → load → embed,
// and checkpoint / resume.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/merging/relevancy.h>
#include <pcl/spnerf/superpoints/cloud_graph.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <cmath>

#include <cstdio>
#include <algorithm>
#include <mutex>
#include <map>

using namespace pcl::spnerf;

namespace
{
/** Fraction of the points whose best text embedding (row of `text`, by dot product) is their
  * label, and the mean over the points of the squared distance of each embedding (row of `e`)
  * to the mean embedding of its superpoint. */
struct EmbeddingScores
{
  double accuracy = 0; ///< share of the points whose best text is their label
  double within = 0;   ///< mean squared distance of an embedding to its superpoint's mean
  double total = 0;    ///< mean squared distance of an embedding to the mean of all of them
};

EmbeddingScores
evaluateEmbeddings (const merging::EmbeddingMatrix& text, const std::vector<int>& labels,
                    const std::vector<int>& superpoints, const merging::EmbeddingMatrix& e)
{
  int correct = 0;
  for (Eigen::Index i = 0; i < e.rows (); ++i) {
    Eigen::Index best;
    (text * e.row (i).transpose ()).maxCoeff (&best);
    correct += int (best) == labels[std::size_t (i)];
  }
  std::map<int, std::pair<Eigen::VectorXd, int>> mean;
  for (Eigen::Index i = 0; i < e.rows (); ++i) {
    auto& m = mean[superpoints[std::size_t (i)]];
    if (m.second == 0)
      m.first = Eigen::VectorXd::Zero (e.cols ());
    m.first += e.row (i).transpose ().cast<double> ();
    ++m.second;
  }
  double var = 0, total = 0;
  const Eigen::VectorXd all = e.cast<double> ().colwise ().mean ().transpose ();
  for (Eigen::Index i = 0; i < e.rows (); ++i) {
    const auto& m = mean[superpoints[std::size_t (i)]];
    var += (e.row (i).transpose ().cast<double> () - m.first / m.second).squaredNorm ();
    total += (e.row (i).transpose ().cast<double> () - all).squaredNorm ();
  }
  return {double (correct) / double (e.rows ()), var / double (e.rows ()), total / double (e.rows ())};
}

struct Fixture
{
  simulation::SyntheticScene scene;
  io::PosedImageSet images;
  std::vector<Eigen::Vector3f> cloud;
  std::vector<int> superpoints;
  std::shared_ptr<simulation::SimulatedFeatureExtractor> extractor;

  Fixture ()
  {
    simulation::SyntheticSceneConfig cfg;
    cfg.width = 96;
    cfg.height = 72;
    cfg.views = 12;
    cfg.points = 8000;
    scene = simulation::generateSyntheticScene (cfg);
    images = simulation::toPosedImageSet (scene);
    cloud = scene.cloud.positions;
    std::vector<float> xyz, nrm;
    for (std::size_t i = 0; i < cloud.size (); ++i)
      for (int k = 0; k < 3; ++k) {
        xyz.push_back (cloud[i][k]);
        nrm.push_back (scene.cloud.normals[i][k]);
      }
    superpoints::CloudGraphOptions g;
    superpoints::GraphCutOptions cut;
    const auto seg = superpoints::segmentCloud (xyz.data (), cloud.size (), nrm.data (), {}, g, cut);
    std::vector<std::int32_t> lab;
    superpoints::relabelContiguous (seg.roots, lab);
    superpoints.assign (lab.begin (), lab.end ());
    simulation::SimulatedFeatureParams p;
    p.dim = 32;
    extractor = std::make_shared<simulation::SimulatedFeatureExtractor> (int (scene.class_names.size ()), p);
  }

  language::LanguageTrainerConfig config (bool consistency) const
  {
    language::LanguageTrainerConfig c;
    c.language.out_dim = 32;
    c.trainer.rays_per_batch = 512;
    c.language_rays_per_batch = 384;
    c.radiance.encoding.log2_hashmap_size = 15;
    for (auto& g : c.language.grids)
      g.log2_hashmap_size = 14;
    c.steps = 160;
    c.language_start = 30;
    c.consistency_start = 90;
    c.use_consistency = consistency;
    c.consistency_weight = 0.1f; // the default
    c.seed = 3;
    return c;
  }

  EmbeddingScores evaluate (const merging::EmbeddingMatrix& e) const
  {
    return evaluateEmbeddings (extractor->textEmbeddings (), scene.cloud.labels, superpoints, e);
  }
  EmbeddingScores evaluate (const LanguageField& f, float scale) const { return evaluate (f.embed (cloud, scale)); }
  /** Share of the most frequent class among the cloud points: what one embedding for every
    * point can reach at best. */
  double majorityShare () const
  {
    std::map<int, int> count;
    for (int l : scene.cloud.labels)
      ++count[l];
    int best = 0;
    for (const auto& kv : count)
      best = std::max (best, kv.second);
    return double (best) / double (scene.cloud.labels.size ());
  }
};

Fixture&
fixture ()
{
  static Fixture f;
  return f;
}
} // namespace

TEST (LanguageTrainer, ScheduleAndTrainedEmbeddingsPickTheRightClass)
{
  Fixture& fx = fixture ();
  language::LanguageTrainer t (fx.images, fx.cloud, fx.superpoints, fx.extractor, fx.config (true));
  std::vector<int> stages;
  double lang_first = 0, lang_last = 0;
  t.train ([&] (const language::LanguageTrainStats& s) {
    stages.push_back (s.stage);
    if (s.step == 31)
      lang_first = s.loss_language;
    lang_last = s.loss_language;
    EXPECT_EQ (s.loss_language != 0.0, s.stage >= 2) << s.step;
    EXPECT_EQ (s.loss_consistency != 0.0, s.stage == 3) << s.step;
    return true;
  });
  ASSERT_EQ (stages.size (), 160u);
  EXPECT_EQ (stages[29], 1);
  EXPECT_EQ (stages[30], 2);
  EXPECT_EQ (stages[90], 3);
  EXPECT_LT (lang_last, lang_first); // the cosine loss goes down (towards -1)
  const LanguageField f = t.result ();
  const EmbeddingScores r = fx.evaluate (f, t.queryScales ()[0]);
  std::printf ("trained: class accuracy %.3f, within-superpoint variance %.4f of %.4f\n", r.accuracy, r.within,
               r.total);
  EXPECT_GT (r.accuracy, 0.5); // measured 0.622
}

TEST (LanguageTrainer, ConsistencyLossReducesVarianceInsideSuperpoints)
{
  Fixture& fx = fixture ();
  language::LanguageTrainer with (fx.images, fx.cloud, fx.superpoints, fx.extractor, fx.config (true));
  language::LanguageTrainer without (fx.images, fx.cloud, fx.superpoints, fx.extractor, fx.config (false));
  with.train (nullptr);
  without.train (nullptr);
  const float s = with.queryScales ()[0];
  const EmbeddingScores a = fx.evaluate (with.result (), s);
  const EmbeddingScores b = fx.evaluate (without.result (), s);
  std::printf ("with L_c: acc %.3f within/total %.4f/%.4f; without: acc %.3f within/total %.4f/%.4f; majority class "
               "%.3f\n",
               a.accuracy, a.within, a.total, b.accuracy, b.within, b.total, fx.majorityShare ());
  // Within-superpoint variance as a share of the whole field's: squeezing every embedding
  // towards one direction (what the plain eq. 3 does, issue 23) lowers both alike and does not
  // count; only making the points of a superpoint alike relative to the rest does.
  EXPECT_LT (a.within / a.total, 0.8 * b.within / b.total);
  // Nor may it be bought with accuracy: embeddings collapsed onto one vector have the accuracy
  // of one class at best (the most frequent: 0.399 here), below this floor
  // (EvaluationOfHandMadeEmbeddings checks the measures on hand-computed cases).
  const double floor = std::max (0.5, fx.majorityShare () + 0.06);
  EXPECT_GT (a.accuracy, floor);
  EXPECT_GT (a.accuracy, b.accuracy - 0.1);
}

TEST (LanguageTrainer, EvaluationOfHandMadeEmbeddings)
{
  // Two classes with text embeddings e0, e1; labels 0 0 1 1; superpoints {0, 1, 2}, {3}.
  merging::EmbeddingMatrix text (2, 2);
  text << 1, 0, 0, 1;
  const std::vector<int> labels = {0, 0, 1, 1}, sp = {0, 0, 0, 1};
  merging::EmbeddingMatrix e (4, 2);
  e << 1, 0, 0, 1, 0, 1, 0, 1;
  // points 0, 2, 3 pick their class, point 1 does not: 3/4. Superpoint 0 has mean (1/3, 2/3):
  // squared distances 8/9, 2/9, 2/9; superpoint 1 has one point: (12/9) / 4 = 1/3.
  // The mean of all rows is (1/4, 3/4): 9/8 for row 0, 1/8 for the others, total (12/8) / 4.
  auto r = evaluateEmbeddings (text, labels, sp, e);
  EXPECT_NEAR (r.accuracy, 0.75, 1e-12);
  EXPECT_NEAR (r.within, 1.0 / 3.0, 1e-7);
  EXPECT_NEAR (r.total, 3.0 / 8.0, 1e-7);
  // Collapsed onto one vector (0.2, 0.9): every point picks class 1, accuracy 2/4, variance 0.
  e.rowwise () = Eigen::RowVector2f (0.2f, 0.9f);
  r = evaluateEmbeddings (text, labels, sp, e);
  EXPECT_NEAR (r.accuracy, 0.5, 1e-12);
  EXPECT_NEAR (r.within, 0.0, 1e-12);
  EXPECT_NEAR (r.total, 0.0, 1e-12);
  // Rows on their class (e0 e0 e1 e1), superpoints as classes: accuracy 1, variance 0; with the
  // superpoints above: superpoint 0 = (e0, e0, e1), mean (2/3, 1/3): (2/9 + 2/9 + 8/9) / 4 = 1/3.
  e << 1, 0, 1, 0, 0, 1, 0, 1;
  r = evaluateEmbeddings (text, labels, {0, 0, 1, 1}, e);
  EXPECT_NEAR (r.accuracy, 1.0, 1e-12);
  EXPECT_NEAR (r.within, 0.0, 1e-12);
  EXPECT_NEAR (r.total, 0.5, 1e-7); // every row 1/2 from the mean (1/2, 1/2)
  r = evaluateEmbeddings (text, labels, sp, e);
  EXPECT_NEAR (r.within, 1.0 / 3.0, 1e-7);
}

TEST (LanguageTrainer, SaveLoadEmbedIdenticalAndCheckpointResume)
{
  Fixture& fx = fixture ();
  auto cfg = fx.config (true);
  cfg.steps = 100;
  const std::string dir = test::makeTempDir ("lang_trainer");
  language::LanguageTrainer a (fx.images, fx.cloud, fx.superpoints, fx.extractor, cfg);
  for (int k = 0; k < 95; ++k)
    a.step ();
  a.saveCheckpoint (dir + "/ckpt.bin");
  language::LanguageTrainer b (fx.images, fx.cloud, fx.superpoints, fx.extractor, cfg);
  b.loadCheckpoint (dir + "/ckpt.bin");
  EXPECT_EQ (b.stepCount (), 95);
  a.train (nullptr);
  b.train (nullptr);
  const auto ea = a.result ().embed (fx.cloud, 0.3f);
  const auto eb = b.result ().embed (fx.cloud, 0.3f);
  EXPECT_EQ ((ea - eb).cwiseAbs ().maxCoeff (), 0.f) << "resume is not bit-identical (OMP_NUM_THREADS=1 required)";

  const LanguageField f = a.result ();
  f.save (dir + "/field.bin");
  const LanguageField g = LanguageField::load (dir + "/field.bin");
  EXPECT_TRUE (f.embed (fx.cloud, 0.3f) == g.embed (fx.cloud, 0.3f));
  EXPECT_EQ (g.info ().feature_identity, fx.extractor->identity ());
  EXPECT_EQ (g.info ().clip_model, "simulated");
  std::string bytes = readFile (dir + "/field.bin");
  bytes[bytes.size () / 2] ^= 0x5a;
  writeTextFileAtomic (dir + "/bad.bin", bytes);
  EXPECT_THROW (LanguageField::load (dir + "/bad.bin"), InputError);
}

namespace
{
/// Counts the frames it is asked for (the simulated extractor underneath).
class CountingExtractor : public features::FeatureExtractor
{
public:
  explicit CountingExtractor (features::FeatureExtractor::ConstPtr inner) : inner_ (std::move (inner)) {}
  std::string identity () const override { return inner_->identity (); }
  int dim () const override { return inner_->dim (); }
  std::vector<float> scales () const override { return inner_->scales (); }
  features::ImageFeatures::ConstPtr extract (const io::PosedImageSet& images, std::size_t i) const override
  {
    std::lock_guard<std::mutex> lock (m_);
    asked_.push_back (i);
    return inner_->extract (images, i);
  }
  std::vector<std::size_t> asked () const { return asked_; }

private:
  features::FeatureExtractor::ConstPtr inner_;
  mutable std::mutex m_;
  mutable std::vector<std::size_t> asked_;
};
} // namespace

TEST (LanguageTrainer, FeatureViewsExtractOnlyKeyframes)
{
  EXPECT_EQ (language::featureViews (10, 4), (std::vector<std::size_t>{0, 3, 6, 9}));
  EXPECT_EQ (language::featureViews (12, 5), (std::vector<std::size_t>{0, 3, 6, 8, 11}));
  EXPECT_EQ (language::featureViews (3, 0).size (), 3u);
  EXPECT_EQ (language::featureViews (3, 7).size (), 3u);
  EXPECT_EQ (language::featureViews (5, 1), (std::vector<std::size_t>{0}));
  Fixture& fx = fixture ();
  auto counting = std::make_shared<CountingExtractor> (fx.extractor);
  language::LanguageTrainerConfig c = fx.config (false);
  c.feature_views = 4;
  c.steps = 40;
  c.language_start = 5;
  c.consistency_start = 40;
  language::LanguageTrainer t (fx.images, fx.cloud, fx.superpoints, counting, c);
  EXPECT_EQ (counting->asked (), (std::vector<std::size_t>{0, 4, 7, 11}));
  for (int s = 0; s < 10; ++s)
    t.step (); // language rays only from the feature views (a null lookup would crash)
  EXPECT_EQ (counting->asked ().size (), 4u);
  EXPECT_EQ (language::LanguageTrainerConfig::fromJson (c.toJson ()).feature_views, 4);
  nlohmann::json bad = c.toJson ();
  bad["feature_views"] = -1;
  EXPECT_THROW (language::LanguageTrainerConfig::fromJson (bad), InputError);
}

TEST (LanguageTrainer, BalancedRaySamplingIsUsedAndItsKeysAreStrict)
{
  Fixture& fx = fixture ();
  language::LanguageTrainerConfig c = fx.config (false);
  c.steps = 12;
  c.language_start = 2;
  c.consistency_start = 12;
  const auto langLosses = [&] (const language::LanguageTrainerConfig& cfg) {
    language::LanguageTrainer t (fx.images, fx.cloud, fx.superpoints, fx.extractor, cfg);
    std::vector<double> l;
    for (int s = 0; s < 8; ++s)
      l.push_back (t.step ().loss_language);
    return l;
  };
  const std::vector<double> uniform = langLosses (c);
  language::LanguageTrainerConfig b = c;
  b.ray_sampling = language::LanguageTrainerConfig::RaySampling::Balanced;
  b.balanced.clusters = 4;
  const std::vector<double> balanced = langLosses (b);
  ASSERT_EQ (balanced.size (), uniform.size ());
  for (std::size_t k = 2; k < balanced.size (); ++k)
    EXPECT_TRUE (std::isfinite (balanced[k]) && balanced[k] != 0.0) << k;
  EXPECT_NE (balanced, uniform);        // other rays, so other losses: the option is used
  EXPECT_EQ (langLosses (b), balanced); // deterministic for a seed
  // The keys round-trip and refuse bad values.
  const nlohmann::json j = b.toJson ();
  EXPECT_EQ (j.at ("ray_sampling"), "balanced");
  EXPECT_EQ (language::LanguageTrainerConfig::fromJson (j).balanced.clusters, 4);
  for (const auto& [key, value] : std::vector<std::pair<std::string, nlohmann::json>>{{"ray_sampling", "sideways"},
                                                                                      {"ray_sampling_power", -1.0},
                                                                                      {"ray_sampling_clusters", 0},
                                                                                      {"ray_sampling_stride", 0}}) {
    nlohmann::json bad = j;
    bad[key] = value;
    EXPECT_THROW (language::LanguageTrainerConfig::fromJson (bad), InputError) << key;
  }
}

TEST (LanguageTrainer, LerfSceneUnitAndScaleInputByHand)
{
  // Cameras at (0,0,0), (2,0,0), (1,3,0): mean (1,1,0), largest centred coordinate |3 - 1| = 2.
  io::PosedImageSet set;
  const float xs[3][3] = {{0, 0, 0}, {2, 0, 0}, {1, 3, 0}};
  for (const auto& c : xs) {
    io::Frame f;
    f.camera.width = 64;
    f.camera.height = 48;
    f.camera.fx = f.camera.fy = 50.f;
    f.c2w = io::Pose::Identity ();
    f.c2w.topRightCorner<3, 1> () = Eigen::Vector3f (c[0], c[1], c[2]);
    set.add (f);
  }
  EXPECT_FLOAT_EQ (language::lerfSceneUnit (set), 2.f);
  LanguageFieldInfo info;
  info.crop_scales = {0.05f, 0.15f, 0.45f};
  info.typical_height_over_fy = 0.96f;
  info.typical_width_over_fx = 1.28f;
  info.typical_distance = 2.5f;
  info.lerf_unit = 2.f;
  field::UnitCubeTransform tf;
  tf.scale = 0.25f;
  EXPECT_FLOAT_EQ (scaleInputFor (info, tf, 0.6f), 0.6f * 0.25f); // "spnerf": the world size in cube units
  info.scale_convention = "lerf";
  // 0.6 m at 2.5 m is the crop 0.6 / (0.96 * 2.5) = 0.25: index 1 + (0.25 - 0.15) / 0.3 = 4/3, u = 2/3;
  // input = u * W/f_x * d / unit = (2/3) * 1.28 * 2.5 / 2.
  EXPECT_NEAR (scaleInputFor (info, tf, 0.6f), (2.0 / 3.0) * 1.28 * 2.5 / 2.0, 1e-6);
  EXPECT_FLOAT_EQ (scaleInputFor (info, tf, 100.f), 1.28f * 2.5f / 2.f); // clamped at the largest crop
  EXPECT_FLOAT_EQ (scaleInputFor (info, tf, 0.f), 0.f);
}
