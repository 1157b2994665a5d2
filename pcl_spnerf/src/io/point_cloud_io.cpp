// readPointCloud: PLY through our reader, PCD through PCL's.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/ply.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <filesystem>

namespace pcl
{
namespace spnerf
{
namespace io
{
namespace
{
bool
hasField (const pcl::PCLPointCloud2& c, const std::string& name)
{
  return std::any_of (c.fields.begin (), c.fields.end (), [&] (const pcl::PCLPointField& f) { return f.name == name; });
}

PlyMesh
readPcd (const std::string& path)
{
  if (!isRegularFile (path))
    throw InputError (path, "cannot open file (missing or unreadable)");
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  if (reader.read (path, blob) < 0)
    throw InputError (path, "not a readable PCD file (bad header or truncated data)");
  if (!hasField (blob, "x") || !hasField (blob, "y") || !hasField (blob, "z"))
    throw InputError (path, "PCD file has no x/y/z fields");
  const std::size_t n = std::size_t (blob.width) * blob.height;
  if (n == 0)
    throw InputError (path, "PCD file holds no points");
  if (blob.data.size () < n * blob.point_step)
    throw InputError (path, "truncated PCD data");
  PlyMesh m;
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2 (blob, xyz);
  m.positions.reserve (n);
  for (const auto& p : xyz)
    m.positions.emplace_back (p.x, p.y, p.z);
  if (hasField (blob, "normal_x")) {
    pcl::PointCloud<pcl::Normal> nrm;
    pcl::fromPCLPointCloud2 (blob, nrm);
    for (const auto& p : nrm)
      m.normals.emplace_back (p.normal_x, p.normal_y, p.normal_z);
  }
  if (hasField (blob, "rgb") || hasField (blob, "rgba")) {
    pcl::PointCloud<pcl::PointXYZRGB> rgb;
    pcl::fromPCLPointCloud2 (blob, rgb);
    for (const auto& p : rgb)
      m.colors.push_back ({p.r, p.g, p.b});
  }
  if (hasField (blob, "label")) {
    pcl::PointCloud<pcl::Label> lab;
    pcl::fromPCLPointCloud2 (blob, lab);
    for (const auto& p : lab)
      m.labels.push_back (std::int32_t (p.label));
  }
  return m;
}
} // namespace

PlyMesh
readPointCloud (const std::string& path, const PlyReadOptions& options)
{
  std::string ext = std::filesystem::path (path).extension ().string ();
  std::transform (ext.begin (), ext.end (), ext.begin (), [] (unsigned char c) { return char (std::tolower (c)); });
  if (ext == ".ply")
    return readPly (path, options);
  if (ext == ".pcd")
    return readPcd (path);
  throw InputError (path, "unknown point cloud format '" + ext + "' (expected .ply or .pcd)");
}

} // namespace io
} // namespace spnerf
} // namespace pcl
