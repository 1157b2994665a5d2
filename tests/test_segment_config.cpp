// The typed run configuration (pipeline/segment_config.h): strict parsing with the key path and
// a did-you-mean, defaults and round trips, and doc/parameters.md against the tables.
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/pipeline/segment_config.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

using namespace pcl::spnerf;
using pipeline::SegmentConfig;
using json = nlohmann::json;

namespace
{
std::string
parseError (const json& j, const std::string& source = "run.json")
{
  try {
    SegmentConfig::fromJson (j, source, 5);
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
  const SegmentConfig d = SegmentConfig::fromJson (json::object (), "run.json", 5);
  EXPECT_EQ (d.merge.samples_per_superpoint, 32);
  EXPECT_EQ (d.merge.affinity_scaling, "paper");
  EXPECT_FALSE (d.superpoints.k_threshold.has_value ());
  EXPECT_EQ (d.train.seed, 5u);     // the run's seed
  EXPECT_EQ (d.simulated.seed, 6u); // --seed + 1
  EXPECT_EQ (d.simulated.preset, "realistic");
  EXPECT_EQ (d.train.toJson (), language::LanguageTrainerConfig::fromJson (json{{"seed", 5}}).toJson ());
  EXPECT_TRUE (d.given.empty ());

  const json j = json::parse (R"({"superpoints": {"k_threshold": 0.02}, "train": {"steps": 40, "language_start": 10,
      "consistency_start": 20, "seed": 9, "language": {"out_dim": 16}}, "merge": {"temperature": 2},
      "simulated": {"preset": "hard", "dim": 16}, "renders": {"query": "sofa"}, "clip": {"pamr_dilations": [2, 4]}})");
  const SegmentConfig c = SegmentConfig::fromJson (j, "run.json", 5);
  EXPECT_FLOAT_EQ (*c.superpoints.k_threshold, 0.02f);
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
  EXPECT_EQ (c.raw, j);

  // the effective configuration has every key and reads back to itself
  const json eff = c.toJson ();
  std::vector<std::string> keys = config::leafKeys (eff);
  std::vector<std::string> all = SegmentConfig::keys ();
  std::sort (keys.begin (), keys.end ());
  std::sort (all.begin (), all.end ());
  EXPECT_EQ (keys, all);
  const SegmentConfig back = SegmentConfig::fromJson (eff, "effective", 5);
  EXPECT_EQ (back.toJson (), eff);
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
      EXPECT_NO_THROW (SegmentConfig::fromJson (j, e.path ().string (), 0)) << e.path ();
      ++n;
    }
  }
  EXPECT_GE (n, 2);
}

namespace
{
/** The config keys doc/parameters.md documents: the first column of the tables under
  * "## `section`" headings of SegmentConfig's sections; a name without a dot after a dotted
  * one shares its prefix ("`trainer.lr`, `lr_decay_to`"); a trailing * is a wildcard. */
std::vector<std::string>
documentedKeys (const std::string& text, std::set<std::string>& sections)
{
  std::vector<std::string> out;
  const std::vector<std::string> names = SegmentConfig::table ().names ();
  std::istringstream is (text);
  std::string line, section;
  const std::regex heading ("^## `([^`]+)`.*");
  const std::regex tick ("`([^`]+)`");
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
    if (section.empty () || line.rfind ("| `", 0) != 0)
      continue;
    const std::string cell = line.substr (1, line.find ('|', 1) - 1);
    std::string prefix;
    for (auto it = std::sregex_iterator (cell.begin (), cell.end (), tick); it != std::sregex_iterator (); ++it) {
      std::string k = (*it)[1].str ();
      const auto dot = k.rfind ('.');
      if (dot != std::string::npos)
        prefix = k.substr (0, dot + 1);
      else
        k = prefix + k;
      out.push_back (section + "." + k);
    }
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
} // namespace

TEST (SegmentConfig, DocParametersListsEveryKeyAndNoOther)
{
  std::ifstream f (std::string (PCL_SPNERF_SOURCE_DIR) + "/doc/parameters.md");
  ASSERT_TRUE (f.good ());
  std::stringstream ss;
  ss << f.rdbuf ();
  std::set<std::string> sections;
  const std::vector<std::string> doc = documentedKeys (ss.str (), sections);
  const std::vector<std::string> keys = SegmentConfig::keys ();
  const std::vector<std::string> names = SegmentConfig::table ().names ();
  EXPECT_EQ (sections, std::set<std::string> (names.begin (), names.end ())) << "a section without its heading";
  ASSERT_GT (keys.size (), 100u);
  for (const auto& k : keys)
    EXPECT_TRUE (std::any_of (doc.begin (), doc.end (), [&] (const std::string& d) { return matches (d, k); }))
        << k << " is not documented in doc/parameters.md";
  for (const auto& d : doc)
    EXPECT_TRUE (std::any_of (keys.begin (), keys.end (), [&] (const std::string& k) { return matches (d, k); }))
        << d << " is documented in doc/parameters.md but is no key";
}
