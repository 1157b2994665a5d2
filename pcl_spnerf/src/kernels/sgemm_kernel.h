// Single-precision matrix product: OpenBLAS's cblas_sgemm when the build found OpenBLAS, else
// Eigen compiled for the build machine's instruction set.
//
// This header has no Eigen on purpose: sgemm_kernel.cpp includes a private copy of Eigen
// (namespace renamed) compiled with -march=native when PCL_SPNERF_NATIVE is ON, while every other
// translation unit of the library is compiled for the baseline ISA. Only raw pointers cross this
// interface, so nothing of the AVX build (Eigen's 32/64-byte heap alignment, its hand-made aligned
// allocator, different template instances under the same names) can meet the baseline code,
// Debian's PCL or a user's program. See sgemm.h for the Eigen-facing helper.
#pragma once

namespace pcl
{
namespace spnerf
{
namespace kernels
{
/** \brief C = A·B, or C += A·B when \a accumulate, for float matrices given by pointer and
  * strides: element (i, j) of X is X[i * x_rs + j * x_cs]. A is M x K, B is K x N, C is M x N;
  * each matrix must have a unit stride in one direction (row- or column-major with any leading
  * dimension, e.g. a block or a transpose) unless it is a single row or column.
  * Single-threaded: callers split the work across threads. C must not overlap A or B.
  * \throws std::invalid_argument for a matrix with no unit stride */
void
sgemm (bool accumulate, long M, long N, long K, const float* A, long a_rs, long a_cs, const float* B, long b_rs,
       long b_cs, float* C, long c_rs, long c_cs);

/** \brief The backend: "openblas" (cblas_sgemm, OpenBLAS picks its kernels at run time), or
  * the instruction set the Eigen fallback was compiled for ("avx512f", "avx2+fma", "sse2"). */
const char*
sgemmInstructionSet ();
} // namespace kernels
} // namespace spnerf
} // namespace pcl
