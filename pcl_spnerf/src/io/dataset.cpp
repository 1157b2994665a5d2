#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>

#include "dataset_util.h"
#include "../common/json_number.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace io
{
namespace fs = std::filesystem;

DatasetFormat
parseDatasetFormat (const std::string& name)
{
  std::string n = name;
  std::transform (n.begin (), n.end (), n.begin (), [] (unsigned char c) { return char (std::tolower (c)); });
  if (n == "replica")
    return DatasetFormat::Replica;
  if (n == "icl" || n == "icl-nuim" || n == "open3d")
    return DatasetFormat::ICL;
  if (n == "nerfstudio" || n == "instant-ngp" || n == "transforms")
    return DatasetFormat::Nerfstudio;
  if (n == "scannet")
    return DatasetFormat::ScanNet;
  if (n == "colmap")
    return DatasetFormat::Colmap;
  if (n == "synthetic" || n == "demo")
    return DatasetFormat::Synthetic;
  throw InputError ("--format", "unknown dataset format '" + name +
                                    "' (expected replica, icl, nerfstudio, scannet, colmap or synthetic)");
}

std::string
toString (DatasetFormat f)
{
  switch (f) {
    case DatasetFormat::Replica:
      return "replica";
    case DatasetFormat::ICL:
      return "icl";
    case DatasetFormat::Nerfstudio:
      return "nerfstudio";
    case DatasetFormat::ScanNet:
      return "scannet";
    case DatasetFormat::Colmap:
      return "colmap";
    case DatasetFormat::Synthetic:
      return "synthetic";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------
// Parsers
// ---------------------------------------------------------------------------------------
namespace
{
/** Splits text into lines, dropping trailing CR. */
std::vector<std::string>
splitLines (const std::string& text)
{
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size ()) {
    std::size_t end = text.find ('\n', start);
    if (end == std::string::npos)
      end = text.size ();
    std::string l = text.substr (start, end - start);
    if (!l.empty () && l.back () == '\r')
      l.pop_back ();
    lines.push_back (std::move (l));
    if (end == text.size ())
      break;
    start = end + 1;
  }
  while (!lines.empty () && lines.back ().find_first_not_of (" \t") == std::string::npos)
    lines.pop_back ();
  return lines;
}

/** Parses all whitespace-separated numbers of a line; throws on a non-number. */
std::vector<double>
parseNumbers (const std::string& line, const std::string& name, std::size_t lineno)
{
  std::vector<double> v;
  const char* p = line.c_str ();
  while (*p) {
    while (*p == ' ' || *p == '\t' || *p == ',')
      ++p;
    if (!*p)
      break;
    char* e = nullptr;
    const double x = std::strtod (p, &e);
    if (e == p)
      throw InputError (name,
                        "line " + std::to_string (lineno) + ": not a number: '" + std::string (p).substr (0, 20) + "'");
    v.push_back (x);
    p = e;
  }
  return v;
}

Pose
poseFromRowMajor (const double* v)
{
  Pose T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      T (r, c) = float (v[4 * r + c]);
  return T;
}

std::string
frameName (const std::string& file, std::size_t i)
{
  return file + " (frame " + std::to_string (i) + ")";
}
} // namespace

std::vector<Pose>
parseReplicaTrajectory (const std::string& text, const std::string& name)
{
  std::vector<Pose> poses;
  const auto lines = splitLines (text);
  for (std::size_t i = 0; i < lines.size (); ++i) {
    const auto v = parseNumbers (lines[i], name, i + 1);
    if (v.size () != 16)
      throw InputError (name, "line " + std::to_string (i + 1) +
                                  ": expected 16 numbers (a 4x4 "
                                  "camera-to-world matrix, row-major), found " +
                                  std::to_string (v.size ()));
    poses.push_back (poseFromRowMajor (v.data ()));
    validatePose (poses.back (), frameName (name, i));
  }
  if (poses.empty ())
    throw InputError (name, "trajectory is empty");
  return poses;
}

std::vector<Pose>
parseTrajectoryLog (const std::string& text, const std::string& name)
{
  const auto lines = splitLines (text);
  std::vector<Pose> poses;
  std::size_t i = 0;
  while (i < lines.size ()) {
    if (lines[i].find_first_not_of (" \t") == std::string::npos) {
      ++i;
      continue;
    }
    const auto head = parseNumbers (lines[i], name, i + 1);
    if (head.size () != 3)
      throw InputError (name, "line " + std::to_string (i + 1) +
                                  ": expected a header of 3 integers "
                                  "('id id id+1'), found " +
                                  std::to_string (head.size ()) + " numbers");
    if (i + 4 >= lines.size ())
      throw InputError (name,
                        "truncated: the entry at line " + std::to_string (i + 1) + " has fewer than 4 matrix rows");
    double m[16];
    for (int r = 0; r < 4; ++r) {
      const auto row = parseNumbers (lines[i + 1 + r], name, i + 2 + r);
      if (row.size () != 4)
        throw InputError (name, "line " + std::to_string (i + 2 + r) + ": expected 4 numbers, found " +
                                    std::to_string (row.size ()));
      std::copy (row.begin (), row.end (), m + 4 * r);
    }
    poses.push_back (poseFromRowMajor (m));
    validatePose (poses.back (), frameName (name, poses.size () - 1));
    i += 5;
  }
  if (poses.empty ())
    throw InputError (name, "trajectory is empty");
  return poses;
}

Eigen::Matrix4f
parseMatrix4 (const std::string& text, const std::string& name)
{
  std::vector<double> v;
  const auto lines = splitLines (text);
  for (std::size_t i = 0; i < lines.size (); ++i) {
    const auto row = parseNumbers (lines[i], name, i + 1);
    v.insert (v.end (), row.begin (), row.end ());
  }
  if (v.size () != 16)
    throw InputError (name, "expected a 4x4 matrix (16 numbers), found " + std::to_string (v.size ()));
  return poseFromRowMajor (v.data ());
}

ClassNameList
parseClassNames (const std::string& text, const std::string& /*name*/)
{
  const auto blank = [] (char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  const auto trim = [&] (std::string l) {
    std::size_t b = 0, e = l.size ();
    while (b < e && blank (l[b]))
      ++b;
    while (e > b && blank (l[e - 1]))
      --e;
    return l.substr (b, e - b);
  };
  const auto parseId = [] (const std::string& t, int& v) {
    if (t.empty ())
      return false;
    const char* b = t.data () + (t[0] == '+' ? 1 : 0);
    const char* e = t.data () + t.size ();
    const auto r = std::from_chars (b, e, v);
    return b != e && r.ec == std::errc () && r.ptr == e;
  };
  ClassNameList out;
  std::vector<std::string> raw;
  {
    std::size_t start = 0;
    while (start < text.size ()) {
      std::size_t end = text.find ('\n', start);
      if (end == std::string::npos)
        end = text.size ();
      raw.push_back (trim (text.substr (start, end - start)));
      start = end + 1;
    }
  }
  while (!raw.empty () && raw.back ().empty ())
    raw.pop_back ();
  struct Split
  {
    bool ok = false;
    int id = 0;
    std::string rest;
  };
  std::vector<Split> split (raw.size ());
  bool with_ids = false;
  for (std::size_t i = 0; i < raw.size (); ++i) {
    const std::string& l = raw[i];
    if (l.empty ())
      continue;
    std::size_t sp = 0;
    while (sp < l.size () && !blank (l[sp]))
      ++sp;
    Split& s = split[i];
    s.ok = sp < l.size () && parseId (l.substr (0, sp), s.id);
    if (s.ok)
      s.rest = trim (l.substr (sp));
    with_ids = s.ok;
    if (!with_ids) {
      out.first_plain_line = i + 1;
      break;
    }
  }
  out.with_ids = with_ids;
  std::size_t index = 0;
  for (std::size_t i = 0; i < raw.size (); ++i) {
    if (raw[i].empty ()) {
      out.empty_lines.push_back (i + 1);
      continue;
    }
    ClassNameList::Entry e;
    e.line = i + 1;
    e.id = with_ids ? split[i].id : static_cast<int> (index);
    e.name = with_ids ? split[i].rest : raw[i];
    ++index;
    out.entries.push_back (std::move (e));
  }
  return out;
}

std::vector<std::string>
readClassNames (const std::string& path)
{
  const ClassNameList list = parseClassNames (readFile (path), path);
  if (!list.empty_lines.empty ())
    throw InputError (path, "line " + std::to_string (list.empty_lines.front ()) + ": empty class name");
  if (list.entries.empty ())
    throw InputError (path, "no class names");
  std::vector<std::string> names;
  for (const auto& e : list.entries)
    names.push_back (e.name);
  return names;
}

// ---------------------------------------------------------------------------------------
// Common scene helpers
// ---------------------------------------------------------------------------------------
namespace detail
{
std::string
firstExisting (const std::vector<fs::path>& candidates)
{
  for (const auto& c : candidates)
    if (isRegularFile (c.string ()))
      return c.string ();
  return "";
}

void
finishScene (Scene& s, const SceneLoadOptions& o)
{
  if (s.images.empty ())
    throw InputError (s.root, "the scene has no frames");
  if (o.stride < 1)
    throw InputError ("--stride", "must be >= 1");
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < s.images.size (); i += std::size_t (o.stride))
    if (o.max_frames <= 0 || keep.size () < std::size_t (o.max_frames))
      keep.push_back (i);
  if (keep.size () != s.images.size ())
    s.images = s.images.subset (keep);
  if (o.validate_images)
    s.images.validate ();
}

nlohmann::json
parseJsonFile (const std::string& path, std::size_t max_bytes)
{
  return parseJsonText (readFile (path, max_bytes), path);
}

nlohmann::json
parseJsonText (const std::string& text, const std::string& name)
{
  try {
    return nlohmann::json::parse (text);
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (name, std::string ("invalid JSON: ") + e.what ());
  }
}
} // namespace detail

namespace
{
using detail::finishScene;
using detail::firstExisting;
using detail::parseJsonFile;

PinholeCamera
readReplicaCamParams (const std::string& path, float& scale)
{
  return parseReplicaCamParams (readFile (path, 1 << 20), path, scale);
}
} // namespace

PinholeCamera
parseReplicaCamParams (const std::string& text, const std::string& path, float& scale)
{
  const nlohmann::json j = detail::parseJsonText (text, path);
  if (!j.is_object () || !j.contains ("camera") || !j["camera"].is_object ())
    throw InputError (path, "expected an object with a \"camera\" entry");
  const auto& c = j["camera"];
  auto num = [&] (const char* k) -> double {
    if (!c.contains (k) || !c[k].is_number ())
      throw InputError (path, std::string ("camera.") + k + " is missing or not a number");
    return c[k].get<double> ();
  };
  PinholeCamera cam;
  const double w = num ("w"), h = num ("h");
  if (!(w >= 1 && h >= 1 && w < 1e6 && h < 1e6))
    throw InputError (path, "camera.w / camera.h out of range");
  cam.width = int (w);
  cam.height = int (h);
  cam.fx = float (num ("fx"));
  cam.fy = float (num ("fy"));
  cam.cx = float (num ("cx"));
  cam.cy = float (num ("cy"));
  const double sc = c.contains ("scale") && c["scale"].is_number () ? c["scale"].get<double> () : 6553.5;
  if (!(sc > 0.0 && sc < 1e30))
    throw InputError (path, "camera.scale must be positive and finite");
  scale = float (sc);
  cam.validate (path);
  return cam;
}

// ---------------------------------------------------------------------------------------
// Replica (NICE-SLAM layout) and the synthetic demo scene (same layout + labels)
// ---------------------------------------------------------------------------------------
Scene
loadReplica (const std::string& path, const SceneLoadOptions& o)
{
  if (!isDirectory (path))
    throw InputError (path, "scene folder does not exist");
  fs::path root (path), scene_dir;
  std::string cam_path;
  if (isRegularFile ((root / "traj.txt").string ())) {
    // A scene folder: cam_params.json beside it or in its parent.
    scene_dir = root;
    cam_path = firstExisting ({root / "cam_params.json", root.parent_path () / "cam_params.json"});
    if (cam_path.empty ())
      throw InputError ((root / "cam_params.json").string (), "missing (looked in the scene folder and its parent)");
  }
  else {
    cam_path = (root / "cam_params.json").string ();
    if (!isRegularFile (cam_path))
      throw InputError (cam_path, "missing: not a Replica dataset root (no cam_params.json) nor a scene "
                                  "folder (no traj.txt)");
    std::vector<std::string> scenes;
    for (const auto& e : fs::directory_iterator (root))
      if (e.is_directory () && isRegularFile ((e.path () / "traj.txt").string ()))
        scenes.push_back (e.path ().filename ().string ());
    std::sort (scenes.begin (), scenes.end ());
    if (!o.scene.empty ()) {
      if (std::find (scenes.begin (), scenes.end (), o.scene) == scenes.end ())
        throw InputError ((root / o.scene).string (), "scene not found (no traj.txt)");
      scene_dir = root / o.scene;
    }
    else if (scenes.size () == 1)
      scene_dir = root / scenes[0];
    else if (scenes.empty ())
      throw InputError (path, "no scene folder with a traj.txt found");
    else {
      std::string list;
      for (const auto& s : scenes)
        list += " " + s;
      throw InputError (path, "several scenes found, choose one with --scene:" + list);
    }
  }
  Scene s;
  s.root = path;
  s.name = scene_dir.filename ().string ();
  float scale = 6553.5f;
  const PinholeCamera cam = readReplicaCamParams (cam_path, scale);
  const std::string traj_path = (scene_dir / "traj.txt").string ();
  const auto poses = parseReplicaTrajectory (readFile (traj_path), traj_path);

  // Count the frame images on disk: traj.txt must have exactly one row per frame.
  const fs::path results = scene_dir / "results";
  if (!isDirectory (results.string ()))
    throw InputError (results.string (), "missing results/ folder with frame*.jpg images");
  std::size_t n_images = 0;
  for (const auto& e : fs::directory_iterator (results)) {
    const std::string f = e.path ().filename ().string ();
    if (f.rfind ("frame", 0) == 0 && (e.path ().extension () == ".jpg" || e.path ().extension () == ".png"))
      ++n_images;
  }
  if (n_images != poses.size ())
    throw InputError (traj_path, "has " + std::to_string (poses.size ()) + " poses but " + results.string () +
                                     " holds " + std::to_string (n_images) + " frame images");
  const fs::path labels_dir = scene_dir / "labels";
  for (std::size_t i = 0; i < poses.size (); ++i) {
    char buf[64];
    Frame f;
    f.camera = cam;
    f.c2w = poses[i];
    std::snprintf (buf, sizeof buf, "frame%06zu", i);
    f.name = buf;
    f.rgb_path = firstExisting ({results / (std::string (buf) + ".jpg"), results / (std::string (buf) + ".png")});
    if (f.rgb_path.empty ())
      throw InputError ((results / (std::string (buf) + ".jpg")).string (), "missing frame image");
    std::snprintf (buf, sizeof buf, "depth%06zu.png", i);
    if (isRegularFile ((results / buf).string ())) {
      f.depth_path = (results / buf).string ();
      f.depth_scale = scale;
    }
    std::snprintf (buf, sizeof buf, "label%06zu.png", i);
    if (isRegularFile ((labels_dir / buf).string ()))
      f.label_path = (labels_dir / buf).string ();
    s.images.add (std::move (f));
  }
  const fs::path dataset_root = (scene_dir == root) ? root.parent_path () : root;
  s.cloud_path =
      firstExisting ({scene_dir / "points.ply", dataset_root / (s.name + "_points.ply"), dataset_root / "points.ply"});
  s.mesh_path = firstExisting (
      {scene_dir / (s.name + "_mesh.ply"), dataset_root / (s.name + "_mesh.ply"), scene_dir / "mesh.ply"});
  s.point_labels_path = firstExisting (
      {scene_dir / ("semantic_labels_" + s.name + ".txt"), dataset_root / ("semantic_labels_" + s.name + ".txt")});
  s.class_names_path = firstExisting ({scene_dir / "class_names.txt", dataset_root / "class_names.txt"});
  finishScene (s, o);
  return s;
}

// ---------------------------------------------------------------------------------------
// ICL-NUIM / Open3D reconstruction layout
// ---------------------------------------------------------------------------------------
namespace
{
std::vector<fs::path>
sortedImages (const fs::path& dir, const std::vector<std::string>& exts)
{
  std::vector<fs::path> files;
  if (!isDirectory (dir.string ()))
    return files;
  for (const auto& e : fs::directory_iterator (dir)) {
    if (!e.is_regular_file ())
      continue;
    std::string ext = e.path ().extension ().string ();
    std::transform (ext.begin (), ext.end (), ext.begin (), [] (unsigned char c) { return char (std::tolower (c)); });
    if (std::find (exts.begin (), exts.end (), ext) != exts.end ())
      files.push_back (e.path ());
  }
  // Numeric order where names are numbers (0.jpg, 1.jpg, 10.jpg), else lexicographic.
  std::sort (files.begin (), files.end (), [] (const fs::path& a, const fs::path& b) {
    const std::string sa = a.stem ().string (), sb = b.stem ().string ();
    char *ea = nullptr, *eb = nullptr;
    const long na = std::strtol (sa.c_str (), &ea, 10), nb = std::strtol (sb.c_str (), &eb, 10);
    if (*ea == '\0' && *eb == '\0' && !sa.empty () && !sb.empty () && na != nb)
      return na < nb;
    return sa < sb;
  });
  return files;
}

PinholeCamera
readOpen3DIntrinsic (const std::string& path)
{
  return parseOpen3DIntrinsic (readFile (path, 1 << 20), path);
}
} // namespace

PinholeCamera
parseOpen3DIntrinsic (const std::string& text, const std::string& path)
{
  const nlohmann::json j = detail::parseJsonText (text, path);
  if (!j.is_object () || !j.contains ("width") || !j.contains ("height") || !j.contains ("intrinsic_matrix") ||
      !j["intrinsic_matrix"].is_array () || j["intrinsic_matrix"].size () != 9)
    throw InputError (path, "expected Open3D PinholeCameraIntrinsic JSON (width, height, intrinsic_matrix[9])");
  PinholeCamera c;
  if (!::pcl::spnerf::detail::jsonToInt (j["width"], c.width) ||
      !::pcl::spnerf::detail::jsonToInt (j["height"], c.height))
    throw InputError (path, "width and height must be integers");
  try {
    const auto& m = j["intrinsic_matrix"]; // column-major 3x3
    c.fx = m[0].get<float> ();
    c.fy = m[4].get<float> ();
    c.cx = m[6].get<float> ();
    c.cy = m[7].get<float> ();
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (path, std::string ("bad value: ") + e.what ());
  }
  c.validate (path);
  return c;
}

Scene
loadICL (const std::string& path, const SceneLoadOptions& o)
{
  if (!isDirectory (path))
    throw InputError (path, "scene folder does not exist");
  const fs::path root (path);
  Scene s;
  s.root = path;
  s.name = root.filename ().string ();
  s.format = DatasetFormat::ICL;
  const std::string traj = firstExisting (
      {root / "trajectory.log", root / "test_scene" / "trajectory.log", root / "scene" / "trajectory.log"});
  if (traj.empty ())
    throw InputError ((root / "trajectory.log").string (), "missing (also looked in test_scene/ and scene/)");
  const auto poses = parseTrajectoryLog (readFile (traj), traj);
  fs::path color_dir = isDirectory ((root / "image").string ()) ? root / "image" : root / "color";
  const auto colors = sortedImages (color_dir, {".jpg", ".png", ".jpeg"});
  const auto depths = sortedImages (root / "depth", {".png"});
  if (colors.empty ())
    throw InputError ((root / "image").string (), "no colour images (looked in image/ and color/)");
  if (colors.size () != poses.size ())
    throw InputError (traj, "has " + std::to_string (poses.size ()) + " poses but " + color_dir.string () + " holds " +
                                std::to_string (colors.size ()) + " images");
  if (!depths.empty () && depths.size () != colors.size ())
    throw InputError ((root / "depth").string (), "holds " + std::to_string (depths.size ()) + " depth images for " +
                                                      std::to_string (colors.size ()) + " colour images");
  PinholeCamera cam;
  const std::string intr = firstExisting ({root / "intrinsic.json", root / "camera_intrinsic.json"});
  if (!intr.empty ())
    cam = readOpen3DIntrinsic (intr);
  else {
    // Open3D's reconstruction system default (PrimeSense) intrinsics; the size comes from the first image.
    int w, h, c, bits;
    readImageInfo (colors[0].string (), w, h, c, bits);
    cam.width = w;
    cam.height = h;
    cam.fx = cam.fy = 525.f * float (w) / 640.f;
    cam.cx = (float (w) - 1.f) / 2.f;
    cam.cy = (float (h) - 1.f) / 2.f;
    s.warnings.push_back ("no intrinsic.json: using Open3D's default PrimeSense intrinsics fx=fy=525 (640x480)");
  }
  for (std::size_t i = 0; i < poses.size (); ++i) {
    Frame f;
    f.camera = cam;
    f.c2w = poses[i];
    f.name = colors[i].stem ().string ();
    f.rgb_path = colors[i].string ();
    if (!depths.empty ()) {
      f.depth_path = depths[i].string ();
      f.depth_scale = 1000.f;
    }
    s.images.add (std::move (f));
  }
  s.cloud_path = firstExisting ({root / "points.ply"});
  s.mesh_path = firstExisting ({root / "mesh.ply"});
  finishScene (s, o);
  return s;
}

Scene
loadScene (const std::string& path, DatasetFormat format, const SceneLoadOptions& options)
{
  Scene s;
  switch (format) {
    case DatasetFormat::Replica:
      s = loadReplica (path, options);
      break;
    case DatasetFormat::Synthetic:
      s = loadReplica (path, options);
      break;
    case DatasetFormat::ICL:
      s = loadICL (path, options);
      break;
    case DatasetFormat::Nerfstudio:
      s = loadNerfstudio (path, options);
      break;
    case DatasetFormat::ScanNet:
      s = loadScanNet (path, options);
      break;
    case DatasetFormat::Colmap:
      s = loadColmap (path, options);
      break;
  }
  s.format = format;
  return s;
}

// ---------------------------------------------------------------------------------------
// Depth reprojection check
// ---------------------------------------------------------------------------------------
double
depthReprojectionError (const PosedImageSet& images, const std::vector<std::pair<std::size_t, std::size_t>>& pairs,
                        int step)
{
  std::vector<double> medians;
  for (const auto& pr : pairs) {
    if (pr.first >= images.size () || pr.second >= images.size ())
      continue;
    const DepthImage di = images.loadDepth (pr.first), dj = images.loadDepth (pr.second);
    const Frame& fi = images.frame (pr.first);
    const Frame& fj = images.frame (pr.second);
    const Eigen::Matrix4f T = fj.c2w.inverse () * fi.c2w;
    std::vector<float> err;
    for (int v = 0; v < di.height; v += step)
      for (int u = 0; u < di.width; u += step) {
        const float z = di.at (u, v);
        if (!(z > 0.f))
          continue;
        const Eigen::Vector3f pc = fi.camera.backproject (float (u), float (v), z);
        const Eigen::Vector3f q = (T * pc.homogeneous ()).head<3> ();
        if (q.z () <= 1e-3f)
          continue;
        const Eigen::Vector2f px = fj.camera.project (q);
        const int x = int (std::lround (px.x ())), y = int (std::lround (px.y ()));
        if (x < 1 || y < 1 || x >= dj.width - 1 || y >= dj.height - 1)
          continue;
        // Bilinear depth where the 4 neighbours agree (no depth jump), else skip.
        const int x0 = int (std::floor (px.x ())), y0 = int (std::floor (px.y ()));
        const float ax = px.x () - x0, ay = px.y () - y0;
        const float d00 = dj.at (x0, y0), d10 = dj.at (x0 + 1, y0), d01 = dj.at (x0, y0 + 1),
                    d11 = dj.at (x0 + 1, y0 + 1);
        const float dmin = std::min (std::min (d00, d10), std::min (d01, d11));
        const float dmax = std::max (std::max (d00, d10), std::max (d01, d11));
        if (!(dmin > 0.f) || dmax - dmin > 0.05f)
          continue;
        const float d = (1 - ax) * (1 - ay) * d00 + ax * (1 - ay) * d10 + (1 - ax) * ay * d01 + ax * ay * d11;
        err.push_back (std::fabs (d - q.z ()));
      }
    if (err.size () < 10)
      continue;
    std::nth_element (err.begin (), err.begin () + err.size () / 2, err.end ());
    medians.push_back (err[err.size () / 2]);
  }
  if (medians.empty ())
    return std::numeric_limits<double>::quiet_NaN ();
  std::sort (medians.begin (), medians.end ());
  return medians[medians.size () / 2];
}

} // namespace io
} // namespace spnerf
} // namespace pcl
