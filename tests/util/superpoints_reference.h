// Slow, obvious reference of the superpoint graph cut, shared by the superpoint tests
// (header-only; the tests compile with -ffp-contract=off like the port).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace test
{
// ---------------------------------------------------------------------------------------
// Slow, obvious reference: written straight from the fixture README, no threads, naive
// union-find (parent chain walk, no rank, no compression). It tracks segments by a
// "representative" chosen like the reference (union by rank) only through the partition, so
// it is compared by partition, not by root ids.
// ---------------------------------------------------------------------------------------
struct NaiveEdge
{
  float w;
  int a, b;
};

inline std::vector<std::int32_t>
naiveSegment (std::size_t n, std::vector<NaiveEdge> edges, float k, int min_size, bool stable)
{
  // NaN last, then by weight.
  std::stable_partition (edges.begin (), edges.end (), [] (const NaiveEdge& e) { return !std::isnan (e.w); });
  auto fin = std::find_if (edges.begin (), edges.end (), [] (const NaiveEdge& e) { return std::isnan (e.w); });
  if (stable)
    std::stable_sort (edges.begin (), fin, [] (const NaiveEdge& x, const NaiveEdge& y) { return x.w < y.w; });
  else
    std::sort (edges.begin (), fin, [] (const NaiveEdge& x, const NaiveEdge& y) { return x.w < y.w; });
  std::vector<int> parent (n);
  std::vector<int> size (n, 1);
  std::vector<float> thr (n, k);
  for (std::size_t i = 0; i < n; ++i)
    parent[i] = static_cast<int> (i);
  auto root = [&] (int x) {
    while (parent[x] != x)
      x = parent[x];
    return x;
  };
  for (const NaiveEdge& e : edges) {
    const int a = root (e.a), b = root (e.b);
    if (a == b)
      continue;
    if (e.w <= thr[a] && e.w <= thr[b]) {
      parent[a] = b; // which root survives does not change the partition
      size[b] += size[a];
      thr[b] = e.w + k / static_cast<float> (size[b]);
    }
  }
  for (const NaiveEdge& e : edges) {
    const int a = root (e.a), b = root (e.b);
    if (a != b && (size[a] < min_size || size[b] < min_size)) {
      parent[a] = b;
      size[b] += size[a];
    }
  }
  std::vector<std::int32_t> out (n);
  for (std::size_t i = 0; i < n; ++i)
    out[i] = root (static_cast<int> (i));
  return out;
}
} // namespace test
} // namespace spnerf
} // namespace pcl
