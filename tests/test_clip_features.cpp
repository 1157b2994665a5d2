/*
 * CLIP feature extractors: dense (MaskCLIP value path) tiles, lookup, on-disk cache.
 */
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/preprocess.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/npy.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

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

ImageRGB8
synthetic (int w, int h)
{
  ImageRGB8 img (w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
    {
      img.at (x, y, 0) = static_cast<std::uint8_t> ((x * 255) / w);
      img.at (x, y, 1) = static_cast<std::uint8_t> ((y * 255) / h);
      img.at (x, y, 2) = static_cast<std::uint8_t> (((x / 40 + y / 40) % 2) * 200);
    }
  return img;
}
} // namespace

TEST (ClipDenseExtractor, SingleTileEqualsPatchFeatures)
{
  const DenseFeatureExtractor ex (tiny (), "tiny");
  const ImageRGB8 img = synthetic (224, 224);
  EXPECT_EQ (ex.forwards (224, 224), 1);
  const ImageFeatures f = ex.extract (img);
  ASSERT_EQ (f.levels.size (), 1u);
  const FeatureGrid& g = f.levels[0];
  ASSERT_EQ (g.grid_w, 14);
  ASSERT_EQ (g.grid_h, 14);
  ASSERT_EQ (g.dim, 32);
  EXPECT_FLOAT_EQ (g.step_x, 16.f);
  EXPECT_FLOAT_EQ (g.x0, 7.5f);
  std::vector<float> x (3 * 224 * 224);
  toNormalizedCHW (img, x.data ());
  const MatrixRM ref = normalizeRows (tiny ()->densePatchFeatures (x.data (), 1));
  float err = 0.f;
  for (int c = 0; c < 196; ++c)
    for (int k = 0; k < 32; ++k)
      err = std::max (err, std::abs (g.data[c * 32 + k] - ref (c, k)));
  EXPECT_LE (err, 1e-5f);
  // Lookup at a cell centre returns the cell.
  std::vector<float> v (32);
  f.lookup (5 * 16 + 7.5f, 3 * 16 + 7.5f, 0.3f, v.data ());
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (v[k], g.cell (3, 5)[k], 1e-6f);
}

TEST (ClipDenseExtractor, TilesA640x480Image)
{
  const DenseFeatureExtractor ex (tiny (), "tiny");
  const ImageRGB8 img = synthetic (640, 480);
  EXPECT_EQ (ex.forwards (640, 480), 2); // resized to 298 x 224: two 224² tiles
  const ImageFeatures f = ex.extract (img);
  const FeatureGrid& g = f.levels[0];
  EXPECT_EQ (g.grid_w, 18);
  EXPECT_EQ (g.grid_h, 14);
  for (int c = 0; c < g.grid_w * g.grid_h; ++c)
  {
    float n = 0.f;
    for (int k = 0; k < g.dim; ++k)
      n += g.data[c * g.dim + k] * g.data[c * g.dim + k];
    EXPECT_NEAR (n, 1.f, 1e-4f);
  }
  std::vector<float> v (32);
  g.lookup (639.f, 479.f, v.data ()); // clamped at the border
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (v[k], g.cell (13, 17)[k], 1e-6f);
  EXPECT_EQ (DenseFeatureExtractor (tiny (), "tiny", {224, 7, true}).forwards (640, 480), 2);
  EXPECT_EQ (DenseFeatureExtractor (tiny (), "tiny", {448, 7, true}).forwards (640, 480), 15); // 597 x 448: 5 x 3 tiles
  EXPECT_THROW (DenseFeatureExtractor (tiny (), "tiny", {100, 0, true}), InputError);
}

TEST (ClipDenseExtractor, CacheIsKeyedOnModelAndParameters)
{
  const std::string dir = test::makeTempDir ("clip_cache");
  const ImageRGB8 img = synthetic (300, 240);
  const DenseFeatureExtractor a (tiny (), "tiny");
  const FeatureGrid g1 = a.extractCached (img, "img0", dir).levels[0];
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator (dir))
    files += e.path ().extension () == ".npy";
  EXPECT_EQ (files, 1);
  const FeatureGrid g2 = a.extractCached (img, "img0", dir).levels[0];
  EXPECT_EQ (g1.data, g2.data);
  EXPECT_EQ (g1.grid_w, g2.grid_w);
  // A changed setting or model identity never reuses the entry.
  const DenseFeatureExtractor b (tiny (), "tiny", {224, 0, false});
  const FeatureGrid g3 = b.extractCached (img, "img0", dir).levels[0];
  EXPECT_NE (g1.data, g3.data);
  EXPECT_NE (a.cacheKey (), DenseFeatureExtractor (tiny (), "other weights").cacheKey ());
  files = 0;
  for (const auto& e : std::filesystem::directory_iterator (dir))
    files += e.path ().extension () == ".npy";
  EXPECT_EQ (files, 2);
  // A corrupt entry is recomputed.
  for (const auto& e : std::filesystem::directory_iterator (dir))
    if (e.path ().extension () == ".npy")
      writeTextFileAtomic (e.path ().string (), "garbage");
  const FeatureGrid g4 = a.extractCached (img, "img0", dir).levels[0];
  EXPECT_EQ (g4.data, g1.data);
}

TEST (ClipPyramidExtractor, LerfCropGrids)
{
  const PyramidFeatureExtractor ex (tiny (), "tiny");
  // 640 x 480: the crop counts LERF's unfold gives (kernel int(480 r), stride, padding kernel/2).
  EXPECT_EQ (ex.forwards (640, 480), 1148);
  // Three scales (0.25, 0.375, 0.5) on a small image keep the test fast (177 crops).
  const PyramidFeatureExtractor ex3 (tiny (), "tiny", {3, 0.25f, 0.5f, 0.5f, 64});
  const ImageRGB8 img = synthetic (64, 48);
  EXPECT_EQ (ex3.forwards (64, 48), 99 + 48 + 30);
  const ImageFeatures f = ex3.extract (img);
  ASSERT_EQ (f.levels.size (), 3u);
  ASSERT_EQ (f.scales.size (), 3u);
  EXPECT_FLOAT_EQ (f.scales.front (), 0.25f);
  EXPECT_FLOAT_EQ (f.scales.back (), 0.5f);
  // Largest scale: kernel 24, stride 12, padding 12 -> (64 + 24 - 24) / 12 + 1 = 6 by 5 cells.
  const FeatureGrid& top = f.levels.back ();
  EXPECT_EQ (top.grid_w, 6);
  EXPECT_EQ (top.grid_h, 5);
  EXPECT_FLOAT_EQ (top.x0, -0.5f);
  EXPECT_FLOAT_EQ (top.step_x, 12.f);
  int total = 0;
  for (const auto& g : f.levels)
    total += g.grid_w * g.grid_h;
  EXPECT_EQ (total, ex3.forwards (64, 48));
  // The cell at (1, 2) of the top level is the CLIP embedding of that zero-padded crop.
  ImageRGB8 crop (24, 24, 0);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x)
    {
      const int ix = 2 * 12 - 12 + x, iy = 1 * 12 - 12 + y;
      if (ix >= 0 && iy >= 0 && ix < 64 && iy < 48)
        for (int c = 0; c < 3; ++c)
          crop.at (x, y, c) = img.at (ix, iy, c);
    }
  std::vector<float> x (3 * 224 * 224);
  toNormalizedCHW (resizeBicubic (crop, 224, 224), x.data ());
  const MatrixRM e = normalizeRows (tiny ()->encodeImage (x.data (), 1));
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (top.cell (1, 2)[k], e (0, k), 1e-5f);
  // Lookup: at a cell centre of a level's scale, the cell itself; between scales, the blend.
  std::vector<float> v (32), a (32), b (32);
  f.lookup (top.x0 + 2 * top.step_x, top.y0 + 1 * top.step_y, 0.5f, v.data ());
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (v[k], top.cell (1, 2)[k], 1e-6f);
  const float mid = 0.5f * (f.scales[0] + f.scales[1]);
  f.lookup (20.f, 20.f, mid, v.data ());
  f.levels[0].lookup (20.f, 20.f, a.data ());
  f.levels[1].lookup (20.f, 20.f, b.data ());
  for (int k = 0; k < 32; ++k)
    EXPECT_NEAR (v[k], 0.5f * (a[k] + b[k]), 1e-5f);
  // Cached round trip of all levels.
  const std::string dir = test::makeTempDir ("clip_pyr");
  const ImageFeatures c1 = ex3.extractCached (img, "small", dir);
  const ImageFeatures c2 = ex3.extractCached (img, "small", dir);
  ASSERT_EQ (c2.levels.size (), 3u);
  for (std::size_t l = 0; l < 3; ++l)
  {
    EXPECT_EQ (c1.levels[l].data, c2.levels[l].data);
    EXPECT_EQ (c2.levels[l].x0, f.levels[l].x0);
  }
  EXPECT_NE (ex.cacheKey (), PyramidFeatureExtractor (tiny (), "tiny", {5, 0.05f, 0.5f, 0.5f, 32}).cacheKey ());
}
