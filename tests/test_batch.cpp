// pcl_spnerf_batch's runner (apps/batch/): manifest parsing (in-process, against the run
// specification) and its errors, the commands it builds, pooled confusion matrices, the bar
// chart. The engines themselves (GNU parallel, Slurm) are tested end to end by
// tests/apps/test_batch_app.sh.
#include "batch/batch.h"
#include "util/test_util.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/viz/render.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

using namespace pcl::spnerf;
using namespace pcl::spnerf::batch;
namespace fs = std::filesystem;
using pcl::spnerf::test::makeTempDir;

namespace
{
std::string
write (const std::string& dir, const std::string& name, const std::string& text)
{
  const std::string p = (fs::path (dir) / name).string ();
  std::ofstream (p) << text;
  return p;
}

std::string
errorOf (const std::string& manifest)
{
  try {
    parseBatchManifest (manifest);
  }
  catch (const InputError& e) {
    return e.what ();
  }
  return "";
}
} // namespace

TEST (BatchManifest, OptionsMergeResolveAndOverride)
{
  const std::string dir = makeTempDir ("batch_manifest");
  fs::create_directories (fs::path (dir) / "data" / "room0");
  write (dir, "cfg.json", "{}");
  write (dir, "names.txt", "wall\nfloor\n");
  const std::string m = write (dir, "m.json", R"({
    "output_root": "runs/x",
    "options": {"classes": "names.txt", "config": "cfg.json", "method": "spnerf", "no_renders": true, "seed": 2,
                "features": "simulated"},
    "scenes": [{"name": "room0", "path": "data/room0", "format": "replica", "scene": "room0"},
               {"name": "d.1", "demo": true, "layout": "office", "seed": 7, "no-renders": false, "method": "fusion2d"}]})");
  const BatchManifest b = parseBatchManifest (m);
  ASSERT_EQ (b.scenes.size (), 2u);
  const fs::path d (dir);
  EXPECT_EQ (b.output_root, (d / "runs" / "x").string ());
  EXPECT_EQ (b.scenes[0].out_dir, (d / "runs" / "x" / "room0").string ());
  // The arguments, written out by hand: paths resolved against the manifest's folder, the scene
  // overriding the shared options, a false flag left out, the demo scene's own keys after the
  // run's.
  using V = std::vector<std::string>;
  EXPECT_EQ (b.scenes[0].args,
             (V{(d / "data" / "room0").string (), "--out", (d / "runs" / "x" / "room0").string (), "--classes",
                (d / "names.txt").string (), "--config", (d / "cfg.json").string (), "--features", "simulated",
                "--format", "replica", "--method", "spnerf", "--no-renders", "--scene", "room0", "--seed", "2"}));
  EXPECT_EQ (b.scenes[1].args, (V{"--demo", (d / "runs" / "x" / "d.1").string (), "--classes",
                                  (d / "names.txt").string (), "--config", (d / "cfg.json").string (), "--features",
                                  "simulated", "--method", "fusion2d", "--seed", "7", "--layout", "office"}));
  // ... and the run they describe, parsed as pcl_spnerf_segment parses it.
  EXPECT_EQ (b.scenes[1].spec.run.method, "fusion2d");
  EXPECT_EQ (b.scenes[1].spec.demo.layout, "office");
  EXPECT_EQ (b.scenes[1].spec.run.scene_dir, (d / "runs" / "x" / "d.1" / "scene").string ());
  EXPECT_EQ (b.indexOf ("d.1"), 1u);
  EXPECT_THROW (b.indexOf ("nope"), InputError);
  EXPECT_FALSE (fs::exists (b.output_root)) << "parsing writes nothing";
}

TEST (BatchManifest, BadManifestsNameTheKey)
{
  const std::string dir = makeTempDir ("batch_bad");
  const std::string m = (fs::path (dir) / "m.json").string ();
  auto err = [&] (const std::string& text) { return errorOf (write (dir, "m.json", text)); };
  const std::string head = R"({"output_root": "r", "options": {"features": "simulated"}, "scenes": )";
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "layuot": "office"}]})"),
             m + ": scenes[0] (\"a\").layuot: unknown key, did you mean layout? (keys are pcl_spnerf_segment's long "
                 "options)");
  EXPECT_EQ (err (R"({"output_root": "r", "optoins": {}, "scenes": []})"),
             m + ": optoins: unknown key, did you mean options? (output_root, options, scenes)");
  EXPECT_EQ (err (head + "[]}"), m + ": scenes: required, a non-empty array");
  EXPECT_EQ (err (R"({"scenes": [{"name": "a", "demo": true}]})"), m + ": output_root: required, a folder path string");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true}, {"name": "a", "demo": true}]})"),
             m + ": scenes[1] (\"a\").name: duplicate; two scenes would write the same folder " +
                 (fs::path (dir) / "r" / "a").string ());
  EXPECT_EQ (err (head + R"([{"name": "../x", "demo": true}]})"),
             m + ": scenes[0] (\"../x\").name: must be a plain folder name (letters, digits, . _ -; not \"batch\")");
  EXPECT_EQ (err (head + R"([{"name": "a", "path": "missing_dir"}]})"), m + ": scenes[0] (\"a\").path: scene folder " +
                                                                            (fs::path (dir) / "missing_dir").string () +
                                                                            " does not exist");
  EXPECT_EQ (err (head + R"([{"name": "a"}]})"),
             m + ": scenes[0] (\"a\"): give exactly one of \"path\" (a scene folder) and \"demo\": true");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "views": [3]}]})"),
             m + ": scenes[0] (\"a\").views: must be an integer, got [3]");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "views": 1}]})"),
             m + ": scenes[0] (\"a\").views: must be in [2, 2000]");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "no_renders": 1}]})"),
             m + ": scenes[0] (\"a\").no_renders: must be true or false, got 1");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "out": "x"}]})"),
             m + ": scenes[0] (\"a\").out: set by pcl_spnerf_batch, not by a manifest (the output folder is "
                 "output_root/name)");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "config": "nope.json"}]})"),
             m + ": scenes[0] (\"a\").config: " + (fs::path (dir) / "nope.json").string () + " does not exist");
  EXPECT_EQ (err (head + R"([{"name": "a", "path": ".", "format": "replika"}]})"),
             m + ": scenes[0] (\"a\").format: must be one of \"replica\", \"scannet\", \"nerfstudio\", \"icl\", "
                 "\"colmap\", \"synthetic\", got \"replika\"");
  // What pcl_spnerf_segment itself would refuse, caught before anything runs: a bad key in the
  // config file (named with the file), an ablation the method does not have, a demo key on a
  // scene folder, CLIP features without weights.
  write (dir, "bad_cfg.json", R"({"merge": {"temprature": 2}})");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "config": "bad_cfg.json"}]})"),
             m + ": scenes[0] (\"a\"): " + (fs::path (dir) / "bad_cfg.json").string () +
                 ": merge.temprature: unknown key, did you mean merge.temperature?");
  EXPECT_EQ (err (head + R"([{"name": "a", "demo": true, "method": "fusion2d", "ablation": "no-affinity"}]})"),
             m + ": scenes[0] (\"a\"): --ablation: no-affinity does not apply to --method fusion2d: no field is "
                 "trained; the superpoint vote's affinity is the config key baseline.superpoint_affinity");
  EXPECT_EQ (err (head + R"([{"name": "a", "path": ".", "layout": "office"}]})"),
             m + ": scenes[0] (\"a\"): demo.layout: (--layout) only applies to the demo scene (--demo)");
  EXPECT_EQ (err (R"({"output_root": "r", "scenes": [{"name": "a", "path": "."}]})")
                 .rfind (m + ": scenes[0] (\"a\"): --clip-weights: --features naclip needs the OpenCLIP weights", 0),
             0u);
  EXPECT_EQ (err ("{\"output_root\": ").rfind (m + ": not valid JSON", 0), 0u);
  EXPECT_EQ (errorOf ((fs::path (dir) / "absent.json").string ()),
             (fs::path (dir) / "absent.json").string () + ": manifest not found");
}

TEST (BatchManifest, ClosestNameAndShellQuoting)
{
  EXPECT_EQ (closestName ("languag-start", {"language-start", "layout"}), "language-start");
  EXPECT_EQ (closestName ("xyzzy", {"layout", "seed"}), "");
  EXPECT_EQ (shellJoin ({"a", "b c", "it's", ""}), "a 'b c' 'it'\\''s' ''");
}

TEST (BatchReport, PooledMatrixIsTheSumOfTheScenes)
{
  // Two scenes' matrices pooled, against the counts written out by hand (rows = ground truth).
  eval::ConfusionMatrix a (3), b (3);
  a.setIgnoreLabels ({-1});
  b.setIgnoreLabels ({-1});
  a.add ({0, 0, 1, 2, -1, 2}, {0, 1, 1, 2, 0, 0}); // (0,0) (0,1) (1,1) (2,2) ignored (2,0)
  b.add ({1, 1, 2, 0, 0}, {1, 2, 2, 0, 2});        // (1,1) (1,2) (2,2) (0,0) (0,2)
  a.merge (b);
  EXPECT_EQ (a.counts (), (std::vector<std::int64_t>{2, 1, 1, /**/ 0, 2, 1, /**/ 1, 0, 2}));
  EXPECT_EQ (a.ignoredCount (), 1);
  // class 0: tp 2, fn 2, fp 1 -> IoU 2/5; class 1: tp 2, fn 1, fp 1 -> 2/4; class 2: tp 2, fn 1, fp 2 -> 2/5
  const eval::Metrics m = eval::computeMetrics (a, eval::Protocol::OpenNeRF);
  EXPECT_DOUBLE_EQ (m.iou[0], 0.4);
  EXPECT_DOUBLE_EQ (m.iou[1], 0.5);
  EXPECT_DOUBLE_EQ (m.iou[2], 0.4);
  EXPECT_NEAR (m.miou, (0.4 + 0.5 + 0.4) / 3, 1e-15);
  EXPECT_NEAR (m.macc, (2.0 / 4 + 2.0 / 3 + 2.0 / 3) / 3, 1e-15);
  EXPECT_THROW (a.merge (eval::ConfusionMatrix (4)), InputError);
  // fromCounts takes what counts () gives, checked: hand-written counts read back at their cells.
  const eval::ConfusionMatrix r = eval::ConfusionMatrix::fromCounts (2, {3, 1, 0, 4}, {2, 0}, 5);
  EXPECT_EQ (r.at (0, 0), 3);
  EXPECT_EQ (r.at (0, 1), 1);
  EXPECT_EQ (r.at (1, 1), 4);
  EXPECT_EQ (r.noFeatureCount (0), 2);
  EXPECT_EQ (r.gtCount (0), 6);
  EXPECT_EQ (r.ignoredCount (), 5);
  EXPECT_THROW (eval::ConfusionMatrix::fromCounts (3, {1, 2}, {0, 0, 0}, 0), InputError);
  EXPECT_THROW (eval::ConfusionMatrix::fromCounts (2, {1, 2, -3, 4}, {0, 0}, 0), InputError);
}

TEST (BatchReport, BarChartDrawsOneBarPerClass)
{
  // Each bar's length is proportional to its value (0 and NaN: no bar), whatever the chart's
  // layout: the longest run of each class colour in any row, against the values' ratios.
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  const std::vector<float> values = {0.2f, 0.7f, nan, 1.0f, 0.5f, 0.0f};
  const io::ImageRGB8 img = viz::barChart (values, {"wall", "floor", "chair", "sofa", "lamp", "rug"}, "iou");
  auto bar = [&] (int cls, int* start) {
    const viz::Color c = viz::classColor (cls);
    int best = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0, run = 0; x < img.width; ++x) {
        run = img.at (x, y, 0) == c[0] && img.at (x, y, 1) == c[1] && img.at (x, y, 2) == c[2] ? run + 1 : 0;
        if (run > best) {
          best = run;
          if (start)
            *start = x - run + 1;
        }
      }
    return best;
  };
  int x_full = -1, x_first = -2;
  const int full = bar (3, &x_full);
  ASSERT_GT (full, 100);
  for (int c : {0, 1, 4}) {
    int x = -3;
    EXPECT_NEAR (bar (c, &x), values[std::size_t (c)] * full, 1.0) << "bar " << c;
    EXPECT_EQ (x, x_full) << "bar " << c << " starts elsewhere";
  }
  EXPECT_EQ (bar (2, &x_first), 0) << "a NaN value drew a bar";
  EXPECT_EQ (bar (5, nullptr), 0);
  EXPECT_THROW (viz::barChart ({0.1f}, {"a", "b"}, "t"), InputError);
  EXPECT_THROW (viz::barChart ({}, {}, "t"), InputError);
}
