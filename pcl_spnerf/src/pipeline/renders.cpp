// renders/ of a segmentation run: labeled cloud, superpoints, ground truth vs prediction, a
// relevancy heat map, the trained field's views beside the inputs, and the training curves.
#include "pipeline_internal.h"

#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/viz/headless_display.h>
#include <pcl/spnerf/viz/render.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <utility>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
namespace
{
using json = nlohmann::json;

/** The class shown in the relevancy picture: config renders.query, else the least frequent
  * predicted class that still covers 1% of the points (walls and floors are rarely interesting). */
int
pictureQuery (const OutputContext& ctx)
{
  if (const auto& q = ctx.spec.renders.query) {
    const int c = ctx.text.find (*q);
    require (c >= 0, "config renders.query", "\"" + *q + "\" is not one of the classes");
    return c;
  }
  std::map<int, std::size_t> count;
  for (int l : ctx.labels)
    if (l >= 0)
      ++count[l];
  int best = count.empty () ? 0 : count.begin ()->first;
  std::size_t best_n = ~std::size_t (0);
  for (const auto& kv : count)
    if (kv.second >= ctx.labels.size () / 100 && kv.second < best_n) {
      best = kv.first;
      best_n = kv.second;
    }
  return best;
}

template <typename T>
std::vector<T>
pick (const std::vector<T>& v, const std::vector<std::size_t>& idx)
{
  std::vector<T> out;
  out.reserve (idx.size ());
  for (std::size_t i : idx)
    out.push_back (v[i]);
  return out;
}

std::vector<viz::Color>
classColors (const std::vector<int>& labels)
{
  std::vector<viz::Color> c (labels.size ());
  for (std::size_t i = 0; i < labels.size (); ++i)
    c[i] = labels[i] < 0 ? viz::Color{{40, 40, 40}} : viz::classColor (labels[i]);
  return c;
}

/** Longest side of a tile of renders/views.png, pixels: the field is rendered at the tile's size,
  * not the input's (a 1200 x 680 Replica view with 512-d features held 1.7 GB and took ~25 s). */
constexpr int kViewTile = 256;

/** The size of a views-figure tile for a camera: its image scaled to at most kViewTile pixels
  * on the long side (never enlarged). */
std::pair<int, int>
viewTileSize (const io::PinholeCamera& camera)
{
  const double f = std::min (1.0, double (kViewTile) / double (std::max (camera.width, camera.height)));
  return {std::max (1, int (std::lround (camera.width * f))), std::max (1, int (std::lround (camera.height * f)))};
}

/** The views figure: for a few training views, input | rendered RGB | depth | feature PCA, each
  * tile at most kViewTile pixels on its long side. */
void
viewsFigure (const OutputContext& ctx, const std::string& file)
{
  const io::PosedImageSet& images = *ctx.images;
  const int n = int (images.size ());
  const int shown = std::min (3, n);
  std::vector<io::ImageRGB8> tiles;
  std::vector<std::string> captions;
  int tile_w = 0, tile_h = 0;
  for (int k = 0; k < shown; ++k) {
    const std::size_t i = std::size_t ((k * 2 + 1) * n / (2 * shown));
    const auto& fr = images.frame (i);
    const auto [w, h] = viewTileSize (fr.camera);
    if (k == 0) {
      tile_w = w;
      tile_h = h;
    }
    const LanguageField::View v = ctx.field->render (fr.camera.scaled (w, h), fr.c2w, true);
    tiles.push_back (images.loadRGB (i)); // composeGrid resizes it to the tile (bicubic)
    tiles.push_back (viz::imageFromFloatRGB (v.rgb.data (), v.width, v.height));
    tiles.push_back (viz::depthImage (v.depth.data (), v.width, v.height));
    tiles.push_back (viz::featurePCAImage (v.features.data (), v.width, v.height, ctx.field->info ().dim));
    const std::string id = "view " + std::to_string (i);
    captions.insert (captions.end (), {id + " input", "rendered RGB", "rendered depth", "language PCA"});
  }
  io::writePNG (file, viz::composeGrid (tiles, 4, captions, tile_w, tile_h));
}
} // namespace

double
rendersMemoryMiB (const io::PinholeCamera& camera, std::size_t points, int dim, bool has_field, double reusable_bytes)
{
  const auto [w, h] = viewTileSize (camera);
  const double views = has_field ? 1.25 * double (w) * double (h) * double (dim) * 4.0 : 0.0; // + the PCA's samples
  const double cloud = double (points) * 64.0;
  return 80.0 + 80.0 + std::max (0.0, views + cloud - reusable_bytes) / (1024.0 * 1024.0);
}

json
writeRenders (const OutputContext& ctx, std::ostream& log)
{
  const fs::path dir = fs::path (ctx.folder.path (RunFolder::kRenders));
  fs::create_directories (dir);
  json out = json::object ();
  auto rel = [] (const std::string& name) { return std::string (RunFolder::kRenders) + "/" + name; };

  if (ctx.field) { // no display needed
    viewsFigure (ctx, (dir / "views.png").string ());
    out["views: input, rendered RGB, depth, language features (PCA)"] = rel ("views.png");
  }

  viz::HeadlessDisplay display;
  if (!display.available ()) {
    log << "[renders] 3D pictures skipped: " << display.problem () << "\n";
    return out;
  }
  // The 3D pictures look from above into the room: the top `clip_top` of its height along z
  // (the up axis of the demo, Replica and ScanNet) is cut away, the ceiling.
  viz::RenderOptions ro;
  const float clip_top = ctx.spec.renders.clip_top;
  const std::vector<std::size_t> shown = viz::cutawayIndices (ctx.cloud.positions, {}, {}, {}, ro, 0.2f, clip_top);
  const std::vector<Eigen::Vector3f> pts = pick (ctx.cloud.positions, shown);
  const std::vector<int> labels = pick (ctx.labels, shown);
  ro.width = 1200;
  ro.height = 900;
  ro.point_size = ctx.cloud.size () > 200000 ? 2.f : 3.f;
  const std::string suffix = ctx.spec.simulatedFeatures () ? " (simulated features)" : "";

  ro.title = "SPNeRF labels" + suffix;
  if (ctx.spec.run.method != "spnerf")
    ro.title = ctx.spec.run.method + " labels" + suffix;
  viz::renderPointCloudPNG (pts, classColors (labels), viz::classLegend (labels, ctx.class_names), ro,
                            (dir / "labels.png").string ());
  out["labels"] = rel ("labels.png");

  std::vector<viz::Color> spc (ctx.superpoints.size ());
  int nsp = 0;
  for (std::size_t i = 0; i < spc.size (); ++i) {
    spc[i] = ctx.superpoints[i] < 0 ? viz::Color{{40, 40, 40}} : viz::superpointColor (ctx.superpoints[i]);
    nsp = std::max (nsp, ctx.superpoints[i] + 1);
  }
  ro.title = std::to_string (nsp) + " superpoints";
  viz::renderPointCloudPNG (pts, pick (spc, shown), {}, ro, (dir / "superpoints.png").string ());
  out["superpoints"] = rel ("superpoints.png");

  if (!ctx.gt.empty ()) {
    viz::RenderOptions so = ro;
    so.width = 800;
    so.height = 640;
    so.title.clear ();
    const std::vector<int> gt = pick (ctx.gt, shown);
    std::vector<int> both = gt;
    both.insert (both.end (), labels.begin (), labels.end ());
    viz::renderSideBySidePNG (pts, classColors (gt), classColors (labels), "ground truth", "prediction" + suffix,
                              viz::classLegend (both, ctx.class_names), so, (dir / "gt_vs_prediction.png").string ());
    out["ground truth vs prediction"] = rel ("gt_vs_prediction.png");
  }

  if (ctx.relevancy.rows () == Eigen::Index (ctx.cloud.size ()) && ctx.relevancy.cols () > 0) {
    const int q = pictureQuery (ctx);
    std::vector<float> v (shown.size ());
    for (std::size_t k = 0; k < v.size (); ++k)
      v[k] = ctx.relevancy (Eigen::Index (shown[k]), q);
    const auto mm = std::minmax_element (v.begin (), v.end ());
    ro.title = "relevancy of \"" + ctx.class_names[std::size_t (q)] + "\"" + suffix;
    viz::renderHeatmapPNG (pts, v, *mm.first, std::max (*mm.second, *mm.first + 1e-6f), "relevancy", ro,
                           (dir / "relevancy.png").string ());
    out["relevancy of \"" + ctx.class_names[std::size_t (q)] + "\""] = rel ("relevancy.png");
  }

  if (ctx.curve.is_array () && ctx.curve.size () >= 2) {
    viz::Curve psnr{"PSNR (dB)", {}, {}};
    viz::Curve rgb{"L_rgb", {}, {}}, lang{"L_lang", {}, {}}, cons{"L_c_batch", {}, {}}, dens{"L_density", {}, {}};
    for (const auto& e : ctx.curve) {
      const double s = e.value ("step", 0.0);
      psnr.xs.push_back (s);
      psnr.ys.push_back (e.value ("psnr", 0.0));
      // 0: the loss is not on yet; a signed loss (the cosine L_lang) keeps its negative values
      auto add = [&] (viz::Curve& c, const char* key, bool is_signed = false) {
        const double y = e.value (key, 0.0);
        if (is_signed ? y != 0 : y > 0) {
          c.xs.push_back (s);
          c.ys.push_back (y);
        }
      };
      add (rgb, "loss_rgb");
      add (lang, "loss_language", true);
      add (cons, "loss_consistency");
      add (dens, "loss_density");
    }
    // The cosine L_lang is negative (-λ cos): on the log axis it is drawn shifted by a whole
    // number (L_lang + 1 = 1 - cos for λ = 1), said in its legend.
    if (!lang.ys.empty ()) {
      const double lo = *std::min_element (lang.ys.begin (), lang.ys.end ());
      if (lo < 0) {
        const double shift = std::floor (-lo) + 1.0; // the smallest whole number that makes every value positive
        for (double& y : lang.ys)
          y += shift;
        char buf[48];
        std::snprintf (buf, sizeof buf, "L_lang + %g", shift);
        lang.name = buf;
      }
    }
    viz::PlotOptions po;
    po.title = "radiance field PSNR on training rays";
    viz::plotCurvesPNG ({psnr}, "step", "PSNR (dB)", po, (dir / "training_psnr.png").string ());
    std::vector<viz::Curve> losses;
    for (auto* c : {&rgb, &lang, &cons, &dens})
      if (c->xs.size () >= 2)
        losses.push_back (*c);
    po.title = "training losses";
    po.log_y = true;
    if (!losses.empty ())
      viz::plotCurvesPNG (losses, "step", "loss", po, (dir / "training_losses.png").string ());
    out["training PSNR"] = rel ("training_psnr.png");
    if (!losses.empty ())
      out["training losses"] = rel ("training_losses.png");
  }
  if (display.started ())
    log << "[renders] pictures rendered offscreen on a private Xvfb display\n";
  return out;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
