#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/query_index.h>
#include <pcl/spnerf/merging/relevancy.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PCL_SPNERF_X86 1
#endif

namespace pcl
{
namespace spnerf
{
namespace merging
{
namespace
{
constexpr char kMagic[8] = {'S', 'P', 'N', 'Q', 'I', 'D', 'X', '1'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint64_t kAlign = 64;

/** The fixed-size header; the sections follow at the recorded offsets (64-byte aligned). */
struct Header
{
  char magic[8];
  std::uint32_t version, dim, n_scales, n_superpoints;
  std::uint64_t samples, points;
  std::uint64_t off_scales, off_offsets, off_emb, off_worst, off_labels, off_positions, file_size;
};

std::uint64_t
alignUp (std::uint64_t x)
{
  return (x + kAlign - 1) / kAlign * kAlign;
}

/** Section offsets for the given sizes (write and open use the same function). */
Header
layout (std::uint32_t dim, std::uint32_t S, std::uint32_t nsp, std::uint64_t samples, std::uint64_t points)
{
  Header h{};
  std::memcpy (h.magic, kMagic, 8);
  h.version = kVersion;
  h.dim = dim;
  h.n_scales = S;
  h.n_superpoints = nsp;
  h.samples = samples;
  h.points = points;
  h.off_scales = alignUp (sizeof (Header));
  h.off_offsets = alignUp (h.off_scales + 4ull * S);
  h.off_emb = alignUp (h.off_offsets + 4ull * (nsp + 1));
  h.off_worst = alignUp (h.off_emb + 2ull * S * samples * dim);
  h.off_labels = alignUp (h.off_worst + 4ull * S * samples);
  h.off_positions = alignUp (h.off_labels + 4ull * points);
  h.file_size = h.off_positions + 12ull * points;
  return h;
}

void
padTo (std::ostream& os, std::uint64_t& pos, std::uint64_t target)
{
  static const char zeros[kAlign] = {};
  if (target > pos)
    os.write (zeros, std::streamsize (target - pos));
  pos = target;
}

void
put (std::ostream& os, std::uint64_t& pos, const void* data, std::uint64_t bytes)
{
  os.write (static_cast<const char*> (data), std::streamsize (bytes));
  pos += bytes;
}

float
dotGeneric (const std::uint16_t* e, const float* q, int D)
{
  float s = 0.f;
  for (int d = 0; d < D; ++d)
    s += halfToFloat (e[d]) * q[d];
  return s;
}

#ifdef PCL_SPNERF_X86
/** The end of one dot of the SIMD kernels: the sum of the accumulator's n lanes in order, then
  * the scalar tail d in [from, D) of the half row e and the query q. */
float
finishDot (const float* lanes, int n, const std::uint16_t* e, const float* q, int from, int D)
{
  float t = 0.f;
  for (int k = 0; k < n; ++k)
    t += lanes[k];
  for (int d = from; d < D; ++d)
    t += halfToFloat (e[d]) * q[d];
  return t;
}

/** Dots of NS samples (rows of D halves from e) with NC queries (rows of D floats from q) in
  * NS x NC AVX-512 accumulators (<= 24 of the 32 registers, with NS conversions and one query
  * load beside them): each half row is converted once per 16 d and used NC times, each query
  * vector loaded once and used NS times. out[s * ldo + c]. */
template <int NS, int NC>
__attribute__ ((target ("avx512f"))) void
blockAvx512 (const std::uint16_t* e, const float* q, int D, int ldo, float* out)
{
  const int D16 = D / 16 * 16;
  __m512 acc[NS][NC];
#pragma GCC unroll 8
  for (int s = 0; s < NS; ++s)
#pragma GCC unroll 8
    for (int c = 0; c < NC; ++c)
      acc[s][c] = _mm512_setzero_ps ();
  for (int d = 0; d < D16; d += 16) {
    __m512 v[NS];
#pragma GCC unroll 8
    for (int s = 0; s < NS; ++s)
      v[s] = _mm512_cvtph_ps (_mm256_loadu_si256 (reinterpret_cast<const __m256i*> (e + std::size_t (s) * D + d)));
#pragma GCC unroll 8
    for (int c = 0; c < NC; ++c) {
      const __m512 w = _mm512_loadu_ps (q + std::size_t (c) * D + d);
#pragma GCC unroll 8
      for (int s = 0; s < NS; ++s)
        acc[s][c] = _mm512_fmadd_ps (v[s], w, acc[s][c]);
    }
  }
  for (int s = 0; s < NS; ++s)
    for (int c = 0; c < NC; ++c) {
      alignas (64) float lanes[16];
      _mm512_store_ps (lanes, acc[s][c]);
      out[std::size_t (s) * ldo + c] = finishDot (lanes, 16, e + std::size_t (s) * D, q + std::size_t (c) * D, D16, D);
    }
}

/** The AVX2 + F16C twin of blockAvx512: NS x NC <= 12 of the 16 registers. */
template <int NS, int NC>
__attribute__ ((target ("avx2,fma,f16c"))) void
blockAvx2 (const std::uint16_t* e, const float* q, int D, int ldo, float* out)
{
  const int D8 = D / 8 * 8;
  __m256 acc[NS][NC];
#pragma GCC unroll 8
  for (int s = 0; s < NS; ++s)
#pragma GCC unroll 8
    for (int c = 0; c < NC; ++c)
      acc[s][c] = _mm256_setzero_ps ();
  for (int d = 0; d < D8; d += 8) {
    __m256 v[NS];
#pragma GCC unroll 8
    for (int s = 0; s < NS; ++s)
      v[s] = _mm256_cvtph_ps (_mm_loadu_si128 (reinterpret_cast<const __m128i*> (e + std::size_t (s) * D + d)));
#pragma GCC unroll 8
    for (int c = 0; c < NC; ++c) {
      const __m256 w = _mm256_loadu_ps (q + std::size_t (c) * D + d);
#pragma GCC unroll 8
      for (int s = 0; s < NS; ++s)
        acc[s][c] = _mm256_fmadd_ps (v[s], w, acc[s][c]);
    }
  }
  for (int s = 0; s < NS; ++s)
    for (int c = 0; c < NC; ++c) {
      alignas (32) float lanes[8];
      _mm256_store_ps (lanes, acc[s][c]);
      out[std::size_t (s) * ldo + c] = finishDot (lanes, 8, e + std::size_t (s) * D, q + std::size_t (c) * D, D8, D);
    }
}

using BlockFn = void (*) (const std::uint16_t*, const float*, int, int, float*);

/** The block kernels as class templates, so that pickBlock can instantiate either ISA's for a
  * given number of samples and queries (the remainders of a chunk included). */
template <int NS, int NC>
struct Avx512Kernel
{
  static void run (const std::uint16_t* e, const float* q, int D, int ldo, float* out)
  {
    blockAvx512<NS, NC> (e, q, D, ldo, out);
  }
};
template <int NS, int NC>
struct Avx2Kernel
{
  static void run (const std::uint16_t* e, const float* q, int D, int ldo, float* out)
  {
    blockAvx2<NS, NC> (e, q, D, ldo, out);
  }
};

template <template <int, int> class K, int NS, int... NC>
BlockFn
pickBlock (int nc, std::integer_sequence<int, NC...>)
{
  BlockFn f = nullptr;
  ((nc == NC + 1 ? (f = &K<NS, NC + 1>::run, 0) : 0), ...);
  return f;
}
#endif

} // namespace

std::uint16_t
floatToHalf (float f)
{
  std::uint32_t x;
  std::memcpy (&x, &f, 4);
  const std::uint32_t sign = (x >> 16) & 0x8000u;
  const std::uint32_t absx = x & 0x7fffffffu;
  if (absx >= 0x7f800000u) // inf or NaN
    return std::uint16_t (sign | 0x7c00u | (absx > 0x7f800000u ? 0x200u : 0u));
  if (absx >= 0x477ff000u) // rounds to >= 65520: infinity
    return std::uint16_t (sign | 0x7c00u);
  if (absx < 0x38800000u) { // below the smallest normal half (2^-14): subnormal or zero
    if (absx < 0x33000000u) // < 2^-25: rounds to zero
      return std::uint16_t (sign);
    const std::uint32_t m = (absx & 0x7fffffu) | 0x800000u;
    const int shift = 126 - int (absx >> 23); // 14 .. 24
    std::uint32_t r = m >> shift;
    const std::uint32_t rem = m & ((1u << shift) - 1u), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (r & 1u)))
      ++r;
    return std::uint16_t (sign | r);
  }
  // Normal: rebias the exponent, round the mantissa to 10 bits (nearest even).
  std::uint32_t r = ((absx - 0x38000000u) >> 13);
  const std::uint32_t rem = absx & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (r & 1u)))
    ++r;
  return std::uint16_t (sign | r);
}

float
halfToFloat (std::uint16_t h)
{
  const std::uint32_t sign = std::uint32_t (h & 0x8000u) << 16;
  const std::uint32_t e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
  std::uint32_t x;
  if (e == 0) {
    if (m == 0)
      x = sign;
    else { // subnormal half: m * 2^-24
      const float v = float (m) * (1.f / 16777216.f);
      std::memcpy (&x, &v, 4);
      x |= sign;
    }
  }
  else if (e == 31)
    x = sign | 0x7f800000u | (m << 13);
  else
    x = sign | ((e + 112u) << 23) | (m << 13);
  float f;
  std::memcpy (&f, &x, 4);
  return f;
}

bool
halfDotKernelAvailable (HalfDotKernel kernel)
{
#ifdef PCL_SPNERF_X86
  static const bool avx512 = __builtin_cpu_supports ("avx512f");
  static const bool avx2 =
      __builtin_cpu_supports ("avx2") && __builtin_cpu_supports ("fma") && __builtin_cpu_supports ("f16c");
#else
  const bool avx512 = false, avx2 = false;
#endif
  switch (kernel) {
    case HalfDotKernel::kAvx512:
      return avx512;
    case HalfDotKernel::kAvx2:
      return avx2;
    default:
      return true;
  }
}

void
halfDots (const std::uint16_t* emb, std::size_t samples, int D, const float* q, int C, float* dots,
          HalfDotKernel kernel)
{
  if (kernel == HalfDotKernel::kDispatched)
    kernel = halfDotKernelAvailable (HalfDotKernel::kAvx512) ? HalfDotKernel::kAvx512
             : halfDotKernelAvailable (HalfDotKernel::kAvx2) ? HalfDotKernel::kAvx2
                                                             : HalfDotKernel::kPlain;
  else if (!halfDotKernelAvailable (kernel))
    throw std::invalid_argument ("halfDots: this CPU cannot run the requested kernel");
  if (samples == 0 || C <= 0)
    return;
  if (kernel == HalfDotKernel::kPlain) {
    const std::ptrdiff_t n = std::ptrdiff_t (samples);
#pragma omp parallel for schedule(static) if (n * D * C > (1 << 20))
    for (std::ptrdiff_t i = 0; i < n; ++i)
      for (int c = 0; c < C; ++c)
        dots[std::size_t (i) * C + c] = dotGeneric (emb + std::size_t (i) * D, q + std::size_t (c) * D, D);
    return;
  }
#ifdef PCL_SPNERF_X86
  // Register blocks of ns samples x up to nc queries; a chunk of 48 samples (48 KiB of halves
  // at D = 512) stays in cache while every query block passes over it.
  const bool wide = kernel == HalfDotKernel::kAvx512;
  const int ns = wide ? 3 : 2, nc = wide ? 8 : 6;
  const auto pick = [&] (int rows, int cols) -> BlockFn {
    if (wide)
      return rows == 3   ? pickBlock<Avx512Kernel, 3> (cols, std::make_integer_sequence<int, 8> ())
             : rows == 2 ? pickBlock<Avx512Kernel, 2> (cols, std::make_integer_sequence<int, 8> ())
                         : pickBlock<Avx512Kernel, 1> (cols, std::make_integer_sequence<int, 8> ());
    return rows == 2 ? pickBlock<Avx2Kernel, 2> (cols, std::make_integer_sequence<int, 6> ())
                     : pickBlock<Avx2Kernel, 1> (cols, std::make_integer_sequence<int, 6> ());
  };
  constexpr std::size_t kChunk = 48;
  const std::ptrdiff_t chunks = std::ptrdiff_t ((samples + kChunk - 1) / kChunk);
#pragma omp parallel for schedule(static) if (std::size_t(chunks) * D * C > (1u << 18))
  for (std::ptrdiff_t k = 0; k < chunks; ++k) {
    const std::size_t i0 = std::size_t (k) * kChunk, i1 = std::min (samples, i0 + kChunk);
    for (int c0 = 0; c0 < C; c0 += nc) {
      const int cols = std::min (nc, C - c0);
      const BlockFn full = pick (ns, cols);
      std::size_t i = i0;
      for (; i + std::size_t (ns) <= i1; i += std::size_t (ns))
        full (emb + i * D, q + std::size_t (c0) * D, D, C, dots + i * C + c0);
      if (i < i1)
        pick (int (i1 - i), cols) (emb + i * D, q + std::size_t (c0) * D, D, C, dots + i * C + c0);
    }
  }
#endif
}

struct QueryIndex::Mapping
{
  explicit Mapping (const std::string& path) : view (path) {}
  FileView view;
};

void
QueryIndex::write (const std::string& path, const SuperpointEmbeddings& emb, const EmbeddingMatrix& negatives,
                   const std::vector<int>& point_labels, const std::vector<Eigen::Vector3f>& positions)
{
  if (positions.size () != point_labels.size ())
    throw InputError (path, "query index: " + std::to_string (positions.size ()) + " positions for " +
                                std::to_string (point_labels.size ()) + " point labels");
  const int D = emb.dim (), S = int (emb.per_scale.size ()), nsp = emb.superpoints ();
  const std::size_t N = std::size_t (emb.samples ());
  if (D == 0 || S == 0 || negatives.rows () == 0 || negatives.cols () != D)
    throw InputError (path, "query index: need embeddings, scales and negatives of the same dimension");
  for (int l : point_labels)
    if (l >= nsp)
      throw InputError (path, "query index: a point label (" + std::to_string (l) + ") is not one of the " +
                                  std::to_string (nsp) + " superpoints");
  EmbeddingMatrix neg = negatives;
  normalizeRows (neg);
  const Header h = layout (std::uint32_t (D), std::uint32_t (S), std::uint32_t (nsp), N, point_labels.size ());
  writeFileAtomic (path, [&] (std::ostream& os) {
    std::uint64_t pos = 0;
    put (os, pos, &h, sizeof (Header));
    padTo (os, pos, h.off_scales);
    put (os, pos, emb.scales.data (), 4ull * S);
    padTo (os, pos, h.off_offsets);
    put (os, pos, emb.offsets.data (), 4ull * (nsp + 1));
    padTo (os, pos, h.off_emb);
    std::vector<std::uint16_t> row (static_cast<std::size_t> (D));
    for (int s = 0; s < S; ++s)
      for (std::size_t i = 0; i < N; ++i) {
        for (int d = 0; d < D; ++d)
          row[std::size_t (d)] = floatToHalf (emb.per_scale[std::size_t (s)](Eigen::Index (i), d));
        put (os, pos, row.data (), 2ull * D);
      }
    padTo (os, pos, h.off_worst);
    for (int s = 0; s < S; ++s) {
      // The largest similarity to a negative, from the float embeddings (as mergeSuperpoints).
      const Eigen::MatrixXf sn = emb.per_scale[std::size_t (s)] * neg.transpose ();
      std::vector<float> worst (N);
      for (std::size_t i = 0; i < N; ++i)
        worst[i] = sn.row (Eigen::Index (i)).maxCoeff ();
      put (os, pos, worst.data (), 4ull * N);
    }
    padTo (os, pos, h.off_labels);
    std::vector<std::int32_t> lab (point_labels.begin (), point_labels.end ());
    put (os, pos, lab.data (), 4ull * lab.size ());
    padTo (os, pos, h.off_positions);
    std::vector<float> xyz (3 * positions.size ());
    for (std::size_t i = 0; i < positions.size (); ++i)
      for (int a = 0; a < 3; ++a)
        xyz[3 * i + std::size_t (a)] = positions[i][a];
    put (os, pos, xyz.data (), 4ull * xyz.size ());
  });
}

QueryIndex
QueryIndex::open (const std::string& path)
{
  QueryIndex q;
  q.path_ = path;
  q.map_ = std::make_shared<Mapping> (path);
  const std::string_view b = q.map_->view.bytes ();
  if (b.size () < sizeof (Header) || std::memcmp (b.data (), kMagic, 8) != 0)
    throw InputError (path, "not a query index (bad magic; written by pcl_spnerf_query / pcl_spnerf_segment)");
  Header h;
  std::memcpy (&h, b.data (), sizeof (Header));
  if (h.version != kVersion)
    throw InputError (path, "unsupported query index version " + std::to_string (h.version) + " (this build reads " +
                                std::to_string (kVersion) + "); delete it and run pcl_spnerf_query again");
  if (h.dim == 0 || h.dim > 65536 || h.n_scales == 0 || h.n_scales > 1024 || h.samples > (1ull << 40) ||
      h.points > (1ull << 40))
    throw InputError (path, "inconsistent query index header");
  const Header want = layout (h.dim, h.n_scales, h.n_superpoints, h.samples, h.points);
  if (std::memcmp (&want, &h, sizeof (Header)) != 0 || b.size () != h.file_size)
    throw InputError (path, "truncated or inconsistent query index (" + std::to_string (b.size ()) +
                                " bytes, its header says " + std::to_string (h.file_size) + ")");
  q.dim_ = int (h.dim);
  q.nsp_ = int (h.n_superpoints);
  q.samples_ = std::size_t (h.samples);
  q.points_ = std::size_t (h.points);
  const char* base = b.data ();
  q.scales_.assign (reinterpret_cast<const float*> (base + h.off_scales),
                    reinterpret_cast<const float*> (base + h.off_scales) + h.n_scales);
  q.offsets_ = reinterpret_cast<const std::int32_t*> (base + h.off_offsets);
  q.emb_ = reinterpret_cast<const std::uint16_t*> (base + h.off_emb);
  q.worst_ = reinterpret_cast<const float*> (base + h.off_worst);
  q.labels_ = reinterpret_cast<const std::int32_t*> (base + h.off_labels);
  q.positions_ = reinterpret_cast<const float*> (base + h.off_positions);
  if (q.offsets_[0] != 0 || std::size_t (q.offsets_[q.nsp_]) != q.samples_)
    throw InputError (path, "inconsistent query index: superpoint offsets do not cover the samples");
  for (int s = 0; s < q.nsp_; ++s)
    if (q.offsets_[s + 1] < q.offsets_[s])
      throw InputError (path, "inconsistent query index: superpoint offsets decrease");
  for (std::size_t i = 0; i < q.points_; ++i)
    if (q.labels_[i] >= q.nsp_ || q.labels_[i] < -1)
      throw InputError (path, "inconsistent query index: point " + std::to_string (i) + " has superpoint " +
                                  std::to_string (q.labels_[i]) + " of " + std::to_string (q.nsp_));
  return q;
}

Eigen::MatrixXf
QueryIndex::superpointRelevancy (const EmbeddingMatrix& queries, float temperature, ScaleSelection selection,
                                 std::vector<int>* chosen_scale) const
{
  const int C = int (queries.rows ()), S = int (scales_.size ()), D = dim_;
  if (C == 0 || queries.cols () != D)
    throw InputError (path_, "query dimension " + std::to_string (queries.cols ()) + " differs from the index's " +
                                 std::to_string (D));
  EmbeddingMatrix qn = queries;
  normalizeRows (qn);
  std::vector<float> q (std::size_t (C) * D); // row-major queries for the kernel
  for (int c = 0; c < C; ++c)
    for (int d = 0; d < D; ++d)
      q[std::size_t (c) * D + d] = qn (c, d);
  // Per scale and query the margin m = s_pos - max_k s_neg_k of every sample, query-major
  // (M[s][c N + i], so a superpoint's samples are contiguous). The relevancy of a sample,
  // 1 / (1 + exp(τ (max_k s_neg_k - s_pos))) = relevancy (m) below, increases with m: the median
  // over a superpoint and the largest median of a scale are taken on m and only they go through
  // the exponential, the same values as taking them on the relevancies (the float path does),
  // with superpoints x C exponentials instead of samples x C x S. Only Mean, which averages the
  // relevancies over the scales before the median, needs them per sample.
  const std::size_t N = samples_;
  const auto relevancy = [temperature] (float m) { return 1.f / (1.f + std::exp (temperature * -m)); };
  std::vector<std::vector<float>> M (std::size_t (S), std::vector<float> (N * C));
  {
    std::vector<float> dots (N * C);
    for (int s = 0; s < S; ++s) {
      halfDots (emb_ + std::size_t (s) * N * D, N, D, q.data (), C, dots.data ());
      const float* w = worst_ + std::size_t (s) * N;
      float* m = M[std::size_t (s)].data ();
      const std::ptrdiff_t n = std::ptrdiff_t (N);
#pragma omp parallel for schedule(static) if (n * C > 65536)
      for (std::ptrdiff_t i = 0; i < n; ++i)
        for (int c = 0; c < C; ++c)
          m[std::size_t (c) * N + std::size_t (i)] = dots[std::size_t (i) * C + c] - w[i];
    }
  }
  Eigen::MatrixXf out = Eigen::MatrixXf::Zero (nsp_, C);
  if (chosen_scale)
    chosen_scale->assign (std::size_t (C), -1);
  const std::ptrdiff_t jobs = std::ptrdiff_t (C) * nsp_;
  std::vector<float> scratch, mean;
  if (selection == ScaleSelection::Mean) {
#pragma omp parallel for schedule(static) private(scratch, mean) if (std::size_t(C) * N > 65536)
    for (std::ptrdiff_t j = 0; j < jobs; ++j) {
      const int c = int (j / nsp_), sp = int (j % nsp_);
      const int n = offsets_[sp + 1] - offsets_[sp];
      if (n == 0)
        continue;
      const std::size_t at = std::size_t (c) * N + std::size_t (offsets_[sp]);
      mean.resize (std::size_t (n));
      for (int k = 0; k < n; ++k) { // the float path's order: scale 0, += the others, / S
        float v = relevancy (M[0][at + std::size_t (k)]);
        for (int s = 1; s < S; ++s)
          v += relevancy (M[std::size_t (s)][at + std::size_t (k)]);
        mean[std::size_t (k)] = v / float (S);
      }
      out (sp, c) = medianValue (mean.data (), n, scratch);
    }
    return out;
  }
  // BestPerQuery: the median margins of every scale, then per query the scale whose largest
  // superpoint relevancy is highest (the first of equal ones, as the float path).
  std::vector<Eigen::MatrixXf> med (std::size_t (S), Eigen::MatrixXf::Zero (nsp_, C));
#pragma omp parallel for schedule(static) private(scratch) if (std::size_t(C) * N > 65536)
  for (std::ptrdiff_t j = 0; j < jobs; ++j) {
    const int c = int (j / nsp_), sp = int (j % nsp_);
    const int n = offsets_[sp + 1] - offsets_[sp];
    if (n == 0)
      continue;
    const std::size_t at = std::size_t (c) * N + std::size_t (offsets_[sp]);
    for (int s = 0; s < S; ++s)
      med[std::size_t (s)](sp, c) = medianValue (M[std::size_t (s)].data () + at, n, scratch);
  }
  for (int c = 0; c < C; ++c) {
    int best = 0;
    float best_val = -1.f;
    for (int s = 0; s < S; ++s) {
      float mx = -std::numeric_limits<float>::infinity (); // stays so when every superpoint is empty
      for (int sp = 0; sp < nsp_; ++sp)
        if (offsets_[sp + 1] > offsets_[sp])
          mx = std::max (mx, med[std::size_t (s)](sp, c));
      const float r = relevancy (mx);
      if (mx > -std::numeric_limits<float>::infinity () && r > best_val) {
        best_val = r;
        best = s;
      }
    }
    if (chosen_scale)
      (*chosen_scale)[std::size_t (c)] = best;
    for (int sp = 0; sp < nsp_; ++sp)
      if (offsets_[sp + 1] > offsets_[sp])
        out (sp, c) = relevancy (med[std::size_t (best)](sp, c));
  }
  return out;
}

std::vector<float>
QueryIndex::pointRelevancy (const Eigen::MatrixXf& rel, int query) const
{
  std::vector<float> out (points_);
  pointRelevancy (rel, query, out.data ());
  return out;
}

void
QueryIndex::pointRelevancy (const Eigen::MatrixXf& rel, int query, float* out) const
{
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  const float* col = rel.col (query).data ();
  const std::ptrdiff_t n = std::ptrdiff_t (points_);
#pragma omp parallel for schedule(static) if (n > 65536)
  for (std::ptrdiff_t i = 0; i < n; ++i)
    out[i] = labels_[i] >= 0 ? col[labels_[i]] : nan;
}

} // namespace merging
} // namespace spnerf
} // namespace pcl
