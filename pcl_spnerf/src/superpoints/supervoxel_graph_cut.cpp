/*
 * pcl_spnerf — explicit instantiations of SupervoxelGraphCut for the common point types, so
 * that users and apps do not compile the template.
 */
#include <pcl/spnerf/supervoxel_graph_cut.h>
#include <pcl/spnerf/impl/supervoxel_graph_cut.hpp>

#include <pcl/point_types.h>

template class pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZ, pcl::Normal>;
template class pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZRGB, pcl::Normal>;
template class pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZRGBA, pcl::Normal>;
template class pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZRGBNormal, pcl::Normal>;
template class pcl::spnerf::SupervoxelGraphCut<pcl::PointNormal, pcl::Normal>;
template class pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZRGBNormal, pcl::PointXYZRGBNormal>;
template class pcl::spnerf::SupervoxelGraphCut<pcl::PointNormal, pcl::PointNormal>;
