#pragma once

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/language_field_estimator.h>

namespace pcl
{
namespace spnerf
{
template <typename PointT>
void
LanguageFieldEstimator<PointT>::compute (LanguageField& field)
{
  if (!initCompute ())
    throw InputError ("LanguageFieldEstimator", "no input cloud");
  if (images_.empty ())
    throw InputError ("LanguageFieldEstimator", "no posed images");
  if (!extractor_)
    throw InputError ("LanguageFieldEstimator", "no feature extractor");
  // The cloud points the estimator uses (indices honoured), and a superpoint label for each.
  const std::size_t n = input_->size ();
  std::vector<int> map (n, -1);
  std::vector<Eigen::Vector3f> pts;
  const auto& idx = *indices_;
  for (int i : idx) {
    const auto p = (*input_)[i].getVector3fMap ();
    if (!p.allFinite ())
      continue;
    map[i] = int (pts.size ());
    pts.push_back (p);
  }
  if (pts.empty ())
    throw InputError ("LanguageFieldEstimator", "the input cloud has no finite points");
  std::vector<int> labels (pts.size (), -1);
  for (std::size_t s = 0; s < superpoints_.size (); ++s)
    for (int i : superpoints_[s].indices) {
      if (i < 0 || std::size_t (i) >= n)
        throw InputError ("LanguageFieldEstimator", "superpoint " + std::to_string (s) + " has point index " +
                                                        std::to_string (i) + " outside the cloud");
      if (map[i] >= 0)
        labels[map[i]] = int (s);
    }
  language::LanguageTrainer trainer (images_, pts, labels, extractor_, config_);
  if (!checkpoint_.empty () && isRegularFile (checkpoint_))
    trainer.loadCheckpoint (checkpoint_);
  trainer.train ([&] (const language::LanguageTrainStats& st) {
    if (checkpoint_every_ > 0 && !checkpoint_.empty () && st.step % checkpoint_every_ == 0)
      trainer.saveCheckpoint (checkpoint_);
    return progress_ ? progress_ (st) : true;
  });
  query_scales_ = trainer.queryScales ();
  field = trainer.result ();
  deinitCompute ();
}

} // namespace spnerf
} // namespace pcl

/** \brief Instantiates LanguageFieldEstimator<T> (src/language/language_field_estimator.cpp
  * expands it over PCL_SPNERF_POINT_TYPES). */
#define PCL_INSTANTIATE_LanguageFieldEstimator(T) template class pcl::spnerf::LanguageFieldEstimator<T>;
