// The typed run specification (pipeline/run_spec.h): strict parsing with the key path and a
// did-you-mean, defaults, the options generated from it, the keys that do nothing in a run, and
// doc/parameters.md (keys and defaults) against it.
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/pipeline/run_spec.h>

#include "spec/spec_options.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

using namespace pcl::spnerf;
using pipeline::RunSpec;
using json = nlohmann::json;

namespace
{
/** The stage sections j of a run with seed 5 and simulated features. */
RunSpec
parse (json j, const std::string& source = "run.json", json run = json::object ())
{
  if (j.is_object ()) {
    run["seed"] = 5;
    if (!run.contains ("features"))
      run["features"] = "simulated";
    j["run"] = run;
  }
  return RunSpec::fromJson (j, source);
}

std::string
parseError (const json& j, const std::string& source = "run.json")
{
  try {
    parse (j, source);
  }
  catch (const InputError& e) {
    return e.what ();
  }
  return "";
}
} // namespace

TEST (SegmentConfig, UnknownKeysNameTheFileThePathAndTheClosestKey)
{
  EXPECT_EQ (parseError (json::parse (R"({"train": {"languag_start": 5}})")),
             "run.json: train.languag_start: unknown key, did you mean train.language_start?");
  EXPECT_EQ (parseError (json::parse (R"({"train": {"trainer": {"rays_per_bach": 5}}})")),
             "run.json: train.trainer.rays_per_bach: unknown key, did you mean train.trainer.rays_per_batch?");
  EXPECT_EQ (parseError (json::parse (R"({"trian": {}})")), "run.json: trian: unknown key, did you mean train?");
  EXPECT_EQ (parseError (json::parse (R"({"merge": {"temprature": 1}})")),
             "run.json: merge.temprature: unknown key, did you mean merge.temperature?");
  EXPECT_EQ (parseError (json::parse (R"({"simulated": {"part_nosie": 0.1}})")),
             "run.json: simulated.part_nosie: unknown key, did you mean simulated.part_noise?");
  EXPECT_EQ (parseError (json::parse (R"({"superpoints": {"max_segmen_size": 10}})")),
             "run.json: superpoints.max_segmen_size: unknown key, did you mean superpoints.max_segment_size?");
  // an element of an array of objects
  EXPECT_EQ (parseError (json::parse (R"({"train": {"language": {"grids": [{"n_levels": 4}, {"n_level": 4}]}}})")),
             "run.json: train.language.grids[1].n_level: unknown key, did you mean train.language.grids[1].n_levels?");
  // far from every key: no suggestion
  EXPECT_EQ (parseError (json::parse (R"({"merge": {"completely_different": 1}})")),
             "run.json: merge.completely_different: unknown key");
}

TEST (SegmentConfig, WrongTypesAndRangesAreRefused)
{
  EXPECT_EQ (parseError (json::parse (R"({"merge": {"temperature": "hot"}})")),
             "run.json: merge.temperature: must be a number, got \"hot\"");
  EXPECT_EQ (parseError (json::parse (R"({"train": {"steps": 1.5}})")),
             "run.json: train.steps: must be an integer, got 1.5");
  EXPECT_EQ (parseError (json::parse (R"({"train": {"trainer": 3}})")),
             "run.json: train.trainer: must be a JSON object, got 3");
  EXPECT_EQ (parseError (json::parse (R"({"superpoints": {"min_segment_size": -1}})")),
             "run.json: superpoints.min_segment_size: must be >= 0");
  EXPECT_EQ (parseError (json::parse (R"({"merge": {"affinity_scaling": "strong"}})")),
             "run.json: merge.affinity_scaling: must be one of \"paper\", \"weighted\", got \"strong\"");
  EXPECT_EQ (parseError (json::parse (R"({"renders": {"query": 3}})")),
             "run.json: renders.query: must be a string, got 3");
  EXPECT_EQ (parseError (json::parse (R"({"clip": {"pamr": 1}})")),
             "run.json: clip.pamr: must be true or false, got 1");
  EXPECT_EQ (parseError (json::parse (R"({"baseline": {"view_stride": 0}})")),
             "run.json: baseline.view_stride: must be >= 1");
  EXPECT_EQ (parseError (json::parse (R"([1])")), "run.json: expected a JSON object");
  // LanguageTrainerConfig's own range checks, under the file and "train"
  const std::string e = parseError (json::parse (R"({"train": {"steps": 10, "language_start": 20}})"));
  EXPECT_EQ (e.rfind ("run.json: train: ", 0), 0u) << e;
  EXPECT_NE (e.find ("language_start <= consistency_start"), std::string::npos) << e;
  // the simulated section's ranges, under the file
  EXPECT_NE (parseError (json::parse (R"({"simulated": {"confusion_rate": 1.5}})"))
                 .find ("run.json: simulated.confusion_rate"),
             std::string::npos);
}

TEST (SegmentConfig, DefaultsGivenKeysAndRoundTrip)
{
  const RunSpec d = parse (json::object ());
  EXPECT_EQ (d.merge.samples_per_superpoint, 32);
  EXPECT_EQ (d.merge.affinity_scaling, "paper");
  EXPECT_FALSE (d.isSet ("superpoints.k_threshold"));
  EXPECT_EQ (d.train.seed, 5u);     // the run's seed
  EXPECT_EQ (d.simulated.seed, 6u); // --seed + 1
  EXPECT_EQ (d.simulated.preset, "realistic");
  EXPECT_EQ (d.train.toJson (), language::LanguageTrainerConfig::fromJson (json{{"seed", 5}}).toJson ());
  EXPECT_EQ (d.given, (std::set<std::string>{"run.features", "run.seed"}));

  const json j = json::parse (R"({"superpoints": {"k_threshold": 0.02}, "train": {"steps": 40, "language_start": 10,
      "consistency_start": 20, "seed": 9, "language": {"out_dim": 16}}, "merge": {"temperature": 2},
      "simulated": {"preset": "hard", "dim": 16}, "renders": {"query": "sofa"}, "clip": {"pamr_dilations": [2, 4]}})");
  const RunSpec c = parse (j);
  EXPECT_FLOAT_EQ (c.superpoints.k_threshold, 0.02f);
  EXPECT_EQ (c.train.steps, 40u);
  EXPECT_EQ (c.train.seed, 9u);
  EXPECT_EQ (c.train.language.out_dim, 16);
  EXPECT_FLOAT_EQ (c.merge.temperature, 2.f);
  EXPECT_EQ (c.simulated.preset, "hard");
  EXPECT_FLOAT_EQ (c.simulated.view_noise, 0.25f); // from the preset
  EXPECT_EQ (*c.renders.query, "sofa");
  EXPECT_EQ (*c.clip.pamr_dilations, (std::vector<int>{2, 4}));
  for (const char* k :
       {"superpoints.k_threshold", "train.steps", "train.seed", "train.language.out_dim", "merge.temperature",
        "simulated.preset", "simulated.dim", "renders.query", "clip.pamr_dilations"})
    EXPECT_TRUE (c.isSet (k)) << k;
  EXPECT_FALSE (c.isSet ("train.language_loss"));
  EXPECT_FALSE (c.isSet ("superpoints.min_segment_size"));
  EXPECT_EQ (c.config, j);
}

TEST (SegmentConfig, TheDemoPresetAConfigFileAndTheSectionsInOrder)
{
  // The demo preset (pcl_spnerf/data/demo_preset.json: train.steps 800, language_start 160), a
  // config file over it, the in-memory sections over both; the file's errors name the file.
  const std::string dir = ::testing::TempDir ();
  const std::string file = dir + "/spec_layers.json";
  std::ofstream (file)
      << R"({"train": {"language_start": 100, "consistency_start": 400}, "merge": {"temperature": 3}})";
  const RunSpec demo = RunSpec::fromJson ({{"run", {{"demo", true}, {"out", dir + "/o"}}}});
  EXPECT_EQ (demo.train.steps, 800u);
  EXPECT_EQ (demo.train.language_start, 160u);
  EXPECT_EQ (demo.effectiveFeatures (), "simulated");
  EXPECT_EQ (demo.run.format, "synthetic");
  EXPECT_EQ (demo.run.scene_dir, dir + "/o/scene");
  const RunSpec layered = RunSpec::fromJson (
      {{"run", {{"demo", true}, {"out", dir + "/o"}, {"config", file}}}, {"train", {{"consistency_start", 500}}}});
  EXPECT_EQ (layered.train.steps, 800u);             // the preset
  EXPECT_EQ (layered.train.language_start, 100u);    // the file
  EXPECT_EQ (layered.train.consistency_start, 500u); // the sections given
  EXPECT_FLOAT_EQ (layered.merge.temperature, 3.f);
  std::ofstream (file) << R"({"merge": {"temprature": 3}})";
  try {
    RunSpec::fromJson ({{"run", {{"features", "simulated"}, {"config", file}}}});
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_EQ (std::string (e.what ()), file + ": merge.temprature: unknown key, did you mean merge.temperature?");
  }
  std::ofstream (file) << R"({"run": {"method": "fusion2d"}})";
  EXPECT_THROW (RunSpec::fromJson ({{"run", {{"features", "simulated"}, {"config", file}}}}), InputError);
}

TEST (SegmentConfig, CombinationsTheRunRefuses)
{
  auto error = [] (const json& run) {
    try {
      RunSpec::fromJson ({{"run", run}}, "m.json");
    }
    catch (const InputError& e) {
      return std::string (e.what ());
    }
    return std::string ();
  };
  EXPECT_EQ (error ({{"features", "naclip"}}).rfind ("--clip-weights: --features naclip needs", 0), 0u);
  EXPECT_EQ (error (json::object ()).rfind ("--clip-weights: --features naclip needs", 0), 0u); // the default
  EXPECT_NE (error ({{"features", "simulated"}, {"method", "fusion2d"}, {"ablation", "no-consistency"}})
                 .find ("no-consistency does not apply to --method fusion2d"),
             std::string::npos);
  EXPECT_EQ (error ({{"features", "simulated"}, {"scene_only", true}}),
             "m.json: run.scene_only: (--scene-only) needs --demo");
  EXPECT_EQ (error ({{"method", "lerf"}}), "m.json: run.method: must be one of \"spnerf\", \"lerf-render-project\", "
                                           "\"lerf-pointwise\", \"fusion2d\", \"fusion2d-superpoints\", \"pointwise\", "
                                           "\"pointwise-superpoints\", \"render-project\", got \"lerf\"");
  try {
    RunSpec::fromJson ({{"run", {{"features", "simulated"}}}, {"demo", {{"depth_noise", 0.1}}}}, "command line");
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_EQ (std::string (e.what ()),
               "command line: demo.depth_noise: (--depth-noise) only applies to the demo scene (--demo)");
  }
  EXPECT_NE (parseError (json::parse (R"({"superpoints": {"max_segment_size": 100, "max_segment_fraction": 0.1}})"))
                 .find ("give one of max_segment_size"),
             std::string::npos);
}

TEST (SegmentConfig, KeysThatDoNothingInTheRunAreNamedWithWhy)
{
  // Each rule of RunSpec::warnings, with the message it gives (key first, then why).
  auto warnings = [] (const json& sections, const json& run) {
    json j = sections;
    j["run"] = run;
    return RunSpec::fromJson (j).warnings ();
  };
  using W = std::vector<std::string>;
  const json sim = {{"features", "simulated"}};
  EXPECT_EQ (warnings (json::object (), sim), W{});
  EXPECT_EQ (warnings ({{"clip", {{"window", 224}}}}, sim),
             W{"clip.window: not used: the features are simulated (--features simulated); clip.* sets the CLIP "
               "extractors"});
  EXPECT_EQ (warnings ({{"clip", {{"batch", 8}}}}, {{"features", "naclip"}, {"clip_weights", "w.safetensors"}}),
             W{"clip.batch: not used: --features naclip is a dense method (one forward per window); clip.batch is "
               "the pyramid's crops per forward"});
  EXPECT_EQ (warnings ({{"clip", {{"batch", 8}}}}, {{"features", "pyramid"}, {"clip_weights", "w.safetensors"}}), W{});
  EXPECT_EQ (warnings ({{"merge", {{"affinity_weight", 3.0}}}}, sim),
             W{"merge.affinity_weight: changes no label: under merge.affinity_scaling \"paper\" eq. 10 multiplies "
               "every class alike (\"weighted\" makes it set how strongly affinity re-ranks)"});
  EXPECT_EQ (warnings ({{"merge", {{"affinity_weight", 3.0}, {"affinity_scaling", "weighted"}}}}, sim), W{});
  EXPECT_EQ (warnings ({{"simulated", {{"dim", 64}}}}, {{"features", "sclip"}, {"clip_weights", "w.safetensors"}}),
             W{"simulated.dim: not used: the features are CLIP's (--features sclip); simulated.* sets --features "
               "simulated"});
  EXPECT_EQ (
      warnings ({{"train", {{"language_start", 5}}}}, {{"features", "simulated"}, {"method", "lerf-pointwise"}}),
      W{"train.language_start: not used: the lerf recipe of --method lerf-pointwise sets it (doc/baselines.md)"});
  EXPECT_EQ (
      warnings ({{"train", {{"language_rays_per_batch", 128}}}}, {{"features", "simulated"}, {"method", "fusion2d"}}),
      W{"train.language_rays_per_batch: not used: --method fusion2d trains no field"});
  EXPECT_EQ (warnings ({{"baseline", {{"view_stride", 3}}}}, sim),
             W{"baseline.view_stride: not used: --method spnerf does not read it (merge.* sets SPNeRF's merging)"});
  EXPECT_EQ (warnings ({{"baseline", {{"resolution", 0.25}}}}, {{"features", "simulated"}, {"method", "fusion2d"}}),
             W{"baseline.resolution: not used: --method fusion2d does not read it"});
  EXPECT_EQ (warnings ({{"merge", {{"affinity_count", 3}}}}, {{"features", "simulated"}, {"ablation", "no-affinity"}}),
             W{"merge.affinity_count: not used: --ablation no-affinity merges without affinity"});
  EXPECT_EQ (warnings ({{"renders", {{"query", "sofa"}}}}, {{"features", "simulated"}, {"no_renders", true}}),
             W{"renders.query: not used: --no-renders"});
  // The demo preset's own keys are the run's settings, not the user's: no warning names them,
  // the same key set by the user is named.
  const std::string out = ::testing::TempDir () + "/o";
  EXPECT_EQ (warnings (json::object (), {{"demo", true}, {"out", out}, {"method", "fusion2d"}}), W{});
  EXPECT_EQ (warnings ({{"train", {{"steps", 900}}}}, {{"demo", true}, {"out", out}, {"method", "fusion2d"}}),
             W{"train.steps: not used: --method fusion2d trains no field"});
}

TEST (SegmentConfig, TheGeneratedOptionsReadThroughTheSpecTables)
{
  auto given = [] (std::vector<std::string> args) {
    CLI::App cli;
    const app::RunSpecOptions options (cli);
    args.insert (args.begin (), "pcl_spnerf_segment");
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back (a.data ());
    cli.parse (int (argv.size ()), argv.data ());
    return options.given ();
  };
  // Hand-written expectation: each option sets its key with the value's type.
  EXPECT_EQ (given ({"--demo", "OUT", "--feature-views", "3", "--no-renders", "--pose-jitter", "0.01,0.5", "--seed",
                     "7", "--layout", "office", "--max-memory", "2048.5"}),
             json::parse (R"({"run": {"demo": true, "out": "OUT", "feature_views": 3, "no_renders": true, "seed": 7,
                                      "max_memory": 2048.5},
                              "demo": {"pose_jitter": [0.01, 0.5], "layout": "office"}})"));
  auto error = [&] (std::vector<std::string> args) {
    try {
      given (std::move (args));
    }
    catch (const InputError& e) {
      return std::string (e.what ());
    }
    catch (const CLI::Error& e) {
      return std::string ("CLI: ") + e.what ();
    }
    return std::string ();
  };
  EXPECT_EQ (error ({"--feature-views", "-1"}), "--feature-views: must be in [0, 1000000]");
  EXPECT_EQ (error ({"--feature-views", "x"}), "--feature-views: must be an integer, got \"x\"");
  EXPECT_EQ (error ({"--layout", "kitchen"}), "--layout: must be one of \"living_room\", \"office\", got \"kitchen\"");
  EXPECT_EQ (error ({"--pose-jitter", "2,0"}), "--pose-jitter: needs METRES in [0, 1] and DEGREES in [0, 30]");
  EXPECT_EQ (error ({"--demo", "OUT", "--out", "X"}).rfind ("CLI: --demo: takes the output folder itself", 0), 0u);
  EXPECT_EQ (error ({"--list-options"}).rfind ("CLI: ", 0), 0u); // no such option any more
}

TEST (SegmentConfig, EveryConfigFileTheRepositoryShipsIsAccepted)
{
  const std::filesystem::path src (PCL_SPNERF_SOURCE_DIR);
  int n = 0;
  for (const auto& dir : {src / "tests" / "data" / "configs", src / "bench" / "simulated_table"}) {
    if (!std::filesystem::is_directory (dir))
      continue;
    for (const auto& e : std::filesystem::directory_iterator (dir)) {
      if (e.path ().extension () != ".json")
        continue;
      std::ifstream f (e.path ());
      const json j = json::parse (f);
      EXPECT_NO_THROW (parse (j, e.path ().string ())) << e.path ();
      ++n;
    }
  }
  EXPECT_GE (n, 2);
}

namespace
{
bool
literal (std::string t, json& v);

/** A documented key and the default its table row gives ("" when the row gives none). */
struct DocKey
{
  std::string key;
  std::string default_text;
};

std::string
trim (const std::string& s)
{
  const auto b = s.find_first_not_of (" \t");
  if (b == std::string::npos)
    return "";
  return s.substr (b, s.find_last_not_of (" \t") - b + 1);
}

/** Splits on ", " outside brackets ("10, [8, 16]" -> "10", "[8, 16]"). */
std::vector<std::string>
splitValues (const std::string& s)
{
  std::vector<std::string> out;
  int depth = 0;
  std::string cur;
  for (std::size_t i = 0; i < s.size (); ++i) {
    const char c = s[i];
    depth += c == '[' ? 1 : c == ']' ? -1 : 0;
    if (c == ',' && depth == 0 && i + 1 < s.size () && s[i + 1] == ' ') {
      out.push_back (trim (cur));
      cur.clear ();
      ++i;
      continue;
    }
    cur += c;
  }
  out.push_back (trim (cur));
  return out;
}

/** The keys doc/parameters.md documents, with the default their row gives: the first column of
  * the tables under "## `section`" headings of the run specification's sections (in "run" and
  * "demo" the command-line options: `--feature-views` is feature_views, SCENE_DIR scene_dir); a
  * name without a dot after a dotted one shares its prefix ("`trainer.lr`, `lr_decay_to`"); a
  * trailing * is a wildcard. The default is the second column ("simulated": the `realistic`
  * column, blank or "same" = v1's), split over the row's keys. */
std::vector<DocKey>
documentedKeys (const std::string& text, std::set<std::string>& sections)
{
  std::vector<DocKey> out;
  const std::vector<std::string> names = RunSpec::table ().names ();
  std::istringstream is (text);
  std::string line, section;
  const std::regex heading ("^## `([^`]+)`.*");
  const std::regex tick ("`([^`]+)`|(SCENE_DIR)");
  while (std::getline (is, line)) {
    std::smatch m;
    if (line.rfind ("## ", 0) == 0) {
      section.clear ();
      if (std::regex_match (line, m, heading) && std::find (names.begin (), names.end (), m[1].str ()) != names.end ())
        section = m[1].str ();
      if (!section.empty ())
        sections.insert (section);
      continue;
    }
    if (section.empty () || !(line.rfind ("| `", 0) == 0 || line.rfind ("| SCENE_DIR", 0) == 0))
      continue;
    std::vector<std::string> cells;
    for (std::size_t b = 1, e; (e = line.find ('|', b)) != std::string::npos; b = e + 1)
      cells.push_back (trim (line.substr (b, e - b)));
    std::vector<std::string> keys;
    std::string prefix;
    for (auto it = std::sregex_iterator (cells[0].begin (), cells[0].end (), tick); it != std::sregex_iterator ();
         ++it) {
      std::string k = (*it)[1].matched ? (*it)[1].str () : "scene_dir";
      if (section == "run" || section == "demo") {
        if (k.rfind ("--", 0) == 0)
          k = k.substr (2, k.find (' ') - 2);
        std::replace (k.begin (), k.end (), '-', '_');
      }
      const auto dot = k.rfind ('.');
      if (dot != std::string::npos)
        prefix = k.substr (0, dot + 1);
      else
        k = prefix + k;
      keys.push_back (section + "." + k);
    }
    std::string def = cells.size () > 1 ? cells[1] : "";
    if (section == "simulated" && cells.size () > 2 && !cells[2].empty () && cells[2] != "same")
      def = cells[2];
    std::vector<std::string> defs = splitValues (def);
    json first;
    if (!defs.empty () && !literal (defs[0], first))
      defs.clear (); // "the extractor's: 7, 0.05, 0.5" describes the first value and the others
    for (std::size_t i = 0; i < keys.size (); ++i)
      out.push_back ({keys[i], defs.size () == keys.size () ? defs[i] : std::string ()});
  }
  return out;
}

bool
matches (const std::string& doc, const std::string& key)
{
  if (!doc.empty () && doc.back () == '*')
    return key.compare (0, doc.size () - 1, doc, 0, doc.size () - 1) == 0;
  return doc == key;
}

/** A documented default that is a plain value ("0.01", "`paper`", "unset", "off", "[8, 16]",
  * "1.0 m"), as JSON; false when the text describes rather than states it. */
bool
literal (std::string t, json& v)
{
  t = trim (t);
  if (t == "unset" || t == "—")
    v = nullptr;
  else if (t == "off" || t == "false")
    v = false;
  else if (t == "on" || t == "true")
    v = true;
  else if (t.size () > 2 && t.front () == '`' && t.back () == '`' && t.find ('`', 1) == t.size () - 1) {
    const std::string inner = t.substr (1, t.size () - 2);
    v = json::parse (inner, nullptr, false);
    if (v.is_discarded () || !v.is_number ())
      v = inner;
  }
  else {
    if (t.size () > 2 && t.compare (t.size () - 2, 2, " m") == 0)
      t = t.substr (0, t.size () - 2);
    v = json::parse (t, nullptr, false);
    if (v.is_discarded () || !(v.is_number () || v.is_array ()))
      return false;
  }
  return true;
}

bool
sameValue (const json& doc, const json& code)
{
  if (doc.is_number () && code.is_number ())
    return std::abs (doc.get<double> () - code.get<double> ()) <= 1e-6 * std::max (1.0, std::abs (doc.get<double> ()));
  if (doc.is_array () && code.is_array () && doc.size () == code.size ()) {
    for (std::size_t i = 0; i < doc.size (); ++i)
      if (!sameValue (doc[i], code[i]))
        return false;
    return true;
  }
  return doc == code;
}
} // namespace

TEST (SegmentConfig, DocParametersListsEveryKeyWithItsDefault)
{
  std::ifstream f (std::string (PCL_SPNERF_SOURCE_DIR) + "/doc/parameters.md");
  ASSERT_TRUE (f.good ());
  std::stringstream ss;
  ss << f.rdbuf ();
  std::set<std::string> sections;
  const std::vector<DocKey> doc = documentedKeys (ss.str (), sections);
  const std::vector<std::string> keys = RunSpec::keys ();
  const std::vector<std::string> names = RunSpec::table ().names ();
  EXPECT_EQ (sections, std::set<std::string> (names.begin (), names.end ())) << "a section without its heading";
  ASSERT_GT (keys.size (), 100u);
  for (const auto& k : keys)
    EXPECT_TRUE (std::any_of (doc.begin (), doc.end (), [&] (const DocKey& d) { return matches (d.key, k); }))
        << k << " is not documented in doc/parameters.md";
  for (const auto& d : doc)
    EXPECT_TRUE (std::any_of (keys.begin (), keys.end (), [&] (const std::string& k) { return matches (d.key, k); }))
        << d.key << " is documented in doc/parameters.md but is no key";
  // The defaults the doc states plainly, against a default run's (every key written).
  const json written = RunSpec::fromJson ({{"run", {{"features", "simulated"}}}}).toJson ();
  int compared = 0;
  for (const auto& d : doc) {
    json v;
    if (d.key.find ("[]") != std::string::npos || d.key.back () == '*' || !literal (d.default_text, v))
      continue;
    std::string pointer = "/" + d.key;
    std::replace (pointer.begin (), pointer.end (), '.', '/');
    ASSERT_TRUE (written.contains (json::json_pointer (pointer))) << d.key;
    const json code = written.at (json::json_pointer (pointer));
    EXPECT_TRUE (sameValue (v, code.is_string () && code.get<std::string> ().empty () ? json () : code))
        << d.key << ": doc/parameters.md says " << d.default_text << ", the code's default is " << code.dump ();
    ++compared;
  }
  std::printf ("doc/parameters.md: %zu keys documented, %d defaults compared\n", doc.size (), compared);
  EXPECT_GE (compared, 90);
}
