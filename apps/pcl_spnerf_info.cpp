// pcl_spnerf_info — inspect a dataset before a long run.
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/ply.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>

using namespace pcl::spnerf;

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_info", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    std::string scene_dir, format, scene, json_out, cloud;
    int pairs = 4;
    cli.description ("Prints what pcl_spnerf sees in a dataset: frames, image size, intrinsics, first pose, "
                     "depth, scene cloud, and the depth-reprojection error between frame pairs.");
    cli.add_option ("SCENE_DIR", scene_dir, "dataset folder (or transforms.json for nerfstudio)")->required ();
    cli.add_option ("--format", format, "replica|icl|nerfstudio|scannet|colmap|synthetic")->required ();
    cli.add_option ("--scene", scene, "scene name inside a dataset root (Replica)");
    cli.add_option ("--cloud", cloud, "scene point cloud / mesh PLY (default: the dataset's own)");
    cli.add_option ("--pairs", pairs, "frame pairs for the depth-reprojection check")
        ->capture_default_str ()
        ->check (CLI::Range (0, 100));
    cli.add_option ("--json", json_out, "also write the summary as JSON");
    cli.parse (argc, argv);

    io::SceneLoadOptions o;
    o.scene = scene;
    const io::Scene s = io::loadScene (scene_dir, io::parseDatasetFormat (format), o);
    const io::Frame& f0 = s.images.frame (0);
    const std::string cloud_path = s.geometryPath (cloud);
    long long points = -1;
    if (!cloud_path.empty ()) {
      io::PlyReadOptions ro;
      ro.read_faces = false;
      points = static_cast<long long> (io::readPly (cloud_path, ro).size ());
    }
    else if (!s.sparse_points.empty ())
      points = static_cast<long long> (s.sparse_points.size ());

    double reproj = std::nan ("");
    const bool has_depth = s.images.hasDepth ();
    if (has_depth && s.images.size () > 1 && pairs > 0) {
      // Pairs spread over the sequence, a few frames apart so that they overlap.
      const std::size_t n = s.images.size ();
      const std::size_t gap = std::max<std::size_t> (1, std::min<std::size_t> (5, n / 10));
      std::vector<std::pair<std::size_t, std::size_t>> pr;
      for (int k = 0; k < pairs; ++k) {
        const std::size_t i = (n - 1 - gap) * std::size_t (k) / std::size_t (std::max (1, pairs - 1));
        pr.emplace_back (i, std::min (n - 1, i + gap));
      }
      reproj = io::depthReprojectionError (s.images, pr, 4);
    }

    std::printf ("scene        %s (%s)\n", s.name.c_str (), io::toString (s.format).c_str ());
    std::printf ("frames       %zu\n", s.images.size ());
    std::printf ("image size   %d x %d\n", f0.camera.width, f0.camera.height);
    std::printf ("intrinsics   fx %.4f  fy %.4f  cx %.4f  cy %.4f  (frame 0, OpenCV pixel centres)\n", f0.camera.fx,
                 f0.camera.fy, f0.camera.cx, f0.camera.cy);
    std::printf ("first pose   camera-to-world, OpenCV axes (x right, y down, z forward)\n");
    for (int r = 0; r < 4; ++r)
      std::printf ("             % .6f % .6f % .6f % .6f\n", f0.c2w (r, 0), f0.c2w (r, 1), f0.c2w (r, 2),
                   f0.c2w (r, 3));
    std::printf ("depth        %s\n", has_depth ? "yes" : "no");
    std::printf ("labels       %s\n", s.images.hasLabels () ? "per-pixel label images" : "no label images");
    if (points >= 0)
      std::printf ("points       %lld  (%s)\n", points, cloud_path.empty () ? "COLMAP points3D" : cloud_path.c_str ());
    else
      std::printf ("points       none (no scene cloud or mesh found)\n");
    if (std::isfinite (reproj))
      std::printf ("depth check  median reprojection error %.5f m over %d frame pairs\n", reproj, pairs);
    for (const auto& w : s.warnings)
      std::printf ("warning      %s\n", w.c_str ());

    if (!json_out.empty ()) {
      nlohmann::json j;
      j["scene"] = s.name;
      j["format"] = io::toString (s.format);
      j["frames"] = s.images.size ();
      j["width"] = f0.camera.width;
      j["height"] = f0.camera.height;
      j["fx"] = f0.camera.fx;
      j["fy"] = f0.camera.fy;
      j["cx"] = f0.camera.cx;
      j["cy"] = f0.camera.cy;
      std::vector<double> pose;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
          pose.push_back (f0.c2w (r, c));
      j["first_pose"] = pose;
      j["has_depth"] = has_depth;
      j["points"] = points >= 0 ? nlohmann::json (points) : nlohmann::json (nullptr);
      j["depth_reprojection_median_m"] = std::isfinite (reproj) ? nlohmann::json (reproj) : nlohmann::json (nullptr);
      j["warnings"] = s.warnings;
      writeTextFileAtomic (json_out, j.dump (2) + "\n");
    }
    return app::kExitOk;
  });
}
