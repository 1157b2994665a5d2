/*
 * pcl_spnerf — the point types the library's PCL stages are compiled for.
 *
 * Each stage's impl/NAME.hpp defines one PCL_INSTANTIATE_<Class> macro; its .cpp expands it over
 * these lists with PCL's PCL_INSTANTIATE / PCL_INSTANTIATE_PRODUCT (pcl/impl/instantiate.hpp).
 * Other point types: define PCL_NO_PRECOMPILE (the headers then include the template bodies)
 * or include the impl/NAME.hpp of the stage and expand its macro yourself, e.g.
 * `PCL_INSTANTIATE_AffinityMerger (MyPoint)`. The list is documented in doc/tutorial.md
 * ("Point types").
 */
#pragma once

// (Token lists only: the file that expands them includes pcl/point_types.h.)

/** \brief Point types of AffinityMerger, LanguageFieldEstimator and SupervoxelGraphCut (the
  * latter with pcl::Normal as its normal type). */
#define PCL_SPNERF_POINT_TYPES \
  (pcl::PointXYZ) (pcl::PointXYZRGB) (pcl::PointXYZRGBA) (pcl::PointNormal) (pcl::PointXYZRGBNormal)

/** \brief Point types that carry their own normals: SupervoxelGraphCut<T, T> is instantiated
  * for these as well. */
#define PCL_SPNERF_POINT_NORMAL_TYPES (pcl::PointNormal) (pcl::PointXYZRGBNormal)
