// The native-ISA float GEMM (src/kernels/sgemm_kernel.cpp) against a naive double-precision
// triple loop, in every storage order of A, B and C, with leading dimensions larger than the
// matrix (blocks), transposed views, accumulate and the degenerate shapes.
#include "../pcl_spnerf/src/kernels/sgemm.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

using pcl::spnerf::kernels::matmul;
using pcl::spnerf::kernels::sgemm;

namespace
{
/// A matrix stored with explicit strides inside a padded buffer.
struct Strided
{
  long rows, cols, rs, cs;
  std::vector<float> buf;
  float& at (long i, long j) { return buf[i * rs + j * cs]; }
  float at (long i, long j) const { return buf[i * rs + j * cs]; }
};

Strided
make (long rows, long cols, bool row_major, long pad, std::mt19937& rng)
{
  std::uniform_real_distribution<float> u (-1.f, 1.f);
  Strided m{rows, cols, row_major ? cols + pad : 1, row_major ? 1 : rows + pad, {}};
  m.buf.resize (static_cast<std::size_t> (row_major ? rows * m.rs : cols * m.cs) + 1);
  for (float& v : m.buf)
    v = u (rng);
  return m;
}

void
check (long M, long N, long K, bool ra, bool rb, bool rc, long pad, bool accumulate)
{
  std::mt19937 rng (static_cast<unsigned> (M * 131 + N * 17 + K + ra * 2 + rb * 4 + rc * 8 + pad + accumulate));
  const Strided A = make (M, K, ra, pad, rng), B = make (K, N, rb, pad, rng);
  Strided C = make (M, N, rc, pad, rng);
  const Strided C0 = C;
  sgemm (accumulate, M, N, K, A.buf.data (), A.rs, A.cs, B.buf.data (), B.rs, B.cs, C.buf.data (), C.rs, C.cs);
  for (long i = 0; i < M; ++i)
    for (long j = 0; j < N; ++j) {
      double ref = accumulate ? C0.at (i, j) : 0.0, mag = std::abs (ref);
      for (long k = 0; k < K; ++k) {
        ref += double (A.at (i, k)) * B.at (k, j);
        mag += std::abs (double (A.at (i, k)) * B.at (k, j));
      }
      ASSERT_NEAR (C.at (i, j), ref, 1e-6 * mag + 1e-6)
          << "M " << M << " N " << N << " K " << K << " order " << ra << rb << rc << " pad " << pad << " acc "
          << accumulate << " at (" << i << ", " << j << ")";
    }
  // Padding between rows/columns is not written.
  for (std::size_t p = 0; p < C.buf.size (); ++p) {
    const long major = C.rs > C.cs ? C.rs : C.cs, idx = static_cast<long> (p) % major;
    const bool inside = static_cast<long> (p) < (rc ? M : N) * major && idx < (rc ? N : M);
    if (!inside) {
      ASSERT_EQ (C.buf[p], C0.buf[p]) << "wrote outside the matrix at " << p;
    }
  }
}
} // namespace

TEST (Sgemm, MatchesNaiveInEveryStorageOrder)
{
  for (const auto& s :
       std::vector<std::array<long, 3>>{{1, 1, 1}, {3, 5, 7}, {17, 33, 65}, {64, 197, 64}, {130, 70, 300}})
    for (int order = 0; order < 8; ++order)
      for (long pad : {0L, 3L})
        for (bool acc : {false, true})
          check (s[0], s[1], s[2], order & 1, order & 2, order & 4, pad, acc);
}

TEST (Sgemm, DegenerateShapes)
{
  check (1, 40, 9, true, false, true, 2, false); // one row of C
  check (40, 1, 9, false, true, false, 2, true); // one column of C
  check (5, 6, 1, true, true, false, 0, false);  // rank-one update
  // K = 0: C = 0 (or unchanged when accumulating); M or N = 0: nothing happens.
  std::vector<float> c (6, 2.f);
  sgemm (true, 2, 3, 0, nullptr, 0, 1, nullptr, 3, 1, c.data (), 3, 1);
  EXPECT_EQ (c, std::vector<float> (6, 2.f));
  sgemm (false, 2, 3, 0, nullptr, 0, 1, nullptr, 3, 1, c.data (), 3, 1);
  EXPECT_EQ (c, std::vector<float> (6, 0.f));
  sgemm (false, 0, 3, 4, nullptr, 4, 1, nullptr, 3, 1, nullptr, 3, 1);
}

TEST (Sgemm, RejectsAMatrixWithoutUnitStride)
{
  std::vector<float> a (64, 1.f), b (64, 1.f), c (64, 0.f);
  EXPECT_THROW (sgemm (false, 3, 3, 3, a.data (), 6, 2, b.data (), 3, 1, c.data (), 3, 1), std::invalid_argument);
}

TEST (Sgemm, EigenFrontMatchesEigenProduct)
{
  // Blocks and transposes of row- and column-major Eigen matrices, as the CLIP encoder and the
  // MLPs pass them; the double instance goes through Eigen itself.
  using MatRM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::srand (3);
  const MatRM x = MatRM::Random (50, 40), W = MatRM::Random (70, 40);
  MatRM y (50, 70);
  y.setZero ();
  matmul (x, W.transpose ().middleCols (10, 30), y.middleCols (5, 30), false);
  const MatRM ref = x * W.transpose ().middleCols (10, 30);
  EXPECT_LT ((y.middleCols (5, 30) - ref).cwiseAbs ().maxCoeff (), 1e-4f);
  EXPECT_EQ (y.leftCols (5).cwiseAbs ().maxCoeff (), 0.f);
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random (30, 20), h = Eigen::MatrixXf::Random (25, 20);
  Eigen::MatrixXf d = Eigen::MatrixXf::Random (30, 25);
  const Eigen::MatrixXf d0 = d;
  matmul (a, h.transpose (), d, true);
  EXPECT_LT ((d - d0 - a * h.transpose ()).cwiseAbs ().maxCoeff (), 1e-4f);
  const Eigen::MatrixXd ad = Eigen::MatrixXd::Random (4, 3), bd = Eigen::MatrixXd::Random (3, 2);
  Eigen::MatrixXd cd (4, 2);
  matmul (ad, bd, cd, false);
  EXPECT_LT ((cd - ad * bd).cwiseAbs ().maxCoeff (), 1e-12);
  EXPECT_STRNE (pcl::spnerf::kernels::sgemmInstructionSet (), "");
}
