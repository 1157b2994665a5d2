// pcl_spnerf_train — trains the radiance field of a scene (the language field joins in
// pcl_spnerf_segment) and writes field.bin, held-out renders beside their ground truth and
// report.json.
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/field/trainer.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/common/progress.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

using namespace pcl::spnerf;
namespace fs = std::filesystem;

namespace
{
/** Ground truth (left) and render (right) side by side. */
io::ImageRGB8
sideBySide (const io::ImageRGB8& gt, const field::RenderedView& r)
{
  io::ImageRGB8 out (gt.width * 2, gt.height);
  for (int y = 0; y < gt.height; ++y)
    for (int x = 0; x < gt.width; ++x)
      for (int c = 0; c < 3; ++c) {
        out.at (x, y, c) = gt.at (x, y, c);
        const float v = r.rgb[(std::size_t (y) * r.width + x) * 3 + c];
        out.at (gt.width + x, y, c) = std::uint8_t (std::lround (std::clamp (v, 0.f, 1.f) * 255.f));
      }
  return out;
}
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_train", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    std::string scene_dir, format, out_dir, scene_name, cloud_path, config_path;
    long long steps = 2000;
    double max_seconds = 0;
    int holdout_every = 8, threads = 0;
    long long eval_every = 0;
    std::uint64_t seed = 0;
    bool resume = false;
    cli.description ("Trains the radiance field of a scene (hash grid + MLPs, volume rendering).");
    cli.add_option ("SCENE", scene_dir, "dataset folder")->required ();
    cli.add_option ("--format", format, "replica|icl|nerfstudio|scannet|colmap|synthetic")->required ();
    cli.add_option ("--out", out_dir, "output folder")->required ();
    cli.add_option ("--scene", scene_name, "scene inside a dataset root (Replica)");
    cli.add_option ("--cloud", cloud_path, "scene point cloud (default: the dataset's)");
    cli.add_option ("--config", config_path, "trainer JSON ({\"trainer\": {...}, \"radiance\": {...}})");
    cli.add_option ("--steps", steps, "training steps")->capture_default_str ()->check (CLI::Range (1LL, 10000000LL));
    cli.add_option ("--max-seconds", max_seconds,
                    "stop after this much training time (evaluations not counted; 0 = no limit)")
        ->capture_default_str ()
        ->check (CLI::NonNegativeNumber);
    cli.add_option ("--holdout-every", holdout_every, "hold out every K-th frame for evaluation")
        ->capture_default_str ()
        ->check (CLI::Range (2, 100000));
    cli.add_option ("--eval-every", eval_every,
                    "held-out PSNR every N steps, written to report.json's curve with the time to 25 and 30 dB "
                    "(0 = only at the end; evaluation time is not counted as training time)")
        ->capture_default_str ()
        ->check (CLI::NonNegativeNumber);
    cli.add_flag ("--resume", resume, "continue from OUT/checkpoint.bin");
    cli.add_option ("--seed", seed, "random seed")->capture_default_str ();
    cli.add_option ("--threads", threads, "OpenMP threads (0 = all)")->capture_default_str ();
    cli.parse (argc, argv);
    app::setThreads (threads);

    io::SceneLoadOptions lo;
    lo.scene = scene_name;
    const io::Scene s = io::loadScene (scene_dir, io::parseDatasetFormat (format), lo);
    language::LanguageTrainerConfig lc;
    if (!config_path.empty ()) {
      nlohmann::json j;
      try {
        j = nlohmann::json::parse (readFile (config_path, 1 << 24));
      }
      catch (const nlohmann::json::exception& e) {
        throw InputError (config_path, std::string ("invalid JSON: ") + e.what ());
      }
      lc = language::LanguageTrainerConfig::fromJson (j, config::Where{config_path, ""});
    }
    field::TrainerConfig tc = lc.trainer;
    tc.seed = seed;
    const io::PosedImageSet::HoldoutSplit split = s.images.splitHoldout (holdout_every, scene_dir);
    const io::PosedImageSet &train = split.train, &test = split.heldout;
    std::vector<Eigen::Vector3f> cloud;
    const std::string cp = s.geometryPath (cloud_path);
    if (!cp.empty ()) {
      io::PlyReadOptions ro;
      ro.read_faces = false;
      cloud = io::readPointCloud (cp, ro).positions;
    }
    const field::UnitCubeTransform tf = language::sceneTransform (cloud, s.images);

    fs::create_directories (out_dir);
    const std::string ckpt = (fs::path (out_dir) / "checkpoint.bin").string ();
    field::RadianceFieldTrainer trainer (train, tf, lc.radiance, tc);
    trainer.setCloud (cloud);
    if (resume && isRegularFile (ckpt))
      trainer.loadCheckpoint (ckpt);
    // Training time excludes the periodic evaluations (and the final one), so that the curve's
    // seconds and rays/s measure training alone.
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now ();
    const auto since = [] (Clock::time_point t) { return std::chrono::duration<double> (Clock::now () - t).count (); };
    double eval_seconds = 0;
    const auto trainSeconds = [&] { return since (t0) - eval_seconds; };
    std::int64_t rays = 0, samples = 0, samples_used = 0, win_rays = 0, win_samples = 0, win_used = 0;
    ProgressBar bar (std::cerr, "[train]", steps, isTerminal (2));
    nlohmann::json curve = nlohmann::json::array ();
    nlohmann::json to_psnr = {{"25", nullptr}, {"30", nullptr}};
    trainer.train (steps, 0.0, [&] (const field::TrainStats& st) {
      rays += tc.rays_per_batch;
      samples += st.samples;
      samples_used += st.samples_used;
      win_rays += tc.rays_per_batch;
      win_samples += st.samples;
      win_used += st.samples_used;
      {
        char info[128];
        std::snprintf (info, sizeof info, "loss %.5f  psnr %.2f dB  %.0f rays/s", st.loss, st.psnr,
                       double (rays) / std::max (trainSeconds (), 1e-9));
        bar.update (st.step, info);
      }
      if (st.step % 500 == 0)
        trainer.saveCheckpoint (ckpt);
      if (eval_every > 0 && st.step % eval_every == 0) {
        const auto e0 = Clock::now ();
        const double p = trainer.evaluatePsnr (test);
        eval_seconds += since (e0);
        const double ts = trainSeconds ();
        // Marched samples per ray and the fraction before early termination since the last point.
        curve.push_back (
            {{"step", st.step},
             {"seconds", ts},
             {"psnr_heldout", p},
             {"samples_per_ray", double (win_samples) / double (std::max<std::int64_t> (win_rays, 1))},
             {"samples_used_fraction", double (win_used) / double (std::max<std::int64_t> (win_samples, 1))},
             {"occupancy", st.occupancy}});
        win_rays = win_samples = win_used = 0;
        for (const char* level : {"25", "30"})
          if (to_psnr[level].is_null () && p >= std::stod (level))
            to_psnr[level] = ts;
        char line[128];
        std::snprintf (line, sizeof line, "[eval] step %lld: held-out PSNR %.2f dB after %.1f s of training",
                       static_cast<long long> (st.step), p, ts);
        bar.message (line);
      }
      return !(max_seconds > 0 && trainSeconds () >= max_seconds);
    });
    bar.finish ();
    const double seconds = trainSeconds ();
    trainer.saveCheckpoint (ckpt);
    trainer.field ().saveFile ((fs::path (out_dir) / "field.bin").string ());

    // Held-out PSNR and the side-by-side pictures from one render per view.
    std::vector<double> per_view;
    const fs::path renders = fs::path (out_dir) / "renders";
    fs::create_directories (renders);
    const double psnr = trainer.evaluatePsnr (
        test, &per_view, [&] (std::size_t k, const io::ImageRGB8& gt, const field::RenderedView& v) {
          io::writePNG ((renders / ("heldout_" + test.frame (k).name + ".png")).string (), sideBySide (gt, v));
        });
    nlohmann::json rep;
    rep["psnr_heldout"] = psnr;
    rep["psnr_heldout_per_view"] = per_view;
    rep["steps"] = trainer.stepCount ();
    rep["seconds"] = seconds;
    rep["rays_per_second"] = double (rays) / std::max (seconds, 1e-9);
    rep["samples_per_second"] = double (samples) / std::max (seconds, 1e-9);
    // Marched samples before early termination: the rest are evaluated but get no gradient.
    rep["samples_used_fraction"] = double (samples_used) / double (std::max<std::int64_t> (samples, 1));
    rep["eval_seconds"] = eval_seconds;
    if (eval_every > 0) {
      rep["curve"] = curve;
      rep["seconds_to_psnr"] = to_psnr;
    }
    rep["train_frames"] = train.size ();
    rep["heldout_frames"] = test.size ();
    rep["trainer"] = tc.toJson ();
    rep["peak_memory_mib"] = app::peakMemoryMiB ();
    writeTextFileAtomic ((fs::path (out_dir) / "report.json").string (), rep.dump (2) + "\n");
    std::printf ("held-out PSNR %.2f dB over %zu views after %lld steps (%.1f s, %.0f rays/s); outputs in %s\n", psnr,
                 test.size (), static_cast<long long> (trainer.stepCount ()), seconds,
                 double (rays) / std::max (seconds, 1e-9), out_dir.c_str ());
    return app::kExitOk;
  });
}
