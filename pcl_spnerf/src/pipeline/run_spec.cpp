#include <pcl/spnerf/pipeline/run_spec.h>

#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/pipeline/methods.h>

#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <filesystem>
#include <cmath>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using config::field;
using config::ifSet;
using json = nlohmann::json;

const config::Table<SuperpointsConfig>&
SuperpointsConfig::table ()
{
  using S = SuperpointsConfig;
  static const config::Table<S> t ({
      field ("k_threshold", &S::k_threshold, "Felzenszwalb's k (ScanNet's kThresh): larger -> larger superpoints",
             config::positive<float> ()),
      field ("min_segment_size", &S::min_segment_size, "segments smaller than this are merged into a neighbour",
             config::atLeast (0)),
      field ("max_segment_size", &S::max_segment_size, "no join may make a segment larger than this (0 = no cap)",
             ifSet (config::atLeast (0))),
      field ("max_segment_fraction", &S::max_segment_fraction,
             "point clouds: the cap as a fraction of the points when max_segment_size is unset (0 = no cap)",
             config::Check<double> (
                 [] (const double& f) { return f >= 0.0 && f <= 1.0 ? "" : "must be in [0, 1] (0 = no cap)"; })),
  });
  return t;
}

const config::Table<MergeConfig>&
MergeConfig::table ()
{
  using S = MergeConfig;
  static const config::Table<S> t ({
      field ("samples_per_superpoint", &S::samples_per_superpoint, "N_p: farthest-point samples per superpoint",
             config::atLeast (1)),
      field ("affinity_count", &S::affinity_count, "N_a: top / bottom superpoints per class (eq. 8-9)",
             config::atLeast (1)),
      field ("affinity_weight", &S::affinity_weight, "w of eq. 10"),
      field ("affinity_scaling", &S::affinity_scaling, "paper (eq. 10 as printed) or weighted",
             config::oneOf ({"paper", "weighted"})),
      field ("temperature", &S::temperature, "tau of eqs. 6 and 8", config::positive<float> ()),
      field ("scale_selection", &S::scale_selection, "best (per query the best scale) or mean",
             config::oneOf ({"best", "mean"})),
      field ("calibrated", &S::calibrated,
             "remove the scene's shared component of the embeddings first (not the paper's; doc/baselines.md)"),
  });
  return t;
}

merging::MergeParams
MergeConfig::toParams (bool use_affinity) const
{
  merging::MergeParams p;
  p.affinity_count = affinity_count;
  p.affinity_weight = affinity_weight;
  p.temperature = temperature;
  p.scaling = affinity_scaling == "weighted" ? merging::AffinityScaling::Weighted : merging::AffinityScaling::Paper;
  p.scale_selection = scale_selection == "mean" ? merging::ScaleSelection::Mean : merging::ScaleSelection::BestPerQuery;
  p.use_affinity = use_affinity;
  p.calibrated = calibrated;
  return p;
}

const config::Table<BaselineConfig>&
BaselineConfig::table ()
{
  using S = BaselineConfig;
  static const config::Table<S> t ({
      field ("temperature", &S::temperature, "tau of the relevancy"),
      field ("scale_selection", &S::scale_selection, "pointwise: best or mean", config::oneOf ({"best", "mean"})),
      field ("view_stride", &S::view_stride, "use every k-th view (render-project: frames / 20, fusion2d: 1)",
             ifSet (config::atLeast (1))),
      field ("resolution", &S::resolution, "render-project: rendering resolution (fraction)",
             config::Check<float> ([] (const float& r) { return r > 0.f && r <= 1.f ? "" : "must be in (0, 1]"; })),
      field ("crop", &S::crop, "render-project: LERF crop scale of the rendered features"),
      field ("depth_tol_abs", &S::depth_tol_abs, "visibility: |z - depth| < abs + rel * depth"),
      field ("depth_tol_rel", &S::depth_tol_rel, "visibility: |z - depth| < abs + rel * depth"),
      field ("scale_index", &S::scale_index, "fusion2d: which crop scale of the features is fused"),
      field ("superpoint_affinity", &S::superpoint_affinity, "fusion2d-superpoints: SPNeRF's affinity refinement"),
      field ("calibrated", &S::calibrated,
             "fusion2d-superpoints: remove the scene's shared component of the point features first"),
  });
  return t;
}

const config::Table<ClipConfig>&
ClipConfig::table ()
{
  using S = ClipConfig;
  static const config::Table<S> t ({
      field ("scales", &S::scales, "LERF crop scales (dense methods: 0 = the dense map itself)"),
      field ("min_ratio", &S::min_ratio, "smallest crop, fraction of the image height"),
      field ("max_ratio", &S::max_ratio, "largest crop, fraction of the image height"),
      field ("stride_ratio", &S::stride_ratio, "crop stride / crop size"),
      field ("batch", &S::batch, "pyramid: crops per CLIP forward"),
      field ("short_side", &S::short_side, "dense: keep-ratio resize of the short side"),
      field ("long_side", &S::long_side, "dense: cap of the long side"),
      field ("window", &S::window, "dense: sliding window (0 = one pass)"),
      field ("stride", &S::stride, "dense: window stride"),
      field ("pamr", &S::pamr, "dense: PAMR refinement"),
      field ("pamr_steps", &S::pamr_steps, "PAMR iterations"),
      field ("pamr_dilations", &S::pamr_dilations, "PAMR dilations"),
      field ("gaussian_std", &S::gaussian_std, "naclip: sigma of the Gaussian attention bias"),
      field ("pamr_stride", &S::pamr_stride, "with PAMR and scales 0: stored every pamr_stride pixels"),
      field ("pamr_chunk", &S::pamr_chunk, "with PAMR: channels refined at a time"),
  });
  return t;
}

const config::Table<RendersConfig>&
RendersConfig::table ()
{
  using S = RendersConfig;
  static const config::Table<S> t ({
      field ("query", &S::query, "class of renders/relevancy.png"),
      field ("clip_top", &S::clip_top, "fraction of the scene's height cut from the top of the 3D pictures"),
  });
  return t;
}

namespace
{
config::Check<int>
inRange (int lo, int hi)
{
  return [lo, hi] (const int& x) {
    return x >= lo && x <= hi ? std::string ()
                              : "must be in [" + std::to_string (lo) + ", " + std::to_string (hi) + "]";
  };
}

template <typename T>
config::Check<T>
between (T lo, T hi)
{
  return [lo, hi] (const T& x) {
    return x >= lo && x <= hi ? std::string () : "must be in [" + json (lo).dump () + ", " + json (hi).dump () + "]";
  };
}

const std::vector<std::string>&
featureNames ()
{
  static const std::vector<std::string> n = {"pyramid", "maskclip", "clearclip", "sclip",
                                             "naclip",  "dense",    "simulated"};
  return n;
}
} // namespace

const config::Table<RunOptions>&
RunOptions::table ()
{
  using S = RunOptions;
  using config::choiceField;
  static const config::Table<S> t ({
      field ("scene_dir", &S::scene_dir, "scene folder (the positional SCENE_DIR)"),
      choiceField<S> ("format", &S::format, "dataset format (doc/data_formats.md)",
                      {"replica", "scannet", "nerfstudio", "icl", "colmap", "synthetic"}),
      field ("scene", &S::scene, "scene inside a dataset root (Replica: room0, office3, ...)"),
      field ("out", &S::out, "output folder"),
      field ("classes", &S::classes, "class names, one per line (default: the scene's class_names.txt)"),
      field ("cloud", &S::cloud, "point cloud or mesh, .ply or .pcd (default: the scene's)"),
      field ("gt", &S::gt, "per-point ground-truth labels, one id per line, for evaluation"),
      field ("clip_weights", &S::clip_weights, "OpenCLIP weights, open_clip_model.safetensors (doc/clip.md)"),
      field ("clip_config", &S::clip_config, "OpenCLIP model config JSON (default: beside the weights)"),
      [] {
        config::Field<S> f = field (
            "features", &S::features,
            "image features: naclip (the default with --clip-weights: the best published training-free dense CLIP "
            "that fits the CPU budget), sclip, clearclip, maskclip (dense = maskclip), pyramid (LERF's crops, ~1148 "
            "forwards per 640x480 view), simulated (NOT CLIP; the demo's default); doc/clip.md",
            config::Check<std::string> ([] (const std::string& v) {
              const auto& n = featureNames ();
              return v.empty () || std::find (n.begin (), n.end (), v) != n.end () ? std::string ()
                                                                                   : config::oneOf (n) (v);
            }));
        f.choices = featureNames ();
        return f;
      }(),
      field ("feature_views", &S::feature_views,
             "features of K evenly spaced views only, which supervise the language field (0 = all; the RGB field "
             "still uses every view; doc/clip.md)",
             inRange (0, 1000000)),
      field ("feature_cache", &S::feature_cache, "CLIP feature cache folder (default OUT_DIR/cache/features)"),
      choiceField<S> ("method", &S::method,
                      "the rows of doc/baselines.md (spnerf, lerf-render-project, lerf-pointwise, fusion2d, "
                      "fusion2d-superpoints) and the readouts pointwise, render-project, pointwise-superpoints of the "
                      "SPNeRF field",
                      methodNames ()),
      choiceField<S> ("ablation", &S::ablation, "SPNeRF's Table 2", ablationNames ()),
      field ("config", &S::config, "run configuration JSON: the stage sections (doc/parameters.md)"),
      field ("resume", &S::resume, "continue an interrupted training from its checkpoint"),
      field ("force", &S::force, "recompute every stage"),
      field ("threads", &S::threads, "OpenMP threads (0 = all cores)", inRange (0, 1024)),
      field ("seed", &S::seed, "random seed (training, sampling, demo scene)"),
      field ("stride", &S::stride, "use every k-th frame", inRange (1, 100000)),
      field ("max_frames", &S::max_frames, "use at most this many frames (0 = all)", inRange (0, 1000000)),
      field ("max_memory", &S::max_memory, "refuse to run when the estimate exceeds this many MiB (0 = available RAM)",
             between (0.0, 1e9)),
      field ("checkpoint_every", &S::checkpoint_every, "training steps between checkpoints (0 = none)",
             inRange (0, 100000000)),
      field ("no_renders", &S::no_renders, "do not write renders/"),
      field ("holdout_every", &S::holdout_every,
             "hold out every K-th frame from every stage and report the radiance field's PSNR on them (0 = none)",
             inRange (0, 100000)),
      field ("estimate_memory", &S::estimate_memory,
             "write the run's memory estimate (JSON {\"memory_estimate_mib\": N, \"parts_mib\": {training, renders}}) "
             "to this file after the superpoints and the first frame's features, and stop (pcl_spnerf_batch slurm "
             "sizes tasks with it)"),
      field ("demo", &S::demo, "the built-in demo scene, generated into OUT_DIR/scene (--demo OUT_DIR)"),
      field ("scene_only", &S::scene_only, "with --demo: only write the demo scene (OUT_DIR/scene) and stop"),
  });
  return t;
}

const config::Table<DemoOptions>&
DemoOptions::table ()
{
  using S = DemoOptions;
  static const config::Table<S> t ({
      config::choiceField<S> ("layout", &S::layout, "demo scene layout", {"living_room", "office"}),
      field ("views", &S::views, "demo scene views", inRange (2, 2000)),
      field ("points", &S::points, "demo scene points", inRange (100, 10000000)),
      field ("depth_noise", &S::depth_noise,
             "demo scene depth noise: std at 1 m in metres, growing as depth^2 (0 = exact depth)", between (0.f, 1.f)),
      field ("depth_holes", &S::depth_holes, "demo scene: fraction of each view's depth pixels missing (blobs)",
             between (0.f, 0.99f)),
      field ("pose_jitter", &S::pose_jitter,
             "demo scene pose error handed to the pipeline: METRES,DEGREES (std per axis of position and rotation; "
             "images are rendered from the true poses)",
             config::Check<std::vector<float>> ([] (const std::vector<float>& v) {
               return v.size () == 2 && v[0] >= 0.f && v[0] <= 1.f && v[1] >= 0.f && v[1] <= 30.f
                          ? std::string ()
                          : std::string ("needs METRES in [0, 1] and DEGREES in [0, 30]");
             })),
  });
  return t;
}

simulation::SyntheticSceneConfig
DemoOptions::sceneConfig (std::uint64_t run_seed) const
{
  simulation::SyntheticSceneConfig c;
  c.seed = run_seed ? run_seed : c.seed;
  c.layout = layout;
  c.views = views;
  c.points = points;
  c.depth_noise = depth_noise;
  c.depth_holes = depth_holes;
  c.pose_jitter_translation = pose_jitter[0];
  c.pose_jitter_rotation = pose_jitter[1];
  return c;
}

namespace
{
/** "train": LanguageTrainerConfig's table (strict, with its sections), then its range checks;
  * the seed follows run.seed unless the file sets train.seed. */
config::Field<RunSpec>
trainField ()
{
  config::Field<RunSpec> f;
  f.name = "train";
  f.doc = "LanguageTrainerConfig";
  f.read = [] (RunSpec& s, const json& v, const config::Where& w, std::set<std::string>* given) {
    language::LanguageTrainerConfig::table ().read (s.train, v, w, given);
    try {
      s.train.validate ();
    }
    catch (const InputError& e) { // a value out of range
      w.fail (e.what ());
    }
    if (!s.isSet ("train.seed") && !(given && given->count ("train.seed")))
      s.train.seed = s.run.seed;
  };
  f.write = [] (const RunSpec& s) { return s.train.toJson (); };
  f.subkeys = [] { return language::LanguageTrainerConfig::table ().keys (); };
  return f;
}

config::Field<RunSpec>
simulatedField ()
{
  config::Field<RunSpec> f;
  f.name = "simulated";
  f.doc = "SimulatedFeatureParams";
  f.read = [] (RunSpec& s, const json& v, const config::Where& w, std::set<std::string>* given) {
    s.simulated = simulation::SimulatedFeatureParams::fromJson (v, s.run.seed + 1, w);
    if (given)
      for (const auto& kv : v.items ())
        given->insert (w.key (kv.key ()).path);
  };
  f.write = [] (const RunSpec& s) { return s.simulated.toJson (); };
  f.subkeys = [] { return simulation::SimulatedFeatureParams::table ().keys (); };
  return f;
}

const std::set<std::string> kCommandLineSections = {"run", "demo"};

/** a ∪ b, b winning (objects merged recursively). */
json
mergeJson (json a, const json& b)
{
  for (const auto& kv : b.items ())
    if (a.contains (kv.key ()) && a[kv.key ()].is_object () && kv.value ().is_object ())
      a[kv.key ()] = mergeJson (a[kv.key ()], kv.value ());
    else
      a[kv.key ()] = kv.value ();
  return a;
}

/** The demo's training schedule (pcl_spnerf/data/demo_preset.json, compiled in): sized to finish
  * in a few minutes on 2 cores; the config file and the sections given override it. */
const json&
demoPreset ()
{
  static const json j = json::parse (
#include "demo_preset.inc"
  );
  return j;
}

/** The stage sections of j (without run and demo). */
json
sectionsOf (const json& j)
{
  json out = json::object ();
  for (const auto& kv : j.items ())
    if (!kCommandLineSections.count (kv.key ()))
      out[kv.key ()] = kv.value ();
  return out;
}

/** Reads the stage sections alone (defaults of a fresh spec with this run), so that an error
  * names the layer it is in. */
void
checkSections (const RunSpec& base, const json& sections, const std::string& source)
{
  RunSpec scratch;
  scratch.run = base.run;
  scratch.train.seed = base.run.seed;
  RunSpec::table ().read (scratch, sections, config::Where{source, ""});
}

/** The key paths a JSON object sets, as the tables name them in RunSpec::given ("a.b",
  * "a.grids[1].c"). */
void
keyPaths (const json& j, const std::string& prefix, std::set<std::string>& out)
{
  if (j.is_object ())
    for (const auto& kv : j.items ())
      keyPaths (kv.value (), prefix.empty () ? kv.key () : prefix + "." + kv.key (), out);
  else if (j.is_array () && !j.empty () && j[0].is_object ())
    for (std::size_t i = 0; i < j.size (); ++i)
      keyPaths (j[i], prefix + "[" + std::to_string (i) + "]", out);
  else
    out.insert (prefix);
}
} // namespace

const config::Table<RunSpec>&
RunSpec::table ()
{
  using S = RunSpec;
  static const config::Table<S> t ({
      config::section ("run", &S::run, RunOptions::table (), "the command line"),
      config::section ("demo", &S::demo, DemoOptions::table (), "the demo scene"),
      config::section ("superpoints", &S::superpoints, SuperpointsConfig::table (), "SupervoxelGraphCut"),
      trainField (),
      config::section ("merge", &S::merge, MergeConfig::table (), "AffinityMerger"),
      config::section ("baseline", &S::baseline, BaselineConfig::table (), "the baselines"),
      simulatedField (),
      config::section ("clip", &S::clip, ClipConfig::table (), "the CLIP extractors"),
      config::section ("renders", &S::renders, RendersConfig::table (), "renders/"),
  });
  return t;
}

RunSpec
RunSpec::fromJson (const json& j_in, const std::string& source)
{
  const json j = j_in.is_null () ? json::object () : j_in;
  const config::Where w{source, ""};
  if (!j.is_object ())
    w.fail ("expected a JSON object");
  RunSpec s;
  // 1. The command line's sections.
  json cmd = json::object ();
  for (const char* k : {"run", "demo"})
    if (j.contains (k))
      cmd[k] = j[k];
  table ().read (s, cmd, w, &s.given);
  const RunOptions& r = s.run;
  auto fail = [&] (const std::string& key, const std::string& problem) { w.key (key).fail (problem); };

  // 2. The stage sections: the demo preset, the config file, the sections of j.
  json file = json::object ();
  if (!r.config.empty ()) {
    require (isRegularFile (r.config), r.config, "config file not found");
    try {
      file = json::parse (readFile (r.config, 1 << 24));
    }
    catch (const json::exception& e) {
      throw InputError (r.config, std::string ("not valid JSON: ") + e.what ());
    }
    require (file.is_object (), r.config, "expected a JSON object");
    for (const char* k : {"run", "demo"})
      if (file.contains (k))
        throw InputError (r.config, std::string (k) +
                                        ": the command-line sections are set by the command line (or a manifest's "
                                        "options), not in --config");
  }
  const json given_sections = sectionsOf (j);
  // Each layer checked over the ones below it, so an error names the layer it is in.
  json merged = json::object ();
  const std::pair<const json*, std::string> layers[] = {
      {r.demo ? &demoPreset () : nullptr, "pcl_spnerf/data/demo_preset.json"},
      {&file, r.config},
      {&given_sections, source}};
  for (const auto& layer : layers)
    if (layer.first) {
      merged = mergeJson (merged, *layer.first);
      checkSections (s, merged, layer.second);
    }
  s.config = merged;
  if (r.demo) { // the keys only the preset sets: the run's own settings, not the user's
    keyPaths (demoPreset (), "", s.preset);
    std::set<std::string> user;
    keyPaths (mergeJson (file, given_sections), "", user);
    for (const auto& k : user)
      s.preset.erase (k);
  }
  s.config_source = !r.config.empty () ? r.config : source;
  s.train = language::LanguageTrainerConfig::fromJson (json::object ());
  s.train.seed = r.seed;
  s.simulated = simulation::SimulatedFeatureParams::fromJson (json::object (), r.seed + 1, w.key ("simulated"));
  table ().read (s, s.config, config::Where{s.config_source, ""}, &s.given);

  // 3. The combination.
  const MethodSpec& m = method (r.method);
  checkAblation (m, parseAblation (r.ablation));
  if (r.demo) {
    if (!r.scene_dir.empty ())
      fail ("run.scene_dir", "the demo scene is generated into OUT_DIR/scene; do not also give SCENE_DIR");
    if (s.isSet ("run.format") && r.format != "synthetic")
      fail ("run.format", "the demo scene is in the synthetic format");
    if (!r.out.empty ())
      s.run.scene_dir = (std::filesystem::path (r.out) / "scene").string ();
    s.run.format = "synthetic";
  }
  else {
    for (const auto& f : DemoOptions::table ().fields ())
      if (s.isSet ("demo." + f.name))
        fail (
            "demo." + f.name, "(--" + [] (std::string n) {
              std::replace (n.begin (), n.end (), '_', '-');
              return n;
            }(f.name) + ") only applies to the demo scene (--demo)");
    if (r.scene_only)
      fail ("run.scene_only", "(--scene-only) needs --demo");
  }
  if (s.isSet ("superpoints.max_segment_size") && s.isSet ("superpoints.max_segment_fraction"))
    config::Where{s.config_source, "superpoints"}.fail (
        "give one of max_segment_size (points, every graph) and max_segment_fraction (point clouds), not both");
  const std::string features = s.effectiveFeatures ();
  if (features != "simulated")
    require (!r.clip_weights.empty (), "--clip-weights",
             "--features " + features +
                 " needs the OpenCLIP weights (open_clip_model.safetensors, see doc/clip.md); "
                 "--features simulated runs without them (simulation, not CLIP)");
  return s;
}

std::string
RunSpec::effectiveFeatures () const
{
  if (!run.features.empty ())
    return run.features;
  return run.demo && run.clip_weights.empty () ? "simulated" : clip::denseMethodName (clip::kDefaultDenseMethod);
}

std::vector<std::string>
RunSpec::warnings () const
{
  // Each rule: a key (or a section's keys) that is set, and why it does nothing in this run.
  std::vector<std::string> out;
  auto setBelow = [&] (const std::string& prefix) {
    std::vector<std::string> keys;
    for (const auto& k : given)
      if (k.rfind (prefix, 0) == 0 && !preset.count (k))
        keys.push_back (k);
    return keys;
  };
  auto unused = [&] (const std::string& prefix, const std::string& why) {
    for (const auto& k : setBelow (prefix))
      out.push_back (k + ": not used: " + why);
  };
  const std::string features = effectiveFeatures ();
  const MethodSpec& m = method (run.method);
  const TrainingRecipe& recipe = trainingRecipe (m.recipe);
  const Ablation ablation = parseAblation (run.ablation);
  const bool dense = features != "simulated" && features != "pyramid";

  // features
  if (features == "simulated") {
    unused ("clip.", "the features are simulated (--features simulated); clip.* sets the CLIP extractors");
    if (isSet ("run.feature_cache"))
      out.push_back ("run.feature_cache: not used: simulated features are not cached");
  }
  else {
    unused ("simulated.",
            "the features are CLIP's (--features " + features + "); simulated.* sets --features simulated");
    if (dense)
      unused ("clip.batch", "--features " + features +
                                " is a dense method (one forward per window); clip.batch is the pyramid's crops per "
                                "forward");
    if (features == "pyramid")
      for (const char* k : {"short_side", "long_side", "window", "stride", "pamr", "pamr_steps", "pamr_dilations",
                            "gaussian_std", "pamr_stride", "pamr_chunk"})
        unused (std::string ("clip.") + k,
                "--features pyramid encodes crops; clip." + std::string (k) + " sets the dense methods");
    if (dense && features != "naclip")
      unused ("clip.gaussian_std", "only naclip has the Gaussian attention bias");
    if (dense && !clip.pamr.value_or (false))
      for (const char* k : {"pamr_steps", "pamr_dilations", "pamr_stride", "pamr_chunk"})
        unused (std::string ("clip.") + k, "PAMR is off (clip.pamr)");
  }
  // the training
  if (!recipe.trains)
    unused ("train.", "--method " + m.name + " trains no field");
  else
    for (const auto& k : recipe.keys)
      if (k.forced && isSet ("train." + k.path) && !preset.count ("train." + k.path))
        out.push_back ("train." + k.path + ": not used: the " + recipe.name + " recipe of --method " + m.name +
                       " sets it (doc/baselines.md)");
  if (ablation.no_consistency && isSet ("train.use_consistency") && !preset.count ("train.use_consistency"))
    out.push_back ("train.use_consistency: not used: --ablation " + run.ablation + " turns the consistency loss off");
  // the readout: the merge.* / baseline.* keys the method's readout reads (methods ())
  std::set<std::string> reads (m.reads.begin (), m.reads.end ());
  const bool affinity = m.name == "spnerf" ? !ablation.no_affinity : baseline.superpoint_affinity;
  for (const std::string& k : setBelow ("merge.")) {
    if (!reads.count (k))
      out.push_back (k + ": not used: --method " + m.name + " does not read it" +
                     (m.name == "spnerf" ? "" : " (baseline.* sets its readout)"));
    else if (k.rfind ("merge.affinity_", 0) == 0 && !affinity)
      out.push_back (k + ": not used: " +
                     (m.name == "spnerf" ? "--ablation " + run.ablation + " merges without affinity"
                                         : std::string ("baseline.superpoint_affinity is off")));
    else if (k == "merge.affinity_weight" && merge.affinity_scaling == "paper")
      out.push_back (k + ": changes no label: under merge.affinity_scaling \"paper\" eq. 10 multiplies every "
                         "class alike (\"weighted\" makes it set how strongly affinity re-ranks)");
  }
  for (const std::string& k : setBelow ("baseline."))
    if (!reads.count (k))
      out.push_back (k + ": not used: --method " + m.name + " does not read it" +
                     (m.name == "spnerf" ? " (merge.* sets SPNeRF's merging)" : ""));
  if (run.no_renders)
    unused ("renders.", "--no-renders");
  return out;
}

json
RunSpec::toJson () const
{
  return table ().write (*this);
}

std::vector<std::string>
RunSpec::keys ()
{
  return table ().keys ();
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
