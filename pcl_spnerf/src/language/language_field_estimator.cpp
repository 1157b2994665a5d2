// LanguageFieldEstimator: the default description of its inputs and the explicit
// instantiations for PCL_SPNERF_POINT_TYPES (common/instantiate.h).
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/hash_key.h>
#include <pcl/spnerf/common/instantiate.h>
#include <pcl/spnerf/impl/language_field_estimator.hpp>

namespace pcl
{
namespace spnerf
{
namespace language
{
std::string
describeTrainingInputs (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& labels,
                        const io::PosedImageSet& images)
{
  std::string pts (reinterpret_cast<const char*> (points.data ()), points.size () * sizeof (Eigen::Vector3f));
  std::string lab (reinterpret_cast<const char*> (labels.data ()), labels.size () * sizeof (int));
  std::string frames;
  for (const auto& f : images.frames ()) {
    frames += f.name + "|" + fileIdentity (f.rgb_path) + "|" + fileIdentity (f.depth_path) + "|" +
              fileIdentity (f.label_path) + "|" + (f.rgb || f.depth || f.labels ? "in-memory" : "") + "|";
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
