/*
 * Radiance-field training on the small demo scene: held-out PSNR and exact checkpoint resume.
 */
#include <pcl/spnerf/field/trainer.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include <gtest/gtest.h>
#include <util/test_util.h>

#include <chrono>
#include <cstdio>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf;
using namespace pcl::spnerf::field;

namespace
{
struct Demo
{
  simulation::SyntheticScene scene;
  io::PosedImageSet train, heldout;
  UnitCubeTransform tf;
};

const Demo&
demo ()
{
  static Demo* d = [] {
    auto* x = new Demo;
    simulation::SyntheticSceneConfig c;
    c.width = 64;
    c.height = 48;
    c.views = 24;
    c.points = 20000;
    x->scene = simulation::generateSyntheticScene (c);
    const io::PosedImageSet all = simulation::toPosedImageSet (x->scene);
    std::vector<std::size_t> tr, ho;
    for (std::size_t i = 0; i < all.size (); ++i)
      (i % 8 == 4 ? ho : tr).push_back (i);
    x->train = all.subset (tr);
    x->heldout = all.subset (ho);
    x->tf = UnitCubeTransform::fromBounds (x->scene.room_min, x->scene.room_max, 0.02f);
    return x;
  }();
  return *d;
}

RadianceFieldConfig
smallField ()
{
  RadianceFieldConfig c;
  c.encoding.n_levels = 8;
  c.encoding.log2_hashmap_size = 14;
  c.encoding.base_resolution = 8;
  c.encoding.max_resolution = 128;
  c.density_neurons = 32;
  c.color_neurons = 32;
  c.color_hidden_layers = 1;
  return c;
}

TrainerConfig
smallTrainer ()
{
  TrainerConfig t;
  t.rays_per_batch = 512;
  t.occupancy_resolution = 64;
  t.occupancy_dilation = 1;
  t.occupancy_warmup = 1 << 30; // keep the cloud's grid fixed in this short run
  t.march.step = 1.7320508f / 256;
  t.steps_for_decay = 400;
  t.seed = 3;
  return t;
}
} // namespace

TEST (FieldTrainer, DemoSceneHeldOutPsnr)
{
  const Demo& d = demo ();
  RadianceFieldTrainer tr (d.train, d.tf, smallField (), smallTrainer ());
  tr.setCloud (d.scene.cloud.positions);
  const double psnr0 = tr.evaluatePsnr (d.heldout);
  const int kSteps = 200;
  const auto t0 = std::chrono::steady_clock::now ();
  double samples = 0;
  tr.train (kSteps, 0.0, [&] (const TrainStats& s) {
    samples += double (s.samples);
    return true;
  });
  const double sec = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  const double psnr = tr.evaluatePsnr (d.heldout);
  std::printf ("held-out PSNR %.2f dB (untrained %.2f dB), %d steps x 512 rays in %.1f s: %.0f rays/s, %.0f samples/s, "
               "%.1f samples/ray, occupancy %.3f\n",
               psnr, psnr0, kSteps, sec, kSteps * 512 / sec, samples / sec, samples / (kSteps * 512.0),
               tr.occupancy ().occupancyFraction ());
  EXPECT_GT (psnr, 15.0); // measured 17.7 dB (Release, 2 threads); untrained 3.7 dB
  EXPECT_GT (psnr, psnr0 + 8.0);
}

TEST (FieldTrainer, CheckpointResumesBitIdentically)
{
#ifdef _OPENMP
  const int saved = omp_get_max_threads ();
  omp_set_num_threads (1);
#endif
  const Demo& d = demo ();
  TrainerConfig tc = smallTrainer ();
  tc.rays_per_batch = 64;
  tc.occupancy_warmup = 4;
  tc.occupancy_update_every = 3;
  tc.occupancy_update_fraction = 0.01f;
  tc.density_weight = 1e-3f;
  tc.density_points_per_batch = 64;
  RadianceFieldTrainer a (d.train, d.tf, smallField (), tc);
  a.setCloud (d.scene.cloud.positions);
  a.train (6, 0.0, nullptr);
  const std::string path = test::makeTempDir ("field_trainer") + "/ckpt.bin";
  a.saveCheckpoint (path);
  a.train (12, 0.0, nullptr);
  RadianceFieldTrainer b (d.train, d.tf, smallField (), tc);
  b.setCloud (d.scene.cloud.positions); // the cloud is an input, not part of the checkpoint
  b.loadCheckpoint (path);
  EXPECT_EQ (b.stepCount (), 6);
  b.train (12, 0.0, nullptr);
  EXPECT_EQ (a.field ().encoding ().params (), b.field ().encoding ().params ());
  EXPECT_EQ (a.field ().densityNet ().params (), b.field ().densityNet ().params ());
  EXPECT_EQ (a.field ().colorNet ().params (), b.field ().colorNet ().params ());
#ifdef _OPENMP
  omp_set_num_threads (saved);
#endif
}

namespace
{
/** Mean training-batch PSNR of the demo's stage 1 (the scene and train config of
  * `pcl_spnerf_segment --demo`: 60 views 320x240, 100k points, 2048 rays, depth-guided
  * sampling, 12 levels x 2^17) over steps [a, b], for a trainer config tc. */
std::vector<double>
demoStage1Psnr (const TrainerConfig& tc, int steps)
{
  static const simulation::SyntheticScene scene =
      simulation::generateSyntheticScene (simulation::SyntheticSceneConfig ());
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  RadianceFieldConfig rc;
  rc.encoding.n_levels = 12;
  rc.encoding.log2_hashmap_size = 17;
  RadianceFieldTrainer tr (images, language::sceneTransform (scene.cloud.positions, images), rc, tc);
  tr.setCloud (scene.cloud.positions);
  std::vector<double> psnr;
  tr.train (steps, 0.0, [&] (const TrainStats& s) {
    psnr.push_back (s.psnr);
    return true;
  });
  return psnr;
}

double
meanOver (const std::vector<double>& v, int first, int last) // steps first..last (1-based)
{
  double s = 0;
  for (int i = first; i <= last; ++i)
    s += v[std::size_t (i - 1)];
  return s / double (last - first + 1);
}
} // namespace

// The dead stretch of issue 23: with the density at 1 everywhere a depth-guided ray marches a
// few centimetres of occupied space and starts ~5 % opaque; the colour network saturated to
// white within ~10 steps to match the pixels through the random background and the field sat
// at the mean colour (14 dB) until step ~290. initial_opacity starts the median ray half
// opaque. Measured (Release; the trainer is deterministic, 1 and 2 threads alike): steps 41-60
// 21.80 dB, 141-160 25.36 dB (seeds 1, 2: +3.31, +3.58 dB); with initial_opacity 0 (the old
// initialisation) 13.9 and 14.2 dB. With 1024 rays (the demo before) the gain was 2.8-3.0 dB:
// the random background's noise dominates the early batches.
TEST (FieldTrainer, DemoStage1LearnsFromTheStart)
{
#ifdef _OPENMP
  const int saved = omp_get_max_threads ();
  omp_set_num_threads (1); // one trajectory whatever OMP_NUM_THREADS says
#endif
  TrainerConfig tc;
  tc.rays_per_batch = 2048;
  tc.depth_guided = true;
  const std::vector<double> p = demoStage1Psnr (tc, 160);
  const double early = meanOver (p, 41, 60), later = meanOver (p, 141, 160);
  std::printf ("training PSNR: steps 41-60 %.2f dB, steps 141-160 %.2f dB\n", early, later);
  EXPECT_GE (later - early, 3.0);
  EXPECT_GT (later, 22.0);
#ifdef _OPENMP
  omp_set_num_threads (saved);
#endif
}
