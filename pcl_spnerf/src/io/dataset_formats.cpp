// Readers for nerfstudio / instant-ngp transforms.json, ScanNet exports and COLMAP text models.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>

#include "dataset_util.h"
#include "../common/json_number.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace io
{
namespace fs = std::filesystem;

namespace
{
using detail::finishScene;
using detail::firstExisting;
using detail::parseJsonFile;

} // namespace

// ---------------------------------------------------------------------------------------
// nerfstudio / instant-ngp transforms.json
// ---------------------------------------------------------------------------------------
namespace
{
/** A JSON number as an image size (NaN, inf or 1e300 would make int() undefined). */
int
jsonImageSize (const nlohmann::json& v, const std::string& where, const char* key)
{
  const double d = v.get<double> ();
  if (!(d >= 1.0 && d < 1e6))
    throw InputError (where, std::string ("\"") + key + "\" out of range");
  return int (d);
}

Scene
nerfstudioFromJson (const nlohmann::json& j, const fs::path& json_path, const std::string& root,
                    const SceneLoadOptions& o);
} // namespace

Scene
loadNerfstudio (const std::string& path, const SceneLoadOptions& o)
{
  fs::path json_path (path);
  if (isDirectory (path))
    json_path = fs::path (path) / "transforms.json";
  if (!isRegularFile (json_path.string ()))
    throw InputError (json_path.string (), "missing transforms.json");
  return nerfstudioFromJson (parseJsonFile (json_path.string ()), json_path, path, o);
}

Scene
parseNerfstudio (const std::string& json_text, const std::string& json_path, const SceneLoadOptions& o)
{
  const fs::path jp (json_path);
  return nerfstudioFromJson (detail::parseJsonText (json_text, json_path), jp, jp.parent_path ().string (), o);
}

namespace
{
Scene
nerfstudioFromJson (const nlohmann::json& j, const fs::path& json_path, const std::string& root,
                    const SceneLoadOptions& o)
{
  const fs::path dir = json_path.parent_path ();
  const std::string jp = json_path.string ();
  if (!j.is_object () || !j.contains ("frames") || !j["frames"].is_array ())
    throw InputError (jp, "expected an object with a \"frames\" array");
  Scene s;
  s.root = root;
  s.name = dir.filename ().string ();
  s.format = DatasetFormat::Nerfstudio;
  const double depth_unit =
      j.contains ("depth_unit_scale_factor")
          ? (j["depth_unit_scale_factor"].is_number () ? j["depth_unit_scale_factor"].get<double> () : -1.0)
          : 1e-3; // metres per depth-PNG unit
  if (!(depth_unit > 0.0 && depth_unit < 1e30))
    throw InputError (jp, "\"depth_unit_scale_factor\" must be a positive number");

  // Intrinsics: per frame or shared; fl_x/fl_y or camera_angle_x/_y (instant-ngp).
  auto intrinsics = [&] (const nlohmann::json& f, const std::string& where, int img_w, int img_h) {
    auto get = [&] (const char* k) -> const nlohmann::json* {
      if (f.contains (k) && f[k].is_number ())
        return &f[k];
      if (j.contains (k) && j[k].is_number ())
        return &j[k];
      return nullptr;
    };
    PinholeCamera c;
    const auto* w = get ("w");
    const auto* h = get ("h");
    c.width = w ? jsonImageSize (*w, where, "w") : img_w;
    c.height = h ? jsonImageSize (*h, where, "h") : img_h;
    if (c.width <= 0 || c.height <= 0)
      throw InputError (where, "image size unknown: no \"w\"/\"h\" and the image could not be read");
    if (const auto* fx = get ("fl_x"))
      c.fx = float (fx->get<double> ());
    else if (const auto* ax = get ("camera_angle_x"))
      c.fx = float (0.5 * c.width / std::tan (0.5 * ax->get<double> ()));
    else
      throw InputError (where, "no focal length (\"fl_x\" or \"camera_angle_x\")");
    if (const auto* fy = get ("fl_y"))
      c.fy = float (fy->get<double> ());
    else if (const auto* ay = get ("camera_angle_y"))
      c.fy = float (0.5 * c.height / std::tan (0.5 * ay->get<double> ()));
    else
      c.fy = c.fx;
    // nerfstudio / instant-ngp put pixel centres at +0.5 (cx = w/2 for a centred camera);
    // OpenCV puts them at integer coordinates: cx_cv = cx - 0.5.
    const auto* cx = get ("cx");
    const auto* cy = get ("cy");
    c.cx = float ((cx ? cx->get<double> () : 0.5 * c.width) - 0.5);
    c.cy = float ((cy ? cy->get<double> () : 0.5 * c.height) - 0.5);
    for (const char* k : {"k1", "k2", "p1", "p2"})
      if (const auto* d = get (k))
        if (std::fabs (d->get<double> ()) > 1e-6)
          s.warnings.push_back (std::string ("distortion coefficient ") + k +
                                " is ignored (images are assumed undistorted)");
    c.validate (where);
    return c;
  };

  std::size_t idx = 0;
  for (const auto& f : j["frames"]) {
    const std::string where = jp + " (frames[" + std::to_string (idx) + "])";
    if (!f.is_object () || !f.contains ("file_path") || !f["file_path"].is_string ())
      throw InputError (where, "frame without a \"file_path\" string");
    if (!f.contains ("transform_matrix") || !f["transform_matrix"].is_array () || f["transform_matrix"].size () != 4)
      throw InputError (where, "frame without a 4x4 \"transform_matrix\"");
    Pose gl;
    for (int r = 0; r < 4; ++r) {
      const auto& row = f["transform_matrix"][r];
      if (!row.is_array () || row.size () != 4)
        throw InputError (where, "\"transform_matrix\" row " + std::to_string (r) + " does not have 4 numbers");
      for (int c = 0; c < 4; ++c) {
        if (!row[c].is_number ())
          throw InputError (where, "\"transform_matrix\" has a non-number");
        gl (r, c) = row[c].get<float> ();
      }
    }
    validatePose (gl, where);
    fs::path img = f["file_path"].get<std::string> ();
    if (img.is_relative ())
      img = dir / img;
    if (!img.has_extension () || !isRegularFile (img.string ())) {
      // instant-ngp's Blender scenes omit the extension
      const std::string alt = firstExisting ({img.string () + ".png", img.string () + ".jpg"});
      if (!alt.empty ())
        img = alt;
    }
    if (!isRegularFile (img.string ()))
      throw InputError (img.string (), "missing frame image (" + where + ")");
    int iw = 0, ih = 0;
    if (!(f.contains ("w") || j.contains ("w"))) {
      int c, bits;
      readImageInfo (img.string (), iw, ih, c, bits);
    }
    Frame fr;
    fr.camera = intrinsics (f, where, iw, ih);
    fr.c2w = openGLToOpenCV (gl);
    fr.name = img.stem ().string ();
    fr.rgb_path = img.string ();
    if (f.contains ("depth_file_path") && f["depth_file_path"].is_string ()) {
      fs::path d = f["depth_file_path"].get<std::string> ();
      if (d.is_relative ())
        d = dir / d;
      if (!isRegularFile (d.string ()))
        throw InputError (d.string (), "missing depth image (" + where + ")");
      fr.depth_path = d.string ();
      fr.depth_scale = float (1.0 / depth_unit);
    }
    s.images.add (std::move (fr));
    ++idx;
  }
  if (j.contains ("ply_file_path") && j["ply_file_path"].is_string ()) {
    fs::path p = j["ply_file_path"].get<std::string> ();
    if (p.is_relative ())
      p = dir / p;
    if (!isRegularFile (p.string ()))
      throw InputError (p.string (), "missing point cloud named by \"ply_file_path\"");
    s.cloud_path = p.string ();
  }
  else
    s.cloud_path = firstExisting ({dir / "points.ply", dir / "sparse_pc.ply"});
  finishScene (s, o);
  return s;
}
} // namespace

// ---------------------------------------------------------------------------------------
// ScanNet exported layout (reader.py of the ScanNet SDK)
// ---------------------------------------------------------------------------------------
Scene
loadScanNet (const std::string& path, const SceneLoadOptions& o)
{
  if (!isDirectory (path))
    throw InputError (path, "scene folder does not exist");
  const fs::path root (path);
  Scene s;
  s.root = path;
  s.name = root.filename ().string ();
  s.format = DatasetFormat::ScanNet;
  for (const char* sub : {"color", "pose", "intrinsic"})
    if (!isDirectory ((root / sub).string ()))
      throw InputError ((root / sub).string (), "missing ScanNet export folder");
  auto readK = [&] (const std::string& name, int w, int h) {
    const std::string p = (root / "intrinsic" / name).string ();
    const Eigen::Matrix4f K = parseMatrix4 (readFile (p), p);
    PinholeCamera c;
    c.width = w;
    c.height = h;
    c.fx = K (0, 0);
    c.fy = K (1, 1);
    c.cx = K (0, 2);
    c.cy = K (1, 2);
    c.validate (p);
    return c;
  };
  // Frames are numbered color/<i>.jpg, depth/<i>.png, pose/<i>.txt.
  std::vector<int> ids;
  for (const auto& e : fs::directory_iterator (root / "color")) {
    const std::string stem = e.path ().stem ().string ();
    char* end = nullptr;
    const long v = std::strtol (stem.c_str (), &end, 10);
    if (*end == '\0' && !stem.empty () && (e.path ().extension () == ".jpg" || e.path ().extension () == ".png"))
      ids.push_back (int (v));
  }
  std::sort (ids.begin (), ids.end ());
  if (ids.empty ())
    throw InputError ((root / "color").string (), "no colour frames (<i>.jpg)");
  const std::string c0 = firstExisting (
      {root / "color" / (std::to_string (ids[0]) + ".jpg"), root / "color" / (std::to_string (ids[0]) + ".png")});
  int cw, ch, cc, cb;
  readImageInfo (c0, cw, ch, cc, cb);
  const PinholeCamera color_cam = readK ("intrinsic_color.txt", cw, ch);
  PinholeCamera depth_cam;
  const bool has_depth = isDirectory ((root / "depth").string ());
  if (has_depth) {
    const std::string d0 = (root / "depth" / (std::to_string (ids[0]) + ".png")).string ();
    if (!isRegularFile (d0))
      throw InputError (d0, "missing depth frame");
    int dw, dh, dc, db;
    readImageInfo (d0, dw, dh, dc, db);
    depth_cam = isRegularFile ((root / "intrinsic" / "intrinsic_depth.txt").string ())
                    ? readK ("intrinsic_depth.txt", dw, dh)
                    : color_cam.scaled (dw, dh);
  }
  for (int id : ids) {
    const std::string pose_path = (root / "pose" / (std::to_string (id) + ".txt")).string ();
    if (!isRegularFile (pose_path))
      throw InputError (pose_path, "missing pose for colour frame " + std::to_string (id));
    const Eigen::Matrix4f T = parseMatrix4 (readFile (pose_path), pose_path);
    if (!T.allFinite ()) {
      // ScanNet marks frames without tracking with -inf poses: skip them, as its tools do.
      s.warnings.push_back (pose_path + ": invalid (non-finite) pose, frame skipped");
      continue;
    }
    validatePose (T, pose_path);
    Frame f;
    f.camera = color_cam;
    f.c2w = T;
    f.name = std::to_string (id);
    f.rgb_path = firstExisting (
        {root / "color" / (std::to_string (id) + ".jpg"), root / "color" / (std::to_string (id) + ".png")});
    if (has_depth) {
      f.depth_path = (root / "depth" / (std::to_string (id) + ".png")).string ();
      f.depth_scale = 1000.f;
      if (depth_cam.width != color_cam.width || depth_cam.height != color_cam.height || depth_cam.fx != color_cam.fx ||
          depth_cam.fy != color_cam.fy)
        f.depth_camera = depth_cam;
    }
    s.images.add (std::move (f));
  }
  s.mesh_path = firstExisting ({root / (s.name + "_vh_clean_2.ply")});
  s.cloud_path = s.mesh_path;
  s.point_labels_path = firstExisting ({root / (s.name + "_vh_clean_2.labels.ply")});
  s.class_names_path = firstExisting ({root / "class_names.txt"});
  finishScene (s, o);
  return s;
}

// ---------------------------------------------------------------------------------------
// COLMAP text model
// ---------------------------------------------------------------------------------------
namespace
{
/** Non-comment, non-empty lines with their 1-based line numbers. */
std::vector<std::pair<std::size_t, std::string>>
dataLines (const std::string& text, bool keep_empty)
{
  std::vector<std::pair<std::size_t, std::string>> out;
  std::istringstream is (text);
  std::string l;
  std::size_t n = 0;
  while (std::getline (is, l)) {
    ++n;
    if (!l.empty () && l.back () == '\r')
      l.pop_back ();
    if (!l.empty () && l[0] == '#')
      continue;
    if (!keep_empty && l.find_first_not_of (" \t") == std::string::npos)
      continue;
    out.emplace_back (n, l);
  }
  return out;
}
} // namespace

std::map<long, PinholeCamera>
parseColmapCameras (const std::string& text, const std::string& cam_path)
{
  // cameras.txt: CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]
  std::map<long, PinholeCamera> cams;
  for (const auto& [ln, line] : dataLines (text, false)) {
    std::istringstream ls (line);
    long id;
    std::string m;
    double w, h;
    if (!(ls >> id >> m >> w >> h))
      throw InputError (cam_path, "line " + std::to_string (ln) + ": expected 'CAMERA_ID MODEL WIDTH HEIGHT PARAMS'");
    if (!(w >= 1 && h >= 1 && w < 1e6 && h < 1e6))
      throw InputError (cam_path, "line " + std::to_string (ln) + ": image size out of range");
    std::vector<double> p;
    double x;
    while (ls >> x)
      p.push_back (x);
    PinholeCamera c;
    c.width = int (w);
    c.height = int (h);
    std::size_t n_dist_start = 0;
    if (m == "SIMPLE_PINHOLE" && p.size () == 3) {
      c.fx = c.fy = float (p[0]);
      c.cx = float (p[1]);
      c.cy = float (p[2]);
      n_dist_start = 3;
    }
    else if (m == "PINHOLE" && p.size () == 4) {
      c.fx = float (p[0]);
      c.fy = float (p[1]);
      c.cx = float (p[2]);
      c.cy = float (p[3]);
      n_dist_start = 4;
    }
    else if ((m == "SIMPLE_RADIAL" && p.size () == 4) || (m == "RADIAL" && p.size () == 5)) {
      c.fx = c.fy = float (p[0]);
      c.cx = float (p[1]);
      c.cy = float (p[2]);
      n_dist_start = 3;
    }
    else if (m == "OPENCV" && p.size () == 8) {
      c.fx = float (p[0]);
      c.fy = float (p[1]);
      c.cx = float (p[2]);
      c.cy = float (p[3]);
      n_dist_start = 4;
    }
    else
      throw InputError (cam_path, "line " + std::to_string (ln) + ": unsupported camera model '" + m + "' with " +
                                      std::to_string (p.size ()) +
                                      " parameters (use PINHOLE/SIMPLE_PINHOLE, "
                                      "or undistort with `colmap image_undistorter`)");
    for (std::size_t k = n_dist_start; k < p.size (); ++k)
      if (std::fabs (p[k]) > 1e-6)
        throw InputError (cam_path,
                          "line " + std::to_string (ln) + ": camera " + std::to_string (id) +
                              " has lens distortion; undistort the images first (`colmap image_undistorter`)");
    // COLMAP's image coordinates put the centre of the top-left pixel at (0.5, 0.5).
    c.cx -= 0.5f;
    c.cy -= 0.5f;
    c.validate (cam_path + " line " + std::to_string (ln));
    cams[id] = c;
  }
  if (cams.empty ())
    throw InputError (cam_path, "no cameras");
  return cams;
}

std::vector<ColmapImage>
parseColmapImages (const std::string& text, const std::string& img_path, const std::map<long, PinholeCamera>& cams)
{
  // images.txt: two lines per image; the second (2D points) may be empty.
  const auto lines = dataLines (text, true);
  std::vector<ColmapImage> entries;
  for (std::size_t i = 0; i < lines.size ();) {
    const auto& [ln, line] = lines[i];
    if (line.find_first_not_of (" \t") == std::string::npos) {
      ++i;
      continue;
    }
    std::istringstream ls (line);
    long id, cam_id;
    double qw, qx, qy, qz, tx, ty, tz;
    std::string name;
    if (!(ls >> id >> qw >> qx >> qy >> qz >> tx >> ty >> tz >> cam_id >> name))
      throw InputError (img_path,
                        "line " + std::to_string (ln) + ": expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME'");
    if (!cams.count (cam_id))
      throw InputError (img_path, "line " + std::to_string (ln) + ": unknown camera id " + std::to_string (cam_id));
    Eigen::Quaterniond q (qw, qx, qy, qz);
    if (!(std::isfinite (q.norm ()) && std::fabs (q.norm () - 1.0) < 1e-3))
      throw InputError (img_path, "line " + std::to_string (ln) + ": rotation quaternion is not unit length");
    // COLMAP stores world-to-camera (OpenCV axes); invert to camera-to-world.
    Eigen::Matrix4d w2c = Eigen::Matrix4d::Identity ();
    w2c.topLeftCorner<3, 3> () = q.normalized ().toRotationMatrix ();
    w2c.topRightCorner<3, 1> () = Eigen::Vector3d (tx, ty, tz);
    ColmapImage e;
    e.name = name;
    e.camera_id = cam_id;
    e.line = ln;
    e.c2w = w2c.inverse ().cast<float> ();
    validatePose (e.c2w, img_path + " line " + std::to_string (ln));
    entries.push_back (std::move (e));
    i += 2; // skip the POINTS2D line
  }
  return entries;
}

Scene
loadColmap (const std::string& path, const SceneLoadOptions& o)
{
  if (!isDirectory (path))
    throw InputError (path, "scene folder does not exist");
  const fs::path root (path);
  fs::path model;
  for (const fs::path& c : {root / "sparse" / "0", root / "sparse", root})
    if (isRegularFile ((c / "cameras.txt").string ())) {
      model = c;
      break;
    }
  if (model.empty ())
    throw InputError ((root / "sparse" / "0" / "cameras.txt").string (),
                      "missing COLMAP text model (looked in sparse/0/, sparse/ and the folder itself; "
                      "convert a binary model with `colmap model_converter --output_type TXT`)");
  const fs::path images_dir = isDirectory ((root / "images").string ()) ? root / "images" : root;
  Scene s;
  s.root = path;
  s.name = root.filename ().string ();
  s.format = DatasetFormat::Colmap;

  const std::string cam_path = (model / "cameras.txt").string ();
  const std::map<long, PinholeCamera> cams = parseColmapCameras (readFile (cam_path), cam_path);
  const std::string img_path = (model / "images.txt").string ();
  if (!isRegularFile (img_path))
    throw InputError (img_path, "missing images.txt");
  std::vector<ColmapImage> entries = parseColmapImages (readFile (img_path), img_path, cams);
  for (const auto& e : entries) {
    const std::string rgb = (images_dir / e.name).string ();
    if (!isRegularFile (rgb))
      throw InputError (rgb, "missing image named in " + img_path + " line " + std::to_string (e.line));
  }
  // COLMAP lists images in registration order; sort by name for a stable frame order.
  std::stable_sort (entries.begin (), entries.end (),
                    [] (const ColmapImage& a, const ColmapImage& b) { return a.name < b.name; });
  for (auto& e : entries) {
    Frame f;
    f.camera = cams.at (e.camera_id);
    f.c2w = e.c2w;
    f.name = fs::path (e.name).stem ().string ();
    f.rgb_path = (images_dir / e.name).string ();
    s.images.add (std::move (f));
  }

  const std::string pts_path = (model / "points3D.txt").string ();
  if (isRegularFile (pts_path))
    for (const auto& [ln, line] : dataLines (readFile (pts_path), false)) {
      std::istringstream ls (line);
      long id;
      double x, y, z;
      if (!(ls >> id >> x >> y >> z))
        throw InputError (pts_path,
                          "line " + std::to_string (ln) + ": expected 'POINT3D_ID X Y Z R G B ERROR TRACK[]'");
      s.sparse_points.emplace_back (float (x), float (y), float (z));
    }
  s.cloud_path = firstExisting ({root / "points.ply", root / "dense" / "fused.ply"});
  finishScene (s, o);
  return s;
}

} // namespace io
} // namespace spnerf
} // namespace pcl
