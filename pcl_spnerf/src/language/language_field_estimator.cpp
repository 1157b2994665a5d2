// Explicit instantiations of LanguageFieldEstimator for PCL_SPNERF_POINT_TYPES (common/instantiate.h).
#include <pcl/impl/instantiate.hpp>
#include <pcl/spnerf/common/instantiate.h>
#include <pcl/spnerf/impl/language_field_estimator.hpp>

PCL_INSTANTIATE (LanguageFieldEstimator, PCL_SPNERF_POINT_TYPES)
