// pcl_spnerf_segment — the main job. Stage 1 (foundation): the built-in demo scene is
// generated, written in the Replica layout, loaded back through the Replica reader and
// summarised. Superpoints, features, training and merging join as those stages land.
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/io/synthetic_scene.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

using namespace pcl::spnerf;
namespace fs = std::filesystem;

namespace
{
double
seconds (std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
}

int
runDemo (const std::string& out_dir, const io::SyntheticSceneConfig& cfg)
{
  fs::create_directories (out_dir);
  const std::string scene_dir = (fs::path (out_dir) / "scene").string ();
  auto t0 = std::chrono::steady_clock::now ();
  std::printf ("[1/2] generating the demo scene (%d views %dx%d, %d points, seed %llu)...\n", cfg.views, cfg.width,
               cfg.height, cfg.points, static_cast<unsigned long long> (cfg.seed));
  std::fflush (stdout);
  const io::SyntheticScene scene = io::generateSyntheticScene (cfg);
  io::writeSyntheticScene (scene, scene_dir);
  const double t_gen = seconds (t0);
  std::printf ("      written to %s in %.1f s\n", scene_dir.c_str (), t_gen);

  t0 = std::chrono::steady_clock::now ();
  std::printf ("[2/2] loading it back through the Replica reader...\n");
  const io::Scene s = io::loadScene (scene_dir, io::DatasetFormat::Synthetic);
  const io::PlyMesh cloud = io::readPly (s.cloud_path);
  std::map<int, std::size_t> per_class;
  for (int l : cloud.labels)
    ++per_class[l];
  const auto names = io::readClassNames (s.class_names_path);
  const double reproj = io::depthReprojectionError (s.images, {{0, 1}, {10, 12}, {20, 23}, {40, 41}}, 4);
  std::printf ("      %zu frames %dx%d, fx %.1f, depth %s, label images %s\n", s.images.size (),
               s.images.frame (0).camera.width, s.images.frame (0).camera.height, s.images.frame (0).camera.fx,
               s.images.hasDepth () ? "yes" : "no", s.images.hasLabels () ? "yes" : "no");
  std::printf ("      cloud %zu points with normals, mesh %s, depth reprojection median %.5f m\n", cloud.size (),
               s.mesh_path.empty () ? "none" : fs::path (s.mesh_path).filename ().c_str (), reproj);
  std::printf ("      %-12s %8s\n", "class", "points");
  for (const auto& kv : per_class)
    std::printf ("      %-12s %8zu\n", kv.first >= 0 && std::size_t (kv.first) < names.size () ? names[kv.first].c_str () : "?",
                 kv.second);
  std::printf ("      contact sheet: %s\n", (fs::path (scene_dir) / "contact_sheet.png").c_str ());
  std::printf ("done in %.1f s (generation %.1f s, reload %.1f s); peak memory %.0f MiB\n", t_gen + seconds (t0), t_gen,
               seconds (t0), app::peakMemoryMiB ());
  return app::kExitOk;
}
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_segment", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    std::string demo_out;
    io::SyntheticSceneConfig cfg;
    int threads = 0;
    cli.description ("SPNeRF open-vocabulary segmentation of a scene.\n"
                     "This build runs the built-in demo scene (--demo OUT_DIR); the segmentation stages are "
                     "being added.");
    cli.add_option ("--demo", demo_out, "generate and process the built-in demo scene into OUT_DIR")->required ();
    cli.add_option ("--seed", cfg.seed, "random seed")->capture_default_str ();
    cli.add_option ("--views", cfg.views, "demo views")->capture_default_str ()->check (CLI::Range (2, 2000));
    cli.add_option ("--threads", threads, "OpenMP threads (0 = all cores)")->capture_default_str ();
    cli.parse (argc, argv);
    app::setThreads (threads);
    return runDemo (demo_out, cfg);
  });
}
