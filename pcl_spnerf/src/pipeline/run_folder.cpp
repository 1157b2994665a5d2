#include <pcl/spnerf/pipeline/run_folder.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>

#include <nlohmann/json.hpp>

#include <filesystem>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
RunFolder::RunFolder (std::string dir) : dir_ (std::move (dir)) {}

std::string
RunFolder::path (const std::string& name) const
{
  return (std::filesystem::path (dir_) / name).string ();
}

std::string
RunFolder::existing (const std::string& name, const std::string& what) const
{
  const std::string p = path (name);
  require (isRegularFile (p), p, "missing (" + what + "); is " + dir_ + " a pcl_spnerf_segment output folder?");
  return p;
}

std::vector<std::string>
RunFolder::classNames () const
{
  return io::readClassNames (existing (kClasses, "the class names, one per line"));
}

RunSummary
RunFolder::summary () const
{
  const std::string p = existing (kReportJson, "the run's report");
  nlohmann::json r;
  try {
    r = nlohmann::json::parse (readFile (p, std::size_t (1) << 28));
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (p, std::string ("not valid JSON: ") + e.what ());
  }
  return readRunSummary (r, p);
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
