/*
 * Neural field kernels: samples/s of the hash grid, the MLPs and the full radiance field,
 * forward and forward+backward, fast vs naive, on 1 and 2 threads (argument = threads).
 *   ./bench_field --benchmark_filter=... ; items_per_second = samples/s
 * BM_LanguageLoss{,Naive}: L_lang forward+backward, 1024 rays x 32 samples, D = 512; the naive
 * variant applies the 64 -> 512 output layer per sample, the default one per ray (renderRays).
 */
#include <pcl/spnerf/field/adam.h>
#include <pcl/spnerf/field/hash_grid.h>
#include <pcl/spnerf/field/language_network.h>
#include <pcl/spnerf/field/mlp.h>
#include <pcl/spnerf/field/radiance_field.h>
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/language/consistency_loss.h>
#include <pcl/spnerf/language/language_loss.h>

#include <benchmark/benchmark.h>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::spnerf::field;

namespace
{
constexpr int kBatch = 4096;

void
setThreads (benchmark::State& state)
{
#ifdef _OPENMP
  omp_set_num_threads (static_cast<int> (state.range (0)));
#endif
}

Mat3X<float>
points (int n)
{
  return Mat3X<float>::Random (3, n) * 0.5f + Mat3X<float>::Constant (3, n, 0.5f);
}

void
BM_HashGridForward (benchmark::State& state)
{
  setThreads (state);
  HashGrid<float> g;
  const Mat3X<float> x = points (kBatch);
  MatX<float> out;
  for (auto _ : state) {
    g.forward (x, out);
    benchmark::DoNotOptimize (out.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
BM_HashGridForwardNaive (benchmark::State& state)
{
  HashGrid<float> g;
  const Mat3X<float> x = points (kBatch);
  MatX<float> out;
  for (auto _ : state) {
    g.forwardReference (x, out);
    benchmark::DoNotOptimize (out.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
hashGridBackward (benchmark::State& state, ScatterMode mode)
{
  setThreads (state);
  HashGrid<float> g;
  g.scatter_mode = mode;
  const Mat3X<float> x = points (kBatch);
  const MatX<float> dout = MatX<float>::Random (g.outputDims (), kBatch);
  for (auto _ : state) {
    g.backward (x, dout);
    benchmark::ClobberMemory ();
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}
void
BM_HashGridBackwardLevelPartition (benchmark::State& s)
{
  hashGridBackward (s, ScatterMode::kLevelPartition);
}
void
BM_HashGridBackwardAtomic (benchmark::State& s)
{
  hashGridBackward (s, ScatterMode::kAtomic);
}
void
BM_HashGridBackwardPerThreadBuffer (benchmark::State& s)
{
  hashGridBackward (s, ScatterMode::kPerThreadBuffer);
}

/** The parameter gradient and the position gradient dL/dx together (the default scatter mode). */
void
BM_HashGridBackwardWithPositionGradient (benchmark::State& state)
{
  setThreads (state);
  HashGrid<float> g;
  const Mat3X<float> x = points (kBatch);
  const MatX<float> dout = MatX<float>::Random (g.outputDims (), kBatch);
  Mat3X<float> dx;
  for (auto _ : state) {
    g.backward (x, dout, &dx);
    benchmark::DoNotOptimize (dx.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
BM_HashGridBackwardNaive (benchmark::State& state)
{
  HashGrid<float> g;
  const Mat3X<float> x = points (kBatch);
  const MatX<float> dout = MatX<float>::Random (g.outputDims (), kBatch);
  for (auto _ : state) {
    g.backwardReference (x, dout);
    benchmark::ClobberMemory ();
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

MlpConfig
densityMlp ()
{
  MlpConfig c;
  c.n_input = 32;
  c.n_output = 16;
  c.n_neurons = 64;
  c.n_hidden_layers = 1;
  return c;
}

void
BM_MlpForward (benchmark::State& state)
{
  setThreads (state);
  Mlp<float> net (densityMlp ());
  const MatX<float> x = MatX<float>::Random (32, kBatch);
  MatX<float> out;
  for (auto _ : state) {
    net.forward (x, out);
    benchmark::DoNotOptimize (out.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
  state.counters["GFLOP/s"] =
      benchmark::Counter (2.0 * net.macsPerSample () * kBatch * state.iterations () / 1e9, benchmark::Counter::kIsRate);
}

void
BM_MlpForwardBackward (benchmark::State& state)
{
  setThreads (state);
  Mlp<float> net (densityMlp ());
  const MatX<float> x = MatX<float>::Random (32, kBatch);
  const MatX<float> dout = MatX<float>::Random (16, kBatch);
  MatX<float> out, din;
  MlpContext<float> ctx;
  for (auto _ : state) {
    net.forward (x, out, &ctx);
    net.backward (ctx, dout, &din);
    benchmark::DoNotOptimize (din.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
  // forward 2 MACs... : forward 2m, backward dW 2m + din 2m FLOPs per sample
  state.counters["GFLOP/s"] =
      benchmark::Counter (6.0 * net.macsPerSample () * kBatch * state.iterations () / 1e9, benchmark::Counter::kIsRate);
}

void
BM_MlpForwardNaive (benchmark::State& state)
{
  Mlp<float> net (densityMlp ());
  const MatX<float> x = MatX<float>::Random (32, kBatch);
  MatX<float> out;
  for (auto _ : state) {
    net.forwardReference (x, out);
    benchmark::DoNotOptimize (out.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
BM_MlpForwardBackwardNaive (benchmark::State& state)
{
  Mlp<float> net (densityMlp ());
  const MatX<float> x = MatX<float>::Random (32, kBatch);
  const MatX<float> dout = MatX<float>::Random (16, kBatch);
  MatX<float> din;
  for (auto _ : state) {
    net.backwardReference (x, dout, &din);
    benchmark::DoNotOptimize (din.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
BM_RadianceFieldForward (benchmark::State& state)
{
  setThreads (state);
  RadianceField<float> f;
  const Mat3X<float> x = points (kBatch);
  Mat3X<float> d = Mat3X<float>::Random (3, kBatch);
  d.colwise ().normalize ();
  VecX<float> s;
  MatX<float> c;
  for (auto _ : state) {
    f.forward (x, d, s, c);
    benchmark::DoNotOptimize (c.data ());
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
BM_RadianceFieldForwardBackward (benchmark::State& state)
{
  setThreads (state);
  RadianceField<float> f;
  const Mat3X<float> x = points (kBatch);
  Mat3X<float> d = Mat3X<float>::Random (3, kBatch);
  d.colwise ().normalize ();
  const VecX<float> ds = VecX<float>::Random (kBatch);
  const MatX<float> dc = MatX<float>::Random (3, kBatch);
  VecX<float> s;
  MatX<float> c;
  RadianceFieldContext<float> ctx;
  for (auto _ : state) {
    f.forward (x, d, s, c, &ctx);
    f.backward (ctx, ds, dc);
    benchmark::ClobberMemory ();
  }
  state.SetItemsProcessed (state.iterations () * kBatch);
}

void
BM_AdamStepFullField (benchmark::State& state)
{
  setThreads (state);
  RadianceField<float> f;
  Adam<float> opt;
  opt.addGroup ("all", f.paramViews (), 1e-2, 1e-6);
  for (auto _ : state) {
    opt.step ();
    benchmark::ClobberMemory ();
  }
  state.SetItemsProcessed (state.iterations () * static_cast<std::int64_t> (f.numParams ()));
}

void
BM_VolumeRenderForwardBackward (benchmark::State& state)
{
  setThreads (state);
  const int rays = kBatch, per = 32;
  std::vector<int> off (rays + 1);
  for (int r = 0; r <= rays; ++r)
    off[r] = r * per;
  const int S = rays * per;
  std::vector<float> sig (S, 2.f), dt (S, 0.01f), t (S);
  for (int i = 0; i < S; ++i)
    t[i] = 0.01f * (i % per);
  const MatX<float> v = MatX<float>::Random (3, S);
  const VecX<float> bg = VecX<float>::Ones (3);
  const MatX<float> g = MatX<float>::Random (3, rays);
  RenderResult<float> res;
  VecX<float> dsig;
  MatX<float> dv;
  for (auto _ : state) {
    renderForward (off, sig.data (), dt.data (), t.data (), v, bg, 1e-4f, res);
    renderBackward<float> (off, sig.data (), dt.data (), t.data (), v, bg, res, g, nullptr, nullptr, dsig, &dv);
    benchmark::DoNotOptimize (dsig.data ());
  }
  state.SetItemsProcessed (state.iterations () * S);
}

/** The language batch of the benchmark: 1024 rays x 32 samples, weights summing to ~0.9 per ray. */
struct LanguageBatch
{
  static constexpr int kRays = 1024, kPer = 32;
  std::vector<int> off;
  Mat3X<float> x;
  VecX<float> s, w;
  MatX<float> targets;
  LanguageBatch (int D)
  {
    off.resize (kRays + 1);
    for (int r = 0; r <= kRays; ++r)
      off[r] = r * kPer;
    x = points (kRays * kPer);
    s = VecX<float>::Random (kRays * kPer).cwiseAbs () * 0.2f;
    w = VecX<float>::Constant (kRays * kPer, 0.9f / kPer);
    targets = MatX<float>::Random (D, kRays);
    targets.colwise ().normalize ();
  }
};

/** The old path (kept as the naive variant): forward per sample (D x S), weighted sum per ray,
  * normalise, cosine loss; backward through df_i = w_i dL/dacc_r per sample. */
float
languageLossPerSample (LanguageNetwork<float>& net, const LanguageBatch& b)
{
  const int R = LanguageBatch::kRays;
  LanguageNetworkContext<float> ctx;
  MatX<float> f;
  net.forward (b.x, b.s, f, &ctx);
  const Eigen::Index D = f.rows (), S = f.cols ();
  MatX<float> acc = MatX<float>::Zero (D, R);
  for (int r = 0; r < R; ++r)
    for (int i = b.off[r]; i < b.off[r + 1]; ++i)
      acc.col (r) += b.w[i] * f.col (i);
  MatX<float> phi, dacc;
  VecX<float> norms;
  pcl::spnerf::language::normalizeColumns (acc, phi, norms);
  float L = 0;
  for (int r = 0; r < R; ++r)
    L -= phi.col (r).dot (b.targets.col (r));
  const MatX<float> g = -(1.f / R) * b.targets;
  pcl::spnerf::language::normalizeColumnsBackward (phi, norms, g, dacc);
  MatX<float> df (D, S);
  for (int r = 0; r < R; ++r)
    for (int i = b.off[r]; i < b.off[r + 1]; ++i)
      df.col (i) = b.w[i] * dacc.col (r);
  net.backward (ctx, df);
  return L / R;
}

void
BM_LanguageLossNaive (benchmark::State& state)
{
  setThreads (state);
  LanguageNetwork<float> net;
  const LanguageBatch b (net.outputDims ());
  for (auto _ : state) {
    benchmark::DoNotOptimize (languageLossPerSample (net, b));
    benchmark::ClobberMemory ();
  }
  state.SetItemsProcessed (state.iterations () * LanguageBatch::kRays);
}

void
BM_LanguageLoss (benchmark::State& state)
{
  setThreads (state);
  LanguageNetwork<float> net;
  const LanguageBatch b (net.outputDims ());
  const pcl::spnerf::language::LanguageLossParams p;
  for (auto _ : state) {
    benchmark::DoNotOptimize (pcl::spnerf::language::languageLoss (net, b.off, b.x, b.s, b.w, b.targets, p, true));
    benchmark::ClobberMemory ();
  }
  state.SetItemsProcessed (state.iterations () * LanguageBatch::kRays);
}
} // namespace

BENCHMARK (BM_HashGridForward)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_HashGridForwardNaive)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_HashGridBackwardLevelPartition)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_HashGridBackwardAtomic)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_HashGridBackwardPerThreadBuffer)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_HashGridBackwardWithPositionGradient)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_HashGridBackwardNaive)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_MlpForward)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_MlpForwardNaive)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_MlpForwardBackward)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_MlpForwardBackwardNaive)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_RadianceFieldForward)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_RadianceFieldForwardBackward)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_VolumeRenderForwardBackward)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_AdamStepFullField)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();

BENCHMARK (BM_LanguageLossNaive)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();
BENCHMARK (BM_LanguageLoss)->Arg (1)->Arg (2)->Unit (benchmark::kMillisecond)->UseRealTime ();

BENCHMARK_MAIN ();
