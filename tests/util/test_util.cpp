#include "util/test_util.h"

#include <atomic>
#include <filesystem>
#include <unistd.h>

namespace pcl
{
namespace spnerf
{
namespace test
{
namespace fs = std::filesystem;

std::string
sharedPath (const std::string& sub)
{
  return sub.empty () ? std::string (PCL_SPNERF_SHARED_DIR) : (fs::path (PCL_SPNERF_SHARED_DIR) / sub).string ();
}

std::string
testDataPath (const std::string& sub)
{
  return sub.empty () ? std::string (PCL_SPNERF_TEST_DATA_DIR) : (fs::path (PCL_SPNERF_TEST_DATA_DIR) / sub).string ();
}

std::string
makeTempDir (const std::string& tag)
{
  static std::atomic<int> counter{0};
  fs::path p = fs::path (PCL_SPNERF_BINARY_DIR) / "test_tmp" /
               (tag + "_" + std::to_string (::getpid ()) + "_" + std::to_string (counter++));
  fs::remove_all (p);
  fs::create_directories (p);
  return p.string ();
}

std::string
appPath (const std::string& name)
{
  return (fs::path (PCL_SPNERF_BINARY_DIR) / "apps" / name).string ();
}

} // namespace test
} // namespace spnerf
} // namespace pcl
