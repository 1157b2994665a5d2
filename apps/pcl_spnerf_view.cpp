/*
 * pcl_spnerf_view — looks at a segmentation output folder (pcl_spnerf_segment's OUT_DIR):
 *   labeled.ply      x y z red green blue + int label       (required)
 *   classes.txt      one class name per line, id = line index (required)
 *   superpoints.ply  x y z red green blue + int superpoint   (optional)
 *   relevancy.ply    x y z red green blue + float relevancy  (optional)
 *
 * With a display: a PCLVisualizer window; keys l / s / r / c switch between semantic labels,
 * superpoints, relevancy and the file's own colours. With --snapshot PNG: no window, the view is
 * rendered offscreen (pcl::spnerf::viz) and written atomically (needs an X server: xvfb-run).
 *
 * Exit status: 0 ok; 1 runtime failure (no display, rendering failed); 2 usage or bad input.
 */
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/pipeline/run_folder.h>
#include <pcl/spnerf/viz/render.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/visualization/pcl_visualizer.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace
{
using namespace pcl::spnerf;
namespace fs = std::filesystem;
using viz::Color;

struct Scene
{
  std::string name;
  std::vector<Eigen::Vector3f> points;
  std::vector<Color> rgb;
  std::vector<int> labels;
  std::vector<std::string> classes;
  std::vector<Eigen::Vector3f> sp_points;
  std::vector<int> superpoints;
  std::vector<Eigen::Vector3f> rel_points;
  std::vector<float> relevancy;
};

std::vector<float>
extraProperty (const io::PlyMesh& m, const std::string& path, std::initializer_list<const char*> names)
{
  for (const char* n : names) {
    auto it = m.extra.find (n);
    if (it != m.extra.end () && it->second.size () == m.size ())
      return it->second;
  }
  throw InputError (path, std::string ("no per-vertex `") + *names.begin () + "` property");
}

Scene
loadScene (const std::string& dir)
{
  require (fs::exists (dir), dir, "does not exist");
  require (isDirectory (dir), dir, "not a folder (expected pcl_spnerf_segment's output folder)");
  Scene s;
  s.name = fs::path (dir).lexically_normal ().filename ().string ();
  if (s.name.empty () || s.name == ".")
    s.name = fs::absolute (dir).lexically_normal ().parent_path ().filename ().string ();
  using F = pipeline::RunFolder;
  const F folder (dir);
  io::PlyReadOptions ro;
  ro.read_faces = false;
  const std::string lp = folder.existing (F::kLabeledPly, "the labelled point cloud");
  io::PlyMesh lm = io::readPly (lp, ro);
  require (lm.size () > 0, lp, "no vertices");
  require (lm.labels.size () == lm.size (), lp, "no per-vertex `label` property");
  s.points = std::move (lm.positions);
  s.labels.assign (lm.labels.begin (), lm.labels.end ());
  s.rgb =
      lm.colors.size () == s.points.size () ? lm.colors : std::vector<Color> (s.points.size (), Color{{128, 128, 128}});
  s.classes = folder.classNames ();

  const std::string sp = folder.path (F::kSuperpointsPly);
  if (isRegularFile (sp)) {
    io::PlyMesh m = io::readPly (sp, ro);
    // pcl_spnerf_segment writes the superpoint id as the `label` property of superpoints.ply.
    const std::vector<float> ids = m.labels.size () == m.size () && !m.labels.empty ()
                                       ? std::vector<float> (m.labels.begin (), m.labels.end ())
                                       : extraProperty (m, sp, {"superpoint", "segment", "superpoint_id"});
    s.sp_points = std::move (m.positions);
    s.superpoints.reserve (ids.size ());
    for (float v : ids)
      s.superpoints.push_back (std::isfinite (v) ? int (std::lround (v)) : -1);
    require (!s.sp_points.empty (), sp, "no vertices");
  }
  const std::string rp = (fs::path (dir) / "relevancy.ply").string ();
  if (isRegularFile (rp)) {
    io::PlyMesh m = io::readPly (rp, ro);
    s.relevancy = extraProperty (m, rp, {"relevancy", "score"});
    s.rel_points = std::move (m.positions);
    require (!s.rel_points.empty (), rp, "no vertices");
  }
  return s;
}

template <typename T>
void
select (std::vector<T>& v, const std::vector<std::size_t>& keep)
{
  std::vector<T> out;
  out.reserve (keep.size ());
  for (std::size_t i : keep)
    out.push_back (v[i]);
  v.swap (out);
}

/** Drops the classes named in `hide` and, when cutaway, the walls between the camera and the
  * room (from labeled.ply's labels; superpoints.ply / relevancy.ply are filtered alike when they
  * have the same number of points, i.e. the same cloud). */
void
filterScene (Scene& s, const std::vector<std::string>& hide, bool cutaway, const viz::RenderOptions& o)
{
  std::vector<int> hide_ids, cut_ids;
  for (std::size_t i = 0; i < s.classes.size (); ++i) {
    if (std::find (hide.begin (), hide.end (), s.classes[i]) != hide.end ())
      hide_ids.push_back (int (i));
    if (cutaway && (s.classes[i] == "wall" || s.classes[i] == "walls"))
      cut_ids.push_back (int (i));
  }
  if (hide_ids.empty () && cut_ids.empty ())
    return;
  const std::size_t n = s.points.size ();
  const std::vector<std::size_t> keep = viz::cutawayIndices (s.points, s.labels, hide_ids, cut_ids, o);
  if (keep.empty () || keep.size () == n)
    return; // never hide everything
  select (s.points, keep);
  select (s.rgb, keep);
  select (s.labels, keep);
  if (s.sp_points.size () == n)
    select (s.sp_points, keep), select (s.superpoints, keep);
  if (s.rel_points.size () == n)
    select (s.rel_points, keep), select (s.relevancy, keep);
}

/** Points and colours of one mode (labels, superpoints, relevancy, rgb). */
void
modeColors (const Scene& s, const std::string& mode, const std::vector<Eigen::Vector3f>*& pts,
            std::vector<Color>& colors, float& lo, float& hi)
{
  colors.clear ();
  if (mode == "superpoints") {
    pts = &s.sp_points;
    for (int id : s.superpoints)
      colors.push_back (viz::superpointColor (id));
  }
  else if (mode == "relevancy") {
    pts = &s.rel_points;
    lo = std::numeric_limits<float>::max ();
    hi = std::numeric_limits<float>::lowest ();
    for (float v : s.relevancy)
      if (std::isfinite (v))
        lo = std::min (lo, v), hi = std::max (hi, v);
    if (!(lo < hi))
      lo = 0.0f, hi = 1.0f;
    for (float v : s.relevancy)
      colors.push_back (std::isfinite (v) ? viz::heatColor ((v - lo) / (hi - lo)) : Color{{150, 150, 150}});
  }
  else if (mode == "rgb") {
    pts = &s.points;
    colors = s.rgb;
  }
  else {
    pts = &s.points;
    for (int l : s.labels)
      colors.push_back (viz::classColor (l));
  }
}

void
requireMode (const Scene& s, const std::string& dir, const std::string& mode)
{
  if (mode == "superpoints")
    require (!s.superpoints.empty (), (fs::path (dir) / "superpoints.ply").string (),
             "missing (needed by --mode superpoints)");
  if (mode == "relevancy")
    require (!s.relevancy.empty (), (fs::path (dir) / "relevancy.ply").string (),
             "missing (needed by --mode relevancy)");
}

std::string
modeTitle (const Scene& s, const std::string& mode)
{
  if (mode == "superpoints") {
    std::vector<int> ids = s.superpoints;
    std::sort (ids.begin (), ids.end ());
    const auto n = std::unique (ids.begin (), ids.end ()) - ids.begin ();
    return s.name + ": " + std::to_string (n) + " superpoints";
  }
  if (mode == "relevancy")
    return s.name + ": relevancy";
  if (mode == "rgb")
    return s.name + ": colour";
  return s.name + ": semantic labels";
}

int
snapshot (const Scene& s, const std::string& mode, const viz::RenderOptions& base, const std::string& png)
{
  viz::RenderOptions o = base;
  if (o.title.empty ())
    o.title = modeTitle (s, mode);
  const std::vector<Eigen::Vector3f>* pts = nullptr;
  std::vector<Color> colors;
  float lo = 0, hi = 1;
  modeColors (s, mode, pts, colors, lo, hi);
  if (mode == "relevancy")
    viz::renderHeatmapPNG (*pts, s.relevancy, lo, hi, "relevancy", o, png);
  else if (mode == "labels")
    viz::renderPointCloudPNG (*pts, colors, viz::classLegend (s.labels, s.classes, 20), o, png);
  else
    viz::renderPointCloudPNG (*pts, colors, {}, o, png);
  std::cout << "wrote " << png << " (" << mode << ", " << pts->size () << " points)\n";
  return app::kExitOk;
}

const char* kKeys = "keys: l = semantic labels, s = superpoints, r = relevancy, c = file colours,\n"
                    "      q = quit (PCLVisualizer's own keys also work: mouse to orbit, "
                    "+/- point size, h = its help)\n";

int
interactive (const Scene& s, std::string mode, const viz::RenderOptions& o, int exit_after_frames,
             const std::string& simulate_keys)
{
  std::cout << "pcl_spnerf_view: " << s.name << " (" << s.points.size () << " points, " << s.classes.size ()
            << " classes" << (s.superpoints.empty () ? "" : ", superpoints")
            << (s.relevancy.empty () ? "" : ", relevancy") << ")\n"
            << kKeys << std::flush;
  pcl::visualization::PCLVisualizer viewer ("pcl_spnerf_view: " + s.name);
  viewer.setBackgroundColor (1.0, 1.0, 1.0);
  viewer.setSize (o.width, o.height);
  std::vector<std::string> text_ids;

  auto show = [&] (const std::string& m) {
    const std::vector<Eigen::Vector3f>* pts = nullptr;
    std::vector<Color> colors;
    float lo = 0, hi = 1;
    modeColors (s, m, pts, colors, lo, hi);
    pcl::PointCloud<pcl::PointXYZRGB>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZRGB>);
    cloud->resize (pts->size ());
    for (std::size_t i = 0; i < pts->size (); ++i) {
      auto& p = (*cloud)[i];
      p.x = (*pts)[i].x ();
      p.y = (*pts)[i].y ();
      p.z = (*pts)[i].z ();
      p.r = colors[i][0];
      p.g = colors[i][1];
      p.b = colors[i][2];
    }
    pcl::visualization::PointCloudColorHandlerRGBField<pcl::PointXYZRGB> handler (cloud);
    // Remove + add instead of PCLVisualizer::updatePointCloud: PCL 1.13's updatePointCloud casts
    // the actor's vtkDataSetMapper to vtkPolyDataMapper (undefined behaviour, UBSan reports it).
    viewer.removePointCloud ("cloud");
    viewer.addPointCloud<pcl::PointXYZRGB> (cloud, handler, "cloud");
    viewer.setPointCloudRenderingProperties (pcl::visualization::PCL_VISUALIZER_POINT_SIZE, double (o.point_size),
                                             "cloud");
    for (const auto& id : text_ids)
      viewer.removeShape (id);
    text_ids.clear ();
    const int fs = 16;
    int y = o.height - 28;
    viewer.addText (modeTitle (s, m), 10, y, fs + 2, 0.05, 0.05, 0.05, "title");
    text_ids.push_back ("title");
    if (m == "labels")
      for (const auto& e : viz::classLegend (s.labels, s.classes, 20)) {
        y -= fs + 4;
        const std::string id = "legend" + std::to_string (text_ids.size ());
        viewer.addText ("# " + e.name, 10, y, fs, e.color[0] / 255.0, e.color[1] / 255.0, e.color[2] / 255.0, id);
        text_ids.push_back (id);
      }
    else if (m == "relevancy") {
      std::ostringstream t;
      t << "blue = " << lo << "  ...  red = " << hi;
      viewer.addText (t.str (), 10, y - fs - 4, fs, 0.1, 0.1, 0.1, "range");
      text_ids.push_back ("range");
    }
  };
  show (mode);

  // a 3/4 view from above, as the snapshots
  Eigen::Vector3f lo = s.points[0], hi = s.points[0];
  for (const auto& p : s.points)
    lo = lo.cwiseMin (p), hi = hi.cwiseMax (p);
  const Eigen::Vector3f c = 0.5f * (lo + hi);
  const Eigen::Vector3f up = o.up.normalized ();
  const Eigen::Vector3f pos = c + 3.0f * (hi - lo).norm () * viz::viewDirection (o);
  viewer.setCameraPosition (pos.x (), pos.y (), pos.z (), c.x (), c.y (), c.z (), up.x (), up.y (), up.z ());
  viewer.resetCamera ();

  std::string pending = mode;
  auto onKey = [&] (const std::string& k) {
    std::string want;
    if (k == "l")
      want = "labels";
    else if (k == "s")
      want = "superpoints";
    else if (k == "r")
      want = "relevancy";
    else if (k == "c")
      want = "rgb";
    else
      return;
    if (want == "superpoints" && s.superpoints.empty ())
      std::cout << "no superpoints.ply in this folder\n" << std::flush;
    else if (want == "relevancy" && s.relevancy.empty ())
      std::cout << "no relevancy.ply in this folder\n" << std::flush;
    else
      pending = want;
  };
  viewer.registerKeyboardCallback ([&] (const pcl::visualization::KeyboardEvent& ev) {
    if (ev.keyDown ())
      onKey (ev.getKeySym ());
  });
  int frames = 0;
  while (!viewer.wasStopped ()) {
    viewer.spinOnce (30);
    if (std::size_t (frames) < simulate_keys.size ()) // tests: one key per frame
      onKey (std::string (1, simulate_keys[std::size_t (frames)]));
    if (pending != mode) {
      mode = pending;
      show (mode);
      std::cout << "showing " << mode << "\n" << std::flush;
    }
    if (++frames >= exit_after_frames && exit_after_frames > 0)
      break;
  }
  // no viewer.close (): PCL 1.13's TerminateApp crashes (XInternAtom on a null display) when
  // the interactor never ran Start (); the destructor releases the window
  return app::kExitOk;
}

int
body (CLI::App& cli, int argc, char** argv)
{
  std::string dir, png, mode = "labels";
  std::vector<float> up{0.0f, 0.0f, 1.0f};
  viz::RenderOptions o;
  int exit_after_frames = 0;
  std::string simulate_keys;
  std::vector<std::string> hide{"ceiling"};
  bool no_cutaway = false;
  cli.description ("Shows a segmentation output folder (labeled.ply, classes.txt, optional "
                   "superpoints.ply and relevancy.ply): a PCLVisualizer window with keys "
                   "l/s/r/c, or with --snapshot an offscreen picture (needs an X server; "
                   "headless: xvfb-run -a pcl_spnerf_view ...).");
  cli.add_option ("out_dir", dir, "pcl_spnerf_segment's output folder")->required ();
  cli.add_option ("--snapshot", png, "write this PNG instead of opening a window");
  cli.add_option ("--mode", mode, "what to colour by")
      ->check (CLI::IsMember ({"labels", "superpoints", "relevancy", "rgb"}))
      ->capture_default_str ();
  cli.add_option ("--width", o.width, "picture / window width")->capture_default_str ();
  cli.add_option ("--height", o.height, "picture / window height")->capture_default_str ();
  cli.add_option ("--point-size", o.point_size, "point size in pixels")->capture_default_str ();
  cli.add_option ("--azimuth", o.azimuth_deg, "camera azimuth around the up axis (degrees)")->capture_default_str ();
  cli.add_option ("--elevation", o.elevation_deg, "camera elevation (degrees, 90 = top view)")->capture_default_str ();
  cli.add_option ("--up", up, "world up axis (x y z)")->expected (3)->capture_default_str ();
  cli.add_option ("--title", o.title, "picture title (default: folder name and mode)");
  cli.add_option ("--hide", hide, "class names (classes.txt) not drawn; '' = none")
      ->delimiter (',')
      ->capture_default_str ();
  cli.add_flag ("--no-cutaway", no_cutaway,
                "--snapshot: keep the walls (class `wall`) between the camera and the room");
  cli.add_option ("--exit-after-frames", exit_after_frames, "window mode: close after this many frames (tests)")
      ->group ("");
  cli.add_option ("--simulate-keys", simulate_keys, "window mode: press these keys, one per frame (tests)")->group ("");
  cli.parse (argc, argv);
  require (o.width >= 16 && o.height >= 16 && o.width <= 8192 && o.height <= 8192, "--width/--height",
           "must be in 16..8192");
  require (o.point_size > 0 && o.point_size <= 64, "--point-size", "must be in (0, 64]");
  o.up = Eigen::Vector3f (up[0], up[1], up[2]);
  require (o.up.allFinite () && o.up.norm () > 1e-6f, "--up", "must be a non-zero vector");

  Scene s = loadScene (dir);
  requireMode (s, dir, mode);
  hide.erase (std::remove (hide.begin (), hide.end (), std::string ()), hide.end ());
  // the cutaway depends on the camera: only for the fixed view of a snapshot
  filterScene (s, hide, !png.empty () && !no_cutaway, o);
  if (!png.empty ())
    return snapshot (s, mode, o, png);
  if (!viz::displayAvailable ()) {
    const char* d = std::getenv ("DISPLAY");
    const std::string why =
        (d == nullptr || *d == '\0') ? "DISPLAY is not set" : "cannot open DISPLAY=" + std::string (d);
    std::cerr << "pcl_spnerf_view: no display available (" << why
              << "); use --snapshot out.png or run under xvfb-run\n";
    return app::kExitFailure;
  }
  return interactive (s, mode, o, exit_after_frames, simulate_keys);
}
} // namespace

int
main (int argc, char** argv)
{
  return pcl::spnerf::app::run ("pcl_spnerf_view", argc, argv, body);
}
