// Explicit instantiations of AffinityMerger for the common point types.
#include <pcl/point_types.h>
#include <pcl/spnerf/impl/affinity_merger.hpp>

template class pcl::spnerf::AffinityMerger<pcl::PointXYZ>;
template class pcl::spnerf::AffinityMerger<pcl::PointXYZRGB>;
template class pcl::spnerf::AffinityMerger<pcl::PointNormal>;
template class pcl::spnerf::AffinityMerger<pcl::PointXYZRGBNormal>;
