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

/** \brief Makes glibc's malloc keep large blocks in the heap: no mmap for big blocks
  * (M_MMAP_MAX = 0) and freed memory kept for reuse (M_TRIM_THRESHOLD = 2 GiB). A training step
  * allocates and frees tens of MiB of batch buffers (samples, encodings, activations); by
  * default each of them is a fresh mmap whose pages the kernel zero-fills on first touch and
  * unmaps on free, which measured as 1/3 of a radiance-field training step on 2 cores
  * (sys time 22.7 s of 66 s). Peak memory is unchanged; memory freed after the peak stays
  * resident until exit. Process-wide and idempotent; the apps call it at start-up, library
  * users who train fields call it themselves (it is not called behind their back). Returns false
  * (and changes nothing) where the C library is not glibc. */
bool
keepLargeAllocationsInHeap ();

} // namespace spnerf
} // namespace pcl
