// Eigen-facing front of the native-ISA float GEMM (sgemm_kernel.h).
#pragma once

#include "sgemm_kernel.h"

#include <Eigen/Core>

#include <type_traits>

namespace pcl
{
namespace spnerf
{
namespace kernels
{
/** \brief C = A·B (C += A·B when \a accumulate) for Eigen matrices, blocks, maps and transposes
  * with direct access. Float operands go through the native-ISA kernel (sgemm); other scalars
  * (the double instances of the gradient checks) through Eigen's product. C must already have
  * the product's size and must not alias A or B. Single-threaded.
  * (C is taken by const reference so that temporaries such as `m.middleCols (c0, n)` bind, as
  * Eigen recommends for writable expression arguments.) */
template <typename DA, typename DB, typename DC>
void
matmul (const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B, const Eigen::MatrixBase<DC>& C_,
        bool accumulate)
{
  auto& C = const_cast<Eigen::MatrixBase<DC>&> (C_);
  eigen_assert (A.cols () == B.rows () && C.rows () == A.rows () && C.cols () == B.cols ());
  constexpr bool direct = (int (Eigen::internal::traits<DA>::Flags) & Eigen::DirectAccessBit) &&
                          (int (Eigen::internal::traits<DB>::Flags) & Eigen::DirectAccessBit) &&
                          (int (Eigen::internal::traits<DC>::Flags) & Eigen::DirectAccessBit);
  if constexpr (direct && std::is_same_v<typename DA::Scalar, float> && std::is_same_v<typename DB::Scalar, float> &&
                std::is_same_v<typename DC::Scalar, float>) {
    const DA& a = A.derived ();
    const DB& b = B.derived ();
    DC& c = C.derived ();
    sgemm (accumulate, static_cast<long> (a.rows ()), static_cast<long> (b.cols ()), static_cast<long> (a.cols ()),
           a.data (), static_cast<long> (a.rowStride ()), static_cast<long> (a.colStride ()), b.data (),
           static_cast<long> (b.rowStride ()), static_cast<long> (b.colStride ()), c.data (),
           static_cast<long> (c.rowStride ()), static_cast<long> (c.colStride ()));
  }
  else {
    if (accumulate)
      C.derived ().noalias () += A * B;
    else
      C.derived ().noalias () = A * B;
  }
}
} // namespace kernels
} // namespace spnerf
} // namespace pcl
