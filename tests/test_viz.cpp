/*
 * pcl::spnerf::viz — offscreen renders checked on their pixels, the image helpers, and the
 * no-display guard (throws, never aborts). Runs under tests/tools/with_display.sh (xvfb-run when
 * DISPLAY is unset); set PCL_SPNERF_VIZ_KEEP=<folder> to keep the pictures.
 */
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/viz/render.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <set>

using namespace pcl::spnerf;
using viz::Color;
namespace fs = std::filesystem;

namespace
{
const Color kRed{{220, 30, 30}};
const Color kBlue{{30, 60, 220}};
const Color kGreen{{40, 180, 60}};

struct Cloud
{
  std::vector<Eigen::Vector3f> points;
  std::vector<Color> colors;
  std::vector<int> labels;
};

/** A red cube of points at x in [0, 1] and a blue one at x in [2, 3]. */
Cloud
twoCubes (int n = 14)
{
  Cloud c;
  for (int cube = 0; cube < 2; ++cube)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          c.points.emplace_back (2.0f * cube + float (i) / (n - 1), float (j) / (n - 1), float (k) / (n - 1));
          c.colors.push_back (cube == 0 ? kRed : kBlue);
          c.labels.push_back (cube);
        }
  return c;
}

bool
near (const std::uint8_t* p, const Color& c, int tol)
{
  return std::abs (int (p[0]) - c[0]) <= tol && std::abs (int (p[1]) - c[1]) <= tol &&
         std::abs (int (p[2]) - c[2]) <= tol;
}

/** Pixels within tol of c in the rectangle [x0, x1) x [y0, y1) (fractions of the size). */
std::size_t
countNear (const io::ImageRGB8& img, const Color& c, int tol = 25, double x0 = 0, double x1 = 1, double y0 = 0,
           double y1 = 1)
{
  std::size_t n = 0;
  for (int y = int (y0 * img.height); y < int (y1 * img.height); ++y)
    for (int x = int (x0 * img.width); x < int (x1 * img.width); ++x)
      n += near (&img.at (x, y), c, tol);
  return n;
}

std::size_t
countNotBackground (const io::ImageRGB8& img, const Color& bg = Color{{255, 255, 255}})
{
  std::size_t n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      n += !near (&img.at (x, y), bg, 8);
  return n;
}

void
keep (const std::string& path)
{
  const char* dir = std::getenv ("PCL_SPNERF_VIZ_KEEP");
  if (dir == nullptr || *dir == '\0')
    return;
  fs::create_directories (dir);
  fs::copy_file (path, fs::path (dir) / fs::path (path).filename (), fs::copy_options::overwrite_existing);
}

bool
noTempFiles (const std::string& dir)
{
  for (const auto& e : fs::directory_iterator (dir))
    if (e.path ().filename ().string ().find (".tmp.") != std::string::npos)
      return false;
  return true;
}

/** Sets or unsets DISPLAY for the scope, restoring it after. */
class DisplayOverride
{
public:
  explicit DisplayOverride (const char* value)
  {
    if (const char* d = std::getenv ("DISPLAY"))
      saved_ = d;
    if (value == nullptr)
      unsetenv ("DISPLAY");
    else
      setenv ("DISPLAY", value, 1);
  }
  ~DisplayOverride ()
  {
    if (saved_)
      setenv ("DISPLAY", saved_->c_str (), 1);
    else
      unsetenv ("DISPLAY");
  }

private:
  std::optional<std::string> saved_;
};
} // namespace

// ---------------------------------------------------------------------------------------------
TEST (VizColors, PaletteIsFixedDistinctAndHashedBeyond)
{
  std::set<Color> seen;
  for (int i = 0; i < 40; ++i)
    seen.insert (viz::classColor (i));
  EXPECT_EQ (seen.size (), 40u);
  EXPECT_EQ (viz::classColor (0), (Color{{174, 199, 232}})); // NYU40 wall
  EXPECT_EQ (viz::classColor (1), (Color{{152, 223, 138}})); // floor
  EXPECT_EQ (viz::classColor (57), viz::classColor (57));
  EXPECT_NE (viz::classColor (57), viz::classColor (58));
  EXPECT_EQ (viz::classColor (-1), (Color{{160, 160, 160}}));
  std::set<Color> sp;
  for (int i = 0; i < 200; ++i) {
    const Color c = viz::superpointColor (i);
    EXPECT_GE (std::max ({c[0], c[1], c[2]}), 170) << "superpoint colours are bright";
    sp.insert (c);
  }
  EXPECT_GE (sp.size (), 195u);
  // turbo: dark blue-purple at 0, dark red at 1, green-yellow in the middle
  const Color lo = viz::heatColor (0.1f), hi = viz::heatColor (0.95f), mid = viz::heatColor (0.5f);
  EXPECT_GT (lo[2], 2 * lo[0]);
  EXPECT_GT (hi[0], 2 * hi[2]);
  EXPECT_GT (mid[1], 180);
  EXPECT_LT (int (viz::heatColor (0.0f)[0]) + viz::heatColor (0.0f)[1] + viz::heatColor (0.0f)[2], 150) << "dark ends";
  EXPECT_EQ (viz::heatColor (-3.0f), viz::heatColor (0.0f));
  EXPECT_EQ (viz::heatColor (7.0f), viz::heatColor (1.0f));
}

TEST (VizColors, ClassLegendMostFrequentFirst)
{
  const auto legend = viz::classLegend ({2, 2, 2, 0, -1, 5, 5}, {"wall", "floor", "chair"}, 20);
  ASSERT_EQ (legend.size (), 3u);
  EXPECT_EQ (legend[0].name, "chair");
  EXPECT_EQ (legend[0].color, viz::classColor (2));
  EXPECT_EQ (legend[1].name, "class 5");
  EXPECT_EQ (legend[2].name, "wall");
  EXPECT_EQ (viz::classLegend ({1, 2, 3}, {}, 2).size (), 2u);
}

/** The obvious PCA picture: mean and covariance of every pixel in double (one rank-1 update per
  * pixel), the eigenvectors of the three largest eigenvalues (sign: largest entry positive),
  * each channel stretched between its 1st and 99th percentile. featurePCAImage's twin for maps
  * of at most 8192 pixels (which it does not subsample). */
io::ImageRGB8
naivePCAImage (const std::vector<float>& f, int w, int h, int dim)
{
  const std::size_t n = std::size_t (w) * std::size_t (h);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero (dim);
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < dim; ++d)
      mean[d] += f[i * std::size_t (dim) + std::size_t (d)];
  mean /= double (n);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero (dim, dim);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        cov (a, b) += (f[i * std::size_t (dim) + std::size_t (a)] - mean[a]) *
                      (f[i * std::size_t (dim) + std::size_t (b)] - mean[b]) / double (n);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es (cov);
  io::ImageRGB8 out (w, h);
  for (int c = 0; c < 3; ++c) {
    Eigen::VectorXd v = es.eigenvectors ().col (dim - 1 - c);
    Eigen::Index arg;
    v.cwiseAbs ().maxCoeff (&arg);
    if (v[arg] < 0)
      v = -v;
    std::vector<double> p (n);
    for (std::size_t i = 0; i < n; ++i)
      for (int d = 0; d < dim; ++d)
        p[i] += v[d] * (f[i * std::size_t (dim) + std::size_t (d)] - mean[d]);
    std::vector<double> sorted = p;
    std::sort (sorted.begin (), sorted.end ());
    const double lo = sorted[std::size_t (0.01 * double (n - 1) + 0.5)];
    const double hi = sorted[std::size_t (0.99 * double (n - 1) + 0.5)];
    for (std::size_t i = 0; i < n; ++i)
      out.data[i * 3 + std::size_t (c)] =
          std::uint8_t (std::lround (std::clamp ((p[i] - lo) / (hi - lo), 0.0, 1.0) * 255.0));
  }
  return out;
}

TEST (VizImages, FeaturePCAMatchesTheNaiveTwin)
{
  // Three regions with distinct features plus noise: three well separated components.
  const int w = 40, h = 30, dim = 24;
  std::vector<float> f (std::size_t (w) * h * dim);
  std::mt19937 rng (5);
  std::normal_distribution<float> noise (0.0f, 0.05f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int d = 0; d < dim; ++d) {
        const int region = x < w / 3 ? 0 : (y < h / 2 ? 1 : 2);
        const float base = region == 0 ? std::sin (0.7f * d) : region == 1 ? std::cos (1.3f * d) : 0.3f * (d % 5);
        f[(std::size_t (y) * w + x) * dim + std::size_t (d)] = base + 0.5f * float (x) / float (w) + noise (rng);
      }
  const io::ImageRGB8 fast = viz::featurePCAImage (f.data (), w, h, dim);
  const io::ImageRGB8 ref = naivePCAImage (f, w, h, dim);
  ASSERT_EQ (fast.data.size (), ref.data.size ());
  int worst = 0;
  for (std::size_t i = 0; i < ref.data.size (); ++i)
    worst = std::max (worst, std::abs (int (fast.data[i]) - int (ref.data[i])));
  EXPECT_LE (worst, 2) << "float covariance against double: at most 2 levels of 255 apart";
}

TEST (VizImages, FeaturePCASeparatesTwoRegions)
{
  const int w = 32, h = 24, dim = 16;
  std::vector<float> f (std::size_t (w) * h * dim);
  std::mt19937 rng (3);
  std::normal_distribution<float> noise (0.0f, 0.02f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int d = 0; d < dim; ++d) {
        const float base = x < w / 2 ? std::sin (0.7f * d) : std::cos (1.3f * d);
        f[(std::size_t (y) * w + x) * dim + d] = base + noise (rng);
      }
  const io::ImageRGB8 img = viz::featurePCAImage (f.data (), w, h, dim);
  ASSERT_EQ (img.width, w);
  ASSERT_EQ (img.height, h);
  auto mean = [&] (int x0, int x1) {
    double m[3] = {0, 0, 0};
    for (int y = 0; y < h; ++y)
      for (int x = x0; x < x1; ++x)
        for (int c = 0; c < 3; ++c)
          m[c] += img.at (x, y, c);
    for (double& v : m)
      v /= double (h * (x1 - x0));
    return std::array<double, 3>{m[0], m[1], m[2]};
  };
  const auto a = mean (1, w / 2 - 1), b = mean (w / 2 + 1, w - 1);
  const double dist = std::fabs (a[0] - b[0]) + std::fabs (a[1] - b[1]) + std::fabs (a[2] - b[2]);
  EXPECT_GT (dist, 150.0) << "the two regions get clearly different colours";
  // first component: one region dark, the other bright
  EXPECT_GT (std::fabs (a[0] - b[0]), 150.0);
  EXPECT_THROW (viz::featurePCAImage (nullptr, w, h, dim), InputError);
}

TEST (VizImages, DepthAndFloatRGB)
{
  const int w = 10, h = 4;
  std::vector<float> depth (w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      depth[std::size_t (y * w + x)] = x == 0 ? 0.0f : float (x);
  depth[5] = std::nanf ("");
  const io::ImageRGB8 d = viz::depthImage (depth.data (), w, h);
  EXPECT_EQ (d.at (0, 1, 0) + d.at (0, 1, 1) + d.at (0, 1, 2), 0) << "invalid depth is black";
  EXPECT_EQ (d.at (5, 0, 0) + d.at (5, 0, 1) + d.at (5, 0, 2), 0) << "NaN depth is black";
  EXPECT_GT (d.at (2, 1, 2), d.at (2, 1, 0)) << "near is blue";
  EXPECT_GT (d.at (1, 1, 0) + d.at (1, 1, 1) + d.at (1, 1, 2), 0) << "valid depth is never black";
  EXPECT_GT (d.at (9, 1, 0), d.at (9, 1, 2)) << "far is red";
  const io::ImageRGB8 fixed = viz::depthImage (depth.data (), w, h, 20.0f);
  EXPECT_NE (fixed.data, d.data);

  const std::vector<float> rgb = {0.0f, 0.5f, 1.0f, 2.0f, -1.0f, 0.25f};
  const io::ImageRGB8 c = viz::imageFromFloatRGB (rgb.data (), 2, 1);
  EXPECT_EQ (c.data, (std::vector<std::uint8_t>{0, 128, 255, 255, 0, 64}));
}

TEST (VizImages, ComposeGridSizesAndCaptions)
{
  io::ImageRGB8 a (20, 10, 0), b (40, 20, 100), c (20, 10, 200);
  const io::ImageRGB8 g = viz::composeGrid ({a, b, c}, 2);
  EXPECT_EQ (g.width, 2 * 20 + 3 * 4);
  EXPECT_EQ (g.height, 2 * 10 + 3 * 4);
  EXPECT_EQ (g.at (4, 4, 0), 0);            // first tile
  EXPECT_EQ (g.at (4 + 24 + 5, 9, 0), 100); // second tile, resized to 20 x 10
  EXPECT_EQ (g.at (4, 4 + 14 + 5, 0), 200); // third tile, second row
  EXPECT_EQ (g.at (1, 1, 0), 255);          // gap = background

  const io::ImageRGB8 gc = viz::composeGrid ({a, b, c}, 3, {"RGB", "depth 1.5m", "x"}, 64, 32, 2);
  EXPECT_EQ (gc.width, 3 * 64 + 4 * 2);
  const int cap_h = 5 * 2 + 6;
  EXPECT_EQ (gc.height, 32 + cap_h + 2 * 2);
  std::size_t ink = 0;
  for (int y = 2 + 32; y < gc.height; ++y)
    for (int x = 0; x < gc.width; ++x)
      ink += gc.at (x, y, 0) == 0 && gc.at (x, y, 1) == 0 && gc.at (x, y, 2) == 0;
  EXPECT_GT (ink, 60u) << "captions are drawn";
  EXPECT_THROW (viz::composeGrid ({a, b}, 2, {"only one"}), InputError);
  EXPECT_THROW (viz::composeGrid ({}, 2), InputError);
  EXPECT_EQ (viz::textWidth ("abc", 2), 3 * 8 - 2);
}

// ---------------------------------------------------------------------------------------------
TEST (VizDisplay, NoDisplayIsReportedAndRenderThrowsInsteadOfAborting)
{
  const Cloud c = twoCubes (4);
  const std::string dir = test::makeTempDir ("viz_nodisplay");
  const std::string png = dir + "/x.png";
  for (const char* value : {static_cast<const char*> (nullptr), ":4711", ""}) {
    DisplayOverride d (value);
    EXPECT_FALSE (viz::displayAvailable ()) << (value ? value : "(unset)");
    try {
      viz::renderPointCloudPNG (c.points, c.colors, {}, viz::RenderOptions (), png);
      ADD_FAILURE () << "expected an exception";
    }
    catch (const std::runtime_error& e) {
      EXPECT_NE (std::string (e.what ()).find ("no X display"), std::string::npos) << e.what ();
      EXPECT_NE (std::string (e.what ()).find ("xvfb-run"), std::string::npos) << e.what ();
    }
    EXPECT_THROW (viz::plotCurves ({{"a", {0, 1}, {0, 1}}}, "x", "y", viz::PlotOptions ()), std::runtime_error);
    EXPECT_FALSE (fs::exists (png));
  }
  // the tests run with a display (tests/tools/with_display.sh): the real one is back
  EXPECT_TRUE (viz::displayAvailable ()) << "DISPLAY=" << (std::getenv ("DISPLAY") ? std::getenv ("DISPLAY") : "");
}

TEST (VizRender, BadInputsThrowInputError)
{
  ASSERT_TRUE (viz::displayAvailable ());
  const Cloud c = twoCubes (3);
  const std::string dir = test::makeTempDir ("viz_bad");
  viz::RenderOptions o;
  o.width = 64;
  o.height = 48;
  EXPECT_THROW (viz::renderPointCloudPNG ({}, {}, {}, o, dir + "/a.png"), InputError);
  auto colors = c.colors;
  colors.pop_back ();
  try {
    viz::renderPointCloudPNG (c.points, colors, {}, o, dir + "/b.png");
    ADD_FAILURE () << "expected InputError";
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("b.png"), std::string::npos) << e.what ();
  }
  try {
    viz::renderPointCloudPNG (c.points, c.colors, {}, o, "/nonexistent_dir_spnerf/c.png");
    ADD_FAILURE () << "expected InputError";
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("/nonexistent_dir_spnerf/c.png"), std::string::npos);
  }
  EXPECT_THROW (viz::renderHeatmapPNG (c.points, {1.0f, 2.0f}, 0, 1, "v", o, dir + "/d.png"), InputError);
  EXPECT_THROW (viz::plotCurvesPNG ({}, "x", "y", viz::PlotOptions (), dir + "/e.png"), InputError);
  EXPECT_THROW (viz::plotCurvesPNG ({{"a", {0, 1, 2}, {0, 1}}}, "x", "y", viz::PlotOptions (), dir + "/f.png"),
                InputError);
  viz::PlotOptions logy;
  logy.log_y = true;
  EXPECT_THROW (viz::plotCurvesPNG ({{"a", {0, 1}, {0, 1}}}, "x", "y", logy, dir + "/g.png"), InputError);
  EXPECT_TRUE (fs::is_empty (dir));
}

TEST (VizRender, TwoColouredClustersWithLegend)
{
  ASSERT_TRUE (viz::displayAvailable ());
  const Cloud c = twoCubes ();
  const std::string dir = test::makeTempDir ("viz_cloud");
  const std::string png = dir + "/viz_two_clusters.png";
  viz::RenderOptions o;
  o.width = 640;
  o.height = 480;
  o.point_size = 4;
  o.title = "two clusters";
  // the legend lists a third class that is not in the cloud: its swatch proves the legend
  const std::vector<viz::LegendEntry> legend = {{"red cube", kRed}, {"blue cube", kBlue}, {"green", kGreen}};
  viz::renderPointCloudPNG (c.points, c.colors, legend, o, png);
  keep (png);
  ASSERT_TRUE (isRegularFile (png));
  EXPECT_TRUE (noTempFiles (dir));
  const io::ImageRGB8 img = io::readImageRGB8 (png);
  ASSERT_EQ (img.width, 640);
  ASSERT_EQ (img.height, 480);
  const std::size_t total = img.pixels ();
  const std::size_t fg = countNotBackground (img);
  const std::size_t red = countNear (img, kRed), blue = countNear (img, kBlue);
  EXPECT_GT (fg, total / 20) << "not blank";
  EXPECT_GT (red, total / 50);
  EXPECT_GT (blue, total / 50);
  EXPECT_GT (double (red + blue), 0.7 * double (fg)) << "the dominant colours are the clusters' (unlit)";
  EXPECT_GT (countNear (img, kGreen, 10, 0.5, 1.0, 0.0, 0.6), 20u) << "legend swatch";
  EXPECT_EQ (countNear (img, kGreen, 10, 0.0, 0.5, 0.0, 1.0), 0u) << "no green in the cloud area";
  // red cube is at smaller x: with the default view from (-60 deg azimuth) it is on the left
  double rx = 0, bx = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (near (&img.at (x, y), kRed, 25))
        rx += x;
      if (near (&img.at (x, y), kBlue, 25))
        bx += x;
    }
  EXPECT_LT (rx / double (red), bx / double (blue));
  // title ink near the top centre
  std::size_t dark = 0;
  for (int y = 0; y < img.height / 12; ++y)
    for (int x = img.width / 3; x < 2 * img.width / 3; ++x)
      dark += img.at (x, y, 0) < 100 && img.at (x, y, 1) < 100 && img.at (x, y, 2) < 100;
  EXPECT_GT (dark, 30u) << "title";
}

TEST (VizRender, UpAxisAndOrthoOptions)
{
  ASSERT_TRUE (viz::displayAvailable ());
  Cloud c = twoCubes (8);
  // y-up copy of the scene: same picture as z-up when `up` follows
  viz::RenderOptions z;
  z.width = 320;
  z.height = 240;
  z.ortho = true;
  const io::ImageRGB8 a = viz::renderPointCloud (c.points, c.colors, {}, z);
  for (auto& p : c.points)
    p = Eigen::Vector3f (p.x (), p.z (), -p.y ());
  viz::RenderOptions y = z;
  y.up = Eigen::Vector3f (0, 1, 0);
  const io::ImageRGB8 b = viz::renderPointCloud (c.points, c.colors, {}, y);
  ASSERT_EQ (a.data.size (), b.data.size ());
  EXPECT_GT (countNear (a, kRed), 500u);
  EXPECT_GT (countNear (b, kRed), 500u);
  EXPECT_NEAR (double (countNear (a, kRed)), double (countNear (b, kRed)), 0.1 * double (countNear (a, kRed)));
}

TEST (VizRender, HeatmapShowsBothEndsAndScalarBar)
{
  ASSERT_TRUE (viz::displayAvailable ());
  const Cloud c = twoCubes ();
  std::vector<float> v;
  for (const auto& p : c.points)
    v.push_back (p.x () / 3.0f);
  const std::string dir = test::makeTempDir ("viz_heat");
  const std::string png = dir + "/viz_heatmap.png";
  viz::RenderOptions o;
  o.width = 640;
  o.height = 480;
  o.title = "relevancy of \"red\"";
  viz::renderHeatmapPNG (c.points, v, 0.0f, 1.0f, "relevancy", o, png);
  keep (png);
  const io::ImageRGB8 img = io::readImageRGB8 (png);
  const Color lo = viz::heatColor (0.0f), hi = viz::heatColor (1.0f);
  EXPECT_GT (countNear (img, lo, 20, 0.0, 0.85), 200u) << "low end in the cloud";
  EXPECT_GT (countNear (img, hi, 20, 0.0, 0.85), 200u) << "high end in the cloud";
  EXPECT_GT (countNear (img, lo, 20, 0.85, 1.0), 20u) << "scalar bar (low end)";
  EXPECT_GT (countNear (img, hi, 20, 0.85, 1.0), 20u) << "scalar bar (high end)";
  // lo >= hi: the data range
  const io::ImageRGB8 auto_range = viz::renderHeatmap (c.points, v, 1.0f, 1.0f, "auto", o);
  EXPECT_GT (countNear (auto_range, hi, 20, 0.0, 0.85), 200u);
}

TEST (VizRender, SideBySideSharesTheCamera)
{
  ASSERT_TRUE (viz::displayAvailable ());
  const Cloud c = twoCubes ();
  const std::vector<Color> left (c.points.size (), kRed), right (c.points.size (), kBlue);
  const std::string dir = test::makeTempDir ("viz_side");
  const std::string png = dir + "/viz_side_by_side.png";
  viz::RenderOptions o;
  o.width = 400;
  o.height = 300;
  o.title = "ground truth vs prediction";
  viz::renderSideBySidePNG (c.points, left, right, "ground truth", "prediction", {{"blue", kBlue}}, o, png);
  keep (png);
  const io::ImageRGB8 img = io::readImageRGB8 (png);
  ASSERT_EQ (img.width, 800);
  ASSERT_EQ (img.height, 300);
  const std::size_t lr = countNear (img, kRed, 25, 0.0, 0.5), lb = countNear (img, kBlue, 25, 0.0, 0.5);
  const std::size_t rr = countNear (img, kRed, 25, 0.5, 1.0), rb = countNear (img, kBlue, 25, 0.5, 1.0);
  EXPECT_GT (lr, 2000u);
  EXPECT_EQ (lb, 0u);
  EXPECT_GT (rb, 2000u);
  EXPECT_EQ (rr, 0u);
  // one camera: the same silhouette in both panels
  EXPECT_NEAR (double (lr), double (rb), 0.15 * double (lr));
}

TEST (VizPlot, CurvesAreDrawnInTheirColours)
{
  ASSERT_TRUE (viz::displayAvailable ());
  viz::Curve loss{"loss", {}, {}, Color{{200, 20, 20}}, 3.0f};
  viz::Curve psnr{"val", {}, {}, Color{{20, 20, 200}}, 3.0f};
  for (int i = 0; i <= 100; ++i) {
    loss.xs.push_back (i);
    loss.ys.push_back (1.0 / (1.0 + 0.1 * i));
    psnr.xs.push_back (i);
    psnr.ys.push_back (0.2 + 0.5 * i / 100.0);
  }
  const std::string dir = test::makeTempDir ("viz_plot");
  const std::string png = dir + "/viz_curves.png";
  viz::PlotOptions o;
  o.width = 640;
  o.height = 400;
  o.title = "training";
  viz::plotCurvesPNG ({loss, psnr}, "iteration", "value", o, png);
  keep (png);
  const io::ImageRGB8 img = io::readImageRGB8 (png);
  ASSERT_EQ (img.width, 640);
  ASSERT_EQ (img.height, 400);
  EXPECT_GT (countNotBackground (img), 2000u);
  EXPECT_GT (countNear (img, loss.color, 40), 300u);
  EXPECT_GT (countNear (img, psnr.color, 40), 300u);
  viz::PlotOptions logy = o;
  logy.log_y = true;
  logy.title = "log";
  const io::ImageRGB8 l = viz::plotCurves ({loss}, "iteration", "loss", logy);
  EXPECT_GT (countNear (l, loss.color, 40), 300u);
  EXPECT_EQ (countNear (l, psnr.color, 40), 0u);
}

// The demo room: the pictures a person looks at (labels with legend, ground truth beside a noisy
// "prediction", a relevancy heat map, a captioned grid of one view's images).
TEST (VizRender, DemoRoomPictures)
{
  ASSERT_TRUE (viz::displayAvailable ());
  simulation::SyntheticSceneConfig cfg;
  cfg.views = 4;
  cfg.width = 200;
  cfg.height = 150;
  cfg.points = 120000;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (cfg);
  const auto& names = scene.class_names;
  auto id = [&] (const std::string& n) { return int (std::find (names.begin (), names.end (), n) - names.begin ()); };
  const std::vector<int> all_labels (scene.cloud.labels.begin (), scene.cloud.labels.end ());
  viz::RenderOptions o;
  o.width = 900;
  o.height = 680;
  o.point_size = 2.5f;
  const auto kept = viz::cutawayIndices (scene.cloud.positions, all_labels, {id ("ceiling")}, {id ("wall")}, o);
  ASSERT_LT (kept.size (), scene.cloud.size ());
  ASSERT_GT (kept.size (), scene.cloud.size () / 3);
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> labels;
  std::vector<Color> gt, pred;
  std::mt19937 rng (5);
  std::uniform_real_distribution<float> u (0.0f, 1.0f);
  for (std::size_t i : kept) {
    pts.push_back (scene.cloud.positions[i]);
    labels.push_back (all_labels[i]);
    gt.push_back (viz::classColor (all_labels[i]));
    // a "prediction": the chair is taken for a sofa, 5% noise
    int p = all_labels[i] == id ("chair") ? id ("sofa") : all_labels[i];
    if (u (rng) < 0.05f)
      p = int (u (rng) * float (names.size ())) % int (names.size ());
    pred.push_back (viz::classColor (p));
  }
  const auto legend = viz::classLegend (labels, names);
  ASSERT_GE (legend.size (), 8u);
  EXPECT_TRUE (std::any_of (legend.begin (), legend.end (), [] (const auto& e) { return e.name == "floor"; }));
  EXPECT_TRUE (std::none_of (legend.begin (), legend.end (), [] (const auto& e) { return e.name == "ceiling"; }));
  const std::string dir = test::makeTempDir ("viz_demo");

  o.title = "demo room: semantic labels";
  const std::string labels_png = dir + "/demo_labels.png";
  viz::renderPointCloudPNG (pts, gt, legend, o, labels_png);
  keep (labels_png);
  const io::ImageRGB8 img = io::readImageRGB8 (labels_png);
  EXPECT_GT (countNotBackground (img), img.pixels () / 4);
  for (const char* cls : {"floor", "wall", "table", "sofa"})
    EXPECT_GT (countNear (img, viz::classColor (id (cls)), 6, 0.0, 0.75), 200u) << cls;
  EXPECT_EQ (countNear (img, viz::classColor (id ("ceiling")), 0, 0.0, 0.7), 0u) << "ceiling hidden";

  o.title = "";
  const std::string side_png = dir + "/demo_gt_vs_pred.png";
  viz::renderSideBySidePNG (pts, gt, pred, "ground truth", "prediction (chair -> sofa)", legend, o, side_png);
  keep (side_png);
  const io::ImageRGB8 side = io::readImageRGB8 (side_png);
  const Color chair = viz::classColor (id ("chair"));
  EXPECT_GT (countNear (side, chair, 0, 0.0, 0.5), 100u);
  EXPECT_LT (countNear (side, chair, 0, 0.5, 0.85), countNear (side, chair, 0, 0.0, 0.5) / 5);

  std::vector<float> rel;
  Eigen::Vector3f sofa_c = Eigen::Vector3f::Zero ();
  int ns = 0;
  for (std::size_t i = 0; i < pts.size (); ++i)
    if (labels[i] == id ("sofa"))
      sofa_c += pts[i], ++ns;
  sofa_c /= float (std::max (1, ns));
  for (const auto& p : pts)
    rel.push_back (std::exp (-(p - sofa_c).squaredNorm () / 0.8f));
  o.title = "relevancy of \"sofa\"";
  const std::string heat_png = dir + "/demo_relevancy.png";
  viz::renderHeatmapPNG (pts, rel, 0.0f, 1.0f, "relevancy", o, heat_png);
  keep (heat_png);
  const io::ImageRGB8 heat = io::readImageRGB8 (heat_png);
  EXPECT_GT (countNear (heat, viz::heatColor (1.0f), 30, 0.0, 0.85), 100u);

  // PCL_SPNERF_VIZ_KEEP: also a segmentation-like output folder of the demo room for
  // pcl_spnerf_view (labeled.ply, classes.txt, superpoints.ply = 0.3 m cells, relevancy.ply)
  if (const char* kdir = std::getenv ("PCL_SPNERF_VIZ_KEEP")) {
    const std::string out = std::string (kdir) + "/demo_out";
    fs::create_directories (out);
    io::PlyMesh m;
    m.positions = scene.cloud.positions;
    m.colors = scene.cloud.colors;
    m.labels = scene.cloud.labels;
    io::writePly (out + "/labeled.ply", m);
    std::string cls;
    for (const auto& n : names)
      cls += n + "\n";
    writeTextFileAtomic (out + "/classes.txt", cls);
    io::PlyMesh sp = m, rp = m;
    sp.labels.clear ();
    rp.labels.clear ();
    auto& spv = sp.extra["superpoint"];
    auto& rv = rp.extra["relevancy"];
    for (const auto& p : m.positions) {
      const Eigen::Vector3i c = (p / 0.3f).array ().floor ().cast<int> ();
      spv.push_back (float ((c.x () + 50) + 100 * (c.y () + 50) + 10000 * (c.z () + 50)));
      rv.push_back (std::exp (-(p - sofa_c).squaredNorm () / 0.8f));
    }
    io::writePly (out + "/superpoints.ply", sp);
    io::writePly (out + "/relevancy.ply", rp);
  }

  // one view: colour, depth, labels, a "feature" map (rgb + position) in PCA colours
  const io::ImageRGB8& rgb = scene.rgb[0];
  const io::DepthImage& depth = scene.depth[0];
  io::ImageRGB8 lab (rgb.width, rgb.height);
  std::vector<float> feat (rgb.pixels () * 6);
  for (int y = 0; y < rgb.height; ++y)
    for (int x = 0; x < rgb.width; ++x) {
      const Color c = viz::classColor (scene.labels[0].at (x, y));
      for (int k = 0; k < 3; ++k)
        lab.at (x, y, k) = c[std::size_t (k)];
      float* f = &feat[(std::size_t (y) * rgb.width + x) * 6];
      for (int k = 0; k < 3; ++k)
        f[k] = rgb.at (x, y, k) / 255.0f;
      f[3] = float (scene.labels[0].at (x, y) % 5);
      f[4] = float (scene.labels[0].at (x, y) % 3);
      f[5] = depth.at (x, y);
    }
  const io::ImageRGB8 grid = viz::composeGrid ({rgb, viz::depthImage (depth.data.data (), depth.width, depth.height),
                                                lab, viz::featurePCAImage (feat.data (), rgb.width, rgb.height, 6)},
                                               2, {"rgb", "depth", "labels", "features (pca)"}, 0, 0, 6);
  const std::string grid_png = dir + "/demo_view_grid.png";
  io::writePNG (grid_png, grid);
  keep (grid_png);
  EXPECT_EQ (grid.width, 2 * rgb.width + 3 * 6);

  // training curves
  viz::Curve loss{"train loss", {}, {}}, val{"held-out loss", {}, {}};
  for (int i = 1; i <= 200; ++i) {
    loss.xs.push_back (i * 10);
    loss.ys.push_back (0.02 + 1.0 / (1.0 + 0.05 * i) + 0.01 * std::sin (i * 0.7));
    val.xs.push_back (i * 10);
    val.ys.push_back (0.05 + 1.1 / (1.0 + 0.04 * i));
  }
  viz::PlotOptions po;
  po.title = "radiance field training";
  po.log_y = true;
  const std::string curves_png = dir + "/demo_curves.png";
  viz::plotCurvesPNG ({loss, val}, "step", "loss", po, curves_png);
  keep (curves_png);
  EXPECT_GT (countNotBackground (io::readImageRGB8 (curves_png)), 3000u);
}

TEST (VizCutaway, ClipTopDropsTheUpperPartAlongUp)
{
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i <= 100; ++i)
    pts.emplace_back (0.3f * float (i % 7), 1.f, 0.01f * float (i)); // heights 0 .. 1
  pts.emplace_back (0.f, 0.f, std::numeric_limits<float>::quiet_NaN ());
  viz::RenderOptions o;
  const auto all = viz::cutawayIndices (pts, {}, {}, {}, o);
  EXPECT_EQ (all.size (), pts.size ()); // no clip: everything, the NaN point too
  const auto kept = viz::cutawayIndices (pts, {}, {}, {}, o, 0.2f, 0.25f);
  ASSERT_EQ (kept.size (), 76u); // heights 0.00 .. 0.75
  for (std::size_t i : kept)
    EXPECT_LE (pts[i].z (), 0.75f + 1e-6f);
  o.up = Eigen::Vector3f::UnitX (); // another up axis: the same rule along x
  const auto kx = viz::cutawayIndices (pts, {}, {}, {}, o, 0.2f, 0.5f);
  for (std::size_t i : kx)
    EXPECT_LE (pts[i].x (), 0.9f + 1e-6f);
  EXPECT_LT (kx.size (), pts.size () - 1);
}
