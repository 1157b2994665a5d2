// Demo scene generation time (default config: 60 views 320x240, 100k points) and write time.
//   build/bench/bench_demo_scene [--benchmark_repetitions=3]
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include <benchmark/benchmark.h>

#include <filesystem>
#include <unistd.h>

using namespace pcl::spnerf;

static void
BM_GenerateDefaultDemo (benchmark::State& state)
{
  for (auto _ : state) {
    const simulation::SyntheticScene s = simulation::generateSyntheticScene (simulation::SyntheticSceneConfig ());
    benchmark::DoNotOptimize (s.cloud.positions.data ());
  }
}
BENCHMARK (BM_GenerateDefaultDemo)->Unit (benchmark::kSecond)->UseRealTime ()->Iterations (1);

static void
BM_WriteDefaultDemo (benchmark::State& state)
{
  const simulation::SyntheticScene s = simulation::generateSyntheticScene (simulation::SyntheticSceneConfig ());
  const std::string dir = "/tmp/pcl_spnerf_bench_demo_" + std::to_string (::getpid ());
  for (auto _ : state)
    simulation::writeSyntheticScene (s, dir);
  std::filesystem::remove_all (dir);
}
BENCHMARK (BM_WriteDefaultDemo)->Unit (benchmark::kSecond)->UseRealTime ()->Iterations (1);

BENCHMARK_MAIN ();
