// The native-ISA matrix product behind sgemm_kernel.h. This translation unit must include no
// header that includes Eigen (the include guard would hand it the shared copy): it renames
// Eigen's namespace so that its template instances and its heap allocator are private to it.
#define Eigen pcl_spnerf_native_eigen
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>
#undef Eigen

#include "sgemm_kernel.h"

#ifdef PCL_SPNERF_HAVE_OPENBLAS
#include <cblas.h>
#endif

#include <stdexcept>
#include <string>

namespace pcl
{
namespace spnerf
{
namespace kernels
{
namespace
{
namespace E = pcl_spnerf_native_eigen;

/// Storage order of a strided matrix: row-major when its column stride is 1, column-major when
/// its row stride is 1; a single row/column takes whichever its one stride allows.
struct Layout
{
  bool row_major;
  long outer;
};

Layout
layoutOf (const char* name, long rows, long cols, long rs, long cs)
{
  if (cs == 1)
    return {true, rows > 1 ? rs : cols};
  if (rs == 1)
    return {false, cols > 1 ? cs : rows};
  if (rows == 1)
    return {false, cs}; // one row: consecutive columns cs apart = column-major, leading dim cs
  if (cols == 1)
    return {true, rs};
  throw std::invalid_argument (std::string ("sgemm: matrix ") + name + " has no unit stride (rs " +
                               std::to_string (rs) + ", cs " + std::to_string (cs) + ")");
}

template <int Order>
using MapC = E::Map<const E::Matrix<float, E::Dynamic, E::Dynamic, Order>, 0, E::OuterStride<>>;
template <int Order>
using Map = E::Map<E::Matrix<float, E::Dynamic, E::Dynamic, Order>, 0, E::OuterStride<>>;

template <int OA, int OB, int OC>
void
run (bool accumulate, long M, long N, long K, const float* A, long la, const float* B, long lb, float* C, long lc)
{
  const MapC<OA> a (A, M, K, E::OuterStride<> (la));
  const MapC<OB> b (B, K, N, E::OuterStride<> (lb));
  Map<OC> c (C, M, N, E::OuterStride<> (lc));
  if (accumulate)
    c.noalias () += a * b;
  else
    c.noalias () = a * b;
}

template <int OA, int OB>
void
runC (bool acc, bool c_row, long M, long N, long K, const float* A, long la, const float* B, long lb, float* C, long lc)
{
  if (c_row)
    run<OA, OB, E::RowMajor> (acc, M, N, K, A, la, B, lb, C, lc);
  else
    run<OA, OB, E::ColMajor> (acc, M, N, K, A, la, B, lb, C, lc);
}

template <int OA>
void
runBC (bool acc, bool b_row, bool c_row, long M, long N, long K, const float* A, long la, const float* B, long lb,
       float* C, long lc)
{
  if (b_row)
    runC<OA, E::RowMajor> (acc, c_row, M, N, K, A, la, B, lb, C, lc);
  else
    runC<OA, E::ColMajor> (acc, c_row, M, N, K, A, la, B, lb, C, lc);
}
} // namespace

void
sgemm (bool accumulate, long M, long N, long K, const float* A, long a_rs, long a_cs, const float* B, long b_rs,
       long b_cs, float* C, long c_rs, long c_cs)
{
  if (M <= 0 || N <= 0)
    return;
  const Layout lc = layoutOf ("C", M, N, c_rs, c_cs);
  if (K <= 0) {
    if (!accumulate)
      for (long i = 0; i < M; ++i)
        for (long j = 0; j < N; ++j)
          C[i * c_rs + j * c_cs] = 0.f;
    return;
  }
  const Layout la = layoutOf ("A", M, K, a_rs, a_cs), lb = layoutOf ("B", K, N, b_rs, b_cs);
#ifdef PCL_SPNERF_HAVE_OPENBLAS
  // CBLAS in C's storage order; an operand stored the other way round is its transpose.
  // OpenBLAS's OpenMP build runs single-threaded inside an active OpenMP team (our callers').
  const CBLAS_ORDER order = lc.row_major ? CblasRowMajor : CblasColMajor;
  const CBLAS_TRANSPOSE ta = la.row_major == lc.row_major ? CblasNoTrans : CblasTrans;
  const CBLAS_TRANSPOSE tb = lb.row_major == lc.row_major ? CblasNoTrans : CblasTrans;
  cblas_sgemm (order, ta, tb, static_cast<blasint> (M), static_cast<blasint> (N), static_cast<blasint> (K), 1.f, A,
               static_cast<blasint> (la.outer), B, static_cast<blasint> (lb.outer), accumulate ? 1.f : 0.f, C,
               static_cast<blasint> (lc.outer));
#else
  if (la.row_major)
    runBC<E::RowMajor> (accumulate, lb.row_major, lc.row_major, M, N, K, A, la.outer, B, lb.outer, C, lc.outer);
  else
    runBC<E::ColMajor> (accumulate, lb.row_major, lc.row_major, M, N, K, A, la.outer, B, lb.outer, C, lc.outer);
#endif
}

const char*
sgemmInstructionSet ()
{
#if defined(PCL_SPNERF_HAVE_OPENBLAS)
  static const std::string name = std::string ("openblas (") + openblas_get_corename () + ")";
  return name.c_str ();
#elif defined(__AVX512F__)
  return "avx512f";
#elif defined(__AVX2__) && defined(__FMA__)
  return "avx2+fma";
#elif defined(__AVX__)
  return "avx";
#elif defined(__SSE2__)
  return "sse2";
#else
  return "generic";
#endif
}
} // namespace kernels
} // namespace spnerf
} // namespace pcl
