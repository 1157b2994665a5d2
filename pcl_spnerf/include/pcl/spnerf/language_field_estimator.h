/*
 * pcl_spnerf — LanguageFieldEstimator: the PCL-style stage that trains a LanguageField
 * (SPNeRF §3.1-3.2) from posed images, a cloud and its superpoints.
 */
#pragma once

#include <pcl/PointIndices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/io/posed_image_set.h>
#include <pcl/spnerf/language/language_trainer.h>
#include <pcl/spnerf/language_field.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief Trains a LanguageField: a radiance field on the images and, beside it, the
  * scale-conditioned language field supervised by the FeatureExtractor's per-image features,
  * with the superpoint consistency and density losses of the paper's progressive schedule
  * (language::LanguageTrainerConfig holds every weight, δ, pair count and stage boundary).
  *
  * \code
  * pcl::spnerf::LanguageFieldEstimator<pcl::PointXYZRGBNormal> est;
  * est.setInputCloud (cloud);
  * est.setSuperpoints (superpoints);            // from SupervoxelGraphCut::segment
  * est.setPosedImages (scene.images);
  * est.setFeatureExtractor (extractor);
  * est.setProgressCallback ([] (const pcl::spnerf::language::LanguageTrainStats& s) { ...; return true; });
  * pcl::spnerf::LanguageField field;
  * est.compute (field);
  * \endcode
  */
template <typename PointT>
class LanguageFieldEstimator : public pcl::PCLBase<PointT>
{
public:
  using Ptr = std::shared_ptr<LanguageFieldEstimator<PointT>>;
  using ConstPtr = std::shared_ptr<const LanguageFieldEstimator<PointT>>;
  using ProgressCallback = std::function<bool (const language::LanguageTrainStats&)>;

  /** \brief Superpoints of the input cloud (indices into it). */
  void setSuperpoints (const std::vector<pcl::PointIndices>& sp) { superpoints_ = sp; }
  /** \brief The training views. */
  void setPosedImages (const PosedImageSet& images) { images_ = images; }
  /** \brief The supervision (pyramid, dense or simulated). */
  void setFeatureExtractor (FeatureExtractor::ConstPtr e) { extractor_ = std::move (e); }
  /** \brief The schedule and architectures (default: the paper's structure). */
  void setConfig (const language::LanguageTrainerConfig& c) { config_ = c; }
  const language::LanguageTrainerConfig& getConfig () const { return config_; }
  /** \brief Called after every step; returning false stops training early. */
  void setProgressCallback (ProgressCallback cb) { progress_ = std::move (cb); }
  /** \brief Checkpoint file: written every `every` steps (0 = never) and, when it exists at
    * compute(), resumed from. */
  void setCheckpoint (const std::string& path, int every) { checkpoint_ = path; checkpoint_every_ = every; }

  /** \brief Trains and returns the field. Throws InputError for missing or inconsistent inputs. */
  void compute (LanguageField& field);

  /** \brief World scales (metres) the consistency loss used; good query scales for AffinityMerger. */
  const std::vector<float>& getQueryScales () const { return query_scales_; }

protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;
  using pcl::PCLBase<PointT>::initCompute;
  using pcl::PCLBase<PointT>::deinitCompute;

  std::vector<pcl::PointIndices> superpoints_;
  PosedImageSet images_;
  FeatureExtractor::ConstPtr extractor_;
  language::LanguageTrainerConfig config_;
  ProgressCallback progress_;
  std::string checkpoint_;
  int checkpoint_every_ = 0;
  std::vector<float> query_scales_;
};

} // namespace spnerf
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl/spnerf/impl/language_field_estimator.hpp>
#endif
