/*
 * pcl_spnerf — a read cloud or mesh (PlyMesh) as a pcl::PointCloud.
 */
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/spnerf/io/ply.h>

namespace pcl
{
namespace spnerf
{
namespace io
{
/** \brief The vertices of mesh as a cloud the stages take: positions, normals (NaN when the
  * file has none: SupervoxelGraphCut then estimates them), colours (grey 128 when none). */
pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr
toPointCloud (const PlyMesh& mesh);
} // namespace io
} // namespace spnerf
} // namespace pcl
