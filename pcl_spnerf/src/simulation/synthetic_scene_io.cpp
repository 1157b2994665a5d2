/*
 * pcl_spnerf — the built-in demo scene: writing it in the Replica layout, contact sheet,
 * in-memory frames.
 */
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace simulation
{
using namespace io; // the types this module builds on

namespace
{
std::string
frameName (const char* prefix, std::size_t i, const char* ext)
{
  char buf[64];
  std::snprintf (buf, sizeof (buf), "%s%06zu.%s", prefix, i, ext);
  return buf;
}

std::string
formatFloat (double v)
{
  char buf[64];
  std::snprintf (buf, sizeof (buf), "%.9g", v);
  return buf;
}

void
makeDirs (const std::string& dir)
{
  std::error_code ec;
  std::filesystem::create_directories (dir, ec);
  if (ec || !isDirectory (dir))
    throw InputError (dir, "cannot create the directory: " + ec.message ());
}

/** \brief Removes "<prefix>NNNNNN.<ext>" files with NNNNNN >= n left by an earlier, longer
  * scene in the same folder (the Replica reader counts the frame images). */
void
removeStaleFrames (const std::string& dir, const std::string& prefix, const std::string& ext, std::size_t n)
{
  std::error_code ec;
  for (std::filesystem::directory_iterator it (dir, ec), end; !ec && it != end; it.increment (ec)) {
    const std::string f = it->path ().filename ().string ();
    if (f.size () != prefix.size () + 7 + ext.size () || f.compare (0, prefix.size (), prefix) != 0 ||
        f.compare (f.size () - ext.size () - 1, std::string::npos, "." + ext) != 0)
      continue;
    const std::string digits = f.substr (prefix.size (), 6);
    if (!std::all_of (digits.begin (), digits.end (), [] (char c) { return c >= '0' && c <= '9'; }))
      continue;
    if (static_cast<std::size_t> (std::stoul (digits)) >= n) {
      std::error_code rm_ec;
      std::filesystem::remove (it->path (), rm_ec);
      if (rm_ec)
        throw InputError (it->path ().string (), "cannot remove a stale frame file: " + rm_ec.message ());
    }
  }
}

/** \brief Area-averaged downscale of an RGB image. */
ImageRGB8
downscale (const ImageRGB8& src, int w, int h)
{
  ImageRGB8 out (w, h, 0);
  for (int y = 0; y < h; ++y) {
    const int y0 = y * src.height / h, y1 = std::max (y0 + 1, (y + 1) * src.height / h);
    for (int x = 0; x < w; ++x) {
      const int x0 = x * src.width / w, x1 = std::max (x0 + 1, (x + 1) * src.width / w);
      for (int c = 0; c < 3; ++c) {
        unsigned sum = 0, n = 0;
        for (int yy = y0; yy < y1; ++yy)
          for (int xx = x0; xx < x1; ++xx, ++n)
            sum += src.at (xx, yy, c);
        out.at (x, y, c) = static_cast<std::uint8_t> ((sum + n / 2) / n);
      }
    }
  }
  return out;
}
} // namespace

ImageRGB8
makeContactSheet (const SyntheticScene& scene, int columns, int thumb_width, int thumb_height)
{
  require (columns > 0 && thumb_width > 0 && thumb_height > 0, "contact sheet", "sizes must be positive");
  const int n = static_cast<int> (scene.rgb.size ());
  if (n == 0)
    return ImageRGB8 ();
  const int cols = std::min (columns, n), rows = (n + cols - 1) / cols, gap = 2;
  ImageRGB8 sheet (cols * (thumb_width + gap) + gap, rows * (thumb_height + gap) + gap, 40);
  for (int i = 0; i < n; ++i) {
    const ImageRGB8 t = downscale (scene.rgb[i], thumb_width, thumb_height);
    const int ox = gap + (i % cols) * (thumb_width + gap), oy = gap + (i / cols) * (thumb_height + gap);
    for (int y = 0; y < thumb_height; ++y)
      for (int x = 0; x < thumb_width; ++x)
        for (int c = 0; c < 3; ++c)
          sheet.at (ox + x, oy + y, c) = t.at (x, y, c);
  }
  return sheet;
}

void
writeSyntheticScene (const SyntheticScene& scene, const std::string& dir)
{
  require (!dir.empty (), "output directory", "is empty");
  require (scene.rgb.size () == scene.poses.size () && scene.depth.size () == scene.poses.size () &&
               scene.labels.size () == scene.poses.size (),
           dir, "the scene's image lists and poses differ in length");
  const std::string scene_dir = dir + "/" + scene.name;
  makeDirs (scene_dir + "/results");
  makeDirs (scene_dir + "/labels");

  const PinholeCamera& c = scene.camera;
  {
    std::ostringstream js;
    js << "{\"camera\": {\"w\": " << c.width << ", \"h\": " << c.height << ", \"fx\": " << formatFloat (c.fx)
       << ", \"fy\": " << formatFloat (c.fy) << ", \"cx\": " << formatFloat (c.cx) << ", \"cy\": " << formatFloat (c.cy)
       << ", \"scale\": " << formatFloat (scene.depth_scale) << "}}\n";
    writeTextFileAtomic (dir + "/cam_params.json", js.str ());
  }
  {
    std::string traj;
    for (const Pose& T : scene.poses) {
      for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k) {
          traj += formatFloat (T (r, k));
          traj += (r == 3 && k == 3) ? "\n" : " ";
        }
    }
    writeTextFileAtomic (scene_dir + "/traj.txt", traj);
  }

  // the images, in parallel (each writer is independent and atomic)
  const int n = static_cast<int> (scene.poses.size ());
  std::exception_ptr error;
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    try {
      const std::size_t k = static_cast<std::size_t> (i);
      writeJPEG (scene_dir + "/results/" + frameName ("frame", k, "jpg"), scene.rgb[k], 95);
      const DepthImage& d = scene.depth[k];
      ImageGray16 d16 (d.width, d.height, 0);
      for (std::size_t p = 0; p < d.data.size (); ++p) {
        const double v = std::round (static_cast<double> (d.data[p]) * scene.depth_scale);
        d16.data[p] = static_cast<std::uint16_t> (std::clamp (v, 0.0, 65535.0));
      }
      writePNG (scene_dir + "/results/" + frameName ("depth", k, "png"), d16);
      const LabelImage& l = scene.labels[k];
      ImageGray16 l16 (l.width, l.height, 0);
      for (std::size_t p = 0; p < l.data.size (); ++p)
        l16.data[p] = static_cast<std::uint16_t> (std::clamp (l.data[p] + 1, 0, 65535));
      writePNG (scene_dir + "/labels/" + frameName ("label", k, "png"), l16);
    }
    catch (...) {
#pragma omp critical(pcl_spnerf_synthetic_write)
      if (!error)
        error = std::current_exception ();
    }
  }
  if (error)
    std::rethrow_exception (error);
  removeStaleFrames (scene_dir + "/results", "frame", "jpg", scene.poses.size ());
  removeStaleFrames (scene_dir + "/results", "frame", "png", 0);
  removeStaleFrames (scene_dir + "/results", "depth", "png", scene.poses.size ());
  removeStaleFrames (scene_dir + "/labels", "label", "png", scene.poses.size ());

  PlyWriteOptions opt;
  opt.comment = "pcl_spnerf synthetic scene '" + scene.name + "' (" + scene.layout + "), class id per vertex";
  writePly (dir + "/points.ply", scene.cloud, opt);
  writePly (dir + "/" + scene.name + "_mesh.ply", scene.mesh, opt);

  std::string lab;
  lab.reserve (scene.cloud.labels.size () * 3);
  for (const std::int32_t l : scene.cloud.labels) {
    lab += std::to_string (l);
    lab += '\n';
  }
  writeTextFileAtomic (dir + "/semantic_labels_" + scene.name + ".txt", lab);

  std::string names;
  for (const std::string& s : scene.class_names)
    names += s + "\n";
  writeTextFileAtomic (dir + "/class_names.txt", names);

  writePNG (dir + "/contact_sheet.png", makeContactSheet (scene));
}

PosedImageSet
toPosedImageSet (const SyntheticScene& scene)
{
  PosedImageSet set;
  for (std::size_t i = 0; i < scene.poses.size (); ++i) {
    Frame f;
    f.camera = scene.camera;
    f.c2w = scene.poses[i];
    f.name = frameName ("frame", i, "");
    f.name.pop_back (); // the trailing '.'
    f.depth_scale = scene.depth_scale;
    if (i < scene.rgb.size ())
      f.rgb = std::make_shared<const ImageRGB8> (scene.rgb[i]);
    if (i < scene.depth.size ())
      f.depth = std::make_shared<const DepthImage> (scene.depth[i]);
    if (i < scene.labels.size ())
      f.labels = std::make_shared<const LabelImage> (scene.labels[i]);
    set.add (std::move (f));
  }
  return set;
}

} // namespace simulation
} // namespace spnerf
} // namespace pcl
