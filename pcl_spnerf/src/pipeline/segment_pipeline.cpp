#include <pcl/spnerf/pipeline/segment_pipeline.h>

#include <pcl/point_types.h>
#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/resources.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/features/cached_extractor.h>
#include <pcl/spnerf/features/simulated_extractor.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/baselines.h>
#include "pipeline_internal.h"
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/pipeline/progress.h>
#include <pcl/spnerf/pipeline/text_embeddings.h>
#include <pcl/spnerf/superpoints/labels.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <map>
#include <ostream>
#include <sstream>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
namespace
{
const std::pair<Method, const char*> kMethods[] = {
    {Method::SPNeRF, "spnerf"},
    {Method::Pointwise, "pointwise"},
    {Method::RenderProject, "render-project"},
    {Method::Fusion2D, "fusion2d"},
    {Method::LerfRenderProject, "lerf-render-project"},
    {Method::LerfPointwise, "lerf-pointwise"},
    {Method::Fusion2DSuperpoints, "fusion2d-superpoints"}};
} // namespace

Method
parseMethod (const std::string& name)
{
  std::string all;
  for (const auto& m : kMethods) {
    if (name == m.second)
      return m.first;
    all += std::string (all.empty () ? "" : ", ") + m.second;
  }
  throw InputError ("--method", "unknown method \"" + name + "\" (" + all + ")");
}

std::string
methodName (Method m)
{
  for (const auto& e : kMethods)
    if (e.first == m)
      return e.second;
  return "?";
}

Recipe
trainingRecipe (Method m)
{
  switch (m) {
  case Method::SPNeRF:
  case Method::Pointwise:
  case Method::RenderProject: return Recipe::SPNeRF;
  case Method::LerfRenderProject:
  case Method::LerfPointwise: return Recipe::LERF;
  case Method::Fusion2D:
  case Method::Fusion2DSuperpoints: return Recipe::None;
  }
  return Recipe::None;
}

std::string
recipeName (Recipe r)
{
  return r == Recipe::SPNeRF ? "spnerf" : r == Recipe::LERF ? "lerf" : "none";
}

Ablation
parseAblation (const std::string& name)
{
  Ablation a;
  if (name == "none" || name.empty ())
    return a;
  if (name == "no-affinity")
    a.no_affinity = true;
  else if (name == "no-consistency")
    a.no_consistency = true;
  else if (name == "no-both")
    a.no_affinity = a.no_consistency = true;
  else
    throw InputError ("--ablation", "unknown ablation \"" + name + "\" (none, no-affinity, no-consistency, no-both)");
  return a;
}

void
checkAblation (Method m, const Ablation& a)
{
  if (!a.no_affinity && !a.no_consistency)
    return;
  const Recipe r = trainingRecipe (m);
  if (r == Recipe::LERF)
    throw InputError ("--ablation", ablationName (a) + " does not apply to --method " + methodName (m) +
                                        ": the LERF recipe has no consistency loss and no affinity step");
  if (r == Recipe::None)
    throw InputError ("--ablation", ablationName (a) + " does not apply to --method " + methodName (m) +
                                        " (no field is trained; the superpoint vote's affinity is the config key "
                                        "baseline.superpoint_affinity)");
  if (a.no_affinity && m != Method::SPNeRF)
    throw InputError ("--ablation", ablationName (a) + " does not apply to --method " + methodName (m) +
                                        ": it has no affinity step (no-consistency selects the field without L_c_batch)");
}

std::string
ablationName (const Ablation& a)
{
  if (a.no_affinity && a.no_consistency)
    return "no-both";
  if (a.no_affinity)
    return "no-affinity";
  if (a.no_consistency)
    return "no-consistency";
  return "none";
}

namespace
{
using Clock = std::chrono::steady_clock;
using PointT = pcl::PointXYZRGBNormal;
using Cloud = pcl::PointCloud<PointT>;
using json = nlohmann::json;

double
since (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

/** FNV-1a 64 of a string, hex. */
std::string
hashKey (const std::string& s)
{
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[20];
  std::snprintf (buf, sizeof buf, "%016llx", static_cast<unsigned long long> (h));
  return buf;
}

/** Path, size and modification time: a changed file changes every key that depends on it. */
std::string
fileIdentity (const std::string& path)
{
  if (path.empty ())
    return "";
  std::error_code ec;
  const auto size = fs::file_size (path, ec);
  const auto mtime = fs::last_write_time (path, ec).time_since_epoch ().count ();
  return fs::absolute (path).lexically_normal ().string () + ":" + std::to_string (ec ? 0 : size) + ":" +
         std::to_string (mtime);
}

/** The stage manifest: stage → {key, ...}; written atomically after each stage. */
class Manifest
{
public:
  explicit Manifest (std::string path) : path_ (std::move (path))
  {
    if (!isRegularFile (path_))
      return;
    try {
      j_ = json::parse (readFile (path_, 1 << 26));
      if (!j_.is_object ())
        j_ = json::object ();
    }
    catch (const std::exception&) {
      j_ = json::object (); // a damaged manifest only costs recomputation
    }
  }
  bool upToDate (const std::string& stage, const std::string& key, const std::vector<std::string>& files) const
  {
    if (!j_.contains (stage) || !j_[stage].is_object () || j_[stage].value ("key", "") != key)
      return false;
    for (const auto& f : files)
      if (!isRegularFile (f))
        return false;
    return true;
  }
  json& operator[] (const std::string& stage) { return j_[stage]; }
  const json& get (const std::string& stage) const { return j_.at (stage); }
  void erase (const std::string& stage) { j_.erase (stage); }
  void save () const { writeTextFileAtomic (path_, j_.dump (2) + "\n"); }

private:
  std::string path_;
  json j_ = json::object ();
};

/** Everything about the loaded scene the stages need. */
struct Inputs
{
  io::Scene scene;
  std::string cloud_path;
  io::PlyMesh cloud;
  std::vector<std::string> class_names;
  std::vector<int> gt; ///< per point, empty when there is no ground truth
  std::string gt_source;
  Cloud::Ptr pcl_cloud{new Cloud};
  PosedImageSet heldout; ///< --holdout-every: views no stage sees, for the radiance field's held-out PSNR
};

Inputs
loadInputs (const SegmentOptions& o, std::ostream& log)
{
  Inputs in;
  in.scene = io::loadScene (o.scene_dir, o.format, o.load);
  require (!in.scene.images.empty (), o.scene_dir, "the scene has no frames");
  in.cloud_path = in.scene.geometryPath (o.cloud_path);
  require (!in.cloud_path.empty (), o.scene_dir, "no point cloud or mesh found in the scene; pass --cloud");
  require (isRegularFile (in.cloud_path), in.cloud_path, "point cloud file not found");
  in.cloud = io::readPointCloud (in.cloud_path);
  require (in.cloud.size () >= 2, in.cloud_path, "the cloud has fewer than 2 points");
  const std::string classes = !o.classes_path.empty () ? o.classes_path : in.scene.class_names_path;
  require (!classes.empty (), o.scene_dir, "no class names: pass --classes names.txt (one name per line)");
  in.class_names = io::readClassNames (classes);
  require (!in.class_names.empty (), classes, "no class names in the file");

  // Ground truth: an explicit file, else the cloud's own labels, else the scene's label file.
  const int n = int (in.cloud.size ());
  if (!o.gt_path.empty ()) {
    in.gt = eval::readLabelFile (o.gt_path);
    in.gt_source = o.gt_path;
  }
  else if (!in.cloud.labels.empty ()) {
    in.gt.assign (in.cloud.labels.begin (), in.cloud.labels.end ());
    in.gt_source = in.cloud_path + " (label)";
  }
  else if (!in.scene.point_labels_path.empty () && fs::path (in.scene.point_labels_path).extension () == ".txt") {
    std::vector<int> g = eval::readLabelFile (in.scene.point_labels_path);
    if (int (g.size ()) == n) {
      in.gt = std::move (g);
      in.gt_source = in.scene.point_labels_path;
    }
    else
      log << "note: " << in.scene.point_labels_path << " has " << g.size () << " labels for " << n
          << " points; not evaluating\n";
  }
  if (!in.gt.empty ())
    require (int (in.gt.size ()) == n, in.gt_source,
             "has " + std::to_string (in.gt.size ()) + " labels for a cloud of " + std::to_string (n) + " points");

  in.pcl_cloud = io::toPointCloud<PointT> (in.cloud);
  return in;
}

/** Rough peak of the training stage: the images as the trainer keeps them (float RGB, float
  * depth only when a depth loss or depth-guided sampling uses it), the feature maps of every
  * frame, both fields with their Adam moments, the cloud, one step's batch buffers (rays x ~48
  * marched samples x ~3 KiB of forward context and backward temporaries per sample) and a
  * checkpoint's payload (one copy of the parameters and Adam moments). Matches the default
  * schedule (ICL-NUIM, demo scene) but errs ~25 % low on the demo's small one, whose peak hardly
  * depends on the batch: the per-ray term stands in for a fixed part not yet found
  * (doc/benchmarks.md). */
double
estimateMemoryMiB (const Inputs& in, std::size_t feature_bytes_per_frame, const language::LanguageTrainerConfig& tc)
{
  const auto& cam = in.scene.images.frame (0).camera;
  const double frames = double (in.scene.images.size ());
  const double pixels = double (cam.width) * double (cam.height);
  const bool keeps_depth =
      in.scene.images.hasDepth () && (tc.trainer.depth_weight > 0.f || tc.trainer.depth_guided);
  const double images = frames * pixels * (12.0 + (keeps_depth ? 4.0 : 0.0));
  const double features = frames * double (feature_bytes_per_frame);
  auto gridBytes = [] (const field::HashGridConfig& g) {
    double entries = 0;
    for (int l = 0; l < g.n_levels; ++l) {
      const double res = g.base_resolution * std::pow (g.growthFactor (), l) + 1;
      entries += std::min (res * res * res, std::ldexp (1.0, g.log2_hashmap_size));
    }
    return entries * g.n_features_per_level * 4.0 * 4.0; // params, grads, Adam m and v
  };
  double fields = gridBytes (tc.radiance.encoding);
  for (const auto& g : tc.language.grids)
    fields += gridBytes (g);
  const double cloud = double (in.cloud.size ()) * 64.0;
  const double batch = double (tc.trainer.rays_per_batch) * 48.0 * 3072.0;
  const double checkpoint = 0.75 * fields; // params, m, v (not the gradients)
  return (images + features + fields + cloud + batch + checkpoint) / (1024.0 * 1024.0) + 150.0; // + code, PCL
}

/** Memory of one frame's features: the size of their serialized form (grid and simulated
  * features serialize for the cache; 0 for a type that does not). */
std::size_t
featureBytes (const ImageFeatures& f)
{
  BinaryWriter w;
  return f.serialize (w) ? w.bytes ().size () : 0;
}

struct Features
{
  FeatureExtractor::ConstPtr extractor;
  TextEmbeddings text;
  bool simulated = false;
};

/** The training's memory estimate, from the size of the first frame's features (the training
  * stage's check and pcl_spnerf_segment --estimate-memory). */
double
trainingMemoryMiB (const Inputs& in, const Features& feats, const language::LanguageTrainerConfig& tc)
{
  return estimateMemoryMiB (in, featureBytes (*feats.extractor->extract (in.scene.images, 0)), tc);
}

/** Prints the estimated feature time of the scene from one measured 224 x 224 forward. */
void
printFeatureEstimate (const std::string& name, const clip::ClipModel& model, const FeatureExtractor& ex,
                      const Inputs& in, int feature_views, std::ostream& log)
{
  const auto* ce = dynamic_cast<const clip::ClipFeatureExtractor*> (&ex);
  if (!ce || in.scene.images.size () == 0)
    return;
  const int S = model.config ().vision.image_size;
  const std::vector<float> img (std::size_t (3) * S * S, 0.1f);
  const auto t0 = Clock::now ();
  model.encodeImage (img.data (), 1);
  const double fwd = since (t0);
  const PinholeCamera& cam = in.scene.images.frame (0).camera;
  const int n = ce->forwards (cam.width, cam.height);
  const std::size_t views = language::featureViews (in.scene.images.size (), feature_views).size ();
  const double total = fwd * n * double (views);
  const auto* dense = dynamic_cast<const clip::DenseClipFeatureExtractor*> (&ex);
  log << "[features] " << name << ": " << n << " ViT forwards per " << cam.width << "x" << cam.height
      << " view; one " << S << "x" << S << " forward measured " << std::fixed << std::setprecision (3) << fwd
      << std::defaultfloat << " s -> about "
      << ProgressBar::formatDuration (total) << " for " << views
      << (views < in.scene.images.size () ? " feature views of " + std::to_string (in.scene.images.size ()) : std::string (" views"))
      << " (cached frames cost nothing)"
      << (dense && dense->params ().dense.pamr ? "; plus PAMR, not in the estimate (doc/clip.md)" : "") << "\n";
}

Features
makeFeatures (const SegmentOptions& o, const Inputs& in, std::ostream& log)
{
  Features f;
  if (o.features == "simulated") {
    const SimulatedFeatureParams p =
        SimulatedFeatureParams::fromJson (o.config.value ("simulated", json::object ()), std::uint64_t (o.seed + 1));
    require (in.scene.images.hasLabels (), o.scene_dir,
             "--features simulated needs per-pixel label images (the demo scene has them)");
    auto sim_ex = std::make_shared<SimulatedFeatureExtractor> (in.class_names, p);
    f.text.model = "simulated:" + sim_ex->identity ();
    f.text.names = in.class_names;
    f.text.classes = sim_ex->textEmbeddings ();
    f.text.negative_names = canonicalNegatives ();
    f.text.negatives = sim_ex->negativeEmbeddings (int (canonicalNegatives ().size ()));
    f.extractor = sim_ex;
    f.simulated = true;
    return f;
  }
  std::string name = o.features;
  if (name == "dense") {
    name = "maskclip";
    log << "[features] --features dense is an alias of maskclip (MaskCLIP's value path with ClearCLIP's sliding "
           "windows; doc/clip.md)\n";
  }
  if (name == "pyramid" || name == "maskclip" || name == "clearclip" || name == "sclip" || name == "naclip") {
    require (!o.clip_weights.empty (), "--clip-weights",
             "--features " + o.features + " needs the OpenCLIP weights (open_clip_model.safetensors, see doc/clip.md); "
             "--features simulated runs without them (simulation, not CLIP)");
    auto model = std::make_shared<clip::ClipModel> (clip::ClipModel::load (o.clip_weights, o.clip_config));
    clip::ClipTokenizer tok;
    f.text.model = "clip:" + fileIdentity (o.clip_weights);
    f.text.names = in.class_names;
    f.text.classes = encodeTexts (*model, tok, in.class_names);
    f.text.negative_names = canonicalNegatives ();
    f.text.negatives = encodeTexts (*model, tok, canonicalNegatives ());
    const auto inner = makeClipExtractor (name, model,
                                          fs::path (o.clip_weights).filename ().string () + ":" +
                                              std::to_string (fileSize (o.clip_weights)),
                                          o.config.value ("clip", json::object ()));
    const std::string cache =
        !o.feature_cache.empty () ? o.feature_cache : (fs::path (o.out_dir) / "cache" / "features").string ();
    fs::create_directories (cache);
    const json train = o.config.value ("train", json::object ());
    const int fv = o.feature_views > 0 ? o.feature_views
                   : train.is_object () && train.contains ("feature_views") && train["feature_views"].is_number_integer ()
                       ? train["feature_views"].get<int> ()
                       : 0; // (validated with the training config)
    printFeatureEstimate (name, *model, *inner, in, fv, log);
    f.extractor = std::make_shared<CachedFeatureExtractor> (inner, cache);
    return f;
  }
  throw InputError ("--features", "unknown feature extractor \"" + o.features +
                                      "\" (pyramid, maskclip, clearclip, sclip, naclip, simulated; dense = maskclip)");
}

/** The demo / default training schedule with the user's "train" overrides on top. */
language::LanguageTrainerConfig
trainerConfig (const SegmentOptions& o, int dim)
{
  json j = o.config.value ("train", json::object ());
  language::LanguageTrainerConfig c = language::LanguageTrainerConfig::fromJson (j);
  if (!j.contains ("language") || !j["language"].contains ("out_dim"))
    c.language.out_dim = dim;
  require (c.language.out_dim == dim, "config train.language.out_dim",
           "must equal the feature dimension " + std::to_string (dim));
  if (!j.contains ("seed"))
    c.seed = o.seed;
  if (o.ablation.no_consistency)
    c.use_consistency = false;
  if (trainingRecipe (o.method) == Recipe::LERF) {
    // LERF's training (kerrj/lerf, doc/baselines.md): the radiance and language fields from
    // step 0, the language loss only. These keys define the recipe and are forced.
    c.language_start = 0;
    c.consistency_start = c.steps;
    c.use_consistency = false;
    c.consistency_weight = 0.f;
    c.density_weight = 0.f;
    // LERF's loss and language-field schedule, unless "train" sets them: Huber (delta 1.25)
    // weighted 0.1, the lr decaying x0.1 over the first 4000 of 30000 steps and then held.
    if (!j.contains ("language_loss"))
      c.language_loss.type = language::LanguageLossType::Huber;
    if (!j.contains ("language_weight"))
      c.language_loss.weight = 0.1f;
    if (!j.contains ("language_huber_delta"))
      c.language_loss.delta = 1.25f;
    if (!j.contains ("language_lr_decay_steps"))
      c.language_lr_decay_steps = std::max<std::int64_t> (1, (c.steps * 4000 + 15000) / 30000);
  }
  if (o.feature_views > 0)
    c.feature_views = o.feature_views;
  return c;
}

std::string
superpointParamsKey (const json& sp)
{
  return sp.dump ();
}

/** Runs or reloads the superpoints; per-point superpoint id (−1 for skipped points). */
std::vector<int>
superpointStage (const SegmentOptions& o, Inputs& in, Manifest& m, const std::string& out, std::string& key,
                 json& report, std::ostream& log)
{
  const auto t0 = Clock::now ();
  const json sp = o.config.value ("superpoints", json::object ());
  key = hashKey (fileIdentity (in.cloud_path) + "|" + superpointParamsKey (sp) + "|mesh=" +
                 std::to_string (in.cloud.hasFaces ()));
  const std::string cache = (fs::path (out) / "cache" / "superpoints.txt").string ();
  std::vector<int> labels;
  if (!o.force && m.upToDate ("superpoints", key, {cache})) {
    labels = eval::readLabelFile (cache);
    if (labels.size () == in.cloud.size ()) {
      log << "[superpoints] up to date (" << m.get ("superpoints").value ("count", 0) << " superpoints)\n";
      report["stages"]["superpoints"] = {{"seconds", since (t0)}, {"skipped", true}};
      return labels;
    }
  }
  SupervoxelGraphCut<PointT, PointT> cut;
  cut.setInputCloud (in.pcl_cloud);
  if (!in.cloud.normals.empty ())
    cut.setInputNormals (in.pcl_cloud);
  if (in.cloud.hasFaces ())
    cut.setPolygons (io::toPolygons (in.cloud));
  if (sp.contains ("k_threshold"))
    cut.setKThreshold (sp["k_threshold"].get<float> ());
  if (sp.contains ("min_segment_size"))
    cut.setMinSegmentSize (sp["min_segment_size"].get<int> ());
  if (sp.contains ("max_segment_size")) // 0 = no cap (the Segmentator); the granularity knob of doc/superpoints.md
    cut.setMaxSegmentSize (sp["max_segment_size"].get<int> ());
  std::vector<pcl::PointIndices> clusters;
  cut.segment (clusters);
  labels.assign (in.cloud.size (), -1);
  for (std::size_t s = 0; s < clusters.size (); ++s)
    for (int i : clusters[s].indices)
      labels[std::size_t (i)] = int (s);
  std::ostringstream os;
  for (int l : labels)
    os << l << "\n";
  fs::create_directories (fs::path (cache).parent_path ());
  writeTextFileAtomic (cache, os.str ());
  m["superpoints"] = {{"key", key}, {"count", clusters.size ()}};
  m.save ();
  log << "[superpoints] " << clusters.size () << " superpoints over " << in.cloud.size () << " points ("
      << (in.cloud.hasFaces () ? "mesh graph" : "k-NN graph") << ") in " << ProgressBar::formatDuration (since (t0)) << "\n";
  report["stages"]["superpoints"] = {{"seconds", since (t0)}, {"skipped", false}};
  return labels;
}

struct Trained
{
  LanguageField field;
  std::vector<float> query_scales;
  json curve = json::array ();
  std::string key;
};

Trained
trainStage (const SegmentOptions& o, const Inputs& in, const Features& feats, const std::vector<int>& sp_labels,
            const std::string& sp_key, Manifest& m, const std::string& out, json& report, std::ostream& log)
{
  const auto t0 = Clock::now ();
  const language::LanguageTrainerConfig tc = trainerConfig (o, feats.extractor->dim ());
  std::string frames;
  for (const auto& f : in.scene.images.frames ()) {
    frames += fileIdentity (f.rgb_path) + fileIdentity (f.label_path);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        frames += std::to_string (f.c2w.matrix () (r, c)) + ",";
  }
  Trained t;
  t.key = hashKey (sp_key + "|" + hashKey (frames) + "|" + feats.extractor->identity () + "|" + tc.toJson ().dump ());
  const std::string field_path = (fs::path (out) / OutputLayout::kField).string ();
  if (!o.force && m.upToDate ("train", t.key, {field_path})) {
    t.field = LanguageField::load (field_path);
    const json& e = m.get ("train");
    t.query_scales = e.value ("query_scales", std::vector<float>{});
    t.curve = e.value ("curve", json::array ());
    log << "[train] up to date (" << t.field.info ().steps << " steps)\n";
    report["stages"]["train"] = {{"seconds", since (t0)}, {"skipped", true}, {"steps", t.field.info ().steps}};
    if (e.contains ("heldout_psnr"))
      report["heldout_psnr"] = e["heldout_psnr"];
    report["train_config"] = tc.toJson (); // the key covers it: the reused field was trained with it
    return t;
  }

  // Memory check before the feature maps of every frame are loaded.
  const double estimate = trainingMemoryMiB (in, feats, tc);
  const double avail = availableMemoryMiB ();
  const double limit = o.max_memory_mib > 0 ? o.max_memory_mib : avail;
  report["memory_estimate_mib"] = estimate;
  if (limit > 0 && estimate > limit)
    throw InputError (o.scene_dir, "training needs about " + std::to_string (int (estimate)) + " MiB (" +
                                       std::to_string (in.scene.images.size ()) + " frames of features), more than " +
                                       (o.max_memory_mib > 0 ? "--max-memory " : "the available ") +
                                       std::to_string (int (limit)) + " MiB; use fewer frames (--stride / --max-frames)");

  log << "[train] " << in.scene.images.size () << " views, " << tc.steps << " steps, recipe "
      << recipeName (trainingRecipe (o.method));
  if (trainingRecipe (o.method) == Recipe::LERF)
    log << " (RGB + language from step 0, no consistency, no density)";
  else
    log << " (RGB to " << tc.language_start << ", + language to " << tc.consistency_start << ", then + consistency"
        << (tc.use_consistency ? "" : " [off: ablation]") << " and density)";
  log << "; features: " << feats.extractor->identity ()
      << (feats.simulated ? "  [SIMULATED, not CLIP]" : "") << "; memory estimate " << int (estimate) << " MiB\n";
  const auto tf0 = Clock::now ();
  language::LanguageTrainer trainer (in.scene.images, in.cloud.positions, sp_labels, feats.extractor, tc);
  const double feature_seconds = since (tf0);
  log << "[train] features of " << in.scene.images.size () << " views ready in "
      << ProgressBar::formatDuration (feature_seconds) << "\n";

  const std::string ckpt = (fs::path (out) / "cache" / "train_checkpoint.bin").string ();
  json curve = json::array ();
  if (o.resume && isRegularFile (ckpt)) {
    json entry;
    try {
      entry = m.get ("train_checkpoint");
    }
    catch (const std::exception&) {
    }
    if (entry.is_object () && entry.value ("key", "") == t.key) {
      trainer.loadCheckpoint (ckpt);
      curve = entry.value ("curve", json::array ());
      log << "[train] resumed from " << ckpt << " at step " << trainer.stepCount () << "\n";
    }
    else
      log << "[train] the checkpoint belongs to other inputs or settings; starting over\n";
  }
  else if (isRegularFile (ckpt) && !o.resume)
    log << "[train] a checkpoint exists; starting over (pass --resume to continue it)\n";

  ProgressBar bar (log, "[train]", tc.steps, isTerminal (2));
  const std::int64_t every = std::max<std::int64_t> (1, tc.steps / 200);
  double acc_rgb = 0, acc_psnr = 0, acc_lang = 0, acc_cons = 0, acc_sec = 0;
  std::int64_t acc_n = 0, acc_rays = 0;
  const std::int64_t start_step = trainer.stepCount ();
  // Step time per schedule stage (1 RGB, 2 + language, 3 + consistency/density), this run only.
  double stage_sec[3] = {0, 0, 0};
  std::int64_t stage_steps[3] = {0, 0, 0};
  trainer.train ([&] (const language::LanguageTrainStats& s) {
    if (s.stage >= 1 && s.stage <= 3) {
      stage_sec[s.stage - 1] += s.seconds;
      ++stage_steps[s.stage - 1];
    }
    acc_rgb += s.loss_rgb;
    acc_psnr += s.psnr;
    acc_lang += s.loss_language;
    acc_cons += s.loss_consistency;
    acc_sec += s.seconds;
    acc_rays += s.rays;
    ++acc_n;
    if (s.step % every == 0 || s.step == tc.steps) {
      curve.push_back ({{"step", s.step}, {"stage", s.stage}, {"loss_rgb", acc_rgb / acc_n}, {"psnr", acc_psnr / acc_n},
                        {"loss_language", acc_lang / acc_n}, {"loss_consistency", acc_cons / acc_n}});
      char info[160];
      std::snprintf (info, sizeof info, "stage %d  psnr %.1f  lang %.3f  cons %.4f  %.0fk rays/s", s.stage,
                     acc_psnr / acc_n, acc_lang / acc_n, acc_cons / acc_n, acc_rays / std::max (acc_sec, 1e-9) / 1000.0);
      bar.update (s.step, info);
      acc_rgb = acc_psnr = acc_lang = acc_cons = acc_sec = 0;
      acc_n = acc_rays = 0;
    }
    if (o.checkpoint_every > 0 && s.step % o.checkpoint_every == 0 && s.step < tc.steps) {
      trainer.saveCheckpoint (ckpt);
      m["train_checkpoint"] = {{"key", t.key}, {"step", s.step}, {"curve", curve}};
      m.save ();
    }
    return true;
  });
  bar.finish ();
  t.field = trainer.result ();
  t.query_scales = trainer.queryScales ();
  t.curve = curve;
  t.field.save (field_path);
  m["train"] = {{"key", t.key}, {"query_scales", t.query_scales}, {"curve", curve}, {"steps", tc.steps}};
  if (!in.heldout.empty ()) { // the radiance field on views no stage trained on
    const double psnr = trainer.radianceTrainer ().evaluatePsnr (in.heldout);
    m["train"]["heldout_psnr"] = psnr;
    report["heldout_psnr"] = psnr;
    log << "[train] held-out PSNR " << psnr << " dB over " << in.heldout.size () << " views\n";
  }
  m.erase ("train_checkpoint");
  m.save ();
  std::error_code ec;
  fs::remove (ckpt, ec);
  const double secs = since (t0);
  report["stages"]["train"] = {{"seconds", secs},
                               {"skipped", false},
                               {"feature_seconds", feature_seconds},
                               {"steps", tc.steps},
                               {"steps_this_run", tc.steps - start_step},
                               {"resumed_from", start_step}};
  json per_step = json::object ();
  const char* stage_names[3] = {"rgb", "language", "consistency_density"};
  for (int k = 0; k < 3; ++k)
    if (stage_steps[k] > 0)
      per_step[stage_names[k]] = {{"steps", stage_steps[k]}, {"seconds_per_step", stage_sec[k] / double (stage_steps[k])}};
  report["stages"]["train"]["per_stage"] = per_step;
  report["train_config"] = tc.toJson ();
  return t;
}

merging::MergeParams
mergeParams (const SegmentOptions& o, int& samples)
{
  const json mj = o.config.value ("merge", json::object ());
  merging::MergeParams p;
  samples = mj.value ("samples_per_superpoint", 32);
  p.affinity_count = mj.value ("affinity_count", p.affinity_count);
  p.affinity_weight = mj.value ("affinity_weight", p.affinity_weight);
  p.temperature = mj.value ("temperature", p.temperature);
  p.scaling = parseAffinityScaling (mj);
  const std::string sel = mj.value ("scale_selection", std::string ("best"));
  require (sel == "best" || sel == "mean", "config merge.scale_selection", "must be \"best\" or \"mean\"");
  p.scale_selection = sel == "mean" ? merging::ScaleSelection::Mean : merging::ScaleSelection::BestPerQuery;
  p.use_affinity = !o.ablation.no_affinity;
  require (samples >= 1 && p.affinity_count >= 1 && p.temperature > 0, "config merge",
           "samples_per_superpoint, affinity_count and temperature must be positive");
  return p;
}

/** Temporary files of atomic writes (".name.tmp.PID.N") left by a killed run; safe to delete
  * while holding the folder's lock. */
void
removeStaleTemporaries (const fs::path& dir, std::ostream& log)
{
  std::error_code ec;
  int removed = 0;
  for (auto it = fs::recursive_directory_iterator (dir, ec); !ec && it != fs::recursive_directory_iterator ();
       it.increment (ec)) {
    const std::string name = it->path ().filename ().string ();
    if (it->is_regular_file (ec) && name.size () > 1 && name[0] == '.' && name.find (".tmp.") != std::string::npos) {
      fs::remove (it->path (), ec);
      ++removed;
    }
  }
  if (removed)
    log << "[out] removed " << removed << " temporary file(s) of an interrupted run\n";
}

} // namespace

SegmentResult
runSegmentation (const SegmentOptions& o, std::ostream& log)
{
  require (!o.out_dir.empty (), "--out", "an output folder is required");
  if (o.features == "simulated") // a bad "simulated" object fails before anything is written
    SimulatedFeatureParams::fromJson (o.config.value ("simulated", json::object ()), std::uint64_t (o.seed + 1));
  const auto t_all = Clock::now ();
  DirectoryLock lock (o.out_dir);
  removeStaleTemporaries (o.out_dir, log);
  if (o.prepare)
    o.prepare ();
  fs::create_directories (fs::path (o.out_dir) / "cache");
  Manifest manifest ((fs::path (o.out_dir) / OutputLayout::kManifest).string ());
  json report;
  report["tool"] = "pcl_spnerf_segment";
  report["scene"] = o.scene_dir;
  report["format"] = io::toString (o.format);
  checkAblation (o.method, o.ablation);
  report["method"] = methodName (o.method);
  report["recipe"] = recipeName (trainingRecipe (o.method));
  report["ablation"] = ablationName (o.ablation);
  report["features"] = o.features;
  report["seed"] = o.seed;
  report["config"] = o.config;
  report["simulated"] = o.features == "simulated";
  report["demo"] = o.demo;
  if (!o.demo_scene.is_null ())
    report["demo_scene"] = o.demo_scene;

  auto t0 = Clock::now ();
  Inputs in = loadInputs (o, log);
  if (o.holdout_every > 0) { // as pcl_spnerf_train (PosedImageSet::splitHoldout)
    auto split = in.scene.images.splitHoldout (o.holdout_every, "--holdout-every");
    in.heldout = std::move (split.heldout);
    in.scene.images = std::move (split.train);
    report["heldout_views"] = in.heldout.size ();
  }
  report["stages"]["load"] = {{"seconds", since (t0)}};
  report["points"] = in.cloud.size ();
  report["frames"] = in.scene.images.size ();
  report["cloud"] = in.cloud_path;
  report["classes"] = in.class_names;
  log << "[load] " << in.scene.images.size () << " views " << in.scene.images.frame (0).camera.width << "x"
      << in.scene.images.frame (0).camera.height << ", " << in.cloud.size () << " points ("
      << fs::path (in.cloud_path).filename ().string () << "), " << in.class_names.size () << " classes"
      << (in.gt.empty () ? ", no ground truth" : ", ground truth from " + in.gt_source) << "\n";

  std::string sp_key;
  const std::vector<int> sp_labels = superpointStage (o, in, manifest, o.out_dir, sp_key, report, log);
  const std::vector<pcl::PointIndices> clusters = superpoints::labelsToClusters (sp_labels);
  report["superpoints"] = clusters.size ();

  t0 = Clock::now ();
  const Features feats = makeFeatures (o, in, log);
  feats.text.save ((fs::path (o.out_dir) / OutputLayout::kText).string ());
  report["stages"]["text"] = {{"seconds", since (t0)}};
  report["feature_identity"] = feats.extractor->identity ();
  if (feats.simulated) {
    const auto& sp = std::static_pointer_cast<const SimulatedFeatureExtractor> (feats.extractor)->params ();
    report["simulated_preset"] = sp.preset;
    report["simulated_params"] = sp.toJson ();
  }

  SegmentResult result;
  result.class_names = in.class_names;
  if (o.estimate_only) { // pcl_spnerf_segment --estimate-memory: the training's estimate, nothing trained
    report["memory_estimate_mib"] = trainingMemoryMiB (in, feats, trainerConfig (o, feats.extractor->dim ()));
    result.report = report;
    return result;
  }
  Trained trained;
  const bool needs_field = trainingRecipe (o.method) != Recipe::None;
  if (needs_field)
    trained = trainStage (o, in, feats, sp_labels, sp_key, manifest, o.out_dir, report, log);

  t0 = Clock::now ();
  Eigen::MatrixXf point_relevancy; // N × C where the method has it
  if (o.method == Method::SPNeRF) {
    int samples = 32;
    const merging::MergeParams mp = mergeParams (o, samples);
    AffinityMerger<PointT> merger;
    merger.setInputCloud (in.pcl_cloud);
    merger.setSuperpoints (clusters);
    merger.setEmbeddingFunction (trained.field.embedFunction ());
    merger.setSamplesPerSuperpoint (samples);
    merger.setScales (trained.query_scales);
    merger.setParams (mp);
    merger.setQueries (feats.text.classes);
    merger.setNegatives (feats.text.negatives);
    std::string scales;
    for (float s : trained.query_scales)
      scales += std::to_string (s) + ",";
    const std::string emb_key = hashKey (trained.key + "|" + std::to_string (samples) + "|" + scales);
    const std::string emb_path = (fs::path (o.out_dir) / OutputLayout::kEmbeddings).string ();
    bool emb_skipped = false;
    if (!o.force && manifest.upToDate ("embeddings", emb_key, {emb_path})) {
      merger.setEmbeddings (merging::SuperpointEmbeddings::load (emb_path));
      emb_skipped = true;
    }
    else {
      merger.computeEmbeddings ();
      merger.getEmbeddings ().save (emb_path);
      manifest["embeddings"] = {{"key", emb_key}};
      manifest.save ();
    }
    report["stages"]["embeddings"] = {{"seconds", since (t0)}, {"skipped", emb_skipped}};
    t0 = Clock::now ();
    merger.segment (result.labels);
    const Eigen::MatrixXf& scaled = merger.getScaledRelevancy ();
    point_relevancy = Eigen::MatrixXf::Zero (Eigen::Index (in.cloud.size ()), scaled.cols ());
    for (std::size_t i = 0; i < in.cloud.size (); ++i)
      if (sp_labels[i] >= 0 && sp_labels[i] < scaled.rows ())
        point_relevancy.row (Eigen::Index (i)) = scaled.row (sp_labels[i]);
    report["merge_params"] = {{"samples_per_superpoint", samples},
                              {"affinity", mp.use_affinity},
                              {"affinity_count", mp.affinity_count},
                              {"affinity_weight", mp.affinity_weight},
                              {"affinity_scaling", mp.scaling == merging::AffinityScaling::Weighted ? "weighted" : "paper"},
                              {"temperature", mp.temperature},
                              {"scale_selection", mp.scale_selection == merging::ScaleSelection::Mean ? "mean" : "best"},
                              {"query_scales", trained.query_scales}};
    if (mp.use_affinity && mp.scaling == merging::AffinityScaling::Paper && mp.affinity_weight != 1.f)
      log << "note: merge.affinity_weight multiplies every class alike in the paper's scaling and changes no label; "
             "merge.affinity_scaling \"weighted\" makes it set how strongly affinity re-ranks\n";
    log << "[merge] " << clusters.size () << " superpoints x " << in.class_names.size () << " classes ("
        << (mp.use_affinity ? "with" : "without") << " affinity) in " << ProgressBar::formatDuration (since (t0)) << "\n";
  }
  else {
    BaselineInputs bi{in.cloud.positions, in.scene.images, feats.extractor.get (), needs_field ? &trained.field : nullptr,
                      trained.query_scales, feats.text.classes, feats.text.negatives, o.config.value ("baseline", json::object ()),
                      &sp_labels, o.config.value ("merge", json::object ())};
    const BaselineOutput bo = runBaseline (o.method, bi, log);
    result.labels = bo.labels;
    point_relevancy = bo.relevancy;
    report["baseline_params"] = bo.params;
    log << "[" << methodName (o.method) << "] labels in " << ProgressBar::formatDuration (since (t0)) << "\n";
  }
  report["stages"]["merge"] = {{"seconds", since (t0)}};

  // Evaluation.
  json metrics_json;
  if (!in.gt.empty ()) {
    eval::ConfusionMatrix cm (int (in.class_names.size ()));
    std::vector<int> ignore = {-1};
    for (int g : in.gt)
      if ((g < 0 || g >= int (in.class_names.size ())) && std::find (ignore.begin (), ignore.end (), g) == ignore.end ())
        ignore.push_back (g);
    cm.setIgnoreLabels (ignore);
    // Points without a prediction (−1) count as wrong, as in OpenNeRF's protocol.
    const std::vector<int> pred = baselines::labelsForEvaluation (result.labels, in.gt, int (in.class_names.size ()),
                                                                  baselines::Unlabelled::AsWrong);
    cm.add (in.gt, pred, in.gt_source);
    const eval::Metrics met = eval::computeMetrics (cm, eval::Protocol::OpenNeRF);
    metrics_json = metricsToJson (met, in.class_names);
    metrics_json["confusion"] = confusionToJson (cm); // pooled over scenes by pcl_spnerf_batch report
    report["metrics"] = metrics_json;
    log << formatMetricsTable (met, in.class_names, o.features == "simulated");
  }

  t0 = Clock::now ();
  OutputContext ctx{o, in.cloud, in.class_names, in.gt, sp_labels, result.labels, feats.text, needs_field ? &trained.field : nullptr,
                    &in.scene.images, trained.curve, point_relevancy};
  writeOutputs (ctx, report, log);
  report["stages"]["outputs"] = {{"seconds", since (t0)}};
  report["seconds_total"] = since (t_all);
  report["peak_memory_mib"] = peakMemoryMiB ();
  writeReports (ctx, report);
  log << "done in " << ProgressBar::formatDuration (since (t_all)) << ", peak memory " << int (peakMemoryMiB ())
      << " MiB; outputs in " << o.out_dir << "\n";
  result.report = report;
  return result;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
