/*
 * CLIP feature extractors: LERF pyramid, lookup, and the dense family through the on-disk cache
 * (CachedFeatureExtractor); the dense family against the originals is in test_clip_dense.cpp.
 */
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/preprocess.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/features/cached_extractor.h>
#include <pcl/spnerf/io/image.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

using namespace pcl::spnerf;
using namespace pcl::spnerf::clip;

namespace
{
std::shared_ptr<const ClipModel>
tiny ()
{
  static const auto m = std::make_shared<const ClipModel> (
      ClipModel::load (test::sharedPath ("fixtures/clip/tiny_vit_b16/model.safetensors"),
                       test::sharedPath ("fixtures/clip/tiny_vit_b16/config.json")));
  return m;
}

io::ImageRGB8
synthetic (int w, int h)
{
  io::ImageRGB8 img (w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      img.at (x, y, 0) = static_cast<std::uint8_t> ((x * 255) / w);
      img.at (x, y, 1) = static_cast<std::uint8_t> ((y * 255) / h);
      img.at (x, y, 2) = static_cast<std::uint8_t> (((x / 40 + y / 40) % 2) * 200);
    }
  return img;
}

/// A one-frame PosedImageSet whose colour image is a PNG file (frame identity from the file).
io::PosedImageSet
fileSet (const std::string& dir, const io::ImageRGB8& img)
{
  const std::string path = dir + "/frame.png";
  io::writePNG (path, img);
  io::Frame f;
  f.camera.width = img.width;
  f.camera.height = img.height;
  f.camera.fx = f.camera.fy = 300.f;
  f.camera.cx = img.width / 2.f;
  f.camera.cy = img.height / 2.f;
  f.rgb_path = path;
  io::PosedImageSet s;
  s.add (f);
  return s;
}

const features::GridImageFeatures&
grid (const features::ImageFeatures::ConstPtr& f)
{
  const auto* g = dynamic_cast<const features::GridImageFeatures*> (f.get ());
  if (!g)
    throw std::runtime_error ("not grid features");
  return *g;
}

int
countFiles (const std::string& dir, const std::string& ext)
{
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator (dir))
    n += e.path ().extension () == ext;
  return n;
}
} // namespace

TEST (ClipDenseExtractor, ThroughTheCacheKeyedOnModelParametersAndImage)
{
  const std::string dir = test::makeTempDir ("clip_cache");
  const std::string cache = dir + "/cache";
  const io::PosedImageSet set = fileSet (dir, synthetic (300, 240));
  const auto a = std::make_shared<const DenseClipFeatureExtractor> (
      tiny (), "tiny", DenseClipExtractorParams::defaults (DenseMethod::Sclip));
  const features::CachedFeatureExtractor ca (a, cache);
  EXPECT_EQ (ca.name (), "sclip");
  EXPECT_EQ (ca.identity (), a->identity ());
  EXPECT_EQ (a->scales (), features::lerfScales ());
  // The PosedImageSet path gives the same features as the image itself.
  const auto fresh = a->extractImage (set.loadRGB (0));
  ASSERT_EQ (fresh->grids ().size (), 7u);
  const auto g1 = ca.extract (set, 0);
  EXPECT_EQ (grid (g1).grids ()[0].data, fresh->grids ()[0].data);
  EXPECT_EQ (countFiles (cache, ".feat"), 1);
  const auto g2 = ca.extract (set, 0);
  EXPECT_EQ (ca.stats ().hits, 1u);
  EXPECT_EQ (ca.stats ().computed, 1u);
  for (std::size_t s = 0; s < 7; ++s)
    EXPECT_EQ (grid (g2).grids ()[s].data, fresh->grids ()[s].data); // bit-exact
  // Unit-length cells.
  for (const auto& g : fresh->grids ())
    for (int c = 0; c < g.width * g.height; ++c) {
      float n = 0.f;
      for (int k = 0; k < 32; ++k)
        n += g.data[c * 32 + k] * g.data[c * 32 + k];
      EXPECT_NEAR (n, 1.f, 1e-4f);
    }
  // A changed setting or model identity never reuses the entry.
  DenseClipExtractorParams other = DenseClipExtractorParams::defaults (DenseMethod::Sclip);
  other.dense.stride = 56;
  const features::CachedFeatureExtractor cb (std::make_shared<const DenseClipFeatureExtractor> (tiny (), "tiny", other),
                                             cache);
  const auto g3 = cb.extract (set, 0);
  EXPECT_EQ (cb.stats ().computed, 1u);
  EXPECT_NE (grid (g1).grids ()[0].data, grid (g3).grids ()[0].data);
  EXPECT_NE (a->identity (), DenseClipFeatureExtractor (tiny (), "other weights",
                                                        DenseClipExtractorParams::defaults (DenseMethod::Sclip))
                                 .identity ());
  EXPECT_EQ (countFiles (cache, ".feat"), 2);
  // The exact single-scale map (DenseMapFeatures) goes through the cache too.
  DenseClipExtractorParams single = DenseClipExtractorParams::defaults (DenseMethod::Naclip);
  single.scales = 0;
  const auto se = std::make_shared<const DenseClipFeatureExtractor> (tiny (), "tiny", single);
  const features::CachedFeatureExtractor cs (se, cache);
  const auto m1 = cs.extract (set, 0);
  const auto m2 = features::CachedFeatureExtractor (se, cache).extract (set, 0);
  ASSERT_TRUE (std::dynamic_pointer_cast<const DenseMapFeatures> (m2));
  std::vector<float> va (32), vb (32);
  m1->lookup (123.4f, 56.7f, 0.f, va.data ());
  m2->lookup (123.4f, 56.7f, 0.f, vb.data ());
  EXPECT_EQ (va, vb);
  EXPECT_EQ (countFiles (cache, ".feat"), 3);
  // A corrupt entry is recomputed (and overwritten).
  writeTextFileAtomic (ca.cachePath (set, 0), "garbage");
  const features::CachedFeatureExtractor ca2 (a, cache);
  EXPECT_EQ (grid (ca2.extract (set, 0)).grids ()[0].data, fresh->grids ()[0].data);
  EXPECT_EQ (ca2.stats ().rejected, 1u);
  EXPECT_EQ (ca2.warnings ().size (), 1u);
  EXPECT_EQ (grid (ca2.extract (set, 0)).grids ()[0].data, fresh->grids ()[0].data);
  EXPECT_EQ (ca2.stats ().hits, 1u);
  // A changed image at the same path is recomputed, not served from the old entry (the frame
  // identity has the file's size and mtime): other pixels, the same size, an older mtime (as a
  // copy that keeps times would give). The features are those of the new image, computed once
  // more (no hit), then cached.
  const std::string old_path = ca.cachePath (set, 0);
  const auto mtime = std::filesystem::last_write_time (set.frame (0).rgb_path);
  io::ImageRGB8 changed = synthetic (300, 240);
  for (auto& v : changed.data)
    v = static_cast<std::uint8_t> (255 - v);
  io::writePNG (set.frame (0).rgb_path, changed);
  std::filesystem::last_write_time (set.frame (0).rgb_path, mtime - std::chrono::hours (1));
  const auto want = a->extractImage (changed);
  ASSERT_NE (want->grids ()[0].data, fresh->grids ()[0].data);
  // The extractor that served the old image (two hits, one computation so far) ...
  ASSERT_EQ (ca.stats ().computed, 1u);
  ASSERT_EQ (ca.stats ().hits, 1u);
  const auto g4 = ca.extract (set, 0);
  EXPECT_EQ (ca.stats ().computed, 2u);
  EXPECT_EQ (ca.stats ().hits, 1u);
  for (std::size_t s = 0; s < 7; ++s)
    EXPECT_EQ (grid (g4).grids ()[s].data, want->grids ()[s].data) << "scale " << s;
  // ... and a fresh one, which now finds the new entry.
  const features::CachedFeatureExtractor ca3 (a, cache);
  EXPECT_EQ (grid (ca3.extract (set, 0)).grids ()[0].data, want->grids ()[0].data);
  EXPECT_EQ (ca3.stats ().hits, 1u);
  EXPECT_EQ (ca3.stats ().computed, 0u);
  EXPECT_NE (ca3.cachePath (set, 0), old_path);
  EXPECT_EQ (countFiles (cache, ".feat"), 4);
}

TEST (ClipPyramidExtractor, LerfCropGrids)
{
  const PyramidFeatureExtractor ex (tiny (), "tiny");
  // 640 x 480: the crop counts LERF's unfold gives (kernel int(480 r), stride, padding kernel/2).
  EXPECT_EQ (ex.forwards (640, 480), 1148);
  // Three scales (0.25, 0.375, 0.5) on a small image keep the test fast (177 crops).
  const PyramidFeatureExtractor ex3 (tiny (), "tiny", {3, 0.25f, 0.5f, 0.5f, 64});
  EXPECT_EQ (ex.scales (), features::lerfScales ());
  EXPECT_EQ (ex.name (), "pyramid");
  const io::ImageRGB8 img = synthetic (64, 48);
  EXPECT_EQ (ex3.forwards (64, 48), 99 + 48 + 30);
  const auto fp = ex3.extractImage (img);
  const features::GridImageFeatures& f = *fp;
  const int D = f.dim ();
  ASSERT_EQ (f.grids ().size (), 3u);
  ASSERT_EQ (f.scales ().size (), 3u);
  EXPECT_EQ (f.scales (), ex3.scales ());
  EXPECT_FLOAT_EQ (f.scales ().front (), 0.25f);
  EXPECT_FLOAT_EQ (f.scales ().back (), 0.5f);
  // Largest scale: kernel 24, stride 12, padding 12 -> (64 + 24 - 24) / 12 + 1 = 6 by 5 cells.
  const features::GridImageFeatures::Grid& top = f.grids ().back ();
  EXPECT_EQ (top.width, 6);
  EXPECT_EQ (top.height, 5);
  EXPECT_FLOAT_EQ (top.origin_x, -0.5f);
  EXPECT_FLOAT_EQ (top.stride, 12.f);
  int total = 0;
  for (const auto& g : f.grids ())
    total += g.width * g.height;
  EXPECT_EQ (total, ex3.forwards (64, 48));
  // The cell at (1, 2) of the top level is the CLIP embedding of that zero-padded crop.
  io::ImageRGB8 crop (24, 24, 0);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x) {
      const int ix = 2 * 12 - 12 + x, iy = 1 * 12 - 12 + y;
      if (ix >= 0 && iy >= 0 && ix < 64 && iy < 48)
        for (int c = 0; c < 3; ++c)
          crop.at (x, y, c) = img.at (ix, iy, c);
    }
  std::vector<float> x (3 * 224 * 224);
  toNormalizedCHW (resizeBicubic (crop, 224, 224), x.data ());
  const MatrixRM e = normalizeRows (tiny ()->encodeImage (x.data (), 1));
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (top.cell (2, 1, D)[k], e (0, k), 1e-5f);
  // Lookup: at a cell centre of a level's scale, the cell itself; between scales, the
  // normalised blend (scale values map to continuous indices with scaleIndex).
  std::vector<float> v (32), a (32), b (32), m (32);
  f.lookup (top.origin_x + 2 * top.stride, top.origin_y + 1 * top.strideY (), features::scaleIndex (f.scales (), 0.5f),
            v.data ());
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (v[k], top.cell (2, 1, D)[k], 1e-6f);
  const float mid = 0.5f * (f.scales ()[0] + f.scales ()[1]);
  EXPECT_FLOAT_EQ (features::scaleIndex (f.scales (), mid), 0.5f);
  f.lookup (20.f, 20.f, features::scaleIndex (f.scales (), mid), v.data ());
  f.lookup (20.f, 20.f, 0.f, a.data ());
  f.lookup (20.f, 20.f, 1.f, b.data ());
  // Grid lookups are unit length; interpolate the raw cells by hand for the blend.
  const auto bilinear = [&] (const features::GridImageFeatures::Grid& g, float x, float y, float* out) {
    const float gx = std::clamp ((x - g.origin_x) / g.stride, 0.f, float (g.width - 1));
    const float gy = std::clamp ((y - g.origin_y) / g.strideY (), 0.f, float (g.height - 1));
    const int x0 = int (gx), y0 = int (gy), x1 = std::min (x0 + 1, g.width - 1), y1 = std::min (y0 + 1, g.height - 1);
    const float ax = gx - x0, ay = gy - y0;
    for (int k = 0; k < D; ++k)
      out[k] = (1 - ax) * (1 - ay) * g.cell (x0, y0, D)[k] + ax * (1 - ay) * g.cell (x1, y0, D)[k] +
               (1 - ax) * ay * g.cell (x0, y1, D)[k] + ax * ay * g.cell (x1, y1, D)[k];
  };
  bilinear (f.grids ()[0], 20.f, 20.f, a.data ());
  bilinear (f.grids ()[1], 20.f, 20.f, b.data ());
  float n = 0.f;
  for (int k = 0; k < 32; ++k) {
    m[k] = 0.5f * (a[k] + b[k]);
    n += m[k] * m[k];
  }
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (v[k], m[k] / std::sqrt (n), 1e-5f);
  // Cached round trip of all levels, through the PosedImageSet interface.
  const std::string dir = test::makeTempDir ("clip_pyr");
  const io::PosedImageSet set = fileSet (dir, img);
  const auto inner = std::make_shared<const PyramidFeatureExtractor> (tiny (), "tiny",
                                                                      PyramidExtractorParams{3, 0.25f, 0.5f, 0.5f, 64});
  const features::CachedFeatureExtractor cached (inner, dir + "/cache");
  const auto c1 = cached.extract (set, 0);
  const auto c2 = cached.extract (set, 0);
  EXPECT_EQ (cached.stats ().hits, 1u);
  ASSERT_EQ (grid (c2).grids ().size (), 3u);
  EXPECT_EQ (c2->scales (), f.scales ());
  for (std::size_t l = 0; l < 3; ++l) {
    EXPECT_EQ (grid (c1).grids ()[l].data, f.grids ()[l].data);
    EXPECT_EQ (grid (c2).grids ()[l].data, f.grids ()[l].data);
    EXPECT_EQ (grid (c2).grids ()[l].origin_x, f.grids ()[l].origin_x);
  }
  EXPECT_NE (ex.identity (), PyramidFeatureExtractor (tiny (), "tiny", {5, 0.05f, 0.5f, 0.5f, 32}).identity ());
}
