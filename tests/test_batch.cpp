// pcl_spnerf_batch's library part: manifest parsing and its errors, the commands it builds,
// pooled confusion matrices, the bar chart. The engines themselves (GNU parallel, Slurm) are
// tested end to end by tests/apps/test_batch_app.sh.
#include "util/test_util.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/pipeline/batch.h>
#include <pcl/spnerf/viz/render.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

using namespace pcl::spnerf;
using namespace pcl::spnerf::pipeline;
namespace fs = std::filesystem;
using pcl::spnerf::test::makeTempDir;

namespace
{
const std::vector<SegmentOptionSpec> kOptions = {{"format", true},       {"classes", true}, {"config", true},
                                                 {"method", true},       {"layout", true},  {"seed", true},
                                                 {"views", true},        {"scene", true},   {"no-renders", false},
                                                 {"clip-weights", true}, {"out", true},     {"demo", true}};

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
    parseBatchManifest (manifest, kOptions);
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
    "options": {"classes": "names.txt", "config": "cfg.json", "method": "spnerf", "no_renders": true, "seed": 2},
    "scenes": [{"name": "room0", "path": "data/room0", "format": "replica", "scene": "room0"},
               {"name": "d.1", "demo": true, "layout": "office", "seed": 7, "no-renders": false, "method": "fusion2d"}]})");
  const BatchManifest b = parseBatchManifest (m, kOptions);
  ASSERT_EQ (b.scenes.size (), 2u);
  EXPECT_EQ (b.output_root, (fs::path (dir) / "runs" / "x").string ());
  EXPECT_EQ (b.scenes[0].out_dir, (fs::path (dir) / "runs" / "x" / "room0").string ());
  const std::vector<std::string> a0 = b.scenes[0].args;
  ASSERT_GE (a0.size (), 3u);
  EXPECT_EQ (a0[0], (fs::path (dir) / "data" / "room0").string ());
  EXPECT_EQ (a0[1], "--out");
  const std::string j0 = shellJoin (a0), j1 = shellJoin (b.scenes[1].args);
  EXPECT_NE (j0.find ("--classes " + (fs::path (dir) / "names.txt").string ()), std::string::npos) << j0;
  EXPECT_NE (j0.find ("--config " + (fs::path (dir) / "cfg.json").string ()), std::string::npos) << j0;
  EXPECT_NE (j0.find ("--format replica"), std::string::npos);
  EXPECT_NE (j0.find ("--no-renders"), std::string::npos);
  EXPECT_NE (j0.find ("--seed 2"), std::string::npos);
  // The second scene overrides seed, method and the flag, and is a demo scene.
  EXPECT_EQ (b.scenes[1].args[0], "--demo");
  EXPECT_NE (j1.find ("--seed 7"), std::string::npos) << j1;
  EXPECT_NE (j1.find ("--method fusion2d"), std::string::npos);
  EXPECT_EQ (j1.find ("--no-renders"), std::string::npos);
  EXPECT_EQ (j1.find ("--seed 2"), std::string::npos);
  EXPECT_EQ (b.indexOf ("d.1"), 1u);
  EXPECT_THROW (b.indexOf ("nope"), InputError);
  EXPECT_FALSE (fs::exists (b.output_root)) << "parsing writes nothing";
}

TEST (BatchManifest, BadManifestsNameTheKey)
{
  const std::string dir = makeTempDir ("batch_bad");
  auto err = [&] (const std::string& text) { return errorOf (write (dir, "m.json", text)); };
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true, "layuot": "office"}]})")
                 .find ("scenes[0] (\"a\").layuot: unknown key, did you mean layout?"),
             std::string::npos);
  EXPECT_NE (
      err (R"({"output_root": "r", "optoins": {}, "scenes": []})").find ("optoins: unknown key, did you mean options?"),
      std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": []})").find ("scenes: required, a non-empty array"),
             std::string::npos);
  EXPECT_NE (err (R"({"scenes": [{"name": "a", "demo": true}]})").find ("output_root: required"), std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true}, {"name": "a", "demo": true}]})")
                 .find ("scenes[1] (\"a\").name: duplicate"),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "../x", "demo": true}]})").find ("plain folder name"),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "path": "missing_dir"}]})").find ("does not exist"),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a"}]})").find ("exactly one of \"path\""),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true, "views": [3]}]})")
                 .find ("views: expected a string or a number"),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true, "no_renders": 1}]})").find ("a flag"),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true, "out": "x"}]})")
                 .find ("set by pcl_spnerf_batch"),
             std::string::npos);
  EXPECT_NE (err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true, "config": "nope.json"}]})")
                 .find ("nope.json does not exist"),
             std::string::npos);
  EXPECT_NE (
      err (R"({"output_root": "r", "scenes": [{"name": "a", "demo": true, "format": "replika"}]})").find ("replika"),
      std::string::npos);
  EXPECT_NE (err ("{\"output_root\": ").find ("not valid JSON"), std::string::npos);
  EXPECT_NE (errorOf ((fs::path (dir) / "absent.json").string ()).find ("manifest not found"), std::string::npos);
}

TEST (BatchManifest, ClosestNameAndShellQuoting)
{
  EXPECT_EQ (closestName ("languag-start", {"language-start", "layout"}), "language-start");
  EXPECT_EQ (closestName ("xyzzy", {"layout", "seed"}), "");
  EXPECT_EQ (shellJoin ({"a", "b c", "it's", ""}), "a 'b c' 'it'\\''s' ''");
  EXPECT_EQ (parseOptionList (R"([{"name": "seed", "value": true}, {"name": "force", "value": false}])").size (), 2u);
  EXPECT_THROW (parseOptionList ("not json"), InputError);
  EXPECT_THROW (parseOptionList ("[]"), InputError);
}

TEST (BatchReport, PooledMatrixIsTheSumOfTheScenes)
{
  eval::ConfusionMatrix a (3), b (3), all (3);
  a.setIgnoreLabels ({-1});
  b.setIgnoreLabels ({-1});
  all.setIgnoreLabels ({-1});
  const std::vector<int> ga = {0, 0, 1, 2, -1, 2}, pa = {0, 1, 1, 2, 0, 0};
  const std::vector<int> gb = {1, 1, 2, 0, 0}, pb = {1, 2, 2, 0, 2};
  a.add (ga, pa);
  b.add (gb, pb);
  std::vector<int> g = ga, p = pa;
  g.insert (g.end (), gb.begin (), gb.end ());
  p.insert (p.end (), pb.begin (), pb.end ());
  all.add (g, p);
  a.merge (b);
  EXPECT_EQ (a.counts (), all.counts ());
  EXPECT_EQ (a.ignoredCount (), 1);
  const eval::Metrics m1 = eval::computeMetrics (a, eval::Protocol::OpenNeRF),
                      m2 = eval::computeMetrics (all, eval::Protocol::OpenNeRF);
  EXPECT_EQ (m1.miou, m2.miou);
  EXPECT_EQ (m1.macc, m2.macc);
  EXPECT_THROW (a.merge (eval::ConfusionMatrix (4)), InputError);
  const eval::ConfusionMatrix r = eval::ConfusionMatrix::fromCounts (3, all.counts (), {0, 0, 0}, all.ignoredCount ());
  EXPECT_EQ (r.counts (), all.counts ());
  EXPECT_THROW (eval::ConfusionMatrix::fromCounts (3, {1, 2}, {0, 0, 0}, 0), InputError);
  EXPECT_THROW (eval::ConfusionMatrix::fromCounts (2, {1, 2, -3, 4}, {0, 0}, 0), InputError);
}

TEST (BatchReport, BarChartDrawsOneBarPerClass)
{
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  const io::ImageRGB8 img = viz::barChart ({0.2f, 0.7f, nan}, {"wall", "floor", "chair"}, "iou");
  ASSERT_GT (img.width, 400);
  ASSERT_GT (img.height, 3 * 20);
  // Pixels of each bar's class colour along the bar's middle row: the bar length, value x 400.
  auto bar = [&] (int row) {
    int n = 0;
    const int y = 10 + 24 + row * 22 + 10;
    const viz::Color c = viz::classColor (row);
    for (int x = 0; x < img.width; ++x)
      n += img.at (x, y, 0) == c[0] && img.at (x, y, 1) == c[1] && img.at (x, y, 2) == c[2];
    return n;
  };
  EXPECT_EQ (bar (0), 80);
  EXPECT_EQ (bar (1), 280);
  EXPECT_EQ (bar (2), 0);
  EXPECT_THROW (viz::barChart ({0.1f}, {"a", "b"}, "t"), InputError);
  EXPECT_THROW (viz::barChart ({}, {}, "t"), InputError);
}
