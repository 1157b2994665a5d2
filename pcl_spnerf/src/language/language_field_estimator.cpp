// LanguageFieldEstimator: the default description of its inputs and the explicit
// instantiations for PCL_SPNERF_POINT_TYPES (common/instantiate.h).
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>
#include <pcl/spnerf/common/hash_key.h>
#include <pcl/spnerf/common/instantiate.h>
#include <pcl/spnerf/impl/language_field_estimator.hpp>

#include <filesystem>

namespace pcl
{
namespace spnerf
{
namespace language
{
namespace
{
std::string
fileStamp (const std::string& path)
{
  if (path.empty ())
    return "-";
  std::error_code ec;
  const auto size = std::filesystem::file_size (path, ec);
  const auto mtime = std::filesystem::last_write_time (path, ec).time_since_epoch ().count ();
  return path + ":" + std::to_string (ec ? 0 : size) + ":" + std::to_string (mtime);
}
} // namespace

std::string
describeTrainingInputs (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& labels,
                        const io::PosedImageSet& images)
{
  std::string pts (reinterpret_cast<const char*> (points.data ()), points.size () * sizeof (Eigen::Vector3f));
  std::string lab (reinterpret_cast<const char*> (labels.data ()), labels.size () * sizeof (int));
  std::string frames;
  for (const auto& f : images.frames ()) {
    frames += f.name + "|" + fileStamp (f.rgb_path) + "|" + fileStamp (f.depth_path) + "|" + fileStamp (f.label_path) +
              "|" + (f.rgb || f.depth || f.labels ? "in-memory" : "") + "|";
    const io::PinholeCamera& c = f.camera;
    for (float v : {float (c.width), float (c.height), c.fx, c.fy, c.cx, c.cy})
      frames += std::to_string (v) + ",";
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 4; ++k)
        frames += std::to_string (f.c2w.matrix () (r, k)) + ",";
  }
  return "points:" + hashKey (pts) + "|labels:" + hashKey (lab) + "|frames:" + hashKey (frames);
}
} // namespace language
} // namespace spnerf
} // namespace pcl

PCL_INSTANTIATE (LanguageFieldEstimator, PCL_SPNERF_POINT_TYPES)
