/*
 * pcl_spnerf — what the CPU offers, which instruction set the float GEMMs use, and the
 * measured fp32 peak of each (bench/bench_step reports its step against it).
 */
#pragma once

#include <string>

namespace pcl
{
namespace spnerf
{
namespace kernels
{
/** \brief What the CPU supports (cpuid through the compiler's builtins). */
bool
cpuHasAvx2Fma ();
bool
cpuHasAvx512 ();

/** \brief Whether the float GEMMs (sgemm_kernel.h, where the MLPs spend their arithmetic) run
  * AVX-512 code: with OpenBLAS, whether the core it chose at run time is an AVX-512 one
  * (SkylakeX, Cooperlake, SapphireRapids); with the Eigen fallback, whether it was compiled
  * with AVX-512. */
bool
gemmUsesAvx512 ();

/** \brief fp32 multiply-add throughput measured with a register-resident FMA loop on every
  * OpenMP thread (FLOP/s; 0 where the CPU lacks the ISA; the AVX-512 loop is compiled with a
  * target attribute, the library itself for the baseline ISA). The arithmetic ceiling a kernel
  * of that ISA can reach here. */
struct CpuPeak
{
  double avx2 = 0, avx512 = 0;
};
CpuPeak
measurePeakFlops (double seconds = 0.25);

/** \brief One line: the GEMM backend (OpenBLAS with the core it chose, or Eigen's ISA) and what
  * the CPU has. */
std::string
describeKernels ();

} // namespace kernels
} // namespace spnerf
} // namespace pcl
