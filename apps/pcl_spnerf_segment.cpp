// pcl_spnerf_segment — the main job: a scene folder in, a labeled point cloud out
// (superpoints → features → training → merging → outputs; see doc/tutorial.md).
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/synthetic_scene.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>

using namespace pcl::spnerf;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace
{
/** The demo's training schedule: sized to finish in a few minutes on 2 cores. Anything in
  * --config overrides it. */
json
demoConfig ()
{
  return json::parse (R"({
    "train": {
      "steps": 800, "language_start": 160, "consistency_start": 480,
      "language_rays_per_batch": 512, "consistency_pairs": 512,
      "trainer": {"rays_per_batch": 1024, "depth_guided": true},
      "radiance": {"encoding": {"n_levels": 12, "log2_hashmap_size": 17}}
    }
  })");
}

/** The demo scene's parameters (the stamp of a generated scene; recorded in report.json). */
json
demoSceneJson (const io::SyntheticSceneConfig& cfg)
{
  return {{"seed", cfg.seed},
          {"width", cfg.width},
          {"height", cfg.height},
          {"views", cfg.views},
          {"points", cfg.points},
          {"layout", cfg.layout},
          {"name", cfg.name},
          {"depth_noise", cfg.depth_noise},
          {"depth_holes", cfg.depth_holes},
          {"pose_jitter_translation", cfg.pose_jitter_translation},
          {"pose_jitter_rotation", cfg.pose_jitter_rotation},
          {"version", 2}};
}

/** Generates the demo scene into dir unless the same scene is already there (regenerating
  * would change every file time and so invalidate the finished stages). */
void
ensureDemoScene (const std::string& dir, const io::SyntheticSceneConfig& cfg)
{
  const json key = demoSceneJson (cfg);
  const std::string stamp = (fs::path (dir) / "demo_scene.json").string ();
  if (isRegularFile (stamp)) {
    try {
      if (json::parse (readFile (stamp, 1 << 20)) == key) {
        std::cout << "[demo] scene up to date in " << dir << "\n";
        return;
      }
    }
    catch (const std::exception&) {
    }
  }
  std::cout << "[demo] generating the demo scene (" << cfg.layout << ", " << cfg.views << " views " << cfg.width << "x"
            << cfg.height << ", " << cfg.points << " points, seed " << cfg.seed << ") into " << dir << std::endl;
  io::writeSyntheticScene (io::generateSyntheticScene (cfg), dir);
  writeTextFileAtomic (stamp, key.dump (2) + "\n");
}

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
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_segment", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    pipeline::SegmentOptions o;
    std::string scene, format = "replica", demo_out, config_path, method = "spnerf", ablation = "none";
    io::SyntheticSceneConfig demo;
    int threads = 0;
    bool no_renders = false;
    cli.description ("SPNeRF open-vocabulary 3D segmentation: labels every point of a scene's cloud with one of the "
                     "given classes.\n"
                     "  pcl_spnerf_segment SCENE_DIR --format replica --classes names.txt --out OUT_DIR "
                     "--clip-weights open_clip_model.safetensors\n"
                     "  pcl_spnerf_segment --demo OUT_DIR   (built-in demo scene, simulated features)\n"
                     "Outputs in OUT_DIR: labels.txt, labeled.ply, superpoints.ply, field.bin, embeddings.bin, "
                     "report.json, report.md, renders/. Finished stages are skipped when their inputs did not change. "
                     "Exit: 0 ok, 1 runtime failure, 2 usage or bad input.");
    cli.add_option ("scene", scene, "scene folder")->check (CLI::ExistingDirectory);
    cli.add_option ("--format", format, "replica | scannet | nerfstudio | icl | colmap | synthetic")
        ->capture_default_str ()
        ->check (CLI::IsMember ({"replica", "scannet", "nerfstudio", "icl", "colmap", "synthetic"}));
    cli.add_option ("--classes", o.classes_path, "class names, one per line (default: the scene's class_names.txt)");
    cli.add_option ("--out", o.out_dir, "output folder");
    cli.add_option ("--cloud", o.cloud_path, "point cloud or mesh, .ply or .pcd (default: the scene's)");
    cli.add_option ("--gt", o.gt_path, "per-point ground-truth labels, one id per line, for evaluation");
    cli.add_option ("--clip-weights", o.clip_weights, "OpenCLIP weights, open_clip_model.safetensors (doc/clip.md)");
    cli.add_option ("--clip-config", o.clip_config, "OpenCLIP model config JSON (default: beside the weights)");
    cli.add_option ("--features", o.features,
                    "pyramid | maskclip | clearclip | sclip | naclip | simulated: image features (naclip, the default "
                    "with --clip-weights, is the best published training-free dense CLIP that fits the CPU budget; "
                    "pyramid = LERF's crops, ~1148 forwards per 640x480 view; dense = alias of maskclip; "
                    "simulated = NOT CLIP, the demo's default; doc/clip.md)")
        ->capture_default_str ()
        ->check (CLI::IsMember ({"pyramid", "maskclip", "clearclip", "sclip", "naclip", "dense", "simulated"}));
    cli.add_option ("--feature-views", o.feature_views,
                    "extract features of K evenly spaced views only and supervise the language field with them "
                    "(0 = all; the RGB field still uses every view; doc/clip.md: cost / quality)")
        ->capture_default_str ()
        ->check (CLI::Range (0, 1000000));
    cli.add_option ("--feature-cache", o.feature_cache, "CLIP feature cache folder (default OUT_DIR/cache/features)");
    cli.add_option ("--method", method,
                    "spnerf | lerf-render-project | lerf-pointwise | fusion2d | fusion2d-superpoints (the rows of "
                    "doc/baselines.md) | pointwise | render-project (readouts of the SPNeRF field, not LERF)")
        ->capture_default_str ()
        ->check (CLI::IsMember (pipeline::methodNames ()));
    cli.add_option ("--ablation", ablation, "none | no-affinity | no-consistency | no-both (SPNeRF's Table 2)")
        ->capture_default_str ()
        ->check (CLI::IsMember (pipeline::ablationNames ()));
    cli.add_option ("--config", config_path, "run configuration JSON (doc/parameters.md)");
    cli.add_flag ("--resume", o.resume, "continue an interrupted training from its checkpoint");
    cli.add_flag ("--force", o.force, "recompute every stage");
    cli.add_option ("--threads", threads, "OpenMP threads (0 = all cores)")
        ->capture_default_str ()
        ->check (CLI::Range (0, 1024));
    cli.add_option ("--seed", o.seed, "random seed (training, sampling, demo scene)")->capture_default_str ();
    cli.add_option ("--scene", o.load.scene, "scene inside a dataset root (Replica: room0, office3, ...)");
    cli.add_option ("--stride", o.load.stride, "use every k-th frame")
        ->capture_default_str ()
        ->check (CLI::Range (1, 100000));
    cli.add_option ("--max-frames", o.load.max_frames, "use at most this many frames (0 = all)")
        ->capture_default_str ()
        ->check (CLI::Range (0, 1000000));
    cli.add_option ("--max-memory", o.max_memory_mib,
                    "refuse to run when the estimate exceeds this many MiB (0 = available RAM)")
        ->capture_default_str ()
        ->check (CLI::Range (0.0, 1e9));
    cli.add_option ("--checkpoint-every", o.checkpoint_every, "training steps between checkpoints (0 = none)")
        ->capture_default_str ()
        ->check (CLI::Range (0, 100000000));
    cli.add_flag ("--no-renders", no_renders, "do not write renders/");
    cli.add_option ("--demo", demo_out, "generate the built-in demo scene into OUT_DIR/scene and process it");
    cli.add_option ("--layout", demo.layout, "demo scene layout: living_room | office")
        ->capture_default_str ()
        ->check (CLI::IsMember ({"living_room", "office"}));
    cli.add_option ("--views", demo.views, "demo scene views")->capture_default_str ()->check (CLI::Range (2, 2000));
    bool scene_only = false;
    cli.add_flag ("--scene-only", scene_only, "with --demo: only write the demo scene (OUT_DIR/scene) and stop");
    cli.add_option ("--points", demo.points, "demo scene points")
        ->capture_default_str ()
        ->check (CLI::Range (100, 10000000));
    std::string estimate_path;
    cli.add_option (
        "--estimate-memory", estimate_path,
        "write the training's memory estimate (JSON {\"memory_estimate_mib\": N}) to this file after the "
        "superpoints and the first frame's features, and stop (pcl_spnerf_batch slurm sizes tasks with it)");
    cli.add_option (
           "--holdout-every", o.holdout_every,
           "hold out every K-th frame from every stage and report the radiance field's PSNR on them (0 = none)")
        ->capture_default_str ()
        ->check (CLI::Range (0, 100000));
    bool list_options = false;
    cli.add_flag ("--list-options", list_options,
                  "print the long options as JSON (pcl_spnerf_batch checks manifests with it)")
        ->group ("");
    cli.add_option ("--depth-noise", demo.depth_noise,
                    "demo scene depth noise: std at 1 m in metres, growing as depth² (0 = exact depth)")
        ->capture_default_str ()
        ->check (CLI::Range (0.0, 1.0));
    cli.add_option ("--depth-holes", demo.depth_holes,
                    "demo scene: fraction of each view's depth pixels missing (blobs)")
        ->capture_default_str ()
        ->check (CLI::Range (0.0, 0.99));
    std::vector<float> pose_jitter;
    cli.add_option ("--pose-jitter", pose_jitter,
                    "demo scene pose error handed to the pipeline: METRES,DEGREES (std per axis of position and "
                    "rotation; images are rendered from the true poses)")
        ->delimiter (',')
        ->expected (2);
    cli.parse (argc, argv);
    if (list_options) {
      json list = json::array ();
      for (const CLI::Option* opt : cli.get_options ())
        for (const std::string& name : opt->get_lnames ())
          list.push_back ({{"name", name}, {"value", opt->get_items_expected_max () != 0}});
      std::cout << list.dump () << "\n";
      return app::kExitOk;
    }
    o.estimate_only = !estimate_path.empty ();
    app::setThreads (threads);
    o.renders = !no_renders;
    o.method = pipeline::method (method).name;
    o.ablation = pipeline::parseAblation (ablation);
    json user = json::object ();
    if (!config_path.empty ()) {
      try {
        user = json::parse (readFile (config_path, 1 << 24));
      }
      catch (const json::exception& e) {
        throw InputError (config_path, std::string ("not valid JSON: ") + e.what ());
      }
      if (!user.is_object ())
        throw InputError (config_path, "expected a JSON object");
    }

    if (!demo_out.empty ()) {
      if (!scene.empty () || !o.out_dir.empty ())
        throw CLI::ValidationError ("--demo", "takes the output folder itself; do not also give SCENE_DIR or --out");
      demo.seed = o.seed ? o.seed : demo.seed;
      if (pose_jitter.size () == 2) {
        if (!(pose_jitter[0] >= 0.f && pose_jitter[0] <= 1.f && pose_jitter[1] >= 0.f && pose_jitter[1] <= 30.f))
          throw CLI::ValidationError ("--pose-jitter", "needs METRES in [0, 1] and DEGREES in [0, 30]");
        demo.pose_jitter_translation = pose_jitter[0];
        demo.pose_jitter_rotation = pose_jitter[1];
      }
      o.demo_scene = demoSceneJson (demo);
      o.out_dir = demo_out;
      o.scene_dir = (fs::path (demo_out) / "scene").string ();
      o.format = io::DatasetFormat::Synthetic;
      if (cli.count ("--features") == 0 && o.clip_weights.empty ())
        o.features = "simulated"; // with --clip-weights: the default dense CLIP method
      o.demo = true;
      o.config = mergeJson (demoConfig (), user);
      if (scene_only) {
        DirectoryLock lock (demo_out);
        ensureDemoScene (o.scene_dir, demo);
        return app::kExitOk;
      }
      const std::string scene_dir = o.scene_dir;
      o.prepare = [scene_dir, demo] { ensureDemoScene (scene_dir, demo); };
    }
    else {
      if (scene.empty ())
        throw CLI::ValidationError ("scene", "give SCENE_DIR (or --demo OUT_DIR)");
      if (scene_only)
        throw CLI::ValidationError ("--scene-only", "needs --demo");
      for (const char* flag : {"--depth-noise", "--depth-holes", "--pose-jitter"})
        if (cli.count (flag))
          throw CLI::ValidationError (flag, "only applies to the demo scene (--demo)");
      if (o.out_dir.empty ())
        throw CLI::ValidationError ("--out", "is required");
      o.scene_dir = scene;
      o.format = io::parseDatasetFormat (format);
      o.config = user;
    }
    o.config_source = config_path.empty () ? "config" : config_path;
    const pipeline::SegmentResult r = pipeline::runSegmentation (o, std::cout);
    if (o.estimate_only) {
      writeTextFileAtomic (estimate_path, json ({{"memory_estimate_mib", r.report.at ("memory_estimate_mib")},
                                                 {"frames", r.report.at ("frames")},
                                                 {"points", r.report.at ("points")}})
                                                  .dump (2) +
                                              "\n");
      std::cout << "memory estimate: " << r.report.at ("memory_estimate_mib").get<double> () << " MiB -> "
                << estimate_path << "\n";
    }
    return app::kExitOk;
  });
}
