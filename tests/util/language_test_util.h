// A tiny language network for gradient checks (header-only test helper).
#pragma once

#include <pcl/spnerf/field/language_network.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>
#include <random>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace test
{
/** Two small hash grids (2^log2_table entries, `levels` levels each, large initial entries so
  * the grid term matters in finite differences) and a one-hidden-layer MLP. */
inline field::LanguageNetworkConfig
tinyLanguageConfig (int out_dim, int neurons, int levels = 2, int log2_table = 8)
{
  field::LanguageNetworkConfig c;
  for (auto& g : c.grids) {
    g.n_levels = levels;
    g.log2_hashmap_size = log2_table;
    g.init_scale = 0.8f;
  }
  c.grids[0].max_resolution = 16;
  c.grids[1].base_resolution = 16;
  c.grids[1].max_resolution = 32;
  c.n_neurons = neurons;
  c.n_hidden_layers = 1;
  c.out_dim = out_dim;
  return c;
}
/** Compares the analytic gradients already accumulated in `net` with central finite
  * differences of `loss` (which must evaluate without touching the gradients), per parameter
  * array:
  *  - entry by entry: every entry of an array of at most `exhaustive_up_to` entries; of a
  *    larger one the `per_array` entries of largest analytic gradient plus `sample` entries
  *    drawn uniformly at random (seeded, so a failure reproduces) — not only the entries the
  *    analytic gradient says the batch touches;
  *  - along `directions` random ±1 directions v over the whole array: g · v against the
  *    finite difference of the loss along v. An entry whose gradient is wrongly zero (or
  *    wrong in any way) shifts g · v by its true gradient, so it fails here even when the
  *    entry-wise sample misses it.
  * Returns how many entries were checked one by one. */
inline int
expectGradientsMatchFiniteDifferences (field::LanguageNetwork<double>& net, const std::function<double ()>& loss,
                                       std::size_t per_array = 5, double rel_tol = 1e-6, double abs_tol = 1e-9,
                                       std::size_t exhaustive_up_to = 2048, std::size_t sample = 256,
                                       int directions = 4, std::uint64_t seed = 12345)
{
  int checked = 0;
  std::mt19937_64 rng (seed);
  const double h = 1e-6;
  for (auto& view : net.paramViews ()) {
    std::vector<std::size_t> idx (view.size);
    std::iota (idx.begin (), idx.end (), std::size_t (0));
    if (view.size > exhaustive_up_to) {
      const std::size_t m = std::min (per_array, view.size);
      std::partial_sort (idx.begin (), idx.begin () + m, idx.end (), [&] (std::size_t a, std::size_t b) {
        return std::abs (view.grads[a]) > std::abs (view.grads[b]);
      });
      // Partial Fisher-Yates over the rest: `sample` distinct uniformly random entries.
      const std::size_t n = std::min (view.size, m + sample);
      for (std::size_t k = m; k < n; ++k)
        std::swap (idx[k], idx[k + std::size_t (rng () % (view.size - k))]);
      idx.resize (n);
    }
    for (const std::size_t i : idx) {
      const double old = view.params[i];
      view.params[i] = old + h;
      const double lp = loss ();
      view.params[i] = old - h;
      const double lm = loss ();
      view.params[i] = old;
      const double fd = (lp - lm) / (2 * h);
      EXPECT_NEAR (view.grads[i], fd, rel_tol * std::max (1.0, std::abs (fd)) + abs_tol)
          << view.name << "[" << i << "]";
      ++checked;
    }
    const std::vector<double> saved (view.params, view.params + view.size);
    for (int d = 0; d < directions; ++d) {
      std::vector<double> v (view.size);
      double gv = 0;
      for (std::size_t i = 0; i < view.size; ++i) {
        v[i] = (rng () & 1) ? 1.0 : -1.0;
        gv += view.grads[i] * v[i];
      }
      for (std::size_t i = 0; i < view.size; ++i)
        view.params[i] = saved[i] + h * v[i];
      const double lp = loss ();
      for (std::size_t i = 0; i < view.size; ++i)
        view.params[i] = saved[i] - h * v[i];
      const double lm = loss ();
      std::copy (saved.begin (), saved.end (), view.params);
      const double fd = (lp - lm) / (2 * h);
      EXPECT_NEAR (gv, fd, rel_tol * std::max (1.0, std::abs (fd)) + abs_tol) << view.name << " along direction " << d;
    }
  }
  return checked;
}
} // namespace test
} // namespace spnerf
} // namespace pcl
