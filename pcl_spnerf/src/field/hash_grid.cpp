/*
 * pcl_spnerf — multi-resolution hash encoding: forward, backward, naive reference.
 */
#include <pcl/spnerf/field/hash_grid.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl
{
namespace spnerf
{
namespace field
{
namespace
{
constexpr std::uint32_t kPrime1 = 2654435761u;
constexpr std::uint32_t kPrime2 = 805459861u;
constexpr Eigen::Index kChunk = 256;

/** Cell coordinate and fraction along one axis; dfdx = d frac / d x (0 when clamped). */
template <typename Scalar>
inline void
axisCell (Scalar x, int res, std::uint32_t& cell, Scalar& frac, Scalar& dfdx)
{
  const bool inside = x >= Scalar (0) && x <= Scalar (1);
  const Scalar xc = std::min (std::max (x, Scalar (0)), Scalar (1));
  const Scalar p = xc * Scalar (res);
  int c = static_cast<int> (std::floor (p));
  c = std::min (std::max (c, 0), res - 1);
  cell = static_cast<std::uint32_t> (c);
  frac = p - Scalar (c);
  dfdx = inside ? Scalar (res) : Scalar (0);
}

/** The constants of one level, read once per level instead of once per corner. */
template <typename Scalar>
struct LevelGeometry
{
  int res;
  bool dense;
  std::uint32_t stride, mask;
  LevelGeometry (const HashGrid<Scalar>& g, int l)
    : res (g.levelResolution (l)), dense (g.levelDense (l)), stride (std::uint32_t (res + 1)),
      mask (g.levelSize (l) - 1u)
  {}
  /** Table entry of grid vertex (X, Y, Z): dense levels index the (res+1)^3 vertices directly,
    * the others hash them, (X ^ Y*p1 ^ Z*p2) mod T (instant-ngp, T a power of two). */
  std::uint32_t index (std::uint32_t X, std::uint32_t Y, std::uint32_t Z) const
  {
    return dense ? X + stride * (Y + stride * Z) : (X ^ (Y * kPrime1) ^ (Z * kPrime2)) & mask;
  }
};

/** Per-point fractions f and their derivatives d = df/dx, kept by CornerBlock<Scalar, true> for
  * the position gradient (the parameter paths do without: 6 KiB more per block cost them ~10 %). */
template <typename Scalar, bool kKeep>
struct BlockFractions
{
  Scalar f[kChunk][3], d[kChunk][3];
};
template <typename Scalar>
struct BlockFractions<Scalar, false>
{};

/** Corner entries and trilinear weights of a block of points at one level: the one place of
  * the grid's index and weight formulas (the reference in the tests recomputes them
  * independently). For corner k = (b0, b1, b2) of the cell holding x, with per-axis fractions f:
  *   w_k = prod_a (b_a ? f_a : 1 - f_a).
  * Each entry's table line is prefetched as soon as its index is known, so that the block's
  * random memory reads are in flight together before the gathers (or scatters) that use them. */
template <typename Scalar, bool kKeepFractions = false>
struct CornerBlock
{
  std::uint32_t idx[kChunk][8];
  Scalar w[kChunk][8];
  BlockFractions<Scalar, kKeepFractions> fr;

  void compute (const LevelGeometry<Scalar>& geo, const Eigen::Ref<const Mat3X<Scalar>>& x, Eigen::Index i0,
                Eigen::Index i1, const Scalar* table, int F)
  {
    for (Eigen::Index i = i0; i < i1; ++i) {
      std::uint32_t c[3];
      Scalar f_local[3], d_local[3];
      Scalar* f = f_local;
      Scalar* d = d_local;
      if constexpr (kKeepFractions) {
        f = fr.f[i - i0];
        d = fr.d[i - i0];
      }
      axisCell (x (0, i), geo.res, c[0], f[0], d[0]);
      axisCell (x (1, i), geo.res, c[1], f[1], d[1]);
      axisCell (x (2, i), geo.res, c[2], f[2], d[2]);
      std::uint32_t* id = idx[i - i0];
      Scalar* wk = w[i - i0];
      for (int k = 0; k < 8; ++k) {
        const std::uint32_t b0 = k & 1, b1 = (k >> 1) & 1, b2 = (k >> 2) & 1;
        id[k] = geo.index (c[0] + b0, c[1] + b1, c[2] + b2);
        wk[k] = (b0 ? f[0] : Scalar (1) - f[0]) * (b1 ? f[1] : Scalar (1) - f[1]) * (b2 ? f[2] : Scalar (1) - f[2]);
        __builtin_prefetch (table + std::size_t (id[k]) * F, 1, 3);
      }
    }
  }
};
} // namespace

double
HashGridConfig::growthFactor () const
{
  if (n_levels <= 1)
    return 1.0;
  return std::exp ((std::log (double (max_resolution)) - std::log (double (base_resolution))) / (n_levels - 1));
}

void
HashGridConfig::validate () const
{
  const std::string ctx = "hash grid";
  require (n_levels >= 1 && n_levels <= 32, ctx, "n_levels must be in [1, 32], got " + std::to_string (n_levels));
  require (n_features_per_level >= 1 && n_features_per_level <= 16, ctx,
           "n_features_per_level must be in [1, 16], got " + std::to_string (n_features_per_level));
  require (log2_hashmap_size >= 4 && log2_hashmap_size <= 26, ctx,
           "log2_hashmap_size must be in [4, 26], got " + std::to_string (log2_hashmap_size));
  require (base_resolution >= 1 && base_resolution <= 65536, ctx,
           "base_resolution must be in [1, 65536], got " + std::to_string (base_resolution));
  require (max_resolution >= base_resolution && max_resolution <= (1 << 20), ctx,
           "max_resolution must be in [base_resolution, 2^20], got " + std::to_string (max_resolution));
  require (std::isfinite (init_scale) && init_scale >= 0.f, ctx, "init_scale must be finite and >= 0");
}

std::size_t
HashGridConfig::paramCount () const
{
  validate ();
  // Same level sizes as the HashGrid constructor.
  const double b = growthFactor ();
  const std::uint64_t table = std::uint64_t (1) << log2_hashmap_size;
  std::uint64_t n = 0;
  for (int l = 0; l < n_levels; ++l) {
    int res = static_cast<int> (std::floor (base_resolution * std::pow (b, l) + 1e-9));
    res = std::max (res, 1);
    const std::uint64_t verts = std::uint64_t (res + 1) * (res + 1) * (res + 1);
    n += std::min (verts, table);
  }
  return static_cast<std::size_t> (n * std::uint64_t (n_features_per_level));
}

HashGridConfig
HashGridConfig::placeholder ()
{
  HashGridConfig g;
  g.n_levels = 1;
  g.n_features_per_level = 1;
  g.log2_hashmap_size = 4;
  g.base_resolution = 1;
  g.max_resolution = 1;
  return g;
}

const config::Table<HashGridConfig>&
HashGridConfig::table ()
{
  using S = HashGridConfig;
  static const config::Table<S> t ({
      config::constant<S> ("otype", "HashGrid", "encoding type (tiny-cuda-nn's name)"),
      config::field ("n_levels", &S::n_levels, "L"),
      config::field ("n_features_per_level", &S::n_features_per_level, "F"),
      config::field ("log2_hashmap_size", &S::log2_hashmap_size, "T: at most 2^T entries per level"),
      config::field ("base_resolution", &S::base_resolution, "N_min, cells per side at level 0"),
      config::field ("max_resolution", &S::max_resolution, "N_max, cells per side at level L-1"),
      config::field ("init_scale", &S::init_scale, "entries start uniform in [-init_scale, init_scale]"),
      config::field ("seed", &S::seed, "initialisation seed"),
  });
  return t;
}

HashGridConfig
HashGridConfig::fromJson (const nlohmann::json& j)
{
  HashGridConfig c;
  table ().read (c, j, config::Where{"hash grid config", ""});
  c.validate ();
  return c;
}

nlohmann::json
HashGridConfig::toJson () const
{
  return table ().write (*this);
}

template <typename Scalar>
HashGrid<Scalar>::HashGrid (const HashGridConfig& config) : config_ (config)
{
  config_.validate ();
  const double b = config_.growthFactor ();
  const std::uint64_t table = std::uint64_t (1) << config_.log2_hashmap_size;
  std::size_t offset = 0;
  for (int l = 0; l < config_.n_levels; ++l) {
    // 1e-9 keeps floor(16 * b^(L-1)) == max_resolution despite rounding in pow.
    int res = static_cast<int> (std::floor (config_.base_resolution * std::pow (b, l) + 1e-9));
    res = std::max (res, 1);
    const std::uint64_t verts = std::uint64_t (res + 1) * (res + 1) * (res + 1);
    res_.push_back (res);
    dense_.push_back (verts <= table);
    sizes_.push_back (static_cast<std::uint32_t> (std::min (verts, table)));
    offsets_.push_back (offset);
    offset += sizes_.back ();
  }
  params_.assign (offset * config_.n_features_per_level, Scalar (0));
  grads_.assign (params_.size (), Scalar (0));
  initParams (config_.seed);
}

template <typename Scalar>
std::uint32_t
HashGrid<Scalar>::entryIndex (int l, std::uint32_t x, std::uint32_t y, std::uint32_t z) const
{
  return LevelGeometry<Scalar> (*this, l).index (x, y, z);
}

template <typename Scalar>
void
HashGrid<Scalar>::initParams (std::uint64_t seed)
{
  std::mt19937_64 rng (seed);
  std::uniform_real_distribution<double> u (-config_.init_scale, config_.init_scale);
  for (auto& p : params_)
    p = static_cast<Scalar> (u (rng));
}

template <typename Scalar>
void
HashGrid<Scalar>::zeroGrad ()
{
  std::fill (grads_.begin (), grads_.end (), Scalar (0));
}

template <typename Scalar>
ParamView<Scalar>
HashGrid<Scalar>::paramView (const std::string& name)
{
  ParamView<Scalar> v;
  v.name = name;
  v.params = params_.data ();
  v.grads = grads_.data ();
  v.size = params_.size ();
  v.is_weight_matrix = false;
  return v;
}

template <typename Scalar>
void
HashGrid<Scalar>::forward (const Eigen::Ref<const Mat3X<Scalar>>& x, MatX<Scalar>& out) const
{
  const Eigen::Index n = x.cols ();
  const int L = config_.n_levels, F = config_.n_features_per_level;
  out.resize (L * F, n);
  const Eigen::Index n_chunks = (n + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static)
  for (Eigen::Index ch = 0; ch < n_chunks; ++ch) {
    const Eigen::Index i0 = ch * kChunk, i1 = std::min (n, i0 + kChunk);
    CornerBlock<Scalar> cb;
    for (int l = 0; l < L; ++l) {
      const Scalar* table = params_.data () + offsets_[l] * F;
      // Two passes per level: all corner indices of the chunk first (prefetching their table
      // lines, so that the chunk's random reads overlap), then the gathers.
      cb.compute (LevelGeometry (*this, l), x, i0, i1, table, F);
      for (Eigen::Index i = i0; i < i1; ++i) {
        const std::uint32_t* idx = cb.idx[i - i0];
        const Scalar* w = cb.w[i - i0];
        Scalar* o = out.data () + i * out.rows () + l * F;
        if (F == 2) {
          Scalar a0 = 0, a1 = 0;
          for (int k = 0; k < 8; ++k) {
            const Scalar* e = table + std::size_t (idx[k]) * 2;
            a0 += w[k] * e[0];
            a1 += w[k] * e[1];
          }
          o[0] = a0;
          o[1] = a1;
        }
        else {
          for (int c = 0; c < F; ++c)
            o[c] = 0;
          for (int k = 0; k < 8; ++k) {
            const Scalar* e = table + std::size_t (idx[k]) * F;
            for (int c = 0; c < F; ++c)
              o[c] += w[k] * e[c];
          }
        }
      }
    }
  }
}

template <typename Scalar>
void
HashGrid<Scalar>::backwardLevelRange (int l0, int l1, const Eigen::Ref<const Mat3X<Scalar>>& x,
                                      const Eigen::Ref<const MatX<Scalar>>& dout, Scalar* g, bool atomic,
                                      Eigen::Index i0, Eigen::Index i1) const
{
  const int F = config_.n_features_per_level;
  CornerBlock<Scalar> cb;
  for (int l = l0; l < l1; ++l) {
    Scalar* table = g + offsets_[l] * F;
    const LevelGeometry<Scalar> geo (*this, l);
    for (Eigen::Index b0 = i0; b0 < i1; b0 += kChunk) {
      const Eigen::Index b1 = std::min (i1, b0 + kChunk);
      cb.compute (geo, x, b0, b1, table, F); // indices first, prefetching the entries to update
      for (Eigen::Index i = b0; i < b1; ++i) {
        const std::uint32_t* idx = cb.idx[i - b0];
        const Scalar* w = cb.w[i - b0];
        for (int k = 0; k < 8; ++k) {
          Scalar* e = table + std::size_t (idx[k]) * F;
          for (int c = 0; c < F; ++c) {
            const Scalar v = w[k] * dout (l * F + c, i);
            if (atomic) {
#pragma omp atomic
              e[c] += v;
            }
            else
              e[c] += v;
          }
        }
      }
    }
  }
}

template <typename Scalar>
void
HashGrid<Scalar>::backward (const Eigen::Ref<const Mat3X<Scalar>>& x, const Eigen::Ref<const MatX<Scalar>>& dout,
                            Mat3X<Scalar>* dx)
{
  const Eigen::Index n = x.cols ();
  const int L = config_.n_levels, F = config_.n_features_per_level;
  require (dout.rows () == L * F && dout.cols () == n, "hash grid", "backward: dout has the wrong shape");
  switch (scatter_mode) {
    case ScatterMode::kLevelPartition: {
#pragma omp parallel for schedule(dynamic, 1)
      for (int l = 0; l < L; ++l)
        backwardLevelRange (l, l + 1, x, dout, grads_.data (), false, 0, n);
      break;
    }
    case ScatterMode::kAtomic: {
      const Eigen::Index n_chunks = (n + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static)
      for (Eigen::Index ch = 0; ch < n_chunks; ++ch)
        backwardLevelRange (0, L, x, dout, grads_.data (), true, ch * kChunk, std::min (n, (ch + 1) * kChunk));
      break;
    }
    case ScatterMode::kPerThreadBuffer: {
      const int T = numThreads ();
      std::vector<std::vector<Scalar>> buf (std::size_t (T > 1 ? T : 0));
#pragma omp parallel num_threads(T)
      {
#ifdef _OPENMP
        const int t = omp_get_thread_num ();
        const int nt = omp_get_num_threads ();
#else
        const int t = 0, nt = 1;
#endif
        const Eigen::Index i0 = n * t / nt, i1 = n * (t + 1) / nt;
        if (nt == 1)
          backwardLevelRange (0, L, x, dout, grads_.data (), false, i0, i1);
        else {
          buf[t].assign (params_.size (), Scalar (0));
          backwardLevelRange (0, L, x, dout, buf[t].data (), false, i0, i1);
        }
      }
      if (T > 1) {
        const std::ptrdiff_t m = static_cast<std::ptrdiff_t> (params_.size ());
#pragma omp parallel for schedule(static)
        for (std::ptrdiff_t p = 0; p < m; ++p) {
          Scalar s = grads_[p];
          for (int t = 0; t < T; ++t)
            if (!buf[t].empty ())
              s += buf[t][p];
          grads_[p] = s;
        }
      }
      break;
    }
  }

  if (dx) {
    dx->resize (3, n);
    const Eigen::Index n_chunks = (n + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static)
    for (Eigen::Index ch = 0; ch < n_chunks; ++ch) {
      const Eigen::Index i0 = ch * kChunk, i1 = std::min (n, i0 + kChunk);
      CornerBlock<Scalar, true> cb;
      Scalar gx[kChunk][3] = {};
      for (int l = 0; l < L; ++l) {
        const Scalar* table = params_.data () + offsets_[l] * F;
        cb.compute (LevelGeometry (*this, l), x, i0, i1, table, F);
        for (Eigen::Index i = i0; i < i1; ++i) {
          const std::uint32_t* idx = cb.idx[i - i0];
          const Scalar* f = cb.fr.f[i - i0];
          const Scalar* d = cb.fr.d[i - i0];
          Scalar* g = gx[i - i0];
          for (int k = 0; k < 8; ++k) {
            Scalar s = 0; // dL/dw_k
            const Scalar* e = table + std::size_t (idx[k]) * F;
            for (int c = 0; c < F; ++c)
              s += e[c] * dout (l * F + c, i);
            const int b[3] = {k & 1, (k >> 1) & 1, (k >> 2) & 1};
            for (int a = 0; a < 3; ++a) {
              // dw_k / df_a = (b_a ? 1 : -1) * prod_{other axes} weight factors
              Scalar p = b[a] ? Scalar (1) : Scalar (-1);
              for (int o = 0; o < 3; ++o)
                if (o != a)
                  p *= b[o] ? f[o] : Scalar (1) - f[o];
              g[a] += s * p * d[a];
            }
          }
        }
      }
      for (Eigen::Index i = i0; i < i1; ++i)
        for (int a = 0; a < 3; ++a)
          (*dx) (a, i) = gx[i - i0][a];
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Naive reference: no threading, no chunking; index and weights recomputed from the definitions
// (64-bit hash arithmetic, explicit modulo) independently of entryIndex().
// ---------------------------------------------------------------------------------------------
namespace
{
template <typename Scalar>
std::uint64_t
referenceIndex (const HashGrid<Scalar>& g, int l, std::uint64_t x, std::uint64_t y, std::uint64_t z)
{
  const std::uint64_t s = std::uint64_t (g.levelResolution (l)) + 1;
  if (s * s * s <= (std::uint64_t (1) << g.config ().log2_hashmap_size))
    return x + s * y + s * s * z;
  const std::uint64_t h = (x * 1u) ^ ((y * 2654435761ull) & 0xffffffffull) ^ ((z * 805459861ull) & 0xffffffffull);
  return h % (std::uint64_t (1) << g.config ().log2_hashmap_size);
}
} // namespace

template <typename Scalar>
void
HashGrid<Scalar>::forwardReference (const Eigen::Ref<const Mat3X<Scalar>>& x, MatX<Scalar>& out) const
{
  const int L = config_.n_levels, F = config_.n_features_per_level;
  out.setZero (L * F, x.cols ());
  for (Eigen::Index i = 0; i < x.cols (); ++i)
    for (int l = 0; l < L; ++l) {
      const Scalar res = Scalar (res_[l]);
      std::uint64_t c[3];
      Scalar f[3];
      for (int a = 0; a < 3; ++a) {
        Scalar p = std::min (std::max (x (a, i), Scalar (0)), Scalar (1)) * res;
        Scalar fl = std::floor (p);
        if (fl >= res)
          fl = res - 1;
        c[a] = static_cast<std::uint64_t> (fl);
        f[a] = p - fl;
      }
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
          for (int dxx = 0; dxx < 2; ++dxx) {
            const Scalar w = (dxx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
            const std::uint64_t e = offsets_[l] + referenceIndex (*this, l, c[0] + dxx, c[1] + dy, c[2] + dz);
            for (int k = 0; k < F; ++k)
              out (l * F + k, i) += w * params_[e * F + k];
          }
    }
}

template <typename Scalar>
void
HashGrid<Scalar>::backwardReference (const Eigen::Ref<const Mat3X<Scalar>>& x,
                                     const Eigen::Ref<const MatX<Scalar>>& dout, Mat3X<Scalar>* dx)
{
  const int L = config_.n_levels, F = config_.n_features_per_level;
  if (dx)
    dx->setZero (3, x.cols ());
  for (Eigen::Index i = 0; i < x.cols (); ++i)
    for (int l = 0; l < L; ++l) {
      const Scalar res = Scalar (res_[l]);
      std::uint64_t c[3];
      Scalar f[3], dfdx[3];
      for (int a = 0; a < 3; ++a) {
        const Scalar xa = x (a, i);
        Scalar p = std::min (std::max (xa, Scalar (0)), Scalar (1)) * res;
        Scalar fl = std::floor (p);
        if (fl >= res)
          fl = res - 1;
        c[a] = static_cast<std::uint64_t> (fl);
        f[a] = p - fl;
        dfdx[a] = (xa >= 0 && xa <= 1) ? res : Scalar (0);
      }
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
          for (int dxx = 0; dxx < 2; ++dxx) {
            const Scalar wx = dxx ? f[0] : 1 - f[0], wy = dy ? f[1] : 1 - f[1], wz = dz ? f[2] : 1 - f[2];
            const std::uint64_t e = offsets_[l] + referenceIndex (*this, l, c[0] + dxx, c[1] + dy, c[2] + dz);
            Scalar s = 0;
            for (int k = 0; k < F; ++k) {
              grads_[e * F + k] += wx * wy * wz * dout (l * F + k, i);
              s += params_[e * F + k] * dout (l * F + k, i);
            }
            if (dx) {
              (*dx) (0, i) += s * (dxx ? 1 : -1) * wy * wz * dfdx[0];
              (*dx) (1, i) += s * (dy ? 1 : -1) * wx * wz * dfdx[1];
              (*dx) (2, i) += s * (dz ? 1 : -1) * wx * wy * dfdx[2];
            }
          }
    }
}

template class HashGrid<float>;
template class HashGrid<double>;

} // namespace field
} // namespace spnerf
} // namespace pcl
