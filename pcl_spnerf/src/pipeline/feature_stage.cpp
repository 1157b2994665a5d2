// Stage 2: the image features (a CLIP extractor with its cache, or the simulated one) and the
// text embeddings of the classes; the training's memory estimate.
#include "pipeline_internal.h"
#include "stages.h"

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/text_encoder.h>
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/features/cached_extractor.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/common/progress.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

namespace
{
/** One step's batch buffers: 64 KiB per radiance ray (measured 32-40 KiB of peak per ray between
  * 1024 and 16384 rays on Replica room0 and the demo; the language rays add < 20 MiB up to 4096
  * of them; doc/benchmarks.md "Memory"). Freed after the training, reused by the pictures. */
double
batchBytes (const language::LanguageTrainerConfig& tc)
{
  return double (tc.trainer.rays_per_batch) * 64.0 * 1024.0;
}

/** The training's peak, by part: the images as the trainer keeps them (float RGB, float depth
  * only when a depth loss or depth-guided sampling uses it), the feature maps of every frame,
  * both fields with their gradients and Adam moments (16 bytes per parameter), a checkpoint's
  * payload (parameters and moments again, built in memory before it is written: +143 MiB on the
  * demo, +290 MiB on Replica, measured), the trained field handed out and field.bin's payload
  * (parameters twice), the cloud, one step's batch and the code. The frames' terms match the
  * measured slope (12.3 MiB per Replica frame, 2.4 MiB per demo view) to the MiB. */
double
trainingMemoryMiB (const Inputs& in, std::size_t feature_bytes_per_frame, const language::LanguageTrainerConfig& tc)
{
  const auto& cam = in.scene.images.frame (0).camera;
  const double frames = double (in.scene.images.size ());
  const double pixels = double (cam.width) * double (cam.height);
  const bool keeps_depth = in.scene.images.hasDepth () && (tc.trainer.depth_weight > 0.f || tc.trainer.depth_guided);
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
  const double checkpoint = 0.75 * fields; // params, m, v (not the gradients)
  const double result = 0.5 * fields;      // the trained field and its file's payload
  return (images + features + fields + checkpoint + result + cloud + batchBytes (tc)) / (1024.0 * 1024.0) +
         150.0; // + code, PCL
}

/** Memory of one frame's features: the size of their serialized form (grid and simulated
  * features serialize for the cache; 0 for a type that does not). */
std::size_t
featureBytes (const features::ImageFeatures& f)
{
  BinaryWriter w;
  return f.serialize (w) ? w.bytes ().size () : 0;
}

} // namespace

MemoryEstimate
runMemoryEstimate (const RunSpec& spec, const Inputs& in, const Features& feats,
                   const language::LanguageTrainerConfig& tc)
{
  MemoryEstimate e;
  e.training_mib = trainingMemoryMiB (in, featureBytes (*feats.extractor->extract (in.scene.images, 0)), tc);
  if (!spec.run.no_renders)
    e.renders_mib = rendersMemoryMiB (in.scene.images.frame (0).camera, in.cloud.size (), feats.extractor->dim (),
                                      trainingRecipe (method (spec.run.method).recipe).trains, batchBytes (tc));
  return e;
}

namespace
{
/** The CLIP extractor of a name ("pyramid", "maskclip", "clearclip", "sclip", "naclip"), parameters
  * from config "clip" (unset ones: the extractor's defaults). */
features::FeatureExtractor::ConstPtr
makeClipExtractor (const std::string& name, std::shared_ptr<const clip::ClipModel> model, const std::string& model_id,
                   const ClipConfig& c)
{
  if (name == "pyramid") {
    clip::PyramidExtractorParams p;
    setIf (p.scales, c.scales);
    setIf (p.min_ratio, c.min_ratio);
    setIf (p.max_ratio, c.max_ratio);
    setIf (p.stride_ratio, c.stride_ratio);
    setIf (p.batch, c.batch);
    return std::make_shared<clip::PyramidFeatureExtractor> (std::move (model), model_id, p);
  }
  if (name == "maskclip" || name == "clearclip" || name == "sclip" || name == "naclip") {
    // The training-free dense family: each original's procedure, PAMR off unless asked for
    // (doc/clip.md), LERF's crop scales pooled from the dense map.
    clip::DenseClipExtractorParams p =
        clip::DenseClipExtractorParams::defaults (clip::parseDenseMethod (name, "--features"));
    setIf (p.dense.short_side, c.short_side);
    setIf (p.dense.long_side, c.long_side);
    setIf (p.dense.window, c.window);
    setIf (p.dense.stride, c.stride);
    setIf (p.dense.pamr, c.pamr);
    setIf (p.dense.pamr_steps, c.pamr_steps);
    setIf (p.dense.pamr_dilations, c.pamr_dilations);
    setIf (p.dense.gaussian_std, c.gaussian_std);
    setIf (p.scales, c.scales);
    setIf (p.min_ratio, c.min_ratio);
    setIf (p.max_ratio, c.max_ratio);
    setIf (p.stride_ratio, c.stride_ratio);
    setIf (p.pamr_stride, c.pamr_stride);
    setIf (p.pamr_chunk, c.pamr_chunk);
    return std::make_shared<clip::DenseClipFeatureExtractor> (std::move (model), model_id, p);
  }
  throw InputError ("--features",
                    "unknown CLIP extractor \"" + name + "\" (pyramid, maskclip, clearclip, sclip, naclip)");
}

/** Prints the estimated feature time of the scene from one measured 224 x 224 forward. */
void
printFeatureEstimate (const std::string& name, const clip::ClipModel& model, const features::FeatureExtractor& ex,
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
  const io::PinholeCamera& cam = in.scene.images.frame (0).camera;
  const int n = ce->forwards (cam.width, cam.height);
  const std::size_t views = language::featureViews (in.scene.images.size (), feature_views).size ();
  const double total = fwd * n * double (views);
  const auto* dense = dynamic_cast<const clip::DenseClipFeatureExtractor*> (&ex);
  log << "[features] " << name << ": " << n << " ViT forwards per " << cam.width << "x" << cam.height << " view; one "
      << S << "x" << S << " forward measured " << std::fixed << std::setprecision (3) << fwd << std::defaultfloat
      << " s -> about " << ProgressBar::formatDuration (total) << " for " << views
      << (views < in.scene.images.size () ? " feature views of " + std::to_string (in.scene.images.size ())
                                          : std::string (" views"))
      << " (cached frames cost nothing)"
      << (dense && dense->params ().dense.pamr ? "; plus PAMR, not in the estimate (doc/clip.md)" : "") << "\n";
}

/** The CLIP feature cache folder of the run. */
std::string
featureCacheDir (const RunSpec& spec)
{
  const RunOptions& o = spec.run;
  return !o.feature_cache.empty () ? o.feature_cache : (fs::path (o.out) / "cache" / "features").string ();
}
} // namespace

Features
makeFeatures (const RunSpec& spec, const Inputs& in, std::ostream& log)
{
  const RunOptions& o = spec.run;
  const std::string features = spec.effectiveFeatures ();
  Features f;
  if (features == "simulated") {
    const simulation::SimulatedFeatureParams& p = spec.simulated;
    require (in.scene.images.hasLabels (), o.scene_dir,
             "--features simulated needs per-pixel label images (the demo scene has them)");
    auto sim_ex = std::make_shared<simulation::SimulatedFeatureExtractor> (in.class_names, p);
    f.text.model = "simulated:" + sim_ex->identity ();
    f.text.names = in.class_names;
    f.text.classes = sim_ex->textEmbeddings ();
    f.text.negative_names = merging::canonicalNegatives ();
    f.text.negatives = sim_ex->negativeEmbeddings (int (merging::canonicalNegatives ().size ()));
    f.extractor = sim_ex;
    f.simulated = true;
    return f;
  }
  std::string name = features;
  if (name == "dense") {
    name = "maskclip";
    log << "[features] --features dense is an alias of maskclip (MaskCLIP's value path with ClearCLIP's sliding "
           "windows; doc/clip.md)\n";
  }
  require (!o.clip_weights.empty (), "--clip-weights", "--features " + features + " needs the OpenCLIP weights");
  auto model = std::make_shared<clip::ClipModel> (clip::ClipModel::load (o.clip_weights, o.clip_config));
  clip::ClipTokenizer tok;
  f.text.model = "clip:" + fileIdentity (o.clip_weights);
  f.text.names = in.class_names;
  f.text.classes = clip::encodeTexts (*model, tok, in.class_names);
  f.text.negative_names = merging::canonicalNegatives ();
  f.text.negatives = clip::encodeTexts (*model, tok, merging::canonicalNegatives ());
  const auto inner = makeClipExtractor (
      name, model, fs::path (o.clip_weights).filename ().string () + ":" + std::to_string (fileSize (o.clip_weights)),
      spec.clip);
  const int fv = o.feature_views > 0 ? o.feature_views : spec.train.feature_views;
  printFeatureEstimate (name, *model, *inner, in, fv, log);
  f.extractor = std::make_shared<features::CachedFeatureExtractor> (inner, featureCacheDir (spec));
  return f;
}

Features
featureStage (Job& job, const Inputs& in)
{
  const StageTimer timer (job, "text");
  if (!job.spec.simulatedFeatures ())
    fs::create_directories (featureCacheDir (job.spec));
  Features feats = makeFeatures (job.spec, in, job.log);
  feats.text.save (job.path (RunFolder::kText));
  FeaturesReport r;
  r.name = job.spec.effectiveFeatures ();
  r.identity = feats.extractor->identity ();
  r.simulated = feats.simulated;
  if (feats.simulated) {
    const auto& sp = std::static_pointer_cast<const simulation::SimulatedFeatureExtractor> (feats.extractor)->params ();
    r.simulated_preset = sp.preset;
    r.simulated_params = sp.toJson ();
  }
  job.report.features = r;
  return feats;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
