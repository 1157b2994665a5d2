/*
 * pcl_spnerf — viz: colour maps and plain-C++ image helpers (no VTK).
 */
#include <pcl/spnerf/clip/preprocess.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/viz/render.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>

namespace pcl
{
namespace spnerf
{
namespace viz
{
namespace
{
// ScanNet's create_color_palette() (NYU40 classes 1..40), without entry 0 (unannotated).
constexpr std::uint8_t kNyu40[40][3] = {
    {174, 199, 232}, {152, 223, 138}, {31, 119, 180},  {255, 187, 120}, {188, 189, 34},  {140, 86, 75},
    {255, 152, 150}, {214, 39, 40},   {197, 176, 213}, {148, 103, 189}, {196, 156, 148}, {23, 190, 207},
    {178, 76, 76},   {247, 182, 210}, {66, 188, 102},  {219, 219, 141}, {140, 57, 197},  {202, 185, 52},
    {51, 176, 203},  {200, 54, 131},  {92, 193, 61},   {78, 71, 183},   {172, 114, 82},  {255, 127, 14},
    {91, 163, 138},  {153, 98, 156},  {140, 153, 101}, {158, 218, 229}, {100, 125, 154}, {178, 127, 135},
    {120, 185, 128}, {146, 111, 194}, {44, 160, 44},   {112, 128, 144}, {96, 207, 209},  {227, 119, 194},
    {213, 92, 176},  {94, 106, 211},  {82, 84, 163},   {100, 85, 144}};

std::uint32_t
mix (std::uint32_t h)
{
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

Color
hsvColor (float h, float s, float v)
{
  h = h - std::floor (h);
  const float c = v * s;
  const float hp = h * 6.0f;
  const float x = c * (1.0f - std::fabs (std::fmod (hp, 2.0f) - 1.0f));
  float r = 0, g = 0, b = 0;
  switch (int (hp) % 6) {
    case 0:
      r = c;
      g = x;
      break;
    case 1:
      r = x;
      g = c;
      break;
    case 2:
      g = c;
      b = x;
      break;
    case 3:
      g = x;
      b = c;
      break;
    case 4:
      r = x;
      b = c;
      break;
    default:
      r = c;
      b = x;
      break;
  }
  const float m = v - c;
  auto q = [m] (float u) { return std::uint8_t (std::lround (std::clamp (u + m, 0.0f, 1.0f) * 255.0f)); };
  return {q (r), q (g), q (b)};
}

Color
hashedBright (std::uint32_t id, std::uint32_t salt)
{
  const std::uint32_t h = mix (id * 2654435761U + salt);
  const float hue = float (h & 0xffff) / 65536.0f;
  const float sat = 0.55f + 0.45f * float ((h >> 16) & 0xff) / 255.0f;
  const float val = 0.70f + 0.30f * float ((h >> 24) & 0xff) / 255.0f;
  return hsvColor (hue, sat, val);
}

std::uint8_t
to8 (float v)
{
  return std::uint8_t (std::lround (std::clamp (v, 0.0f, 1.0f) * 255.0f));
}

/** Value at quantile q of v (copied; v may be reordered). */
float
quantile (std::vector<float>& v, double q)
{
  if (v.empty ())
    return 0.0f;
  const std::size_t k = std::min (v.size () - 1, std::size_t (q * double (v.size () - 1) + 0.5));
  std::nth_element (v.begin (), v.begin () + std::ptrdiff_t (k), v.end ());
  return v[k];
}

// A 3x5 bitmap font: per character 5 rows of 3 columns, '#' = ink.
const std::unordered_map<char, const char*>&
fontRows ()
{
  static const std::unordered_map<char, const char*> m = {
      {'A', ".#."
            "#.#"
            "###"
            "#.#"
            "#.#"},
      {'B', "##."
            "#.#"
            "##."
            "#.#"
            "##."},
      {'C', ".##"
            "#.."
            "#.."
            "#.."
            ".##"},
      {'D', "##."
            "#.#"
            "#.#"
            "#.#"
            "##."},
      {'E', "###"
            "#.."
            "##."
            "#.."
            "###"},
      {'F', "###"
            "#.."
            "##."
            "#.."
            "#.."},
      {'G', ".##"
            "#.."
            "#.#"
            "#.#"
            ".##"},
      {'H', "#.#"
            "#.#"
            "###"
            "#.#"
            "#.#"},
      {'I', "###"
            ".#."
            ".#."
            ".#."
            "###"},
      {'J', "..#"
            "..#"
            "..#"
            "#.#"
            ".#."},
      {'K', "#.#"
            "#.#"
            "##."
            "#.#"
            "#.#"},
      {'L', "#.."
            "#.."
            "#.."
            "#.."
            "###"},
      {'M', "#.#"
            "###"
            "###"
            "#.#"
            "#.#"},
      {'N', "##."
            "#.#"
            "#.#"
            "#.#"
            "#.#"},
      {'O', ".#."
            "#.#"
            "#.#"
            "#.#"
            ".#."},
      {'P', "##."
            "#.#"
            "##."
            "#.."
            "#.."},
      {'Q', ".#."
            "#.#"
            "#.#"
            "##."
            ".##"},
      {'R', "##."
            "#.#"
            "##."
            "#.#"
            "#.#"},
      {'S', ".##"
            "#.."
            ".#."
            "..#"
            "##."},
      {'T', "###"
            ".#."
            ".#."
            ".#."
            ".#."},
      {'U', "#.#"
            "#.#"
            "#.#"
            "#.#"
            "###"},
      {'V', "#.#"
            "#.#"
            "#.#"
            "#.#"
            ".#."},
      {'W', "#.#"
            "#.#"
            "###"
            "###"
            "#.#"},
      {'X', "#.#"
            "#.#"
            ".#."
            "#.#"
            "#.#"},
      {'Y', "#.#"
            "#.#"
            ".#."
            ".#."
            ".#."},
      {'Z', "###"
            "..#"
            ".#."
            "#.."
            "###"},
      {'0', "###"
            "#.#"
            "#.#"
            "#.#"
            "###"},
      {'1', ".#."
            "##."
            ".#."
            ".#."
            "###"},
      {'2', "##."
            "..#"
            ".#."
            "#.."
            "###"},
      {'3', "##."
            "..#"
            ".#."
            "..#"
            "##."},
      {'4', "#.#"
            "#.#"
            "###"
            "..#"
            "..#"},
      {'5', "###"
            "#.."
            "##."
            "..#"
            "##."},
      {'6', ".##"
            "#.."
            "###"
            "#.#"
            "###"},
      {'7', "###"
            "..#"
            ".#."
            ".#."
            ".#."},
      {'8', "###"
            "#.#"
            "###"
            "#.#"
            "###"},
      {'9', "###"
            "#.#"
            "###"
            "..#"
            "##."},
      {' ', "..."
            "..."
            "..."
            "..."
            "..."},
      {'.', "..."
            "..."
            "..."
            "..."
            ".#."},
      {',', "..."
            "..."
            "..."
            ".#."
            "#.."},
      {':', "..."
            ".#."
            "..."
            ".#."
            "..."},
      {'-', "..."
            "..."
            "###"
            "..."
            "..."},
      {'_', "..."
            "..."
            "..."
            "..."
            "###"},
      {'+', "..."
            ".#."
            "###"
            ".#."
            "..."},
      {'/', "..#"
            "..#"
            ".#."
            "#.."
            "#.."},
      {'(', ".#."
            "#.."
            "#.."
            "#.."
            ".#."},
      {')', ".#."
            "..#"
            "..#"
            "..#"
            ".#."},
      {'[', "##."
            "#.."
            "#.."
            "#.."
            "##."},
      {']', ".##"
            "..#"
            "..#"
            "..#"
            ".##"},
      {'=', "..."
            "###"
            "..."
            "###"
            "..."},
      {'%', "#.#"
            "..#"
            ".#."
            "#.."
            "#.#"},
      {'|', ".#."
            ".#."
            ".#."
            ".#."
            ".#."},
      {'#', "#.#"
            "###"
            "#.#"
            "###"
            "#.#"},
      {'?', "##."
            "..#"
            ".#."
            "..."
            ".#."},
      {'!', ".#."
            ".#."
            ".#."
            "..."
            ".#."},
      {'\'', ".#."
             ".#."
             "..."
             "..."
             "..."},
      {'*', "..."
            "#.#"
            ".#."
            "#.#"
            "..."},
      {'<', "..#"
            ".#."
            "#.."
            ".#."
            "..#"},
      {'>', "#.."
            ".#."
            "..#"
            ".#."
            "#.."},
  };
  return m;
}

} // namespace

Color
classColor (int class_id)
{
  if (class_id < 0)
    return {160, 160, 160};
  if (class_id < 40)
    return {kNyu40[class_id][0], kNyu40[class_id][1], kNyu40[class_id][2]};
  return hashedBright (std::uint32_t (class_id), 0x51ed270bU);
}

Color
superpointColor (int id)
{
  if (id < 0)
    return {0, 0, 0};
  return hashedBright (std::uint32_t (id), 0x9e3779b9U);
}

Color
heatColor (float t)
{
  if (!std::isfinite (t))
    t = 0.0f;
  t = std::clamp (t, 0.0f, 1.0f);
  // Turbo, polynomial approximation (Mikhail, Google AI, 2019).
  const float r =
      0.13572138f +
      t * (4.61539260f + t * (-42.66032258f + t * (132.13108234f + t * (-152.94239396f + t * 59.28637943f))));
  const float g =
      0.09140261f + t * (2.19418839f + t * (4.84296658f + t * (-14.18503333f + t * (4.27729857f + t * 2.82956604f))));
  const float b =
      0.10667330f +
      t * (12.64194608f + t * (-60.58204836f + t * (110.36276771f + t * (-89.90310912f + t * 27.34824973f))));
  return {to8 (r), to8 (g), to8 (b)};
}

std::vector<LegendEntry>
classLegend (const std::vector<int>& labels, const std::vector<std::string>& class_names, int max_entries)
{
  std::map<int, std::size_t> count;
  for (int l : labels)
    if (l >= 0)
      ++count[l];
  std::vector<std::pair<int, std::size_t>> order (count.begin (), count.end ());
  std::stable_sort (order.begin (), order.end (), [] (const auto& a, const auto& b) { return a.second > b.second; });
  if (max_entries >= 0 && order.size () > std::size_t (max_entries))
    order.resize (std::size_t (max_entries));
  std::vector<LegendEntry> out;
  for (const auto& o : order) {
    LegendEntry e;
    e.name =
        o.first < int (class_names.size ()) ? class_names[std::size_t (o.first)] : "class " + std::to_string (o.first);
    e.color = classColor (o.first);
    out.push_back (e);
  }
  return out;
}

Eigen::Vector3f
viewDirection (const RenderOptions& o)
{
  const Eigen::Vector3f up = o.up.allFinite () && o.up.norm () > 1e-6f ? o.up.normalized () : Eigen::Vector3f::UnitZ ();
  const Eigen::Vector3f e = std::fabs (up.x ()) > 0.9f ? Eigen::Vector3f::UnitY () : Eigen::Vector3f::UnitX ();
  const Eigen::Vector3f a = (e - e.dot (up) * up).normalized ();
  const Eigen::Vector3f b = up.cross (a);
  const float az = o.azimuth_deg * float (M_PI) / 180.0f;
  const float el = std::clamp (o.elevation_deg, -89.5f, 89.5f) * float (M_PI) / 180.0f;
  return (std::cos (el) * (std::cos (az) * a + std::sin (az) * b) + std::sin (el) * up).normalized ();
}

std::vector<std::size_t>
cutawayIndices (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& labels,
                const std::vector<int>& hide, const std::vector<int>& cut, const RenderOptions& o, float margin,
                float clip_top)
{
  std::vector<std::size_t> keep;
  keep.reserve (points.size ());
  const Eigen::Vector3f up = o.up.allFinite () && o.up.norm () > 1e-6f ? o.up.normalized () : Eigen::Vector3f::UnitZ ();
  // Height clip: keep heights <= hi - clip_top (hi - lo).
  const bool clip = clip_top > 0.f;
  float cut_height = std::numeric_limits<float>::infinity ();
  if (clip) {
    float lo = std::numeric_limits<float>::max (), hi = -lo;
    for (const auto& p : points) {
      const float h = p.dot (up);
      if (std::isfinite (h))
        lo = std::min (lo, h), hi = std::max (hi, h);
    }
    cut_height = hi - clip_top * (hi - lo);
  }
  const bool by_label = labels.size () == points.size () && !(hide.empty () && cut.empty ()) && !points.empty ();
  if (!by_label) {
    for (std::size_t i = 0; i < points.size (); ++i)
      if (!clip || points[i].dot (up) <= cut_height)
        keep.push_back (i);
    return keep;
  }
  Eigen::Vector3f dh = viewDirection (o);
  dh -= dh.dot (up) * up;
  if (dh.norm () < 1e-4f)
    dh = Eigen::Vector3f::Zero (); // top view: nothing to cut
  else
    dh.normalize ();
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const auto& p : points)
    lo = lo.cwiseMin (p), hi = hi.cwiseMax (p);
  const Eigen::Vector3f c = 0.5f * (lo + hi);
  float half = 0.0f; // horizontal half extent along dh
  for (const auto& p : points)
    half = std::max (half, std::fabs ((p - c).dot (dh)));
  auto in = [] (const std::vector<int>& v, int l) { return std::find (v.begin (), v.end (), l) != v.end (); };
  for (std::size_t i = 0; i < points.size (); ++i) {
    const int l = labels[i];
    if (in (hide, l) || (clip && !(points[i].dot (up) <= cut_height)))
      continue;
    if (in (cut, l) && (points[i] - c).dot (dh) > margin * half)
      continue;
    keep.push_back (i);
  }
  return keep;
}

io::ImageRGB8
featurePCAImage (const float* feats, int width, int height, int dim)
{
  require (feats != nullptr && width > 0 && height > 0 && dim > 0, "featurePCAImage", "empty feature map");
  const std::size_t n = std::size_t (width) * std::size_t (height);
  // The basis from every step-th pixel (at most kPcaPixels of them): mean, then the covariance
  // as one product of the centred samples (the eigen-decomposition in double). A 320 x 240 x 512
  // map: ~30 ms; one rank-1 update per pixel took ~4 s.
  constexpr std::size_t kPcaPixels = 8192;
  const std::size_t step = (n + kPcaPixels - 1) / kPcaPixels;
  const Eigen::Index m = Eigen::Index ((n + step - 1) / step);
  const Eigen::Map<const Eigen::MatrixXf> F (feats, dim, Eigen::Index (n));
  Eigen::MatrixXf X (dim, m);
  for (Eigen::Index j = 0; j < m; ++j)
    X.col (j) = F.col (j * Eigen::Index (step));
  const Eigen::VectorXd mean = X.cast<double> ().rowwise ().sum () / double (m);
  X.colwise () -= mean.cast<float> ();
  Eigen::MatrixXf cov_f = Eigen::MatrixXf::Zero (dim, dim);
  cov_f.selfadjointView<Eigen::Lower> ().rankUpdate (X, 1.0f / float (m));
  const Eigen::MatrixXd cov = cov_f.selfadjointView<Eigen::Lower> ().toDenseMatrix ().cast<double> ();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es (cov);
  const int k = std::min (3, dim);
  Eigen::MatrixXf basis = Eigen::MatrixXf::Zero (dim, 3);
  for (int c = 0; c < k; ++c) {
    Eigen::VectorXd v = es.eigenvectors ().col (dim - 1 - c); // eigenvalues ascending
    Eigen::Index arg;
    v.cwiseAbs ().maxCoeff (&arg);
    if (v[arg] < 0)
      v = -v;
    basis.col (c) = v.cast<float> ();
  }
  // Projections of every pixel: one 3 x dim x n product.
  Eigen::MatrixXf proj = basis.transpose () * F;
  proj.colwise () -= basis.transpose () * mean.cast<float> ();
  proj = proj.unaryExpr ([] (float p) { return std::isfinite (p) ? p : 0.0f; });
  io::ImageRGB8 out (width, height);
  for (int c = 0; c < 3; ++c) {
    std::vector<float> ch;
    ch.reserve (std::size_t (m));
    for (std::size_t i = 0; i < n; i += step)
      ch.push_back (proj (c, Eigen::Index (i)));
    const float lo = quantile (ch, 0.01), hi = quantile (ch, 0.99);
    const float scale = hi > lo ? 1.0f / (hi - lo) : 0.0f;
    for (std::size_t i = 0; i < n; ++i)
      out.data[i * 3 + std::size_t (c)] =
          scale > 0.0f ? to8 ((proj (c, Eigen::Index (i)) - lo) * scale) : std::uint8_t (128);
  }
  return out;
}

io::ImageRGB8
depthImage (const float* depth, int width, int height, float max_depth)
{
  require (depth != nullptr && width > 0 && height > 0, "depthImage", "empty depth map");
  const std::size_t n = std::size_t (width) * std::size_t (height);
  std::vector<float> valid;
  valid.reserve (n);
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite (depth[i]) && depth[i] > 0.0f)
      valid.push_back (depth[i]);
  float lo = 0.0f, hi = max_depth;
  if (!(max_depth > 0.0f)) {
    lo = quantile (valid, 0.01);
    hi = quantile (valid, 0.99);
  }
  io::ImageRGB8 out (width, height);
  const float scale = hi > lo ? 1.0f / (hi - lo) : 0.0f;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = depth[i];
    if (!(std::isfinite (d) && d > 0.0f))
      continue;
    const Color c = heatColor (scale > 0.0f ? (d - lo) * scale : 0.5f);
    for (int k = 0; k < 3; ++k)
      out.data[i * 3 + std::size_t (k)] = c[std::size_t (k)];
  }
  return out;
}

io::ImageRGB8
imageFromFloatRGB (const float* rgb, int width, int height)
{
  require (rgb != nullptr && width > 0 && height > 0, "imageFromFloatRGB", "empty image");
  io::ImageRGB8 out (width, height);
  for (std::size_t i = 0; i < out.data.size (); ++i)
    out.data[i] = std::isfinite (rgb[i]) ? to8 (rgb[i]) : std::uint8_t (0);
  return out;
}

int
textWidth (const std::string& text, int scale)
{
  return text.empty () ? 0 : int (text.size ()) * 4 * scale - scale;
}

int
drawText (io::ImageRGB8& img, int x, int y, const std::string& text, Color color, int scale)
{
  const auto& font = fontRows ();
  int cx = x;
  for (char ch : text) {
    char u = char (std::toupper (static_cast<unsigned char> (ch)));
    auto it = font.find (u);
    const char* rows = it != font.end () ? it->second : font.at ('?');
    for (int r = 0; r < 5; ++r)
      for (int c = 0; c < 3; ++c) {
        if (rows[r * 3 + c] != '#')
          continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            const int px = cx + c * scale + dx, py = y + r * scale + dy;
            if (px < 0 || py < 0 || px >= img.width || py >= img.height)
              continue;
            for (int k = 0; k < 3; ++k)
              img.at (px, py, k) = color[std::size_t (k)];
          }
      }
    cx += 4 * scale;
  }
  return textWidth (text, scale);
}

io::ImageRGB8
barChart (const std::vector<float>& values, const std::vector<std::string>& labels, const std::string& title)
{
  require (!values.empty (), "barChart", "no values");
  require (values.size () == labels.size (), "barChart",
           std::to_string (values.size ()) + " values for " + std::to_string (labels.size ()) + " labels");
  const int scale = 2, row = 22, bar_w = 400, margin = 10;
  int label_w = 0;
  for (const std::string& l : labels)
    label_w = std::max (label_w, textWidth (l, scale));
  const int width = margin + label_w + 12 + bar_w + 12 + textWidth ("100.0", scale) + margin;
  const int height = margin + 24 + int (values.size ()) * row + margin;
  io::ImageRGB8 img (width, height, 255);
  drawText (img, margin, margin, title, Color{{0, 0, 0}}, scale);
  const int x0 = margin + label_w + 12;
  for (std::size_t i = 0; i < values.size (); ++i) {
    const int y = margin + 24 + int (i) * row;
    drawText (img, margin + label_w - textWidth (labels[i], scale), y + 5, labels[i], Color{{0, 0, 0}}, scale);
    const float v = values[i];
    char text[16];
    if (std::isfinite (v)) {
      const int len = int (std::lround (std::clamp (v, 0.f, 1.f) * float (bar_w)));
      const Color c = classColor (int (i));
      for (int yy = y + 2; yy < y + row - 4; ++yy)
        for (int xx = x0; xx < x0 + len; ++xx)
          for (int k = 0; k < 3; ++k)
            img.at (xx, yy, k) = c[std::size_t (k)];
      std::snprintf (text, sizeof text, "%.1f", 100.0 * double (v));
      drawText (img, x0 + len + 6, y + 5, text, Color{{0, 0, 0}}, scale);
    }
    else
      drawText (img, x0 + 6, y + 5, "-", Color{{0, 0, 0}}, scale);
  }
  for (int yy = margin + 22; yy < height - margin; ++yy) // the zero axis
    for (int k = 0; k < 3; ++k)
      img.at (x0 - 1, yy, k) = 0;
  return img;
}

io::ImageRGB8
composeGrid (const std::vector<io::ImageRGB8>& tiles, int cols, const std::vector<std::string>& captions,
             int tile_width, int tile_height, int gap, Color background)
{
  require (!tiles.empty (), "composeGrid", "no tiles");
  require (cols > 0, "composeGrid", "cols must be positive");
  require (captions.empty () || captions.size () == tiles.size (), "composeGrid",
           "captions must be empty or one per tile");
  for (const auto& t : tiles)
    require (!t.empty () && t.width > 0 && t.height > 0, "composeGrid", "empty tile");
  const int tw = tile_width > 0 ? tile_width : tiles[0].width;
  const int th = tile_height > 0 ? tile_height : tiles[0].height;
  gap = std::max (0, gap);
  const int n = int (tiles.size ());
  cols = std::min (cols, n);
  const int rows = (n + cols - 1) / cols;
  const int scale = 2;
  const int cap_h = captions.empty () ? 0 : 5 * scale + 6;
  const int W = cols * tw + (cols + 1) * gap;
  const int H = rows * (th + cap_h) + (rows + 1) * gap;
  io::ImageRGB8 out (W, H);
  for (std::size_t i = 0; i < out.pixels (); ++i)
    for (int k = 0; k < 3; ++k)
      out.data[i * 3 + std::size_t (k)] = background[std::size_t (k)];
  // caption ink: black on light, white on dark backgrounds
  const int lum = (int (background[0]) * 3 + int (background[1]) * 6 + int (background[2])) / 10;
  const Color ink = lum > 128 ? Color{{0, 0, 0}} : Color{{255, 255, 255}};
  for (int i = 0; i < n; ++i) {
    const int r = i / cols, c = i % cols;
    const int x0 = gap + c * (tw + gap), y0 = gap + r * (th + cap_h + gap);
    const io::ImageRGB8& src = tiles[std::size_t (i)];
    const io::ImageRGB8 tile = (src.width == tw && src.height == th) ? src : clip::resizeBicubic (src, tw, th);
    for (int y = 0; y < th; ++y)
      std::copy_n (&tile.at (0, y), std::size_t (tw) * 3, &out.at (x0, y0 + y));
    if (!captions.empty ()) {
      std::string text = captions[std::size_t (i)];
      const int max_chars = std::max (0, (tw + scale) / (4 * scale));
      if (int (text.size ()) > max_chars)
        text = text.substr (0, std::size_t (max_chars));
      const int tx = x0 + (tw - textWidth (text, scale)) / 2;
      drawText (out, tx, y0 + th + 3, text, ink, scale);
    }
  }
  return out;
}

} // namespace viz
} // namespace spnerf
} // namespace pcl
