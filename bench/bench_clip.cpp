// Benchmark of the CLIP encoders on a full-size ViT-B/16 with random weights (built in memory).
//   bench_clip [--benchmark_filter=...]   (threads: OMP_NUM_THREADS, default all cores)
// Per-view cost of the dense CLIP methods next to the pyramid and one 224 encode (README table):
//   OMP_NUM_THREADS=2 bench_clip --benchmark_filter='BM_DenseClipView|BM_PyramidViewEstimate'

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/feature_extractor.h>

#include <pcl/spnerf/common/resources.h>

#include <benchmark/benchmark.h>

#include <chrono>
#include <fstream>
#include <functional>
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
  for (auto _ : state) {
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
  for (int b = 0; b < batch; ++b) {
    const int len = 8 + b % 5;
    tok[b * 77] = 49406;
    for (int i = 1; i < len; ++i)
      tok[b * 77 + i] = 320 + 37 * i + b;
    tok[b * 77 + len] = 49407;
  }
  for (auto _ : state) {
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
  for (int b = 0; b < batch; ++b) {
    tok[b * 77] = 49406;
    tok[b * 77 + 76] = 49407;
  }
  for (auto _ : state) {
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
  for (auto _ : state) {
    MatrixRM f = m.densePatchFeatures (img.data (), 1);
    benchmark::DoNotOptimize (f.data ());
  }
}

double
secondsOf (const std::function<void ()>& fn)
{
  const auto t0 = std::chrono::steady_clock::now ();
  fn ();
  return std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
}

/// Seconds of one 224 x 224 image encode (batch 1), measured now (the reference of the
/// forward-equivalent ratio, robust to the machine's load).
double
oneEncodeSeconds ()
{
  static const std::vector<float> img = [] {
    std::vector<float> v (3 * 224 * 224);
    for (std::size_t i = 0; i < v.size (); ++i)
      v[i] = static_cast<float> ((i * 2654435761u) % 1000) / 500.f - 1.f;
    return v;
  }();
  const ClipModel& m = model ();
  return secondsOf ([&] { benchmark::DoNotOptimize (m.encodeImage (img.data (), 1).data ()); });
}

pcl::spnerf::io::ImageRGB8
noiseImage (int w, int h)
{
  pcl::spnerf::io::ImageRGB8 img (w, h);
  for (std::size_t i = 0; i < img.data.size (); ++i)
    img.data[i] = static_cast<std::uint8_t> ((i * 2654435761u) >> 24);
  return img;
}

/// One view through a training-free dense CLIP extractor (the pipeline's: pooled LERF scales),
/// next to one 224 encode (the mean of one just before and one just after it). Args: method (0 maskclip, 1 clearclip,
/// 2 sclip, 3 naclip), PAMR (0 off = the pipeline's default, 1 on = NACLIP's original), width,
/// height. Counters: s_view, s_224, fwd_equiv = s_view / s_224 (the budget: <= 8 per
/// 640x480 view, <= 14 per 1200x680 for the default method), windows.
void
BM_DenseClipView (benchmark::State& state)
{
  const DenseMethod methods[] = {DenseMethod::MaskClip, DenseMethod::ClearClip, DenseMethod::Sclip,
                                 DenseMethod::Naclip};
  std::shared_ptr<const ClipModel> m (&model (), [] (const ClipModel*) {});
  DenseClipExtractorParams p = DenseClipExtractorParams::defaults (methods[state.range (0)]);
  p.dense.pamr = state.range (1) != 0;
  const DenseClipFeatureExtractor ex (m, "random", p);
  const int w = static_cast<int> (state.range (2)), h = static_cast<int> (state.range (3));
  const auto img = noiseImage (w, h);
  oneEncodeSeconds (); // warm-up
  double s224 = 0.0, sview = 0.0;
  int n = 0;
  for (auto _ : state) {
    // the reference encode before and after the view (the load of a shared machine drifts)
    s224 += 0.5 * oneEncodeSeconds ();
    sview += secondsOf ([&] { benchmark::DoNotOptimize (ex.extractFeatures (img).get ()); });
    s224 += 0.5 * oneEncodeSeconds ();
    ++n;
  }
  state.SetLabel (std::string (denseMethodName (p.dense.method)) + (p.dense.pamr ? "+pamr" : "") + " " +
                  std::to_string (w) + "x" + std::to_string (h));
  state.counters["s_view"] = sview / n;
  state.counters["s_224"] = s224 / n;
  state.counters["fwd_equiv"] = sview / s224;
  state.counters["windows"] = ex.forwards (w, h);
  state.counters["peak_MiB"] = peakMiB ();
}

/// The pyramid's cost of the same views, from its forward count and the measured per-image time
/// of a batch-8 encode (it batches its crops; running it takes minutes per view). Args: width,
/// height.
void
BM_PyramidViewEstimate (benchmark::State& state)
{
  std::shared_ptr<const ClipModel> m (&model (), [] (const ClipModel*) {});
  const PyramidFeatureExtractor pyr (m, "random");
  const int w = static_cast<int> (state.range (0)), h = static_cast<int> (state.range (1));
  std::vector<float> img (static_cast<std::size_t> (8) * 3 * 224 * 224, 0.1f);
  double s8 = 0.0, s224 = 0.0;
  int n = 0;
  for (auto _ : state) {
    s224 += oneEncodeSeconds ();
    s8 += secondsOf ([&] { benchmark::DoNotOptimize (model ().encodeImage (img.data (), 8).data ()); });
    ++n;
  }
  const int f = pyr.forwards (w, h);
  state.SetLabel ("pyramid " + std::to_string (w) + "x" + std::to_string (h) + " (estimate)");
  state.counters["forwards"] = f;
  state.counters["s_224"] = s224 / n;
  state.counters["s_view_est"] = f * s8 / 8 / n;
  state.counters["fwd_equiv"] = f * (s8 / 8) / s224;
}
} // namespace

BENCHMARK (BM_DenseClipView)
    ->ArgsProduct ({{0, 1, 2, 3}, {0}, {640}, {480}})
    ->Args ({3, 1, 640, 480})
    ->ArgsProduct ({{0, 1, 2, 3}, {0}, {1200}, {680}})
    ->Args ({3, 1, 1200, 680})
    ->Iterations (1)
    ->Unit (benchmark::kSecond)
    ->UseRealTime ();
BENCHMARK (BM_PyramidViewEstimate)
    ->Args ({640, 480})
    ->Args ({1200, 680})
    ->Iterations (1)
    ->Unit (benchmark::kSecond)
    ->UseRealTime ();

// Args: batch, split the batch across threads (1) or parallelise inside each GEMM (0).
BENCHMARK (BM_ClipImageEncoder)
    ->Args ({8, 1})
    ->Args ({8, 0})
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime ()
    ->MeasureProcessCPUTime ()
    ->MinTime (5.0);
BENCHMARK (BM_ClipTextEncoder)
    ->Args ({8, 1})
    ->Args ({8, 0})
    ->Unit (benchmark::kMillisecond)
    ->UseRealTime ()
    ->MeasureProcessCPUTime ();
BENCHMARK (BM_ClipTextEncoderFull77)->Arg (8)->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ();
BENCHMARK (BM_ClipDenseFeatures)->Unit (benchmark::kMillisecond)->UseRealTime ()->MeasureProcessCPUTime ();

BENCHMARK_MAIN ();
