// Pieces of the segmentation pipeline that the app tests do not isolate: the output-folder
// lock, the text-embedding file, the progress bar, method / ablation names, and every row of
// Tables 1-2 end to end on a tiny demo scene (recipes, ablations, shared trainings, the
// affinity scaling).
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/io/synthetic_scene.h>
#include <pcl/spnerf/pipeline/progress.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>
#include <pcl/spnerf/pipeline/text_embeddings.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <sstream>

using namespace pcl::spnerf;

TEST (DirectoryLock, SecondHolderIsRefusedUntilTheFirstReleases)
{
  const std::string dir = test::makeTempDir ("lock") + "/out";
  {
    DirectoryLock a (dir); // creates the folder
    EXPECT_TRUE (isDirectory (dir));
    try {
      DirectoryLock b (dir);
      FAIL () << "a second lock on the same folder was granted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("another run is using this output folder"), std::string::npos);
      EXPECT_NE (std::string (e.what ()).find (dir), std::string::npos);
    }
  }
  EXPECT_NO_THROW (DirectoryLock c (dir)); // released with the first holder
}

TEST (TextEmbeddings, RoundTripFindAndCorruption)
{
  pipeline::TextEmbeddings t;
  t.model = "test-model";
  t.names = {"Chair", "sofa"};
  t.classes = merging::EmbeddingMatrix::Random (2, 8);
  t.negative_names = pipeline::canonicalNegatives ();
  t.negatives = merging::EmbeddingMatrix::Random (4, 8);
  const std::string path = test::makeTempDir ("text") + "/t.bin";
  t.save (path);
  const pipeline::TextEmbeddings u = pipeline::TextEmbeddings::load (path);
  EXPECT_EQ (u.model, t.model);
  EXPECT_EQ (u.names, t.names);
  EXPECT_EQ (u.negative_names, t.negative_names);
  EXPECT_TRUE (u.classes == t.classes);
  EXPECT_TRUE (u.negatives == t.negatives);
  EXPECT_EQ (u.find ("sofa"), 1);
  EXPECT_EQ (u.find ("chair"), 0); // case-insensitive fallback
  EXPECT_EQ (u.find ("lamp"), -1);
  EXPECT_EQ (pipeline::canonicalNegatives (), (std::vector<std::string>{"object", "things", "stuff", "texture"}));

  std::string bytes = readFile (path);
  bytes[bytes.size () / 2] ^= 0x5a;
  {
    std::ofstream (path, std::ios::binary) << bytes;
  }
  EXPECT_THROW (pipeline::TextEmbeddings::load (path), InputError);
  {
    std::ofstream (path, std::ios::binary) << bytes.substr (0, 10);
  }
  EXPECT_THROW (pipeline::TextEmbeddings::load (path), InputError);
}

TEST (ProgressBar, NonTerminalPrintsEveryTenthAndAFinalLine)
{
  std::ostringstream os;
  pipeline::ProgressBar bar (os, "[train]", 100, false);
  for (int i = 1; i <= 100; ++i)
    bar.update (i, "psnr 20.0");
  bar.finish ();
  std::istringstream is (os.str ());
  std::string line;
  int lines = 0;
  bool eta = false, done = false;
  while (std::getline (is, line)) {
    ++lines;
    EXPECT_EQ (line.rfind ("[train] [", 0), 0u) << line;
    eta |= line.find ("ETA") != std::string::npos;
    done |= line.find ("100% 100/100") != std::string::npos && line.find (" in ") != std::string::npos;
  }
  EXPECT_EQ (lines, 11 + 1); // 0%..100% in tenths (the first update is at 1%), then the final line
  EXPECT_TRUE (eta);
  EXPECT_TRUE (done);
  EXPECT_EQ (pipeline::ProgressBar::formatDuration (5), "5s");
  EXPECT_EQ (pipeline::ProgressBar::formatDuration (185), "3m05s");
  EXPECT_EQ (pipeline::ProgressBar::formatDuration (3720), "1h02m");
}

TEST (ProgressBar, MessagesKeepTheBarAndOnlyTheTerminalGetsCarriageReturns)
{
  for (bool terminal : {false, true}) {
    std::ostringstream os;
    pipeline::ProgressBar bar (os, "[train]", 50, terminal);
    for (int i = 1; i <= 50; ++i) {
      bar.update (i, "loss 0.1");
      if (i == 25)
        bar.message ("[eval] step 25: held-out PSNR 20.00 dB");
    }
    bar.finish ();
    const std::string out = os.str ();
    EXPECT_EQ (out.find ('\r') != std::string::npos, terminal) << out;
    EXPECT_NE (out.find ("[eval] step 25: held-out PSNR 20.00 dB\n"), std::string::npos) << out;
    if (terminal) {
      // The message clears the bar line first; the final bar line ends the output.
      EXPECT_NE (out.find ("\r\033[K[eval]"), std::string::npos);
      EXPECT_EQ (out.back (), '\n');
    }
    else {
      std::istringstream is (out);
      std::string line;
      int bars = 0;
      while (std::getline (is, line))
        bars += line.rfind ("[train] [", 0) == 0;
      EXPECT_EQ (bars, 11 + 1);
    }
  }
}

TEST (Pipeline, MethodAndAblationNames)
{
  for (const char* m : {"spnerf", "pointwise", "render-project", "fusion2d", "lerf-render-project", "lerf-pointwise",
                        "fusion2d-superpoints"})
    EXPECT_EQ (pipeline::method (m).name, m);
  EXPECT_EQ (pipeline::methods ().size (), 7u);
  EXPECT_THROW (pipeline::method ("lerf"), InputError);
  for (const char* a : {"none", "no-affinity", "no-consistency", "no-both"})
    EXPECT_EQ (pipeline::ablationName (pipeline::parseAblation (a)), a);
  EXPECT_TRUE (pipeline::parseAblation ("no-both").no_affinity);
  EXPECT_TRUE (pipeline::parseAblation ("no-both").no_consistency);
  EXPECT_THROW (pipeline::parseAblation ("without"), InputError);

  // Ablations only where the method has the part they remove.
  const auto none = pipeline::parseAblation ("none"), aff = pipeline::parseAblation ("no-affinity"),
             cons = pipeline::parseAblation ("no-consistency"), both = pipeline::parseAblation ("no-both");
  using pipeline::checkAblation;
  using pipeline::method;
  for (const auto& a : {none, aff, cons, both})
    EXPECT_NO_THROW (checkAblation (method ("spnerf"), a));
  EXPECT_NO_THROW (checkAblation (method ("pointwise"), cons));
  EXPECT_NO_THROW (checkAblation (method ("render-project"), cons));
  EXPECT_THROW (checkAblation (method ("pointwise"), aff), InputError);
  EXPECT_THROW (checkAblation (method ("render-project"), both), InputError);
  for (const char* m : {"lerf-pointwise", "lerf-render-project", "fusion2d", "fusion2d-superpoints"}) {
    EXPECT_NO_THROW (checkAblation (method (m), none));
    for (const auto& a : {aff, cons, both})
      EXPECT_THROW (checkAblation (method (m), a), InputError) << m;
  }
}

TEST (Pipeline, DocBaselinesListsTheRowsOfTheRegistry)
{
  // The rows table and the commands of doc/baselines.md, read as written, against the rows the
  // registry has (a method's row, and the rows of its ablations).
  std::set<std::pair<std::string, std::string>> registry, table, commands;
  for (const auto& m : pipeline::methods ()) {
    if (!m.row.empty ())
      registry.insert ({m.row, "--method " + m.name});
    for (const auto& a : m.ablations)
      if (!a.row.empty ())
        registry.insert ({a.row, "--method " + m.name + " --ablation " + a.ablation});
  }
  ASSERT_GE (registry.size (), 8u);
  std::istringstream doc (readFile (std::string (PCL_SPNERF_SOURCE_DIR) + "/doc/baselines.md"));
  const std::regex row ("^\\| `([^`]+)` \\| `([^`]+)` \\|.*");
  const std::regex command ("^\\$SEG --demo OUT (--method [a-z0-9-]+( --ablation [a-z-]+)?) +# (.+)$");
  std::string line, section;
  while (std::getline (doc, line)) {
    if (line.rfind ("## ", 0) == 0)
      section = line;
    std::smatch m;
    if (section == "## The rows" && std::regex_match (line, m, row)) {
      std::string cmd = m[2].str ();
      // the table writes `spnerf` or `spnerf --ablation no-affinity` (the --method value first)
      table.insert ({m[1].str (), "--method " + cmd});
    }
    if (std::regex_match (line, m, command))
      commands.insert ({m[3].str (), m[1].str ()});
  }
  EXPECT_EQ (table, registry) << "doc/baselines.md's table of rows";
  EXPECT_EQ (commands, registry) << "doc/baselines.md's commands";
}

namespace
{
/** A tiny generated demo scene and the rows of doc/baselines.md run on it through
  * runSegmentation (what pcl_spnerf_segment --demo calls), on a short schedule. */
class Rows
{
public:
  struct Run
  {
    std::vector<int> labels;
    nlohmann::json report; ///< report.json as written
  };

  Rows () : root_ (test::makeTempDir ("pipeline_rows"))
  {
    io::SyntheticSceneConfig cfg;
    cfg.width = 80;
    cfg.height = 60;
    cfg.views = 12;
    cfg.points = 5000;
    cfg.seed = 5;
    io::writeSyntheticScene (io::generateSyntheticScene (cfg), root_ + "/scene");
  }

  Run run (const std::string& out, const std::string& method, const std::string& ablation,
           const nlohmann::json& extra = nlohmann::json::object ()) const
  {
    pipeline::SegmentOptions o;
    o.scene_dir = root_ + "/scene";
    o.format = io::DatasetFormat::Synthetic;
    o.features = "simulated";
    o.out_dir = root_ + "/" + out;
    o.method = method;
    o.ablation = pipeline::parseAblation (ablation);
    o.renders = false;
    o.checkpoint_every = 0;
    o.seed = 3;
    o.config = nlohmann::json::parse (R"({
      "superpoints": {"k_threshold": 0.003},
      "train": {"steps": 120, "language_start": 30, "consistency_start": 70, "consistency_weight": 1.0,
                "language_rays_per_batch": 256, "consistency_pairs": 256,
                "trainer": {"rays_per_batch": 256}, "radiance": {"encoding": {"n_levels": 8, "log2_hashmap_size": 14}}},
      "simulated": {"preset": "v1", "dim": 16}})"); // the features the label counts below were measured with
    for (const auto& kv : extra.items ())
      o.config[kv.key ()] = kv.value ();
    std::ostringstream log;
    Run r;
    r.labels = pipeline::runSegmentation (o, log).labels;
    r.report = nlohmann::json::parse (readFile (o.out_dir + "/report.json"));
    EXPECT_EQ (eval::readLabelFile (o.out_dir + "/labels.txt"), r.labels);
    return r;
  }

  std::string dir (const std::string& out) const { return root_ + "/" + out; }

private:
  std::string root_;
};

int
differing (const std::vector<int>& a, const std::vector<int>& b)
{
  EXPECT_EQ (a.size (), b.size ());
  int n = 0;
  for (std::size_t i = 0; i < std::min (a.size (), b.size ()); ++i)
    n += a[i] != b[i];
  return n;
}

bool
trainSkipped (const nlohmann::json& report)
{
  return report["stages"]["train"].value ("skipped", false);
}
} // namespace

TEST (Pipeline, EveryRowEndToEndRecordsItsRecipeAndChangesTheLabels)
{
  const Rows rows;
  // spnerf and w/o affinity: one field (the second run skips the training).
  const auto full = rows.run ("full", "spnerf", "none");
  const auto noaff = rows.run ("full", "spnerf", "no-affinity");
  EXPECT_FALSE (trainSkipped (full.report));
  EXPECT_TRUE (trainSkipped (noaff.report));
  EXPECT_EQ (full.report["recipe"], "spnerf");
  EXPECT_EQ (full.report["ablation"], "none");
  EXPECT_EQ (full.report["merge_params"]["affinity"], true);
  EXPECT_EQ (noaff.report["merge_params"]["affinity"], false);
  EXPECT_EQ (noaff.report["ablation"], "no-affinity");
  EXPECT_EQ (full.report["train_config"]["use_consistency"], true);
  EXPECT_GT (full.report["train_config"]["consistency_weight"].get<double> (), 0.0);
  EXPECT_GT (full.report["train_config"]["density_weight"].get<double> (), 0.0);
  EXPECT_GT (differing (full.labels, noaff.labels), 0) << "the affinity refinement changed no label";

  // w/o consistency and w/o both: another field, shared by the two.
  const auto nocons = rows.run ("nocons", "spnerf", "no-consistency");
  const auto noboth = rows.run ("nocons", "spnerf", "no-both");
  EXPECT_FALSE (trainSkipped (nocons.report));
  EXPECT_TRUE (trainSkipped (noboth.report));
  EXPECT_EQ (nocons.report["train_config"]["use_consistency"], false);
  EXPECT_EQ (noboth.report["train_config"]["use_consistency"], false);
  EXPECT_EQ (nocons.report["merge_params"]["affinity"], true);
  EXPECT_EQ (noboth.report["merge_params"]["affinity"], false);
  EXPECT_GT (differing (full.labels, nocons.labels), 0) << "the consistency loss changed no label";
  EXPECT_GT (differing (nocons.labels, noboth.labels), 0);

  // The LERF recipe: language loss only, from step 0; both LERF rows share one training.
  const auto lerf_pw = rows.run ("lerf", "lerf-pointwise", "none");
  const auto lerf_rp = rows.run ("lerf", "lerf-render-project", "none");
  EXPECT_FALSE (trainSkipped (lerf_pw.report));
  EXPECT_TRUE (trainSkipped (lerf_rp.report));
  for (const auto* r : {&lerf_pw, &lerf_rp}) {
    const auto& tc = r->report["train_config"];
    EXPECT_EQ (r->report["recipe"], "lerf");
    EXPECT_EQ (tc["consistency_weight"].get<double> (), 0.0);
    EXPECT_EQ (tc["density_weight"].get<double> (), 0.0);
    EXPECT_EQ (tc["use_consistency"], false);
    EXPECT_EQ (tc["language_start"], 0);
    EXPECT_EQ (tc["consistency_start"], tc["steps"]);
    EXPECT_EQ (tc["language_loss"], "huber");
    EXPECT_NEAR (tc["language_weight"].get<double> (), 0.1, 1e-7);
    EXPECT_EQ (tc["language_lr_decay_steps"], 16); // 120 steps x 4000 / 30000
  }
  // Per-stage timings: every step of the LERF training supervised the language field.
  EXPECT_FALSE (lerf_pw.report["stages"]["train"]["per_stage"].contains ("rgb"));
  EXPECT_EQ (lerf_pw.report["stages"]["train"]["per_stage"]["language"]["steps"], 120);
  EXPECT_GT (differing (full.labels, lerf_pw.labels), 0);
  EXPECT_GT (differing (full.labels, lerf_rp.labels), 0);
  // The same readouts of the SPNeRF field differ from the LERF rows (another field).
  const auto spnerf_pw = rows.run ("full", "pointwise", "none");
  EXPECT_TRUE (trainSkipped (spnerf_pw.report));
  EXPECT_EQ (spnerf_pw.report["recipe"], "spnerf");
  EXPECT_GT (differing (spnerf_pw.labels, lerf_pw.labels), 0);

  // fusion2d superpoints: no training; the vote gives one label per superpoint.
  const auto fsp = rows.run ("fusion", "fusion2d-superpoints", "none");
  EXPECT_EQ (fsp.report["recipe"], "none");
  EXPECT_FALSE (fsp.report["stages"].contains ("train"));
  EXPECT_EQ (fsp.report["baseline_params"]["superpoint_affinity"], false);
  const auto sp = eval::readLabelFile (rows.dir ("fusion") + "/cache/superpoints.txt");
  std::map<int, int> label_of;
  for (std::size_t i = 0; i < sp.size (); ++i)
    if (sp[i] >= 0 && fsp.labels[i] >= 0) {
      const auto it = label_of.emplace (sp[i], fsp.labels[i]).first;
      EXPECT_EQ (it->second, fsp.labels[i]) << "superpoint " << sp[i];
    }
  EXPECT_GT (label_of.size (), 5u);
  const auto fsp_aff = rows.run ("fusion", "fusion2d-superpoints", "none",
                                 {{"baseline", {{"superpoint_affinity", true}}},
                                  {"merge", {{"affinity_scaling", "weighted"}, {"affinity_weight", 4.0}}}});
  EXPECT_EQ (fsp_aff.report["baseline_params"]["superpoint_affinity"], true);
  EXPECT_GT (differing (fsp.labels, fsp_aff.labels), 0);

  // merge.affinity_weight: no effect on labels in the paper's scaling (eq. 10 multiplies every
  // class by w), an effect in the weighted one (w = 1 there is the paper's labels).
  const auto paper_w3 = rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_weight", 3.0}}}});
  EXPECT_EQ (paper_w3.labels, full.labels);
  const auto weighted_w1 =
      rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_weight", 1.0}, {"affinity_scaling", "weighted"}}}});
  EXPECT_EQ (weighted_w1.labels, full.labels);
  const auto weighted_w3 =
      rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_weight", 3.0}, {"affinity_scaling", "weighted"}}}});
  EXPECT_EQ (weighted_w3.report["merge_params"]["affinity_scaling"], "weighted");
  EXPECT_TRUE (trainSkipped (weighted_w3.report));
  EXPECT_GT (differing (weighted_w3.labels, full.labels), 0) << "merge.affinity_weight changed no label";
  std::printf ("labels changed (of %zu points): w/o affinity %d, w/o consistency %d, w/o both vs w/o consistency %d, "
               "lerf pointwise %d, lerf render-project %d, affinity in the vote %d, weighted w = 3 %d\n",
               full.labels.size (), differing (full.labels, noaff.labels), differing (full.labels, nocons.labels),
               differing (nocons.labels, noboth.labels), differing (full.labels, lerf_pw.labels),
               differing (full.labels, lerf_rp.labels), differing (fsp.labels, fsp_aff.labels),
               differing (full.labels, weighted_w3.labels));
  EXPECT_THROW (rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_scaling", "odd"}}}}), InputError);
  EXPECT_THROW (rows.run ("lerf", "lerf-pointwise", "no-consistency"), InputError);
}

namespace
{
/** Which of the cached stages a run computed (false: skipped as up to date). */
std::map<std::string, bool>
computed (const nlohmann::json& report)
{
  std::map<std::string, bool> out;
  for (const char* s : {"superpoints", "train", "embeddings"})
    out[s] = report["stages"].contains (s) && !report["stages"][s].value ("skipped", true);
  return out;
}

std::map<std::string, bool>
expectComputed (bool superpoints, bool train, bool embeddings)
{
  return {{"superpoints", superpoints}, {"train", train}, {"embeddings", embeddings}};
}
} // namespace

TEST (Pipeline, StagesRerunExactlyWhenWhatTheyReadChanges)
{
  // A tiny scene on disk; each change below is made to the scene or the config of the run
  // before it, and the next run must recompute the first stage that reads the changed thing
  // and every stage after it, and nothing else.
  const std::string root = test::makeTempDir ("pipeline_keys");
  const std::string scene = root + "/scene";
  io::SyntheticSceneConfig sc;
  sc.width = 48;
  sc.height = 36;
  sc.views = 6;
  sc.points = 2500;
  sc.seed = 4;
  io::writeSyntheticScene (io::generateSyntheticScene (sc), scene);
  nlohmann::json config = nlohmann::json::parse (R"({
    "train": {"steps": 12, "language_start": 4, "consistency_start": 8, "language_rays_per_batch": 64,
              "consistency_pairs": 64, "trainer": {"rays_per_batch": 64, "occupancy_resolution": 32},
              "radiance": {"encoding": {"n_levels": 4, "log2_hashmap_size": 12}},
              "language": {"grids": [{"n_levels": 2, "log2_hashmap_size": 10}, {"n_levels": 2, "log2_hashmap_size": 10}]}},
    "simulated": {"preset": "v1", "dim": 8}})");
  auto run = [&] () {
    pipeline::SegmentOptions o;
    o.scene_dir = scene;
    o.format = io::DatasetFormat::Synthetic;
    o.features = "simulated";
    o.out_dir = root + "/out";
    o.renders = false;
    o.checkpoint_every = 0;
    o.seed = 1;
    o.config = config;
    std::ostringstream log;
    pipeline::runSegmentation (o, log);
    return computed (nlohmann::json::parse (readFile (o.out_dir + "/report.json")));
  };
  const std::string frame = scene + "/demo/results/frame000002.jpg";
  const std::string depth = scene + "/demo/results/depth000004.png";
  const std::string label = scene + "/demo/labels/label000001.png";
  const std::string cam = scene + "/cam_params.json";
  const std::string traj = scene + "/demo/traj.txt";
  const std::string cloud = scene + "/points.ply";
  for (const std::string& f : {frame, depth, label, cam, traj, cloud})
    ASSERT_TRUE (isRegularFile (f)) << f;

  EXPECT_EQ (run (), expectComputed (true, true, true));
  EXPECT_EQ (run (), expectComputed (false, false, false)) << "nothing changed";

  io::ImageRGB8 rgb = io::readImageRGB8 (frame); // an image file
  rgb.at (3, 3, 0) = std::uint8_t (rgb.at (3, 3, 0) ^ 0x80);
  io::writeJPEG (frame, rgb);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a colour image";

  io::ImageGray16 d = io::readImageGray16 (depth); // a depth file
  d.data[d.data.size () / 2] = std::uint16_t (d.data[d.data.size () / 2] + 100);
  io::writePNG (depth, d);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a depth image";

  io::ImageGray16 l = io::readImageGray16 (label); // a label image (the simulated features read them)
  l.data[0] = std::uint16_t (l.data[0] == 1 ? 2 : 1);
  io::writePNG (label, l);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a label image";

  for (const char* key : {"fx", "cy"}) { // the intrinsics (the stale field of issue 24)
    nlohmann::json c = nlohmann::json::parse (readFile (cam));
    c["camera"][key] = c["camera"][key].get<double> () * 1.01;
    writeTextFileAtomic (cam, c.dump (2));
    EXPECT_EQ (run (), expectComputed (false, true, true)) << "intrinsic " << key;
  }

  std::istringstream lines (readFile (traj)); // a pose: the x translation of the third frame
  std::string t, row;
  for (int k = 0; std::getline (lines, row); ++k) {
    if (k == 2) {
      std::istringstream is (row);
      std::vector<double> v ((std::istream_iterator<double> (is)), std::istream_iterator<double> ());
      ASSERT_EQ (v.size (), 16u) << row;
      v[3] += 1e-3;
      row.clear ();
      for (double x : v)
        row += (row.empty () ? "" : " ") + std::to_string (x);
    }
    t += row + "\n";
  }
  writeTextFileAtomic (traj, t);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a pose";

  io::PlyMesh m = io::readPly (cloud); // the cloud
  m.positions[10].x () += 1e-3f;
  io::writePly (cloud, m);
  EXPECT_EQ (run (), expectComputed (true, true, true)) << "the cloud";

  config["superpoints"]["min_segment_size"] = 15; // a key of each stage's section
  EXPECT_EQ (run (), expectComputed (true, true, true)) << "superpoints.min_segment_size";
  config["train"]["trainer"]["lr"] = 0.02;
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "train.trainer.lr";
  config["simulated"]["view_noise"] = 0.2;
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "simulated.view_noise";
  config["merge"]["samples_per_superpoint"] = 16;
  EXPECT_EQ (run (), expectComputed (false, false, true)) << "merge.samples_per_superpoint";
  config["merge"]["temperature"] = 5.0; // read by the merging only, which is not cached
  EXPECT_EQ (run (), expectComputed (false, false, false)) << "merge.temperature";
}

TEST (Pipeline, MissingInputsAreInputErrorsAndLeaveNoOutputs)
{
  const std::string root = test::makeTempDir ("pipeline_bad");
  pipeline::SegmentOptions o;
  o.scene_dir = root + "/no_such_scene";
  o.format = io::DatasetFormat::Replica;
  o.out_dir = root + "/out";
  std::ostringstream log;
  EXPECT_THROW (pipeline::runSegmentation (o, log), InputError);
  EXPECT_FALSE (isRegularFile (o.out_dir + "/labels.txt"));
  EXPECT_FALSE (isRegularFile (o.out_dir + "/report.json"));
  o.out_dir.clear ();
  EXPECT_THROW (pipeline::runSegmentation (o, log), InputError);
}
