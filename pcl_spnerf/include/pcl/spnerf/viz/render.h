/*
 * pcl_spnerf — pictures: offscreen VTK renders of labelled clouds, heat maps, side-by-side
 * comparisons and training curves, plus plain-C++ image helpers (feature PCA, depth colour map,
 * captioned grids).
 *
 * The header carries no VTK: including it is cheap. The renders need an X display (Debian's
 * VTK 9.1 renders through GLX even offscreen); displayAvailable() says whether one is there and
 * every render function throws std::runtime_error("no X display: ...") instead of letting VTK
 * abort the process. Headless machines: run under `xvfb-run -a`.
 *
 * Every PNG is written atomically (temporary name, then rename) through io/image.h's writePNG.
 */
#pragma once

#include <pcl/spnerf/io/image.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace viz
{
using Color = std::array<std::uint8_t, 3>;

/** \brief Colour of a semantic class id (= line of classes.txt): ScanNet's NYU40 palette
  * without its "unannotated" entry (id 0 gets NYU40's wall colour, 1 floor, 2 cabinet, ...; 40
  * fixed colours), hashed bright colours beyond; a negative id (unlabelled) is grey. */
Color
classColor (int class_id);

/** \brief A bright pseudo-random colour for a superpoint / segment id (negative: black). */
Color
superpointColor (int id);

/** \brief The turbo colour map (Google's polynomial fit) at t, clamped to [0, 1]. */
Color
heatColor (float t);

/** \brief One row of a legend: a colour swatch and a name. */
struct LegendEntry
{
  std::string name;
  Color color{{0, 0, 0}};
};

/** \brief Legend of the classes that occur in `labels` (most frequent first, at most
  * max_entries), names from `class_names` (id = index; "class <id>" when out of range), colours
  * from classColor. Negative labels are skipped. */
std::vector<LegendEntry>
classLegend (const std::vector<int>& labels, const std::vector<std::string>& class_names, int max_entries = 20);

/** \brief How a 3-D render looks. */
struct RenderOptions
{
  int width = 1024; ///< picture size in pixels (side by side: each panel)
  int height = 768;
  float point_size = 3.0f;     ///< screen-space point size in pixels (unlit squares)
  std::string title;           ///< text at the top (empty: none)
  float azimuth_deg = -60.0f;  ///< camera direction around `up`, 0 = along the first horizontal axis
  float elevation_deg = 35.0f; ///< camera height above the horizontal plane (90 = top view)
  float zoom = 1.25f;          ///< extra zoom after fitting the bounding box (1 = VTK's fit)
  Eigen::Vector3f up = Eigen::Vector3f (0.0f, 0.0f, 1.0f); ///< world "up" (z-up: Replica, demo)
  bool ortho = false;                                      ///< parallel projection instead of perspective
  Color background{{255, 255, 255}};
};

/** \brief Unit vector from the scene centre towards the camera of these options (azimuth around
  * `up` from the horizontal axis that is the world x axis made orthogonal to up, or y when up is
  * close to x; elevation above the horizontal plane). */
Eigen::Vector3f
viewDirection (const RenderOptions& options);

/** \brief Indices of the points to draw for a look into a room from outside: drops the points
  * whose label is in `hide` (e.g. the ceiling) and the points of the classes in `cut` (walls)
  * on the camera's side of the cloud centre (more than `margin` times the horizontal half
  * extent towards the camera); labels may be empty (nothing dropped by label). With
  * `clip_top` > 0 it also drops the top fraction `clip_top` of the cloud's height along
  * `options.up` (the ceiling of an unlabelled room; points of non-finite height go too). */
std::vector<std::size_t>
cutawayIndices (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& labels,
                const std::vector<int>& hide, const std::vector<int>& cut, const RenderOptions& options,
                float margin = 0.2f, float clip_top = 0.f);

/** \brief True when an X display can be opened (DISPLAY is set and XOpenDisplay succeeds,
  * retried briefly). Never aborts; false when libX11 cannot be loaded. The first successful
  * connection to a display stays open for the life of the process, so that a server started
  * for this program (xvfb-run) does not reset under VTK when other clients disconnect. */
bool
displayAvailable ();

/** \brief Throws std::runtime_error("no X display: run under xvfb-run ...") when
  * displayAvailable() is false. */
void
requireDisplay ();

/** \brief Renders a coloured point cloud to a PNG: points as unlit squares, the camera fitted to
  * the bounding box, a legend box (when `legend` is not empty) and the title.
  * Throws InputError (naming png_path) for an empty cloud, colours of the wrong size or a
  * missing output folder; std::runtime_error without a display. */
void
renderPointCloudPNG (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors,
                     const std::vector<LegendEntry>& legend, const RenderOptions& options, const std::string& png_path);

/** \brief Same as renderPointCloudPNG, returning the picture instead of writing it. */
io::ImageRGB8
renderPointCloud (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors,
                  const std::vector<LegendEntry>& legend, const RenderOptions& options);

/** \brief Heat map of a per-point scalar (turbo colours, values clamped to [lo, hi]) with a
  * scalar bar titled bar_title. lo >= hi: the range of the finite values. Non-finite values are
  * drawn grey. */
void
renderHeatmapPNG (const std::vector<Eigen::Vector3f>& points, const std::vector<float>& values, float lo, float hi,
                  const std::string& bar_title, const RenderOptions& options, const std::string& png_path);

io::ImageRGB8
renderHeatmap (const std::vector<Eigen::Vector3f>& points, const std::vector<float>& values, float lo, float hi,
               const std::string& bar_title, const RenderOptions& options);

/** \brief Two panels of the same cloud with one shared camera (e.g. ground truth | prediction),
  * each options.width x options.height (the picture is 2 * width wide); the legend goes in the
  * right panel, options.title (if any) above both. */
void
renderSideBySidePNG (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors_left,
                     const std::vector<Color>& colors_right, const std::string& title_left,
                     const std::string& title_right, const std::vector<LegendEntry>& legend,
                     const RenderOptions& options, const std::string& png_path);

io::ImageRGB8
renderSideBySide (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors_left,
                  const std::vector<Color>& colors_right, const std::string& title_left, const std::string& title_right,
                  const std::vector<LegendEntry>& legend, const RenderOptions& options);

/** \brief One line of a plot. */
struct Curve
{
  std::string name;
  std::vector<double> xs;
  std::vector<double> ys;
  Color color{{0, 0, 0}}; ///< all zero: the i-th colour of a default palette
  float width = 2.0f;
};

/** \brief How a plot looks. */
struct PlotOptions
{
  int width = 900;
  int height = 540;
  std::string title;
  bool log_y = false; ///< logarithmic y axis (all y must be > 0)
  bool legend = true;
};

/** \brief Line plot of curves (vtkChartXY, offscreen). Throws InputError for no curves, a
  * curve with xs/ys of different sizes or fewer than 2 points, or a non-positive y with log_y. */
void
plotCurvesPNG (const std::vector<Curve>& curves, const std::string& x_label, const std::string& y_label,
               const PlotOptions& options, const std::string& png_path);

io::ImageRGB8
plotCurves (const std::vector<Curve>& curves, const std::string& x_label, const std::string& y_label,
            const PlotOptions& options);

// ------------------------------------------------------------------------------------------
// Plain image helpers (no VTK, no display needed)
// ------------------------------------------------------------------------------------------

/** \brief First three principal components of a per-pixel feature map (h x w x dim, row-major,
  * channels interleaved) mapped to RGB, each channel stretched between its 1st and 99th
  * percentile. */
io::ImageRGB8
featurePCAImage (const float* feats, int width, int height, int dim);

/** \brief Depth map (metres) in the turbo colour map, near = blue, far = red, stretched between
  * the 1st and 99th percentile of the valid depths (max_depth > 0: 0..max_depth); 0 or non-finite
  * depth is black. */
io::ImageRGB8
depthImage (const float* depth, int width, int height, float max_depth = 0.0f);

/** \brief Float RGB in [0, 1] (h x w x 3, interleaved) to 8 bits (clamped, rounded). */
io::ImageRGB8
imageFromFloatRGB (const float* rgb, int width, int height);

/** \brief Tiles in a grid of `cols` columns, each resized (bicubic) to tile_width x tile_height
  * (0: the first tile's size), separated by `gap` pixels of background; a caption line under each
  * tile in a small built-in bitmap font when captions are given (captions.size() must be 0 or
  * tiles.size()). */
io::ImageRGB8
composeGrid (const std::vector<io::ImageRGB8>& tiles, int cols, const std::vector<std::string>& captions = {},
             int tile_width = 0, int tile_height = 0, int gap = 4, Color background = Color{{255, 255, 255}});

/** \brief Horizontal bar chart of values in [0, 1] (one bar per label, in order, each in its
  * class colour, the value in percent at its end), with a title; the built-in bitmap font.
  * Values outside [0, 1] are clamped for drawing; NaN draws no bar and "-". Throws
  * InputError when the sizes differ or there are no values. */
io::ImageRGB8
barChart (const std::vector<float>& values, const std::vector<std::string>& labels, const std::string& title);

/** \brief Draws text with the built-in 3x5 bitmap font (upper case; scale = pixels per font
  * pixel) with its top-left corner at (x, y); clipped to the image. Returns the text width. */
int
drawText (io::ImageRGB8& img, int x, int y, const std::string& text, Color color, int scale = 2);

/** \brief Width in pixels of drawText's output. */
int
textWidth (const std::string& text, int scale = 2);

} // namespace viz
} // namespace spnerf
} // namespace pcl
