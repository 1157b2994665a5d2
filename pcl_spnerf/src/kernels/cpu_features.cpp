// Run-time CPU features, the ISA of the float GEMMs, and the measured fp32 FMA peak.
#include <pcl/spnerf/kernels/cpu_features.h>

#include "sgemm_kernel.h"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PCL_SPNERF_X86 1
#endif

namespace pcl
{
namespace spnerf
{
namespace kernels
{
bool
cpuHasAvx2Fma ()
{
#ifdef PCL_SPNERF_X86
  return __builtin_cpu_supports ("avx2") && __builtin_cpu_supports ("fma");
#else
  return false;
#endif
}

bool
cpuHasAvx512 ()
{
#ifdef PCL_SPNERF_X86
  return __builtin_cpu_supports ("avx512f") && cpuHasAvx2Fma ();
#else
  return false;
#endif
}

namespace
{
#ifdef PCL_SPNERF_X86
// 12 independent accumulators: enough to cover FMA latency x pipes on current cores.
__attribute__ ((target ("avx2,fma"))) float
fmaLoopAvx2 (long iters)
{
  __m256 a[12];
  const __m256 m = _mm256_set1_ps (0.999999f), c = _mm256_set1_ps (1e-7f);
  for (int k = 0; k < 12; ++k)
    a[k] = _mm256_set1_ps (float (k));
  for (long i = 0; i < iters; ++i)
    for (int k = 0; k < 12; ++k)
      a[k] = _mm256_fmadd_ps (a[k], m, c);
  __m256 s = a[0];
  for (int k = 1; k < 12; ++k)
    s = _mm256_add_ps (s, a[k]);
  float out[8];
  _mm256_storeu_ps (out, s);
  return out[0];
}

__attribute__ ((target ("avx512f"))) float
fmaLoopAvx512 (long iters)
{
  __m512 a[12];
  const __m512 m = _mm512_set1_ps (0.999999f), c = _mm512_set1_ps (1e-7f);
  for (int k = 0; k < 12; ++k)
    a[k] = _mm512_set1_ps (float (k));
  for (long i = 0; i < iters; ++i)
    for (int k = 0; k < 12; ++k)
      a[k] = _mm512_fmadd_ps (a[k], m, c);
  __m512 s = a[0];
  for (int k = 1; k < 12; ++k)
    s = _mm512_add_ps (s, a[k]);
  float out[16];
  _mm512_storeu_ps (out, s);
  return out[0];
}
#endif

/** FLOP/s of fn on every thread at once (2 FLOP per lane per FMA). */
template <typename Fn>
double
measure (Fn fn, int lanes, double seconds)
{
  volatile float sink = 0;
  long iters = 1 << 16;
  double best = 0;
  const auto t_end = std::chrono::steady_clock::now () + std::chrono::duration<double> (seconds);
  while (std::chrono::steady_clock::now () < t_end) {
    int threads = 1;
    const auto t0 = std::chrono::steady_clock::now ();
#pragma omp parallel
    {
#ifdef _OPENMP
#pragma omp master
      threads = omp_get_num_threads ();
#endif
      const float r = fn (iters);
#pragma omp critical
      sink = sink + r;
    }
    const double dt = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
    if (dt < 0.02) {
      iters *= 2;
      continue;
    }
    best = std::max (best, double (iters) * 12.0 * lanes * 2.0 * threads / dt);
  }
  (void) sink;
  return best;
}
} // namespace

bool
gemmUsesAvx512 ()
{
  const std::string isa = sgemmInstructionSet ();
  for (const char* core : {"SkylakeX", "SKYLAKEX", "Cooperlake", "COOPERLAKE", "SapphireRapids", "SAPPHIRERAPIDS"})
    if (isa.find (core) != std::string::npos)
      return true;
  return isa == "avx512f";
}

CpuPeak
measurePeakFlops (double seconds)
{
  CpuPeak p;
#ifdef PCL_SPNERF_X86
  if (cpuHasAvx2Fma ())
    p.avx2 = measure (fmaLoopAvx2, 8, seconds);
  if (cpuHasAvx512 ())
    p.avx512 = measure (fmaLoopAvx512, 16, seconds);
#else
  (void) seconds;
#endif
  return p;
}

std::string
describeKernels ()
{
  return std::string ("sgemm: ") + sgemmInstructionSet () + (gemmUsesAvx512 () ? " (AVX-512)" : " (AVX2 or less)") +
         "; cpu: avx2+fma " + (cpuHasAvx2Fma () ? "yes" : "no") + ", avx512f " + (cpuHasAvx512 () ? "yes" : "no");
}

} // namespace kernels
} // namespace spnerf
} // namespace pcl
