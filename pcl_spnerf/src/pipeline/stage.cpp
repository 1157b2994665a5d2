#include "stage.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/hash_key.h>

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
StageInputs::key () const
{
  json files_j = json::array ();
  for (const auto& f : files)
    files_j.push_back (fileIdentity (f));
  return hashKey (
      json ({{"upstream", upstream}, {"settings", settings}, {"files", files_j}, {"values", values}}).dump ());
}

namespace
{
json
cameraJson (const io::PinholeCamera& c)
{
  return {c.width, c.height, c.fx, c.fy, c.cx, c.cy};
}
} // namespace

void
addFrames (StageInputs& in, const std::string& name, const io::PosedImageSet& images)
{
  json frames = json::array ();
  for (const io::Frame& f : images.frames ()) {
    for (const std::string* p : {&f.rgb_path, &f.depth_path, &f.label_path})
      if (!p->empty ())
        in.files.push_back (*p);
    json pose = json::array ();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        pose.push_back (f.c2w.matrix () (r, c));
    frames.push_back ({{"name", f.name},
                       {"camera", cameraJson (f.camera)},
                       {"depth_camera", cameraJson (f.depth_camera)},
                       {"depth_scale", f.depth_scale},
                       {"c2w", pose},
                       {"files", {f.rgb_path, f.depth_path, f.label_path}},
                       {"in_memory", {bool (f.rgb), bool (f.depth), bool (f.labels)}}});
  }
  in.values[name] = frames;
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
