/*
 * pcl_spnerf — the one conversion of a read mesh / cloud (io::PlyMesh) to pcl::PointCloud.
 */
#pragma once

#include <pcl/spnerf/io/ply.h>

#include <pcl/Vertices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace io
{
/** \brief A PlyMesh as a pcl::PointCloud<PointT>, one point per vertex: x y z when PointT has
  * them; the mesh's normals when PointT has normals (NaN when the mesh has none, so that
  * SupervoxelGraphCut estimates them); its colours when PointT has colour (grey 128 when the
  * mesh has none). Other fields keep PointT's defaults.
  * \param[in] mesh vertices (and optional normals / colours) as read by readPointCloud / readPly */
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr
toPointCloud (const PlyMesh& mesh)
{
  typename pcl::PointCloud<PointT>::Ptr cloud (new pcl::PointCloud<PointT>);
  const std::size_t n = mesh.size ();
  cloud->resize (n);
  const bool has_normals = mesh.normals.size () == n && n > 0;
  const bool has_colors = mesh.colors.size () == n && n > 0;
  for (std::size_t i = 0; i < n; ++i) {
    PointT& p = (*cloud)[i];
    if constexpr (pcl::traits::has_xyz_v<PointT>)
      p.getVector3fMap () = mesh.positions[i];
    if constexpr (pcl::traits::has_normal_v<PointT>) {
      if (has_normals)
        p.getNormalVector3fMap () = mesh.normals[i];
      else
        p.normal_x = p.normal_y = p.normal_z = std::numeric_limits<float>::quiet_NaN ();
    }
    if constexpr (pcl::traits::has_color_v<PointT>) {
      const std::array<std::uint8_t, 3> c = has_colors ? mesh.colors[i] : std::array<std::uint8_t, 3>{{128, 128, 128}};
      p.r = c[0];
      p.g = c[1];
      p.b = c[2];
    }
  }
  return cloud;
}

/** \brief The mesh's triangles as pcl::Vertices (e.g. for SupervoxelGraphCut::setPolygons);
  * empty when the mesh has no faces. */
inline std::vector<pcl::Vertices>
toPolygons (const PlyMesh& mesh)
{
  std::vector<pcl::Vertices> polys (mesh.triangles.size ());
  for (std::size_t f = 0; f < polys.size (); ++f)
    polys[f].vertices.assign (mesh.triangles[f].begin (), mesh.triangles[f].end ());
  return polys;
}

} // namespace io
} // namespace spnerf
} // namespace pcl
