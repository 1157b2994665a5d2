// A tiny language network for gradient checks (header-only test helper).
#pragma once

#include <pcl/spnerf/field/language_network.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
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
  * differences of `loss` (which must evaluate without touching the gradients), for the
  * `per_array` entries of largest analytic gradient of every parameter array (the entries
  * the batch touches). Returns how many entries were checked. */
inline int
expectGradientsMatchFiniteDifferences (field::LanguageNetwork<double>& net, const std::function<double ()>& loss,
                                       std::size_t per_array = 5, double rel_tol = 1e-6, double abs_tol = 1e-9)
{
  int checked = 0;
  for (auto& view : net.paramViews ()) {
    std::vector<std::size_t> idx (view.size);
    std::iota (idx.begin (), idx.end (), std::size_t (0));
    const std::size_t m = std::min (per_array, view.size);
    std::partial_sort (idx.begin (), idx.begin () + m, idx.end (),
                       [&] (std::size_t a, std::size_t b) { return std::abs (view.grads[a]) > std::abs (view.grads[b]); });
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = idx[k];
      const double old = view.params[i], h = 1e-6;
      view.params[i] = old + h;
      const double lp = loss ();
      view.params[i] = old - h;
      const double lm = loss ();
      view.params[i] = old;
      const double fd = (lp - lm) / (2 * h);
      EXPECT_NEAR (view.grads[i], fd, rel_tol * std::max (1.0, std::abs (fd)) + abs_tol) << view.name << "[" << i << "]";
      ++checked;
    }
  }
  return checked;
}
} // namespace test
} // namespace spnerf
} // namespace pcl
