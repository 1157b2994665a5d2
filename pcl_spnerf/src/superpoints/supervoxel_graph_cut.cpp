/*
 * pcl_spnerf — explicit instantiations of SupervoxelGraphCut, so that users and apps do not
 * compile the template: <T, pcl::Normal> for PCL_SPNERF_POINT_TYPES and <T, T> for
 * PCL_SPNERF_POINT_NORMAL_TYPES (common/instantiate.h).
 */
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>
#include <pcl/spnerf/common/instantiate.h>
#include <pcl/spnerf/impl/supervoxel_graph_cut.hpp>

#include <boost/preprocessor/seq/for_each.hpp>

PCL_INSTANTIATE_PRODUCT (SupervoxelGraphCut, (PCL_SPNERF_POINT_TYPES) ((pcl::Normal)))
#define PCL_SPNERF_INSTANTIATE_OWN_NORMALS(r, data, T) PCL_INSTANTIATE_SupervoxelGraphCut (T, T)
BOOST_PP_SEQ_FOR_EACH (PCL_SPNERF_INSTANTIATE_OWN_NORMALS, _, PCL_SPNERF_POINT_NORMAL_TYPES)
