#include <pcl/spnerf/io/pcl_conversion.h>

#include <array>
#include <limits>

namespace pcl
{
namespace spnerf
{
namespace io
{
pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr
toPointCloud (const PlyMesh& mesh)
{
  pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZRGBNormal>);
  const std::size_t n = mesh.size ();
  cloud->resize (n);
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZRGBNormal& p = (*cloud)[i];
    p.getVector3fMap () = mesh.positions[i];
    if (!mesh.normals.empty ())
      p.getNormalVector3fMap () = mesh.normals[i];
    else
      p.normal_x = p.normal_y = p.normal_z = std::numeric_limits<float>::quiet_NaN ();
    const auto c = mesh.colors.empty () ? std::array<std::uint8_t, 3>{{128, 128, 128}} : mesh.colors[i];
    p.r = c[0];
    p.g = c[1];
    p.b = c[2];
  }
  return cloud;
}
} // namespace io
} // namespace spnerf
} // namespace pcl
