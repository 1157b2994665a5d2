/*
 * pcl_spnerf — process resource figures for reports and benchmarks.
 */
#pragma once

namespace pcl
{
namespace spnerf
{
/** \brief Peak resident memory of this process in MiB (VmHWM of /proc/self/status; 0 where
  * unavailable). */
double
peakMemoryMiB ();

/** \brief Resets the peak so that the next peakMemoryMiB() covers only what follows
  * (writes 5 to /proc/self/clear_refs; no-op where unsupported). */
void
resetPeakMemory ();

/** \brief Memory the kernel says is available for new allocations (MemAvailable of
  * /proc/meminfo) in MiB; 0 where unavailable. */
double
availableMemoryMiB ();

} // namespace spnerf
} // namespace pcl
