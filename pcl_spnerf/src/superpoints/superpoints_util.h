// Private helpers shared by the superpoint translation units (not installed).
#pragma once

#include <chrono>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl
{
namespace spnerf
{
namespace superpoints
{
namespace detail
{
using Clock = std::chrono::steady_clock;

inline double
secondsSince (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

/** OpenMP threads to use: `requested` when positive, else the OpenMP default. */
inline int
threadCount (int requested)
{
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_max_threads ();
#else
  (void) requested;
  return 1;
#endif
}
} // namespace detail
} // namespace superpoints
} // namespace spnerf
} // namespace pcl
