#include <pcl/spnerf/common/resources.h>

#include <fstream>
#include <limits>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace pcl
{
namespace spnerf
{
double
peakMemoryMiB ()
{
  std::ifstream is ("/proc/self/status");
  std::string line;
  while (std::getline (is, line))
    if (line.rfind ("VmHWM:", 0) == 0)
      return std::stod (line.substr (6)) / 1024.0;
  return 0.0;
}

void
resetPeakMemory ()
{
  std::ofstream ("/proc/self/clear_refs") << "5";
}

bool
keepLargeAllocationsInHeap ()
{
#if defined(__GLIBC__)
  const bool no_mmap = mallopt (M_MMAP_MAX, 0) == 1;
  const bool keep = mallopt (M_TRIM_THRESHOLD, std::numeric_limits<int>::max ()) == 1;
  return no_mmap && keep;
#else
  return false;
#endif
}

double
availableMemoryMiB ()
{
  std::ifstream is ("/proc/meminfo");
  std::string line;
  while (std::getline (is, line))
    if (line.rfind ("MemAvailable:", 0) == 0)
      return std::stod (line.substr (13)) / 1024.0;
  return 0.0;
}

} // namespace spnerf
} // namespace pcl
