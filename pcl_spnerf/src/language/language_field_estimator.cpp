// Explicit instantiations of LanguageFieldEstimator for the common point types.
#include <pcl/point_types.h>
#include <pcl/spnerf/impl/language_field_estimator.hpp>

template class pcl::spnerf::LanguageFieldEstimator<pcl::PointXYZ>;
template class pcl::spnerf::LanguageFieldEstimator<pcl::PointXYZRGB>;
template class pcl::spnerf::LanguageFieldEstimator<pcl::PointNormal>;
template class pcl::spnerf::LanguageFieldEstimator<pcl::PointXYZRGBNormal>;
