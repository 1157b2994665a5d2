// Benchmark of the CLIP encoders on a full-size ViT-B/16 with random weights (built in memory).
//   bench_clip [--benchmark_filter=...]   (threads: OMP_NUM_THREADS, default all cores)
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/feature_extractor.h>

#include <pcl/spnerf/common/resources.h>

#include <benchmark/benchmark.h>

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf::clip;

namespace
{
const ClipModel&
model ()
{
  static const std::unique_ptr<ClipModel> m = [] {
    const ClipConfig c = ClipConfig::vitB16 ();
    return std::make_unique<ClipModel> (c, randomClipWeights (c, 42));
  }();
  return *m;
}

double
peakMiB ()
{
  return pcl::spnerf::peakMemoryMiB ();
}

void
BM_ClipImageEncoder (benchmark::State& state)
{
  const int batch = static_cast<int> (state.range (0));
  ClipModel& m = const_cast<ClipModel&> (model ());
  m.setBatchParallel (state.range (1) != 0);
  std::vector<float> img (static_cast<std::size_t> (batch) * 3 * 224 * 224);
  for (std::size_t i = 0; i < img.size (); ++i)
    img[i] = static_cast<float> ((i * 2654435761u) % 1000) / 500.f - 1.f;
  for (auto _ : state)
  {
    MatrixRM f = m.encodeImage (img.data (), batch);
    benchmark::DoNotOptimize (f.data ());
  }
  state.counters["images/s"] =
      benchmark::Counter (static_cast<double> (batch), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_MiB"] = peakMiB ();
#ifdef _OPENMP
  state.counters["threads"] = omp_get_max_threads ();
#endif
}

void
BM_ClipTextEncoder (benchmark::State& state)
{
  const int batch = static_cast<int> (state.range (0));
  ClipModel& m = const_cast<ClipModel&> (model ());
  m.setBatchParallel (state.range (1) != 0);
  // Prompts of typical length ("a photo of a <class>."): EOT at position 8..12.
  std::vector<std::int64_t> tok (static_cast<std::size_t> (batch) * 77, 0);
  for (int b = 0; b < batch; ++b)
  {
    const int len = 8 + b % 5;
    tok[b * 77] = 49406;
    for (int i = 1; i < len; ++i)
      tok[b * 77 + i] = 320 + 37 * i + b;
    tok[b * 77 + len] = 49407;
  }
  for (auto _ : state)
  {
    MatrixRM f = m.encodeText (tok.data (), batch);
    benchmark::DoNotOptimize (f.data ());
  }
  state.counters["texts/s"] =
      benchmark::Counter (static_cast<double> (batch), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_MiB"] = peakMiB ();
}

void
BM_ClipTextEncoderFull77 (benchmark::State& state)
{
  // All 77 positions (a 75-token text in every row): the worst case, as open_clip always runs.
  const int batch = static_cast<int> (state.range (0));
  const ClipModel& m = model ();
  std::vector<std::int64_t> tok (static_cast<std::size_t> (batch) * 77, 400);
  for (int b = 0; b < batch; ++b)
  {
    tok[b * 77] = 49406;
    tok[b * 77 + 76] = 49407;
  }
  for (auto _ : state)
  {
    MatrixRM f = m.encodeText (tok.data (), batch);
    benchmark::DoNotOptimize (f.data ());
  }
  state.counters["texts/s"] =
      benchmark::Counter (static_cast<double> (batch), benchmark::Counter::kIsIterationInvariantRate);
}

void
BM_ClipDenseFeatures (benchmark::State& state)
{
  const ClipModel& m = model ();
  std::vector<float> img (3 * 224 * 224, 0.25f);
  for (auto _ : state)
  {
    MatrixRM f = m.densePatchFeatures (img.data (), 1);
    benchmark::DoNotOptimize (f.data ());
  }
}

void
BM_ClipDenseExtractor640x480 (benchmark::State& state)
{
  // The dense extractor on a 640 x 480 image (2 tiles), and the pyramid's forward count for
  // the same image (1148 crops: run time = crops / images-per-second of BM_ClipImageEncoder).
  std::shared_ptr<const ClipModel> m (&model (), [] (const ClipModel*) {});
  const DenseFeatureExtractor dense (m, "random");
  const PyramidFeatureExtractor pyramid (m, "random");
  pcl::spnerf::ImageRGB8 img (640, 480);
  for (std::size_t i = 0; i < img.data.size (); ++i)
    img.data[i] = static_cast<std::uint8_t> ((i * 2654435761u) >> 24);
  for (auto _ : state)
  {
    const auto f = dense.extractImage (img);
    benchmark::DoNotOptimize (f->grids ()[0].data.data ());
  }
  state.counters["dense_forwards"] = dense.forwards (640, 480);
  state.counters["pyramid_forwards"] = pyramid.forwards (640, 480);
}
} // namespace

// Args: batch, split the batch across threads (1) or parallelise inside each GEMM (0).
BENCHMARK (BM_ClipImageEncoder)->Args ({8, 1})->Args ({8, 0})->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ()->MinTime (5.0);
BENCHMARK (BM_ClipTextEncoder)->Args ({8, 1})->Args ({8, 0})->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ();
BENCHMARK (BM_ClipTextEncoderFull77)->Arg (8)->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ();
BENCHMARK (BM_ClipDenseFeatures)->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ();
BENCHMARK (BM_ClipDenseExtractor640x480)->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ();

BENCHMARK_MAIN ();
