/*
 * pcl_spnerf — viz: offscreen VTK renders (point clouds, heat maps, side by side, curves).
 *
 * VTK stays in this file. The object-factory overrides (vtkRenderWindow -> the X11/OpenGL2
 * window, text rendering, context 2-D) are registered by vtk_module_autoinit on the library
 * target (see pcl_spnerf/CMakeLists.txt).
 */
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/viz/render.h>

#include <vtkActor.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkCoordinate.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPlot.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace pcl
{
namespace spnerf
{
namespace viz
{
namespace
{
namespace fs = std::filesystem;

void
checkOutputPath (const std::string& png_path)
{
  require (!png_path.empty (), "png", "empty output path");
  const fs::path parent = fs::path (png_path).parent_path ();
  std::error_code ec;
  require (parent.empty () || fs::is_directory (parent, ec), png_path, "output folder does not exist");
}

void
checkCloud (const std::vector<Eigen::Vector3f>& points, std::size_t n_values, const char* what, const std::string& name)
{
  require (!points.empty (), name, "empty point cloud");
  require (n_values == points.size (), name,
           std::string ("expected one ") + what + " per point (" + std::to_string (points.size ()) + "), got " +
               std::to_string (n_values));
}

vtkSmartPointer<vtkRenderWindow>
makeWindow (int width, int height)
{
  requireDisplay ();
  require (width > 0 && height > 0 && width <= 16384 && height <= 16384, "RenderOptions",
           "bad picture size " + std::to_string (width) + "x" + std::to_string (height));
  auto win = vtkSmartPointer<vtkRenderWindow>::New ();
  win->SetOffScreenRendering (1);
  win->SetMultiSamples (0);
  win->SetSize (width, height);
  return win;
}

io::ImageRGB8
grab (vtkRenderWindow* win)
{
  win->Render ();
  vtkNew<vtkWindowToImageFilter> filter;
  filter->SetInput (win);
  filter->SetInputBufferTypeToRGB ();
  filter->ReadFrontBufferOff ();
  filter->ShouldRerenderOff ();
  filter->Update ();
  vtkImageData* im = filter->GetOutput ();
  int dims[3];
  im->GetDimensions (dims);
  const int nc = im->GetNumberOfScalarComponents ();
  if (dims[0] <= 0 || dims[1] <= 0 || nc < 3 || im->GetScalarType () != VTK_UNSIGNED_CHAR)
    throw std::runtime_error ("viz: could not read back the rendered picture");
  const auto* p = static_cast<const unsigned char*> (im->GetScalarPointer ());
  io::ImageRGB8 out (dims[0], dims[1]);
  for (int y = 0; y < dims[1]; ++y) {
    const unsigned char* row = p + std::size_t (dims[1] - 1 - y) * std::size_t (dims[0]) * std::size_t (nc);
    for (int x = 0; x < dims[0]; ++x)
      for (int c = 0; c < 3; ++c)
        out.at (x, y, c) = row[std::size_t (x) * std::size_t (nc) + std::size_t (c)];
  }
  return out;
}

void
setBackground (vtkRenderer* ren, const Color& bg)
{
  ren->SetBackground (bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0);
}

/** Ink colour readable on the background. */
void
inkFor (const Color& bg, double rgb[3])
{
  const double lum = (0.3 * bg[0] + 0.6 * bg[1] + 0.1 * bg[2]) / 255.0;
  const double v = lum > 0.5 ? 0.08 : 0.95;
  rgb[0] = rgb[1] = rgb[2] = v;
}

vtkSmartPointer<vtkActor>
pointActor (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors, float point_size)
{
  const vtkIdType n = vtkIdType (points.size ());
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToFloat ();
  pts->SetNumberOfPoints (n);
  vtkNew<vtkCellArray> verts;
  verts->AllocateExact (1, n);
  verts->InsertNextCell (n);
  vtkNew<vtkUnsignedCharArray> col;
  col->SetNumberOfComponents (3);
  col->SetName ("colors");
  col->SetNumberOfTuples (n);
  for (vtkIdType i = 0; i < n; ++i) {
    const auto& p = points[std::size_t (i)];
    pts->SetPoint (i, double (p.x ()), double (p.y ()), double (p.z ()));
    verts->InsertCellPoint (i);
    col->SetTypedTuple (i, colors[std::size_t (i)].data ());
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints (pts);
  poly->SetVerts (verts);
  poly->GetPointData ()->SetScalars (col);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData (poly);
  mapper->ScalarVisibilityOn ();
  mapper->SetColorModeToDirectScalars ();
  mapper->SetScalarModeToUsePointData ();
  auto actor = vtkSmartPointer<vtkActor>::New ();
  actor->SetMapper (mapper);
  actor->GetProperty ()->SetRepresentationToPoints ();
  actor->GetProperty ()->SetPointSize (std::max (1.0f, point_size));
  actor->GetProperty ()->LightingOff (); // exact colours: no shading
  return actor;
}

/** Fits the camera to the cloud; right_margin (fraction of the viewport width) is kept free for
  * a legend or scalar bar by shifting the picture left (vtkCamera window centre). */
void
fitCamera (vtkRenderer* ren, const std::vector<Eigen::Vector3f>& points, const RenderOptions& o,
           double right_margin = 0.0)
{
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const auto& p : points)
    if (p.allFinite ()) {
      lo = lo.cwiseMin (p);
      hi = hi.cwiseMax (p);
    }
  const Eigen::Vector3f c = 0.5f * (lo + hi);
  float radius = 0.5f * (hi - lo).norm ();
  if (!(radius > 0.0f))
    radius = 1.0f;
  const Eigen::Vector3f up = o.up.allFinite () && o.up.norm () > 1e-6f ? o.up.normalized () : Eigen::Vector3f::UnitZ ();
  const Eigen::Vector3f dir = viewDirection (o);
  const Eigen::Vector3f pos = c + dir * (radius * 4.0f);
  vtkCamera* cam = ren->GetActiveCamera ();
  cam->SetFocalPoint (c.x (), c.y (), c.z ());
  cam->SetPosition (pos.x (), pos.y (), pos.z ());
  cam->SetViewUp (up.x (), up.y (), up.z ());
  cam->SetParallelProjection (o.ortho ? 1 : 0);
  const double bounds[6] = {lo.x (), hi.x (), lo.y (), hi.y (), lo.z (), hi.z ()};
  ren->ResetCamera (bounds);
  if (o.zoom > 0.0f)
    cam->Zoom (double (o.zoom));
  if (right_margin > 0.0) {
    // viewport coordinates span [-1, 1]: a shift of `right_margin` centres the picture in the
    // free part; shrink when the free part is narrower than the fitted height
    cam->SetWindowCenter (right_margin, 0.0);
    const double aspect = double (o.width) / double (std::max (1, o.height));
    cam->Zoom (std::min (1.0, (1.0 - right_margin) * aspect));
  }
  ren->ResetCameraClippingRange (bounds);
}

vtkSmartPointer<vtkTextActor>
textActor (const std::string& text, int font_size, double x, double y, const Color& bg, bool bold)
{
  auto t = vtkSmartPointer<vtkTextActor>::New ();
  t->SetInput (text.c_str ());
  vtkTextProperty* tp = t->GetTextProperty ();
  tp->SetFontSize (font_size);
  double ink[3];
  inkFor (bg, ink);
  tp->SetColor (ink);
  tp->SetBold (bold ? 1 : 0);
  tp->SetJustificationToCentered ();
  tp->SetVerticalJustificationToTop ();
  t->GetPositionCoordinate ()->SetCoordinateSystemToNormalizedViewport ();
  t->SetPosition (x, y);
  return t;
}

double
legendWidth (const std::vector<LegendEntry>& legend)
{
  std::size_t longest = 4;
  for (const auto& e : legend)
    longest = std::max (longest, e.name.size ());
  return std::clamp (0.06 + 0.014 * double (longest), 0.14, 0.32);
}

vtkSmartPointer<vtkLegendBoxActor>
legendActor (const std::vector<LegendEntry>& legend, const Color& bg, int viewport_height, double top)
{
  const int n = int (legend.size ());
  auto leg = vtkSmartPointer<vtkLegendBoxActor>::New ();
  leg->SetNumberOfEntries (n);
  vtkNew<vtkPoints> sp;
  sp->InsertNextPoint (0, 0, 0);
  sp->InsertNextPoint (1, 0, 0);
  sp->InsertNextPoint (1, 1, 0);
  sp->InsertNextPoint (0, 1, 0);
  const vtkIdType ids[4] = {0, 1, 2, 3};
  double ink[3];
  inkFor (bg, ink);
  for (int i = 0; i < n; ++i) {
    const auto& e = legend[std::size_t (i)];
    // the swatch carries its colour as cell scalars; the entry colour (which VTK also gives
    // the text) is the ink, so light class colours stay readable on a light background
    vtkNew<vtkCellArray> quad;
    quad->InsertNextCell (4, ids);
    vtkNew<vtkUnsignedCharArray> col;
    col->SetNumberOfComponents (3);
    col->InsertNextTypedTuple (e.color.data ());
    auto square = vtkSmartPointer<vtkPolyData>::New ();
    square->SetPoints (sp);
    square->SetPolys (quad);
    square->GetCellData ()->SetScalars (col);
    leg->SetEntry (i, square, e.name.c_str (), ink);
  }
  // about 22 px per row, capped to the free height
  const double row = std::max (0.025, std::min (0.06, 22.0 / std::max (1, viewport_height)));
  const double h = std::min (top - 0.02, row * n + 0.02);
  const double w = legendWidth (legend);
  leg->GetPositionCoordinate ()->SetCoordinateSystemToNormalizedViewport ();
  leg->GetPosition2Coordinate ()->SetCoordinateSystemToNormalizedViewport ();
  leg->SetPosition (0.985 - w, top - h);
  leg->SetPosition2 (w, h);
  leg->UseBackgroundOn ();
  leg->SetBackgroundColor (bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0);
  leg->SetBackgroundOpacity (0.9);
  leg->BorderOn ();
  leg->SetPadding (4);
  leg->GetProperty ()->SetColor (0.6, 0.6, 0.6); // border
  leg->GetEntryTextProperty ()->SetColor (ink);
  leg->GetEntryTextProperty ()->SetBold (0);
  leg->GetEntryTextProperty ()->SetItalic (0);
  leg->GetEntryTextProperty ()->SetShadow (0);
  return leg;
}

int
titleFontSize (int height)
{
  return std::clamp (height / 28, 12, 40);
}

/** A 3-D renderer holding the cloud, fitted camera, title and legend. */
vtkSmartPointer<vtkRenderer>
cloudRenderer (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors,
               const std::vector<LegendEntry>& legend, const std::string& title, const RenderOptions& o,
               int viewport_height, double title_y)
{
  auto ren = vtkSmartPointer<vtkRenderer>::New ();
  setBackground (ren, o.background);
  ren->AddActor (pointActor (points, colors, o.point_size));
  double legend_top = 0.98;
  if (!title.empty ()) {
    ren->AddViewProp (textActor (title, titleFontSize (viewport_height), 0.5, title_y, o.background, true));
    legend_top = title_y - 0.06;
  }
  if (!legend.empty ())
    ren->AddViewProp (legendActor (legend, o.background, viewport_height, legend_top));
  return ren;
}

void
drawSeparator (io::ImageRGB8& img, int x)
{
  for (int y = 0; y < img.height; ++y)
    for (int dx = -1; dx <= 0; ++dx)
      if (x + dx >= 0 && x + dx < img.width)
        for (int c = 0; c < 3; ++c)
          img.at (x + dx, y, c) = 190;
}

} // namespace

// ------------------------------------------------------------------------------------------
bool
displayAvailable ()
{
  const char* d = std::getenv ("DISPLAY");
  if (d == nullptr || *d == '\0')
    return false;
  void* x11 = dlopen ("libX11.so.6", RTLD_LAZY | RTLD_LOCAL);
  if (x11 == nullptr)
    return false;
  // libX11 stays loaded (VTK links it anyway; unloading X libraries is unsafe)
  using OpenFn = void* (*) (const char*);
  using CloseFn = int (*) (void*);
  auto open = reinterpret_cast<OpenFn> (dlsym (x11, "XOpenDisplay"));
  auto close = reinterpret_cast<CloseFn> (dlsym (x11, "XCloseDisplay"));
  if (open == nullptr || close == nullptr)
    return false;
  // An X server started for one program (xvfb-run without -noreset) resets when its last
  // client disconnects and refuses connections meanwhile; VTK aborts the process when its
  // connection fails. So: retry briefly, and keep the first good connection open for the life
  // of the process, which keeps the server from resetting under VTK's feet.
  static std::mutex mutex;
  static std::map<std::string, void*> keep_alive;
  std::lock_guard<std::mutex> lock (mutex);
  for (int attempt = 0; attempt < 4; ++attempt) {
    if (attempt > 0)
      std::this_thread::sleep_for (std::chrono::milliseconds (50 * attempt));
    void* dpy = open (d);
    if (dpy == nullptr)
      continue;
    auto& kept = keep_alive[d];
    if (kept == nullptr)
      kept = dpy;
    else
      close (dpy);
    return true;
  }
  return false;
}

void
requireDisplay ()
{
  if (displayAvailable ())
    return;
  const char* d = std::getenv ("DISPLAY");
  const std::string why =
      (d == nullptr || *d == '\0') ? "DISPLAY is not set" : "cannot open DISPLAY=" + std::string (d);
  throw std::runtime_error ("no X display (" + why +
                            "): VTK rendering needs one even offscreen; run under xvfb-run -a");
}

io::ImageRGB8
renderPointCloud (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors,
                  const std::vector<LegendEntry>& legend, const RenderOptions& o)
{
  checkCloud (points, colors.size (), "colour", "renderPointCloud");
  auto win = makeWindow (o.width, o.height);
  auto ren = cloudRenderer (points, colors, legend, o.title, o, o.height, 0.985);
  win->AddRenderer (ren);
  fitCamera (ren, points, o, legend.empty () ? 0.0 : legendWidth (legend) + 0.02);
  return grab (win);
}

void
renderPointCloudPNG (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors,
                     const std::vector<LegendEntry>& legend, const RenderOptions& o, const std::string& png_path)
{
  checkOutputPath (png_path);
  checkCloud (points, colors.size (), "colour", png_path);
  io::writePNG (png_path, renderPointCloud (points, colors, legend, o));
}

io::ImageRGB8
renderHeatmap (const std::vector<Eigen::Vector3f>& points, const std::vector<float>& values, float lo, float hi,
               const std::string& bar_title, const RenderOptions& o)
{
  checkCloud (points, values.size (), "value", "renderHeatmap");
  if (!(lo < hi)) {
    lo = std::numeric_limits<float>::max ();
    hi = std::numeric_limits<float>::lowest ();
    for (float v : values)
      if (std::isfinite (v)) {
        lo = std::min (lo, v);
        hi = std::max (hi, v);
      }
    if (!(lo <= hi))
      lo = 0.0f, hi = 1.0f;
    if (!(lo < hi))
      hi = lo + 1.0f;
  }
  std::vector<Color> colors (points.size ());
  const float inv = 1.0f / (hi - lo);
  for (std::size_t i = 0; i < values.size (); ++i)
    colors[i] = std::isfinite (values[i]) ? heatColor ((values[i] - lo) * inv) : Color{{150, 150, 150}};
  auto win = makeWindow (o.width, o.height);
  auto ren = cloudRenderer (points, colors, {}, o.title, o, o.height, 0.985);
  vtkNew<vtkLookupTable> lut;
  lut->SetNumberOfTableValues (256);
  for (int i = 0; i < 256; ++i) {
    const Color c = heatColor (float (i) / 255.0f);
    lut->SetTableValue (i, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0, 1.0);
  }
  lut->SetRange (double (lo), double (hi));
  vtkNew<vtkScalarBarActor> bar;
  bar->SetLookupTable (lut);
  bar->SetTitle (bar_title.c_str ());
  bar->SetNumberOfLabels (5);
  bar->SetMaximumNumberOfColors (256);
  bar->GetPositionCoordinate ()->SetCoordinateSystemToNormalizedViewport ();
  bar->SetPosition (0.88, 0.12);
  bar->SetWidth (0.10);
  bar->SetHeight (o.title.empty () ? 0.8 : 0.72);
  bar->SetBarRatio (0.35);
  bar->UnconstrainedFontSizeOn ();
  double ink[3];
  inkFor (o.background, ink);
  for (vtkTextProperty* tp : {bar->GetTitleTextProperty (), bar->GetLabelTextProperty ()}) {
    tp->SetColor (ink);
    tp->SetShadow (0);
    tp->SetItalic (0);
    tp->SetFontSize (std::clamp (o.height / 45, 10, 24));
  }
  bar->GetTitleTextProperty ()->SetBold (1);
  bar->SetLabelFormat ("%-#6.3g");
  ren->AddViewProp (bar);
  win->AddRenderer (ren);
  fitCamera (ren, points, o, 0.14);
  return grab (win);
}

void
renderHeatmapPNG (const std::vector<Eigen::Vector3f>& points, const std::vector<float>& values, float lo, float hi,
                  const std::string& bar_title, const RenderOptions& o, const std::string& png_path)
{
  checkOutputPath (png_path);
  checkCloud (points, values.size (), "value", png_path);
  io::writePNG (png_path, renderHeatmap (points, values, lo, hi, bar_title, o));
}

io::ImageRGB8
renderSideBySide (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors_left,
                  const std::vector<Color>& colors_right, const std::string& title_left, const std::string& title_right,
                  const std::vector<LegendEntry>& legend, const RenderOptions& o)
{
  checkCloud (points, colors_left.size (), "left colour", "renderSideBySide");
  checkCloud (points, colors_right.size (), "right colour", "renderSideBySide");
  auto win = makeWindow (2 * o.width, o.height);
  const bool has_title = !o.title.empty ();
  const double panel_title_y = has_title ? 0.985 - 1.6 * titleFontSize (o.height) / double (o.height) : 0.985;
  auto left = cloudRenderer (points, colors_left, {}, title_left, o, o.height, panel_title_y);
  auto right = cloudRenderer (points, colors_right, legend, title_right, o, o.height, panel_title_y);
  left->SetViewport (0.0, 0.0, 0.5, 1.0);
  right->SetViewport (0.5, 0.0, 1.0, 1.0);
  win->AddRenderer (left);
  win->AddRenderer (right);
  // one camera for both panels: both keep the legend's margin free, so they stay identical
  fitCamera (left, points, o, legend.empty () ? 0.0 : legendWidth (legend) + 0.02);
  right->SetActiveCamera (left->GetActiveCamera ());
  if (has_title) {
    // overall title on a transparent layer over both panels
    win->SetNumberOfLayers (2);
    vtkNew<vtkRenderer> top;
    top->SetLayer (1);
    top->InteractiveOff ();
    top->SetViewport (0.0, 0.0, 1.0, 1.0);
    top->AddViewProp (textActor (o.title, titleFontSize (o.height), 0.5, 0.985, o.background, true));
    win->AddRenderer (top);
  }
  io::ImageRGB8 img = grab (win);
  drawSeparator (img, o.width);
  return img;
}

void
renderSideBySidePNG (const std::vector<Eigen::Vector3f>& points, const std::vector<Color>& colors_left,
                     const std::vector<Color>& colors_right, const std::string& title_left,
                     const std::string& title_right, const std::vector<LegendEntry>& legend, const RenderOptions& o,
                     const std::string& png_path)
{
  checkOutputPath (png_path);
  checkCloud (points, colors_left.size (), "left colour", png_path);
  checkCloud (points, colors_right.size (), "right colour", png_path);
  io::writePNG (png_path, renderSideBySide (points, colors_left, colors_right, title_left, title_right, legend, o));
}

io::ImageRGB8
plotCurves (const std::vector<Curve>& curves, const std::string& x_label, const std::string& y_label,
            const PlotOptions& o)
{
  require (!curves.empty (), "plotCurves", "no curves");
  for (const auto& c : curves) {
    require (c.xs.size () == c.ys.size (), "curve " + c.name,
             "xs and ys differ in size (" + std::to_string (c.xs.size ()) + " vs " + std::to_string (c.ys.size ()) +
                 ")");
    require (c.xs.size () >= 2, "curve " + c.name, "needs at least 2 points");
    if (o.log_y)
      for (double y : c.ys)
        require (y > 0.0, "curve " + c.name, "log_y needs positive values");
  }
  requireDisplay ();
  require (o.width > 0 && o.height > 0 && o.width <= 16384 && o.height <= 16384, "PlotOptions", "bad picture size");
  vtkNew<vtkContextView> view;
  vtkRenderWindow* win = view->GetRenderWindow ();
  win->SetOffScreenRendering (1);
  win->SetMultiSamples (0);
  win->SetSize (o.width, o.height);
  view->GetRenderer ()->SetBackground (1.0, 1.0, 1.0);
  vtkNew<vtkChartXY> chart;
  view->GetScene ()->AddItem (chart);
  if (!o.title.empty ()) {
    chart->SetTitle (o.title);
    chart->GetTitleProperties ()->SetFontSize (std::clamp (o.height / 30, 12, 28));
    chart->GetTitleProperties ()->SetBold (1);
  }
  chart->SetShowLegend (o.legend);
  if (o.legend)
    chart->GetLegend ()->SetHorizontalAlignment (vtkChartLegend::RIGHT);
  const int fs = std::clamp (o.height / 40, 10, 20);
  vtkAxis* ax = chart->GetAxis (vtkAxis::BOTTOM);
  vtkAxis* ay = chart->GetAxis (vtkAxis::LEFT);
  ax->SetTitle (x_label);
  ay->SetTitle (y_label);
  for (vtkAxis* a : {ax, ay}) {
    a->GetTitleProperties ()->SetFontSize (fs);
    a->GetLabelProperties ()->SetFontSize (fs);
  }
  if (o.log_y)
    ay->SetLogScale (true);
  for (std::size_t k = 0; k < curves.size (); ++k) {
    const Curve& c = curves[k];
    vtkNew<vtkTable> table;
    vtkNew<vtkDoubleArray> xa, ya;
    xa->SetName ("x");
    ya->SetName (c.name.empty () ? ("curve " + std::to_string (k)).c_str () : c.name.c_str ());
    table->AddColumn (xa);
    table->AddColumn (ya);
    table->SetNumberOfRows (vtkIdType (c.xs.size ()));
    for (std::size_t i = 0; i < c.xs.size (); ++i) {
      table->SetValue (vtkIdType (i), 0, c.xs[i]);
      table->SetValue (vtkIdType (i), 1, c.ys[i]);
    }
    vtkPlot* line = chart->AddPlot (vtkChart::LINE);
    line->SetInputData (table, 0, 1);
    Color col = c.color;
    if (col[0] == 0 && col[1] == 0 && col[2] == 0) {
      static const Color kDefault[] = {{31, 119, 180},  {255, 127, 14}, {44, 160, 44},   {214, 39, 40},
                                       {148, 103, 189}, {140, 86, 75},  {227, 119, 194}, {23, 190, 207}};
      col = kDefault[k % 8];
    }
    line->SetColor (col[0], col[1], col[2], 255);
    line->SetWidth (c.width);
    line->SetLabel (ya->GetName ());
  }
  win->Render ();
  return grab (win);
}

void
plotCurvesPNG (const std::vector<Curve>& curves, const std::string& x_label, const std::string& y_label,
               const PlotOptions& o, const std::string& png_path)
{
  checkOutputPath (png_path);
  io::writePNG (png_path, plotCurves (curves, x_label, y_label, o));
}

} // namespace viz
} // namespace spnerf
} // namespace pcl
