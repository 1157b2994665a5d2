// The on-disk feature cache (CachedFeatureExtractor) with the simulated extractor: cached
// features equal fresh ones bit-exactly, changed parameters or inputs recompute, corrupt /
// truncated / other-version files are recomputed (or rejected with a clear message), and
// concurrent extraction through one cache.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/features/cached_extractor.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

using namespace pcl::spnerf;

namespace
{
struct Scene
{
  simulation::SyntheticScene scene;
  io::PosedImageSet images;
  int classes = 0;
  Scene ()
  {
    simulation::SyntheticSceneConfig cfg;
    cfg.width = 96;
    cfg.height = 72;
    cfg.views = 4;
    cfg.points = 2000;
    scene = simulation::generateSyntheticScene (cfg);
    images = simulation::toPosedImageSet (scene);
    classes = int (scene.class_names.size ());
  }
};

const Scene&
demo ()
{
  static const Scene s;
  return s;
}

std::shared_ptr<const simulation::SimulatedFeatureExtractor>
simulated (std::uint64_t seed = 1)
{
  simulation::SimulatedFeatureParams p;
  p.dim = 32;
  p.seed = seed;
  return std::make_shared<const simulation::SimulatedFeatureExtractor> (demo ().classes, p);
}

/// Lookups on a grid of pixels and scale indices (the features' observable behaviour).
std::vector<float>
probe (const features::ImageFeatures& f, int w, int h)
{
  std::vector<float> out, v (f.dim ());
  for (float si : {0.f, 1.5f, 3.f, float (f.scales ().size () - 1)})
    for (int y = 1; y < h; y += 9)
      for (int x = 2; x < w; x += 11) {
        f.lookup (x + 0.3f, y + 0.6f, si, v.data ());
        out.insert (out.end (), v.begin (), v.end ());
      }
  return out;
}

int
countFeat (const std::string& dir)
{
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator (dir))
    n += e.path ().extension () == ".feat";
  return n;
}
} // namespace

TEST (FeatureCache, SimulatedThroughTheCacheIsBitExact)
{
  const auto& d = demo ();
  const std::string dir = test::makeTempDir ("feature_cache") + "/cache"; // created by the cache
  const auto sim = simulated ();
  const features::CachedFeatureExtractor cached (sim, dir);
  EXPECT_EQ (cached.name (), "simulated");
  EXPECT_EQ (cached.identity (), sim->identity ());
  EXPECT_EQ (cached.dim (), sim->dim ());
  EXPECT_EQ (cached.scales (), sim->scales ());
  for (std::size_t i = 0; i < d.images.size (); ++i) {
    const auto fresh = probe (*sim->extract (d.images, i), 96, 72);
    EXPECT_EQ (probe (*cached.extract (d.images, i), 96, 72), fresh); // computed, written
    EXPECT_EQ (probe (*cached.extract (d.images, i), 96, 72), fresh); // read back
  }
  EXPECT_EQ (cached.stats ().computed, d.images.size ());
  EXPECT_EQ (cached.stats ().hits, d.images.size ());
  EXPECT_EQ (countFeat (dir), int (d.images.size ()));
  // The simulated features depend on the view index and the labels, not on the colour.
  EXPECT_NE (cached.cachePath (d.images, 0), cached.cachePath (d.images, 1));
  io::PosedImageSet changed = d.images;
  io::LabelImage lab = changed.loadLabels (0);
  lab.at (10, 10) = lab.at (10, 10) + 1;
  changed.frame (0).labels = std::make_shared<const io::LabelImage> (lab);
  EXPECT_NE (cached.cachePath (changed, 0), cached.cachePath (d.images, 0));
  changed = d.images;
  changed.frame (0).rgb = std::make_shared<const io::ImageRGB8> (96, 72, 7);
  EXPECT_EQ (cached.cachePath (changed, 0), cached.cachePath (d.images, 0));
  // A new cache object over the same folder only reads.
  const features::CachedFeatureExtractor again (sim, dir);
  EXPECT_EQ (probe (*again.extract (d.images, 2), 96, 72), probe (*sim->extract (d.images, 2), 96, 72));
  EXPECT_EQ (again.stats ().hits, 1u);
  EXPECT_EQ (again.stats ().computed, 0u);
}

TEST (FeatureCache, ChangedParametersRecompute)
{
  const auto& d = demo ();
  const std::string dir = test::makeTempDir ("feature_cache_params");
  const features::CachedFeatureExtractor a (simulated (1), dir), b (simulated (2), dir);
  EXPECT_NE (a.cachePath (d.images, 0), b.cachePath (d.images, 0));
  const auto fa = probe (*a.extract (d.images, 0), 96, 72);
  const auto fb = probe (*b.extract (d.images, 0), 96, 72);
  EXPECT_EQ (b.stats ().computed, 1u);
  EXPECT_EQ (b.stats ().hits, 0u);
  EXPECT_NE (fa, fb);
  EXPECT_EQ (fb, probe (*simulated (2)->extract (d.images, 0), 96, 72));
  EXPECT_EQ (countFeat (dir), 2);
}

TEST (FeatureCache, InvalidFilesAreRecomputedOrRejected)
{
  const auto& d = demo ();
  const std::string dir = test::makeTempDir ("feature_cache_bad");
  const auto sim = simulated ();
  const auto fresh = probe (*sim->extract (d.images, 1), 96, 72);
  {
    const features::CachedFeatureExtractor c (sim, dir);
    c.extract (d.images, 1);
  }
  const std::string path = features::CachedFeatureExtractor (sim, dir).cachePath (d.images, 1);
  const std::string good = readFile (path);
  ASSERT_GT (good.size (), 100u);
  std::string flipped = good;
  flipped[good.size () / 2] ^= 0x20;
  std::string other_version = good;
  other_version[8] = 99; // the header's version field
  const std::vector<std::pair<std::string, std::string>> bad = {{"garbage", "bad magic"},
                                                                {good.substr (0, good.size () / 2), "truncated"},
                                                                {flipped, "checksum"},
                                                                {other_version, "version"},
                                                                {std::string (), "bad magic"}};
  for (const auto& [bytes, what] : bad) {
    writeTextFileAtomic (path, bytes);
    const features::CachedFeatureExtractor strict (sim, dir, features::CachedFeatureExtractor::Invalid::Throw);
    try {
      strict.extract (d.images, 1);
      ADD_FAILURE () << "no error for a " << what << " cache file";
    }
    catch (const InputError& e) {
      EXPECT_EQ (e.file (), path);
      EXPECT_NE (std::string (e.what ()).find ("invalid feature cache file"), std::string::npos) << e.what ();
    }
    const features::CachedFeatureExtractor c (sim, dir);
    EXPECT_EQ (probe (*c.extract (d.images, 1), 96, 72), fresh) << what;
    EXPECT_EQ (c.stats ().rejected, 1u) << what;
    ASSERT_EQ (c.warnings ().size (), 1u);
    EXPECT_NE (c.warnings ()[0].find (path), std::string::npos);
    // ... and the entry was rewritten.
    EXPECT_EQ (readFile (path), good) << what;
  }
  // A valid file for another key under this name (a hash collision) is not used either.
  const std::string other = features::CachedFeatureExtractor (simulated (5), dir).cachePath (d.images, 1);
  features::CachedFeatureExtractor (simulated (5), dir).extract (d.images, 1);
  std::filesystem::copy_file (other, path, std::filesystem::copy_options::overwrite_existing);
  const features::CachedFeatureExtractor c (sim, dir);
  EXPECT_EQ (probe (*c.extract (d.images, 1), 96, 72), fresh);
  EXPECT_EQ (c.stats ().rejected, 1u);
  EXPECT_NE (c.warnings ().at (0).find ("identity differs"), std::string::npos) << c.warnings ()[0];
}

TEST (FeatureCache, ConcurrentExtraction)
{
  const auto& d = demo ();
  const std::string dir = test::makeTempDir ("feature_cache_mt");
  const auto sim = simulated ();
  const features::CachedFeatureExtractor c (sim, dir);
  std::vector<std::vector<float>> got (8);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t)
    threads.emplace_back (
        [&, t] { got[t] = probe (*c.extract (d.images, std::size_t (t) % d.images.size ()), 96, 72); });
  for (auto& th : threads)
    th.join ();
  for (int t = 0; t < 8; ++t)
    EXPECT_EQ (got[t], probe (*sim->extract (d.images, std::size_t (t) % d.images.size ()), 96, 72));
  EXPECT_EQ (c.stats ().hits + c.stats ().computed, 8u);
  EXPECT_EQ (countFeat (dir), int (d.images.size ()));
  for (const auto& e : std::filesystem::directory_iterator (dir))
    EXPECT_EQ (e.path ().extension (), ".feat") << "left-over temporary " << e.path ();
}

TEST (FeatureCache, GridFeaturesRoundTripAndErrors)
{
  std::vector<features::GridImageFeatures::Grid> g (1);
  g[0].width = 2;
  g[0].height = 1;
  g[0].stride = 3.f;
  g[0].stride_y = 5.f;
  g[0].origin_x = 1.f;
  g[0].data = {1.f, 0.f, 0.f, 1.f};
  const features::GridImageFeatures f (2, {0.25f}, g);
  BinaryWriter w;
  ASSERT_TRUE (f.serialize (w));
  BinaryReader r (w.bytes (), "mem");
  const auto back = features::GridImageFeatures::deserialize (r);
  EXPECT_TRUE (r.atEnd ());
  EXPECT_EQ (back->scales (), f.scales ());
  EXPECT_EQ (back->grids ()[0].data, g[0].data);
  EXPECT_EQ (back->grids ()[0].strideY (), 5.f);
  const std::string cut = w.bytes ().substr (0, w.bytes ().size () - 3);
  BinaryReader rc (cut, "mem");
  EXPECT_THROW (features::GridImageFeatures::deserialize (rc), InputError);
  EXPECT_THROW (features::CachedFeatureExtractor (nullptr, "x"), std::invalid_argument);
}
