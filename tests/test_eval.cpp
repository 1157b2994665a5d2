/*
 * Tests of pcl::spnerf::eval: confusion matrix, IoU / Acc, OpenNeRF and OpenScene protocols
 * against the shared metric fixtures (../shared/fixtures/metrics), label readers.
 */
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/eval/metrics.h>

#include <util/test_util.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>

using namespace pcl::spnerf;
using namespace pcl::spnerf::eval;
using nlohmann::json;

namespace
{
constexpr double kTol = 1e-12;

std::string
casePath (const std::string& c, const std::string& file = "")
{
  return test::sharedPath ("fixtures/metrics/" + c + (file.empty () ? "" : "/" + file));
}

json
loadJson (const std::string& path)
{
  std::ifstream is (path);
  EXPECT_TRUE (is.good ()) << path;
  return json::parse (is);
}

const ClassTable&
replicaTable ()
{
  static const ClassTable t = readClassTable (test::sharedPath ("data/replica_labels/replica_classes.json"));
  return t;
}

/** OpenNeRF input: raw GT ids mapped via replica_classes.json, ignored -> 51. */
ConfusionMatrix
openNerfMatrix (const std::string& c)
{
  const ClassTable& t = replicaTable ();
  ConfusionMatrix cm (t.num_classes);
  cm.setIgnoreLabels ({t.ignore_reduced_id});
  for (const std::string scene : {"sceneA", "sceneB"}) {
    const auto gt = t.mapRawToReduced (readLabelFile (casePath (c, "gt_raw_" + scene + ".txt")), "gt_raw_" + scene);
    cm.add (gt, readLabelFile (casePath (c, "pred_" + scene + ".txt")), scene);
  }
  return cm;
}

/** OpenScene input: reduced GT ids, 255 ignored, 256 = no feature. */
ConfusionMatrix
openSceneMatrix (const std::string& c)
{
  ConfusionMatrix cm (51);
  cm.setIgnoreLabels ({255});
  cm.setNoFeatureLabels ({256});
  for (const std::string scene : {"sceneA", "sceneB"})
    cm.add (readLabelFile (casePath (c, "gt_reduced_" + scene + ".txt")),
            readLabelFile (casePath (c, "pred_" + scene + ".txt")), scene);
  return cm;
}

void
expectValue (const json& expected, double actual, const std::string& what)
{
  if (expected.is_null ())
    EXPECT_TRUE (std::isnan (actual)) << what << ": expected NaN, got " << actual;
  else
    EXPECT_NEAR (actual, expected.get<double> (), kTol) << what;
}

void
expectList (const json& expected, const std::vector<double>& actual, const std::string& what)
{
  ASSERT_EQ (expected.size (), actual.size ()) << what;
  for (std::size_t i = 0; i < actual.size (); ++i)
    expectValue (expected[i], actual[i], what + "[" + std::to_string (i) + "]");
}

const std::vector<std::string> kCases = {"case1_all_classes_present", "case2_classes_absent_from_gt",
                                         "case3_classes_absent_everywhere", "case4_openscene_no_feature_256"};
} // namespace

TEST (EvalConfusion, HandComputed)
{
  ConfusionMatrix cm (3);
  cm.setIgnoreLabels ({-1});
  cm.add ({0, 0, 1, 2, -1, 2}, {0, 1, 1, 1, 2, 2});
  cm.add ({1}, {0}); // pooled by a second add
  EXPECT_EQ (cm.at (0, 0), 1);
  EXPECT_EQ (cm.at (0, 1), 1);
  EXPECT_EQ (cm.at (1, 1), 1);
  EXPECT_EQ (cm.at (1, 0), 1);
  EXPECT_EQ (cm.at (2, 1), 1);
  EXPECT_EQ (cm.at (2, 2), 1);
  EXPECT_EQ (cm.ignoredCount (), 1);
  const Metrics m = computeMetrics (cm, Protocol::OpenNeRF);
  ASSERT_TRUE (m.valid);
  // class 0: tp 1, fn 1, fp 1 -> IoU 1/3, Acc 1/2; class 1: tp 1, fn 1, fp 2 -> 1/4, 1/2;
  // class 2: tp 1, fn 1, fp 0 -> 1/2, 1/2.
  EXPECT_DOUBLE_EQ (m.iou[0], 1.0 / 3);
  EXPECT_DOUBLE_EQ (m.iou[1], 1.0 / 4);
  EXPECT_DOUBLE_EQ (m.iou[2], 1.0 / 2);
  EXPECT_DOUBLE_EQ (m.acc[1], 0.5);
  EXPECT_NEAR (m.miou, (1.0 / 3 + 0.25 + 0.5) / 3, 1e-15);
  EXPECT_NEAR (m.macc, 0.5, 1e-15);
}

TEST (EvalConfusion, BadInputLeavesMatrixUnchanged)
{
  ConfusionMatrix cm (3);
  cm.add ({0}, {0});
  EXPECT_THROW (cm.add ({0, 1}, {0}), InputError);
  try {
    cm.add ({0, 1, 3}, {0, 1, 1}, "g.txt");
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("line 3"), std::string::npos) << e.what ();
    EXPECT_NE (std::string (e.what ()).find ("g.txt"), std::string::npos) << e.what ();
  }
  EXPECT_THROW (cm.add ({0, 1}, {0, -1}), InputError);
  EXPECT_THROW (cm.add ({0, 1}, {0, 256}), InputError);
  EXPECT_EQ (cm.rowSum (0) + cm.rowSum (1) + cm.rowSum (2), 1);
}

TEST (EvalConfusion, PointsWithoutAPredictionUnderEachProtocol)
{
  // Predictions −1 ("no feature") for ground truth 1, 2 and an ignored point; hand-computed:
  // OpenNeRF counts each as wrong, class (gt + 1) mod 3 (1 -> 2, 2 -> 0); OpenScene drops them
  // from the matrix but keeps them in the accuracy denominator.
  ConfusionMatrix cm (3);
  cm.setIgnoreLabels ({-1});
  cm.setNoFeatureLabels ({-1});
  cm.add ({0, 1, 2, 2, -1, 1}, {0, -1, 2, -1, -1, 1});
  EXPECT_EQ (cm.noFeatureCount (1), 1);
  EXPECT_EQ (cm.noFeatureCount (2), 1);
  EXPECT_EQ (cm.ignoredCount (), 1);
  const ConfusionMatrix wrong = cm.withNoFeatureAsWrong ();
  EXPECT_EQ (wrong.at (1, 2), 1);
  EXPECT_EQ (wrong.at (2, 0), 1);
  EXPECT_EQ (wrong.noFeatureCount (1), 0);
  const Metrics on = computeMetrics (cm, Protocol::OpenNeRF);
  // class 0: tp 1, fp 1 -> IoU 1/2, Acc 1; class 1: tp 1, fn 1 -> 1/2, 1/2; class 2: tp 1, fn 1,
  // fp 1 -> 1/3, 1/2.
  EXPECT_DOUBLE_EQ (on.iou[0], 0.5);
  EXPECT_DOUBLE_EQ (on.iou[1], 0.5);
  EXPECT_DOUBLE_EQ (on.iou[2], 1.0 / 3);
  EXPECT_DOUBLE_EQ (on.acc[0], 1.0);
  EXPECT_DOUBLE_EQ (on.acc[2], 0.5);
  const Metrics os = computeMetrics (cm, Protocol::OpenScene);
  // the matrix without them: every class tp 1, nothing else; accuracy over 1, 2, 2 points.
  EXPECT_DOUBLE_EQ (os.iou[1], 1.0);
  EXPECT_DOUBLE_EQ (os.iou[2], 1.0);
  EXPECT_DOUBLE_EQ (os.acc[1], 0.5);
  EXPECT_DOUBLE_EQ (os.acc[2], 0.5);
  EXPECT_DOUBLE_EQ (os.miou, 1.0);
  EXPECT_DOUBLE_EQ (os.macc, (1.0 + 0.5 + 0.5) / 3);
  // One class: nothing can be wrong, the point counts as class 0.
  ConfusionMatrix one (1);
  one.setNoFeatureLabels ({-1});
  one.add ({0, 0}, {0, -1});
  EXPECT_EQ (one.withNoFeatureAsWrong ().at (0, 0), 2);
}

TEST (EvalMetrics, AbsentClassesProtocols)
{
  // Class 2 absent from GT but predicted; class 3 absent everywhere.
  ConfusionMatrix cm (4);
  cm.add ({0, 1, 1}, {0, 1, 2});
  const Metrics on = computeMetrics (cm, Protocol::OpenNeRF);
  EXPECT_FALSE (on.valid);
  EXPECT_EQ (on.absent_everywhere, std::vector<int> ({3}));
  EXPECT_EQ (on.absent_from_gt, std::vector<int> ({2, 3}));
  EXPECT_DOUBLE_EQ (on.iou[2], 0.0);
  EXPECT_TRUE (std::isnan (on.acc[2]));
  EXPECT_TRUE (std::isnan (on.iou[3]));
  EXPECT_TRUE (std::isnan (on.miou));
  const Metrics os = computeMetrics (cm, Protocol::OpenScene);
  EXPECT_TRUE (os.valid);
  EXPECT_TRUE (std::isnan (os.iou[2]));
  EXPECT_DOUBLE_EQ (os.miou, 1.0 / 4 + 0.5 / 4);
  EXPECT_DOUBLE_EQ (os.macc, 1.0 / 4 + 0.5 / 4);
}

TEST (EvalFixtures, OpenSceneAllCases)
{
  for (const auto& c : kCases) {
    SCOPED_TRACE (c);
    const json e = loadJson (casePath (c, "expected.json"));
    const json& os = e["openscene"];
    ASSERT_EQ (os["status"], "ok");
    const ConfusionMatrix cm = openSceneMatrix (c);
    const Metrics m = computeMetrics (cm, Protocol::OpenScene);
    EXPECT_TRUE (m.valid);
    expectList (os["per_class_iou"], m.iou, "iou");
    expectList (os["per_class_acc"], m.acc, "acc");
    expectValue (os["mIoU"], m.miou, "mIoU");
    expectValue (os["mAcc"], m.macc, "mAcc");
    EXPECT_NEAR (m.miou, os["evaluate_return"].get<double> (), kTol);
    // Prediction-major in OpenScene.
    const json& conf = os["confusion_pred_rows_gt_cols"];
    ASSERT_EQ (conf.size (), 51u);
    for (int p = 0; p < 51; ++p)
      for (int g = 0; g < 51; ++g)
        ASSERT_EQ (cm.at (g, p), conf[p][g].get<std::int64_t> ()) << "pred " << p << " gt " << g;
    EXPECT_EQ (cm.ignoredCount (), e["num_ignored_gt_points"].get<std::int64_t> ());
    std::int64_t no_feature = 0;
    for (int g = 0; g < 51; ++g)
      no_feature += cm.noFeatureCount (g);
    // The fixture counts every 256 prediction, including those on ignored GT points.
    std::int64_t no_feature_all = 0, no_feature_valid = 0;
    for (const std::string scene : {"sceneA", "sceneB"}) {
      const auto gt = readLabelFile (casePath (c, "gt_reduced_" + scene + ".txt"));
      const auto pred = readLabelFile (casePath (c, "pred_" + scene + ".txt"));
      for (std::size_t i = 0; i < pred.size (); ++i)
        if (pred[i] == 256) {
          ++no_feature_all;
          no_feature_valid += gt[i] != 255;
        }
    }
    EXPECT_EQ (no_feature_all, e["num_no_feature_predictions"].get<std::int64_t> ());
    EXPECT_EQ (no_feature, no_feature_valid);
    EXPECT_EQ (json (m.absent_from_gt), e["classes_absent_from_gt"]);
    EXPECT_EQ (json (m.absent_everywhere), e["classes_absent_from_gt_and_prediction"]);
    EXPECT_EQ (51 - static_cast<int> (m.absent_from_gt.size ()), os["num_classes_in_gt"].get<int> ());
  }
}

TEST (EvalFixtures, OpenNerfCases1And2)
{
  for (const std::string c : {"case1_all_classes_present", "case2_classes_absent_from_gt"}) {
    SCOPED_TRACE (c);
    const json e = loadJson (casePath (c, "expected.json"));
    const json& on = e["opennerf"];
    ASSERT_EQ (on["status"], "ok");
    const ConfusionMatrix cm = openNerfMatrix (c);
    const Metrics m = computeMetrics (cm, Protocol::OpenNeRF, replicaTable ().splits);
    EXPECT_TRUE (m.valid) << m.error;
    expectList (on["per_class_iou"], m.iou, "iou");
    expectList (on["per_class_acc"], m.acc, "acc");
    expectValue (on["mIoU"], m.miou, "mIoU");
    expectValue (on["mAcc"], m.macc, "mAcc");
    const json& conf = on["confusion_gt_rows_pred_cols"];
    ASSERT_EQ (conf.size (), 51u);
    for (int g = 0; g < 51; ++g)
      for (int p = 0; p < 51; ++p)
        ASSERT_EQ (cm.at (g, p), conf[g][p].get<std::int64_t> ()) << "gt " << g << " pred " << p;
    ASSERT_EQ (m.splits.size (), 3u);
    const std::vector<std::string> names = {"head", "common", "tail"};
    for (std::size_t s = 0; s < 3; ++s) {
      EXPECT_EQ (m.splits[s].name, names[s]);
      expectValue (on["splits"][names[s]]["mIoU"], m.splits[s].miou, names[s] + " mIoU");
      expectValue (on["splits"][names[s]]["mAcc"], m.splits[s].macc, names[s] + " mAcc");
    }
  }
}

TEST (EvalFixtures, Case1SplitsExactAndProtocolsAgree)
{
  const std::string c = "case1_all_classes_present";
  const json on = loadJson (casePath (c, "expected.json"))["opennerf"];
  const Metrics m = computeMetrics (openNerfMatrix (c), Protocol::OpenNeRF, replicaTable ().splits);
  // numpy summation order reproduced: bit-exact.
  EXPECT_EQ (m.miou, on["mIoU"].get<double> ());
  EXPECT_EQ (m.macc, on["mAcc"].get<double> ());
  for (const auto& s : m.splits) {
    EXPECT_EQ (s.miou, on["splits"][s.name]["mIoU"].get<double> ()) << s.name;
    EXPECT_EQ (s.macc, on["splits"][s.name]["mAcc"].get<double> ()) << s.name;
  }
  const Metrics os = computeMetrics (openSceneMatrix (c), Protocol::OpenScene);
  for (int i = 0; i < 51; ++i) {
    EXPECT_EQ (os.iou[i], m.iou[i]);
    EXPECT_EQ (os.acc[i], m.acc[i]);
  }
  EXPECT_NEAR (os.miou, m.miou, kTol);
}

TEST (EvalFixtures, OpenNerfCase3ReportsError)
{
  const std::string c = "case3_classes_absent_everywhere";
  const json e = loadJson (casePath (c, "expected.json"));
  const json& on = e["opennerf"];
  ASSERT_NE (on["status"].get<std::string> ().find ("error"), std::string::npos);
  const Metrics m = computeMetrics (openNerfMatrix (c), Protocol::OpenNeRF, replicaTable ().splits);
  EXPECT_FALSE (m.valid);
  EXPECT_FALSE (m.error.empty ());
  EXPECT_TRUE (std::isnan (m.miou));
  EXPECT_TRUE (std::isnan (m.macc));
  // The classes flagged are the ones whose get_iou returned a bare NaN (cause of the crash).
  EXPECT_EQ (json (m.absent_everywhere), on["per_class_get_iou_returned_bare_nan"]);
  // Per-class values of the other classes are what the script computed before crashing.
  expectList (on["per_class_iou"], m.iou, "iou");
  expectList (on["per_class_acc"], m.acc, "acc");
}

TEST (EvalFixtures, OpenNerfCase4ReportsError)
{
  const std::string c = "case4_openscene_no_feature_256";
  const json on = loadJson (casePath (c, "expected.json"))["opennerf"];
  ASSERT_NE (on["status"].get<std::string> ().find ("IndexError"), std::string::npos);
  try {
    openNerfMatrix (c);
    FAIL () << "OpenNeRF mode must reject the 'no feature' predictions";
  }
  catch (const InputError& ex) {
    EXPECT_NE (std::string (ex.what ()).find ("256"), std::string::npos) << ex.what ();
    EXPECT_NE (std::string (ex.what ()).find ("line "), std::string::npos) << ex.what ();
  }
}

TEST (EvalIo, LabelFileErrors)
{
  EXPECT_EQ (parseLabels ("1\n-2\n 3 \r\n+4", "x"), std::vector<int> ({1, -2, 3, 4}));
  EXPECT_TRUE (parseLabels ("", "x").empty ());
  for (const std::string bad : {"1\n2.5\n", "1\nabc\n", "1\n\n2\n", "1\n2 3\n", "99999999999\n"}) {
    try {
      parseLabels (bad, "labels.txt");
      FAIL () << bad;
    }
    catch (const InputError& e) {
      const std::string msg = e.what ();
      EXPECT_NE (msg.find ("labels.txt"), std::string::npos) << msg;
      EXPECT_NE (msg.find ("line "), std::string::npos) << msg;
    }
  }
  try {
    parseLabels ("1\n2\nfoo\n", "f.txt");
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("line 3: 'foo'"), std::string::npos) << e.what ();
  }
  EXPECT_THROW (readLabelFile ("/nonexistent/labels.txt"), InputError);
}

TEST (EvalIo, ReplicaTables)
{
  const ClassTable& t = replicaTable ();
  EXPECT_EQ (t.num_classes, 51);
  EXPECT_EQ (t.ignore_reduced_id, 51);
  EXPECT_EQ (t.names[0], "wall");
  EXPECT_EQ (t.names[50], "switch");
  EXPECT_EQ (t.raw_ids[0], 93);
  EXPECT_EQ (t.raw_to_reduced.at (-1), 51);
  EXPECT_EQ (t.raw_to_reduced.at (256), 51);
  ASSERT_EQ (t.splits.size (), 3u);
  EXPECT_EQ (t.splits[0].name, "head");
  EXPECT_EQ (t.splits[1].name, "common");
  EXPECT_EQ (t.splits[2].classes.front (), 34);
  EXPECT_EQ (t.splits[2].classes.size (), 17u);
  EXPECT_THROW (t.mapRawToReduced ({93, 1000}, "g"), InputError);

  const auto splits = readSplits (test::sharedPath ("data/replica_labels/replica_classes.json"), 51);
  ASSERT_EQ (splits.size (), 3u);
  EXPECT_EQ (splits[1].classes.front (), 17);

  const auto ids = readIdNameFile (test::sharedPath ("data/replica_labels/replica_class_id_to_names.txt"));
  ASSERT_EQ (ids.size (), 52u);
  EXPECT_EQ (ids[0].first, -1);
  EXPECT_EQ (ids[0].second, "undefined");
  const auto names = readClassNames (test::sharedPath ("data/replica_labels/replica_class_id_to_names.txt"), 51, &t);
  EXPECT_EQ (names, t.names);
}

TEST (EvalIo, ClassNamesPlainAndSplitErrors)
{
  const std::string dir = test::makeTempDir ("eval_io");
  writeTextFileAtomic (dir + "/names.txt", "a\nb c\n");
  const auto names = readClassNames (dir + "/names.txt", 3);
  EXPECT_EQ (names, std::vector<std::string> ({"a", "b c", "class_2"}));
  writeTextFileAtomic (dir + "/split.json", "{\"x\": [0, 1], \"y\": {\"reduced_ids\": [2]}}");
  const auto s = readSplits (dir + "/split.json", 3);
  ASSERT_EQ (s.size (), 2u);
  EXPECT_EQ (s[0].name, "x");
  EXPECT_EQ (s[1].classes, std::vector<int> ({2}));
  EXPECT_THROW (readSplits (dir + "/split.json", 2), InputError);
  writeTextFileAtomic (dir + "/bad.json", "{\"x\": [0, ");
  EXPECT_THROW (readSplits (dir + "/bad.json", 3), InputError);
}

TEST (EvalIo, ReplicaRoom0Labels)
{
  const auto raw = readLabelFile (test::sharedPath ("data/replica_labels/semantic_labels_room0.txt"));
  ASSERT_EQ (raw.size (), 954492u);
  std::map<int, std::int64_t> counts;
  for (int v : raw)
    ++counts[v];
  EXPECT_EQ (counts[-2], 262);
  EXPECT_EQ (counts[-1], 8123);
  const auto reduced = replicaTable ().mapRawToReduced (raw, "room0");
  std::map<int, std::int64_t> classes;
  for (int v : reduced)
    if (v != 51)
      ++classes[v];
  // 28 distinct classes besides -1 / -2 (the data README says 29).
  EXPECT_EQ (classes.size (), 28u);
}

TEST (EvalMetrics, OpenSceneSplitMeansCountAbsentAsZero)
{
  const std::string c = "case2_classes_absent_from_gt";
  const json os = loadJson (casePath (c, "expected.json"))["openscene"];
  const Metrics m = computeMetrics (openSceneMatrix (c), Protocol::OpenScene, replicaTable ().splits);
  ASSERT_EQ (m.splits.size (), 3u);
  for (std::size_t s = 0; s < 3; ++s) {
    double iou = 0.0, acc = 0.0;
    for (int k : replicaTable ().splits[s].classes)
      if (!os["per_class_iou"][k].is_null ()) {
        iou += os["per_class_iou"][k].get<double> ();
        acc += os["per_class_acc"][k].get<double> ();
      }
    EXPECT_NEAR (m.splits[s].miou, iou / 17.0, kTol);
    EXPECT_NEAR (m.splits[s].macc, acc / 17.0, kTol);
  }
}

TEST (EvalMetrics, NumpyMean)
{
  std::vector<double> v;
  double naive = 0.0;
  for (int i = 0; i < 1000; ++i) {
    v.push_back (1.0 / (i + 1));
    naive += v.back ();
  }
  EXPECT_NEAR (numpyMean (v), naive / 1000.0, 1e-15);
  EXPECT_DOUBLE_EQ (numpyMean ({1.0, 2.0, 3.0}), 2.0);
  EXPECT_TRUE (std::isnan (numpyMean ({1.0, std::nan ("")})));
  EXPECT_TRUE (std::isnan (numpyMean ({})));
}
