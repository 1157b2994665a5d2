// The PCL-style stages composed over pcl::PointCloud<pcl::PointXYZRGBNormal>:
// SupervoxelGraphCut → LanguageFieldEstimator → AffinityMerger, on a tiny demo scene with the
// simulated extractor; progress reporting, early stop, checkpoint resume and bad inputs.
#include <pcl/point_types.h>
#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/language_field_estimator.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>

using namespace pcl::spnerf;
using Cloud = pcl::PointCloud<pcl::PointXYZRGBNormal>;

namespace
{
struct Tiny
{
  simulation::SyntheticScene scene;
  Cloud::Ptr cloud{new Cloud};
  std::vector<pcl::PointIndices> superpoints;
  std::shared_ptr<simulation::SimulatedFeatureExtractor> extractor;
  language::LanguageTrainerConfig config;

  Tiny ()
  {
    simulation::SyntheticSceneConfig cfg;
    cfg.width = 64;
    cfg.height = 48;
    cfg.views = 8;
    cfg.points = 4000;
    scene = simulation::generateSyntheticScene (cfg);
    for (std::size_t i = 0; i < scene.cloud.size (); ++i) {
      pcl::PointXYZRGBNormal p;
      p.getVector3fMap () = scene.cloud.positions[i];
      p.getNormalVector3fMap () = scene.cloud.normals[i];
      p.r = scene.cloud.colors[i][0];
      p.g = scene.cloud.colors[i][1];
      p.b = scene.cloud.colors[i][2];
      cloud->push_back (p);
    }
    SupervoxelGraphCut<pcl::PointXYZRGBNormal, pcl::PointXYZRGBNormal> sp;
    sp.setInputCloud (cloud);
    sp.setInputNormals (cloud);
    sp.setMaxSegmentFraction (0.0); // the uncapped cut these expectations were measured with
    sp.segment (superpoints);
    simulation::SimulatedFeatureParams p;
    p.dim = 16;
    extractor = std::make_shared<simulation::SimulatedFeatureExtractor> (int (scene.class_names.size ()), p);
    config.language.out_dim = 16;
    config.trainer.rays_per_batch = 256;
    config.language_rays_per_batch = 256;
    config.radiance.encoding.log2_hashmap_size = 14;
    for (auto& g : config.language.grids)
      g.log2_hashmap_size = 12;
    config.steps = 40;
    config.language_start = 10;
    config.consistency_start = 25;
  }
};

Tiny&
tiny ()
{
  static Tiny t;
  return t;
}
} // namespace

TEST (LanguageFieldEstimator, ComposesWithSuperpointsAndMerger)
{
  Tiny& t = tiny ();
  ASSERT_GT (t.superpoints.size (), 5u);
  LanguageFieldEstimator<pcl::PointXYZRGBNormal> est;
  est.setInputCloud (t.cloud);
  est.setSuperpoints (t.superpoints);
  est.setPosedImages (simulation::toPosedImageSet (t.scene));
  est.setFeatureExtractor (t.extractor);
  est.setConfig (t.config);
  int calls = 0, last_stage = 0;
  est.setProgressCallback ([&] (const language::LanguageTrainStats& s) {
    ++calls;
    last_stage = s.stage;
    return true;
  });
  LanguageField field;
  est.compute (field);
  EXPECT_EQ (calls, 40);
  EXPECT_EQ (last_stage, 3);
  EXPECT_EQ (field.info ().steps, 40);
  ASSERT_FALSE (est.getQueryScales ().empty ());

  AffinityMerger<pcl::PointXYZRGBNormal> merger;
  merger.setInputCloud (t.cloud);
  merger.setSuperpoints (t.superpoints);
  merger.setEmbeddingFunction (field.embedFunction ());
  merger.setScales (est.getQueryScales ());
  merger.setQueries (t.extractor->textEmbeddings ());
  merger.setNegatives (t.extractor->negativeEmbeddings ());
  std::vector<int> labels;
  merger.segment (labels);
  ASSERT_EQ (labels.size (), t.cloud->size ());
  // Against the ground truth: the share of points labelled with their true class must beat
  // the best a constant answer gets (the most frequent class) by a wide margin.
  const int C = int (t.scene.class_names.size ());
  std::map<int, int> count;
  int correct = 0, labelled = 0;
  for (std::size_t i = 0; i < labels.size (); ++i) {
    ASSERT_LT (labels[i], C);
    ++count[t.scene.cloud.labels[i]];
    labelled += labels[i] >= 0;
    correct += labels[i] == t.scene.cloud.labels[i];
  }
  int majority = 0;
  for (const auto& kv : count)
    majority = std::max (majority, kv.second);
  const double n = double (labels.size ());
  std::printf ("merged labels: %.3f correct, %.3f labelled, majority class %.3f\n", correct / n, labelled / n,
               majority / n);
  EXPECT_GT (labelled / n, 0.95);
  // Measured 2026-12-20 (40 steps): 0.477 correct, the most frequent class 0.393.
  EXPECT_GT (correct / n, majority / n + 0.05);
}

TEST (LanguageFieldEstimator, EarlyStopCheckpointResumeAndBadInput)
{
  Tiny& t = tiny ();
  const std::string dir = test::makeTempDir ("estimator");
  LanguageFieldEstimator<pcl::PointXYZRGBNormal> est;
  est.setInputCloud (t.cloud);
  est.setSuperpoints (t.superpoints);
  est.setPosedImages (simulation::toPosedImageSet (t.scene));
  est.setFeatureExtractor (t.extractor);
  est.setConfig (t.config);
  est.setCheckpoint (dir + "/ckpt.bin", 10);
  est.setProgressCallback ([] (const language::LanguageTrainStats& s) { return s.step < 20; }); // "killed" at 20
  LanguageField partial;
  est.compute (partial);
  EXPECT_EQ (partial.info ().steps, 20);
  // Resume from the step-20 checkpoint and finish; compare with an uninterrupted run.
  est.setProgressCallback (nullptr);
  LanguageField resumed;
  est.compute (resumed);
  EXPECT_EQ (resumed.info ().steps, 40);
  LanguageFieldEstimator<pcl::PointXYZRGBNormal> ref = est;
  ref.setCheckpoint ("", 0);
  LanguageField full;
  ref.compute (full);
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < t.cloud->size (); i += 37)
    pts.push_back ((*t.cloud)[i].getVector3fMap ());
  EXPECT_TRUE (resumed.embed (pts, 0.3f) == full.embed (pts, 0.3f));

  LanguageFieldEstimator<pcl::PointXYZRGBNormal> bad;
  bad.setInputCloud (t.cloud);
  LanguageField f;
  EXPECT_THROW (bad.compute (f), InputError); // no images
  bad.setPosedImages (simulation::toPosedImageSet (t.scene));
  EXPECT_THROW (bad.compute (f), InputError); // no extractor
  std::vector<pcl::PointIndices> broken (1);
  broken[0].indices = {0, int (t.cloud->size ()) + 5};
  bad.setFeatureExtractor (t.extractor);
  bad.setSuperpoints (broken);
  EXPECT_THROW (bad.compute (f), InputError); // index outside the cloud
}

TEST (LanguageFieldEstimator, CheckpointOfOtherSettingsIsRefusedAndTheCurveSurvivesAResume)
{
  Tiny& t = tiny ();
  const std::string dir = test::makeTempDir ("estimator_key");
  const std::string ckpt = dir + "/ckpt.bin";
  using Est = LanguageFieldEstimator<pcl::PointXYZRGBNormal>;
  auto make = [&] (const language::LanguageTrainerConfig& c) {
    Est e;
    e.setInputCloud (t.cloud);
    e.setSuperpoints (t.superpoints);
    e.setPosedImages (simulation::toPosedImageSet (t.scene));
    e.setFeatureExtractor (t.extractor);
    e.setConfig (c);
    return e;
  };
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < t.cloud->size (); i += 37)
    pts.push_back ((*t.cloud)[i].getVector3fMap ());

  // The uninterrupted run: its curve (one entry per step here: 40 / 200 < 1) and stage stats.
  Est ref = make (t.config);
  LanguageField full;
  ref.compute (full);
  EXPECT_EQ (ref.getCheckpointState (), Est::CheckpointState::None);
  ASSERT_EQ (ref.getTrainingCurve ().size (), 40u);
  EXPECT_EQ (ref.getTrainingCurve ().back ().step, 40);
  EXPECT_EQ (ref.getTrainingCurve ().back ().stage, 3);
  std::int64_t steps = 0;
  for (const auto& s : ref.getStageStats ())
    steps += s.steps;
  EXPECT_EQ (steps, 40);
  EXPECT_EQ (ref.getStageStats ()[0].steps, 10); // RGB only until language_start
  EXPECT_GT (ref.getStageStats ()[2].steps, 0);

  // Stopped at step 20 with a checkpoint there.
  Est a = make (t.config);
  a.setCheckpoint (ckpt, 10);
  a.setProgressCallback ([] (const language::LanguageTrainStats& s) { return s.step < 20; });
  LanguageField partial;
  a.compute (partial);
  ASSERT_TRUE (isRegularFile (ckpt) && isRegularFile (ckpt + ".json"));

  // Other settings: the key differs, the checkpoint is not loaded, training restarts at step 0
  // and equals an uninterrupted run with those settings.
  language::LanguageTrainerConfig other = t.config;
  other.consistency_weight *= 2.f;
  Est b = make (other);
  EXPECT_NE (b.getCheckpointKey (), a.getCheckpointKey ());
  b.setCheckpoint (ckpt, 0);
  LanguageField restarted;
  b.compute (restarted);
  EXPECT_EQ (b.getCheckpointState (), Est::CheckpointState::Mismatched);
  EXPECT_EQ (b.getResumedFrom (), 0);
  Est b_ref = make (other);
  LanguageField other_full;
  b_ref.compute (other_full);
  EXPECT_TRUE (restarted.embed (pts, 0.3f) == other_full.embed (pts, 0.3f));
  // Other inputs (a different identity) are refused as well.
  Est c = make (t.config);
  c.setInputIdentity ("another scene");
  EXPECT_NE (c.getCheckpointKey (), a.getCheckpointKey ());

  // The same settings resume at 20; the field and the whole curve equal the uninterrupted run's.
  Est d = make (t.config);
  EXPECT_EQ (d.getCheckpointKey (), a.getCheckpointKey ());
  d.setCheckpoint (ckpt, 10);
  LanguageField resumed;
  d.compute (resumed);
  EXPECT_EQ (d.getCheckpointState (), Est::CheckpointState::Resumed);
  EXPECT_EQ (d.getResumedFrom (), 20);
  EXPECT_TRUE (resumed.embed (pts, 0.3f) == full.embed (pts, 0.3f));
  ASSERT_EQ (d.getTrainingCurve ().size (), ref.getTrainingCurve ().size ());
  for (std::size_t i = 0; i < ref.getTrainingCurve ().size (); ++i) {
    EXPECT_EQ (d.getTrainingCurve ()[i].step, ref.getTrainingCurve ()[i].step);
    EXPECT_EQ (d.getTrainingCurve ()[i].psnr, ref.getTrainingCurve ()[i].psnr) << i;
    EXPECT_EQ (d.getTrainingCurve ()[i].loss_language, ref.getTrainingCurve ()[i].loss_language) << i;
  }
  steps = 0;
  for (const auto& s : d.getStageStats ())
    steps += s.steps;
  EXPECT_EQ (steps, 20); // this run's steps only

  // setResume (false): the checkpoint is left alone and training starts over.
  Est e = make (t.config);
  e.setCheckpoint (ckpt, 0);
  e.setResume (false);
  LanguageField fresh;
  e.compute (fresh);
  EXPECT_EQ (e.getCheckpointState (), Est::CheckpointState::None);
  EXPECT_TRUE (fresh.embed (pts, 0.3f) == full.embed (pts, 0.3f));
  e.removeCheckpoint ();
  EXPECT_FALSE (isRegularFile (ckpt) || isRegularFile (ckpt + ".json"));
}
