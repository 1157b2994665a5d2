#include "stage.h"

#include <pcl/spnerf/common/atomic_file.h>

#include <filesystem>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

std::string
fileIdentity (const std::string& path)
{
  if (path.empty ())
    return "";
  std::error_code ec;
  const auto size = fs::file_size (path, ec);
  const auto mtime = fs::last_write_time (path, ec).time_since_epoch ().count ();
  return fs::absolute (path).lexically_normal ().string () + ":" + std::to_string (ec ? 0 : size) + ":" +
         std::to_string (mtime);
}

Manifest::Manifest (std::string path) : path_ (std::move (path))
{
  if (!isRegularFile (path_))
    return;
  try {
    j_ = json::parse (readFile (path_, 1 << 26));
    if (!j_.is_object ())
      j_ = json::object ();
  }
  catch (const std::exception&) {
    j_ = json::object (); // a damaged manifest only costs recomputation
  }
}

bool
Manifest::upToDate (const std::string& stage, const std::string& key, const std::vector<std::string>& files) const
{
  if (!j_.contains (stage) || !j_[stage].is_object () || j_[stage].value ("key", "") != key)
    return false;
  for (const auto& f : files)
    if (!isRegularFile (f))
      return false;
  return true;
}

void
Manifest::save () const
{
  writeTextFileAtomic (path_, j_.dump (2) + "\n");
}

std::string
Job::path (const std::string& name) const
{
  return (fs::path (options.out_dir) / name).string ();
}

void
removeStaleTemporaries (const std::string& dir, std::ostream& log)
{
  std::error_code ec;
  int removed = 0;
  for (auto it = fs::recursive_directory_iterator (dir, ec); !ec && it != fs::recursive_directory_iterator ();
       it.increment (ec)) {
    const std::string name = it->path ().filename ().string ();
    if (it->is_regular_file (ec) && name.size () > 1 && name[0] == '.' && name.find (".tmp.") != std::string::npos) {
      fs::remove (it->path (), ec);
      ++removed;
    }
  }
  if (removed)
    log << "[out] removed " << removed << " temporary file(s) of an interrupted run\n";
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
