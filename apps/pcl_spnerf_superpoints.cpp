/*
 * pcl_spnerf_superpoints — superpoints (ScanNet Segmentator graph cut) of a PLY mesh or cloud.
 *
 * Mesh mode (reference-exact) when the PLY has faces, unless --graph says otherwise;
 * point-cloud mode (kNN or radius graph, PCA normals) otherwise.
 *
 * Exit status: 0 ok; 1 runtime failure; 2 usage or bad input (nothing is written).
 */
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <nlohmann/json.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace
{
using namespace pcl::spnerf;
using Clock = std::chrono::steady_clock;

double
since (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

std::array<std::uint8_t, 3>
segmentColor (int label)
{
  if (label < 0)
    return {0, 0, 0};
  std::uint32_t h = static_cast<std::uint32_t> (label) * 2654435761u + 0x9e3779b9u;
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  return {static_cast<std::uint8_t> (55 + (h & 0xff) % 200), static_cast<std::uint8_t> (55 + ((h >> 8) & 0xff) % 200),
          static_cast<std::uint8_t> (55 + ((h >> 16) & 0xff) % 200)};
}

int
body (CLI::App& cli, int argc, char** argv)
{
  std::string input, out_labels, out_json, out_ply, graph_name = "auto", scene_id;
  double k_thresh = 0.01;
  float radius = 0.0f;
  int min_verts = 20, max_verts = 0, knn = 16, normal_k = 0, threads = 0;
  double max_fraction = superpoints::kDefaultMaxSegmentFraction;
  bool estimate_normals = false, stable_sort = false;
  cli.description ("Superpoints by ScanNet Segmentator's normal-based graph cut. Mesh mode "
                   "(bit-exact port) when the PLY has faces; point-cloud mode otherwise.");
  cli.add_option ("input", input, "input PLY (mesh or point cloud)")->required ();
  cli.add_option ("--k-thresh", k_thresh, "Felzenszwalb k (kThresh)")->capture_default_str ();
  cli.add_option ("--min-verts", min_verts, "minimum segment size (segMinVerts)")->capture_default_str ();
  cli.add_option ("--max-verts", max_verts,
                  "maximum segment size in points, mesh and point cloud (0 = none); replaces --max-fraction");
  cli.add_option ("--max-fraction", max_fraction,
                  "point-cloud graphs: maximum segment size as a fraction of the points (0 = none; the mesh "
                  "graph has no cap, as the Segmentator)")
      ->capture_default_str ();
  cli.add_option ("--graph", graph_name, "auto (mesh when the PLY has faces, else knn), mesh, knn or radius")
      ->capture_default_str ();
  cli.add_option ("--knn", knn, "neighbours per point (knn graph; cap for radius)")->capture_default_str ();
  cli.add_option ("--radius", radius, "radius of the radius graph (required for --graph radius)");
  cli.add_option ("--normal-k", normal_k, "neighbours for PCA normals (0 = the graph's)")->capture_default_str ();
  cli.add_flag ("--estimate-normals", estimate_normals,
                "point-cloud mode: estimate normals even when the PLY has them");
  cli.add_flag ("--stable-sort", stable_sort,
                "mesh mode: parallel stable sort instead of std::sort (same partition on "
                "tie-free meshes, not the reference's tie order)");
  cli.add_option ("--threads", threads, "OpenMP threads (0 = default)")->capture_default_str ();
  cli.add_option ("--out", out_labels, "labels: one integer per input vertex, in input order")->required ();
  cli.add_option ("--segs-json", out_json, "ScanNet-format segmentation JSON");
  cli.add_option ("--colored-ply", out_ply, "PLY with a random colour per superpoint");
  cli.add_option ("--scene-id", scene_id, "sceneId for --segs-json (default: input file stem)");
  cli.parse (argc, argv);

  require (std::isfinite (k_thresh) && k_thresh > 0.0, "--k-thresh", "must be a finite number > 0");
  require (min_verts >= 0, "--min-verts", "must be >= 0");
  require (max_verts >= 0, "--max-verts", "must be >= 0");
  require (max_fraction >= 0.0 && max_fraction <= 1.0, "--max-fraction", "must be in [0, 1]");
  require (!(cli.count ("--max-verts") && cli.count ("--max-fraction")), "--max-fraction",
           "give either --max-verts or --max-fraction");
  require (knn >= 1 && knn <= 1000, "--knn", "must be in [1, 1000]");
  require (normal_k >= 0 && normal_k <= 1000, "--normal-k", "must be in [0, 1000]");
  require (threads >= 0, "--threads", "must be >= 0");
  using GT = superpoints::GraphType;
  GT graph = GT::Auto;
  if (graph_name == "mesh")
    graph = GT::Mesh;
  else if (graph_name == "knn")
    graph = GT::KNN;
  else if (graph_name == "radius")
    graph = GT::Radius;
  else
    require (graph_name == "auto", "--graph", "must be auto, mesh, knn or radius (got '" + graph_name + "')");
  if (graph == GT::Radius)
    require (std::isfinite (radius) && radius > 0.0f, "--radius", "a radius > 0 is required with --graph radius");
  for (const std::string* o : {&out_labels, &out_json, &out_ply}) {
    if (o->empty ())
      continue;
    const std::filesystem::path parent = std::filesystem::path (*o).parent_path ();
    require (parent.empty () || isDirectory (parent.string ()), *o, "the output folder does not exist");
  }
  app::setThreads (threads);

  auto t0 = Clock::now ();
  io::PlyReadOptions ro;
  ro.read_faces = graph == GT::Auto || graph == GT::Mesh;
  io::PlyMesh mesh = io::readPly (input, ro);
  // The faces move into a shared array that the stage reads in place (setTriangles).
  const auto triangles =
      std::make_shared<const SupervoxelGraphCut<pcl::PointXYZ>::Triangles> (std::move (mesh.triangles));
  mesh.triangles.clear ();
  const double t_read = since (t0);
  require (!mesh.positions.empty (), input, "has no vertices");
  if (graph == GT::Auto)
    graph = !triangles->empty () ? GT::Mesh : GT::KNN;
  if (graph == GT::Mesh)
    require (!triangles->empty (), input, "has no faces; use --graph knn or --graph radius");

  SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setInputCloud (io::toPointCloud<pcl::PointXYZ> (mesh));
  sp.setGraph (graph);
  sp.setKThreshold (static_cast<float> (k_thresh));
  sp.setMinSegmentSize (min_verts);
  if (cli.count ("--max-verts"))
    sp.setMaxSegmentSize (max_verts);
  else
    sp.setMaxSegmentFraction (max_fraction);
  sp.setK (knn);
  sp.setRadius (radius);
  sp.setNormalK (normal_k);
  sp.setNumberOfThreads (threads);
  sp.setSortMode (stable_sort ? superpoints::SortMode::Stable : superpoints::SortMode::Exact);
  if (graph == GT::Mesh)
    sp.setTriangles (triangles);
  else if (!mesh.normals.empty () && !estimate_normals)
    sp.setInputNormals (io::toPointCloud<pcl::Normal> (mesh));
  std::vector<pcl::PointIndices> segments;
  t0 = Clock::now ();
  sp.segment (segments);
  const double t_segment = since (t0);
  const std::vector<int>& labels = sp.getLabels ();

  t0 = Clock::now ();
  // Integers through std::to_chars (no locale, no format parsing): the same text as "%d".
  const auto append_int = [] (std::string& out, int v, char sep) {
    char buf[16];
    char* end = std::to_chars (buf, buf + sizeof (buf), v).ptr;
    if (sep)
      *end++ = sep;
    out.append (buf, end);
  };
  std::string text;
  text.reserve (labels.size () * 5);
  for (int l : labels)
    append_int (text, l, '\n');
  // All outputs are prepared before any is committed.
  std::string json_text;
  if (!out_json.empty ()) {
    if (scene_id.empty ())
      scene_id = std::filesystem::path (input).stem ().string ();
    nlohmann::ordered_json j;
    j["params"] = {{"kThresh", k_thresh}, {"segMinVerts", min_verts}};
    j["sceneId"] = scene_id;
    // segIndices written directly (as nlohmann::json would: [1,2,...], no spaces), without a
    // json value per vertex.
    json_text = j.dump ();
    json_text.pop_back (); // the closing brace
    json_text.reserve (json_text.size () + text.size () + 32);
    json_text += ",\"segIndices\":[";
    for (std::size_t i = 0; i < labels.size (); ++i) {
      if (i)
        json_text += ',';
      append_int (json_text, labels[i], 0);
    }
    json_text += "]}";
  }
  writeTextFileAtomic (out_labels, text);
  if (!out_json.empty ())
    writeTextFileAtomic (out_json, json_text);
  if (!out_ply.empty ()) {
    io::PlyMesh colored;
    colored.positions = mesh.positions;
    colored.triangles = graph == GT::Mesh ? *triangles : std::vector<std::array<std::int32_t, 3>>{};
    colored.colors.resize (mesh.size ());
    colored.labels.assign (labels.begin (), labels.end ());
    for (std::size_t i = 0; i < mesh.size (); ++i)
      colored.colors[i] = segmentColor (labels[i]);
    io::writePly (out_ply, colored);
  }
  const double t_write = since (t0);

  const auto& pt = sp.getPhaseTimes ();
  const char* gname = graph == GT::Mesh ? "mesh" : graph == GT::KNN ? "knn" : "radius";
  std::printf ("%d segments (graph %s, %zu vertices, %zu faces, kThresh %g, segMinVerts %d)\n", sp.getSegmentCount (),
               gname, mesh.size (), triangles->size (), k_thresh, min_verts);
  if (sp.getInvalidPointCount () > 0)
    std::printf ("warning: %zu point(s) with NaN/Inf coordinates skipped (label -1)\n", sp.getInvalidPointCount ());
  std::printf ("time: read %.3f s, normals %.3f s, graph %.3f s, sort %.3f s, merge %.3f s "
               "(segment total %.3f s), write %.3f s; peak memory %.0f MiB\n",
               t_read, pt.normals, pt.graph, pt.sort, pt.merge, t_segment, t_write, app::peakMemoryMiB ());
  return app::kExitOk;
}
} // namespace

int
main (int argc, char** argv)
{
  return pcl::spnerf::app::run ("pcl_spnerf_superpoints", argc, argv, body);
}
