#include <pcl/spnerf/common/resources.h>

#include <fstream>
#include <string>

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
