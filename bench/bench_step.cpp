// Whole training steps of the SPNeRF schedule, per stage, on a fixed generated scene: seconds
// per step, samples per second, the step's FLOP count from the configuration and the measured
// sample counts, and the fraction of the machine's peak (measured here with an FMA loop) for
// the instruction set the kernels use. Not a google-benchmark program: one run trains W + M
// steps of each stage in order (stage 1, then 2, then 3, as the schedule does) and reports the
// median of the last M of each.
//
//   build/bench/bench_step [--config default|demo] [--warmup W] [--steps M] [--stages 123]
//                          [--json out.json]
//
// bench/step_benchmark.sh runs it beside the PyTorch peer (bench/torch_radiance_step.py).
#include <pcl/spnerf/common/resources.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/kernels/cpu_features.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/superpoints/cloud_graph.h>
#include <pcl/spnerf/superpoints/graph_cut.h>

#include <nlohmann/json.hpp>

#include <xmmintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf;
using json = nlohmann::json;

namespace
{
double
median (std::vector<double> v)
{
  if (v.empty ())
    return 0;
  std::sort (v.begin (), v.end ());
  const std::size_t n = v.size ();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/** Multiply-adds of one forward pass per column of an MLP n_in -> (n_neurons)^hidden -> n_out. */
double
mlpMacs (int n_in, int n_neurons, int hidden, int n_out)
{
  double m = 0;
  int prev = n_in;
  for (int k = 0; k < hidden; ++k) {
    m += double (prev) * n_neurons;
    prev = n_neurons;
  }
  return m + double (prev) * n_out;
}

/** FLOP of one training step, from the configuration and the step's measured counts. An MLP
  * layer costs 2 m n per column forward and 4 m n backward (the weight gradient and the input
  * gradient); a hash-grid level 8 corners x F features x 2 forward and as much backward. */
struct StepFlops
{
  double rgb = 0, language = 0, consistency = 0, density = 0, adam = 0;
  double total () const { return rgb + language + consistency + density + adam; }
};

StepFlops
stepFlops (const language::LanguageTrainerConfig& c, const language::LanguageTrainStats& st,
           std::size_t radiance_params, std::size_t language_params)
{
  StepFlops f;
  const auto& rf = c.radiance;
  const double grid_r = double (rf.encoding.n_levels) * 8 * rf.encoding.n_features_per_level * 2;
  const double dens = mlpMacs (rf.encoding.n_levels * rf.encoding.n_features_per_level, rf.density_neurons,
                               rf.density_hidden_layers, 1 + rf.n_geo_features);
  const double col =
      mlpMacs (rf.sh_degree * rf.sh_degree + 1 + rf.n_geo_features, rf.color_neurons, rf.color_hidden_layers, 3);
  // Per RGB sample: grid + both MLPs, forward and backward.
  f.rgb = double (st.samples_rgb) * (2 * grid_r + 6 * (dens + col));
  double grid_l = 0;
  for (const auto& g : c.language.grids)
    grid_l += double (g.n_levels) * 8 * g.n_features_per_level * 2;
  const double hidden =
      mlpMacs (c.language.inputDims (), c.language.n_neurons, c.language.n_hidden_layers - 1, c.language.n_neurons);
  const double out_layer = double (c.language.n_neurons) * c.language.out_dim;
  if (st.stage >= 2) {
    // The marched language samples: density forward only (their weights); the kept ones
    // through the language network. Per-ray output layer unless LERF's per-sample normalisation.
    f.language = double (st.samples_language_marched) * (grid_r + 2 * dens) +
                 double (st.samples_language) * (2 * grid_l + 6 * hidden);
    f.language += c.language_loss.per_sample_normalization ? double (st.samples_language) * 6 * out_layer
                                                           : double (c.language_rays_per_batch) * 6 * out_layer;
  }
  f.consistency = double (st.consistency_points) * (2 * grid_l + 6 * (hidden + out_layer));
  f.density = double (st.density_points) * (2 * grid_r + 6 * dens);
  // Adam: ~10 FLOP per parameter (moments, bias corrections, square root, division).
  f.adam = 10.0 * double (radiance_params) + (st.stage >= 2 ? 10.0 * double (language_params) : 0.0);
  return f;
}

struct Args
{
  std::string config = "default";
  int warmup = 5, steps = 15;
  std::string stages = "123";
  std::string json_path;
  bool ftz = false;
};

void
usage ()
{
  std::cout << "bench_step [--config default|demo] [--warmup W (5)] [--steps M (15)] [--stages 123] [--json out]\n"
               "Trains W + M steps of each stage of the SPNeRF schedule on a fixed generated scene\n"
               "(24 views 320x240, 100k points, seed 7; simulated 512-d features) and reports the median\n"
               "of the last M: seconds per step, samples/s, FLOP per step, fraction of the measured peak.\n";
}
} // namespace

int
main (int argc, char** argv)
{
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&] () -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "bench_step: " << k << " needs a value\n";
        std::exit (2);
      }
      return argv[++i];
    };
    if (k == "--config")
      a.config = next ();
    else if (k == "--warmup")
      a.warmup = std::stoi (next ());
    else if (k == "--steps")
      a.steps = std::stoi (next ());
    else if (k == "--stages")
      a.stages = next ();
    else if (k == "--ftz")
      a.ftz = true;
    else if (k == "--json")
      a.json_path = next ();
    else if (k == "-h" || k == "--help") {
      usage ();
      return 0;
    }
    else {
      std::cerr << "bench_step: unknown argument " << k << "\n";
      usage ();
      return 2;
    }
  }
  if ((a.config != "default" && a.config != "demo") || a.warmup < 1 || a.steps < 1) {
    usage ();
    return 2;
  }
  keepLargeAllocationsInHeap ();
  if (a.ftz) {
#pragma omp parallel
    _mm_setcsr (_mm_getcsr () | 0x8040); // flush-to-zero and denormals-are-zero, every thread
  }

  // The fixed scene.
  simulation::SyntheticSceneConfig sc;
  sc.views = 24;
  sc.points = 100000;
  const simulation::SyntheticScene scene = simulation::generateSyntheticScene (sc);
  const io::PosedImageSet images = simulation::toPosedImageSet (scene);
  const std::vector<Eigen::Vector3f>& cloud = scene.cloud.positions;
  std::vector<float> xyz, nrm;
  for (std::size_t i = 0; i < cloud.size (); ++i)
    for (int k = 0; k < 3; ++k) {
      xyz.push_back (cloud[i][k]);
      nrm.push_back (scene.cloud.normals[i][k]);
    }
  const auto seg = superpoints::segmentCloud (xyz.data (), cloud.size (), nrm.data (), {},
                                              superpoints::CloudGraphOptions (), superpoints::GraphCutOptions ());
  std::vector<std::int32_t> lab;
  superpoints::relabelContiguous (seg.roots, lab);
  const std::vector<int> sp (lab.begin (), lab.end ());
  auto extractor = std::make_shared<simulation::SimulatedFeatureExtractor> (
      int (scene.class_names.size ()), simulation::SimulatedFeatureParams::fromPreset ("realistic"));

  language::LanguageTrainerConfig c;
  if (a.config == "demo") { // apps/pcl_spnerf_segment.cpp demoConfig()
    c.language_rays_per_batch = 512;
    c.consistency_pairs = 512;
    c.trainer.rays_per_batch = 2048;
    c.trainer.depth_guided = true;
    c.radiance.encoding.n_levels = 12;
    c.radiance.encoding.log2_hashmap_size = 17;
  }
  const int per = a.warmup + a.steps;
  c.language_start = a.stages.find ('1') != std::string::npos ? per : 0;
  c.consistency_start = c.language_start + (a.stages.find ('2') != std::string::npos ? per : 0);
  c.steps = c.consistency_start + (a.stages.find ('3') != std::string::npos ? per : 0);
  c.seed = 1;
  language::LanguageTrainer trainer (images, cloud, sp, extractor, c);
  const std::size_t radiance_params = trainer.radianceTrainer ().field ().numParams ();
  const std::size_t language_params = trainer.languageNetwork ().numParams ();

  const kernels::CpuPeak peak = kernels::measurePeakFlops ();
#ifdef _OPENMP
  const int threads = omp_get_max_threads ();
#else
  const int threads = 1;
#endif
  std::printf ("bench_step: config %s, %d threads; %s\n", a.config.c_str (), threads,
               kernels::describeKernels ().c_str ());
  std::printf ("measured fp32 FMA peak, %d threads: AVX2 %.1f GFLOP/s, AVX-512 %s\n", threads, peak.avx2 * 1e-9,
               peak.avx512 > 0 ? (std::to_string (peak.avx512 * 1e-9).substr (0, 6) + " GFLOP/s").c_str ()
                               : "not available");
  // The ISA in use is the GEMMs' (94 % of the step's FLOP are MLP products).
  const double peak_used = kernels::gemmUsesAvx512 () ? peak.avx512 : peak.avx2;

  json report = {{"config", a.config},
                 {"threads", threads},
                 {"kernels", kernels::describeKernels ()},
                 {"peak_avx2_gflops", peak.avx2 * 1e-9},
                 {"peak_avx512_gflops", peak.avx512 * 1e-9},
                 {"peak_in_use_gflops", peak_used * 1e-9},
                 {"warmup", a.warmup},
                 {"steps", a.steps},
                 {"stages", json::object ()}};
  std::printf ("%-6s %9s %12s %12s %10s %9s %8s  (FLOP: rgb / lang / cons / dens / adam, G)\n", "stage", "s/step",
               "samples/s", "GFLOP/step", "GFLOP/s", "bound ms", "x bound");
  int stage_seen = 0, in_stage = 0;
  std::vector<double> secs, samples, flops;
  StepFlops parts;
  auto flush = [&] () {
    if (secs.empty ())
      return;
    const double s = median (secs), n = median (samples), fl = median (flops);
    const double bound = fl / peak_used;
    std::printf ("%-6d %9.4f %12.0f %12.3f %10.1f %9.1f %8.2f  (%.2f / %.2f / %.2f / %.2f / %.2f)\n", stage_seen, s,
                 n / s, fl * 1e-9, fl / s * 1e-9, bound * 1e3, s / bound, parts.rgb * 1e-9, parts.language * 1e-9,
                 parts.consistency * 1e-9, parts.density * 1e-9, parts.adam * 1e-9);
    report["stages"][std::to_string (stage_seen)] = {
        {"seconds_per_step", s},    {"samples_per_step", n},         {"samples_per_second", n / s},
        {"flop_per_step", fl},      {"gflops", fl / s * 1e-9},       {"compute_bound_seconds", bound},
        {"times_bound", s / bound}, {"fraction_of_peak", bound / s}, {"all_seconds", secs}};
    secs.clear ();
    samples.clear ();
    flops.clear ();
  };
  while (trainer.stepCount () < c.steps) {
    const language::LanguageTrainStats st = trainer.step ();
    if (st.stage != stage_seen) {
      flush ();
      stage_seen = st.stage;
      in_stage = 0;
    }
    if (++in_stage > a.warmup) {
      parts = stepFlops (c, st, radiance_params, language_params);
      secs.push_back (st.seconds);
      samples.push_back (double (st.samples_rgb + st.samples_language + st.consistency_points + st.density_points));
      flops.push_back (parts.total ());
    }
  }
  flush ();
  if (!a.json_path.empty ()) {
    std::ofstream o (a.json_path);
    o << report.dump (2) << "\n";
  }
  return 0;
}
