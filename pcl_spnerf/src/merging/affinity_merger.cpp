// Explicit instantiations of AffinityMerger for PCL_SPNERF_POINT_TYPES (common/instantiate.h).
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>
#include <pcl/spnerf/common/instantiate.h>
#include <pcl/spnerf/impl/affinity_merger.hpp>

PCL_INSTANTIATE (AffinityMerger, PCL_SPNERF_POINT_TYPES)
