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

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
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
  * est.setCheckpoint ("train_checkpoint.bin", 200); // resumable
  * est.setProgressCallback ([] (const pcl::spnerf::language::LanguageTrainStats& s) { ...; return true; });
  * pcl::spnerf::LanguageField field;
  * est.compute (field);                           // est.getTrainingCurve (), getStageStats (), ...
  * \endcode
  *
  * Checkpoints: every `every` steps the whole training state is written to the checkpoint
  * file and, beside it, `<file>.json` = {"key", "step", "curve"}. The key (getCheckpointKey)
  * hashes the inputs (setInputIdentity, or by default the points, the superpoint labels and the
  * frames' files, intrinsics and poses), the extractor's identity and the configuration. At
  * compute() with setResume (true) (the default) an existing checkpoint is resumed only when
  * its side file's key matches; otherwise (other inputs or settings, no or a damaged side
  * file) it is not loaded and training restarts from step 0 (getCheckpointState () says which;
  * the stale file is overwritten at the next checkpoint). The files stay after compute();
  * removeCheckpoint () deletes them.
  */
template <typename PointT>
class LanguageFieldEstimator : public pcl::PCLBase<PointT>
{
public:
  using Ptr = std::shared_ptr<LanguageFieldEstimator<PointT>>;
  using ConstPtr = std::shared_ptr<const LanguageFieldEstimator<PointT>>;
  using ProgressCallback = std::function<bool (const language::LanguageTrainStats&)>;

  /** \brief One entry of the training curve: the means over the steps since the previous
    * entry. Entries are taken every max(1, steps / 200) steps and at the last step. */
  struct CurvePoint
  {
    std::int64_t step = 0;
    int stage = 0;
    double loss_rgb = 0, psnr = 0, loss_language = 0, loss_consistency = 0, loss_density = 0;
  };
  /** \brief A curve as JSON, [{"step", "stage", "loss_rgb", "psnr", "loss_language",
    * "loss_consistency", "loss_density"}, ...] (the checkpoint's side file and report.json).
    * loss_rgb is the photometric loss alone (before, it held the density loss of stage 3 too). */
  static nlohmann::json curveToJson (const std::vector<CurvePoint>& curve);
  /** \brief Steps and seconds of one schedule stage (1 RGB, 2 + language, 3 + consistency and
    * density) in the last compute() (a resumed run counts only its own steps). */
  struct StageStats
  {
    std::int64_t steps = 0;
    double seconds = 0;
  };
  enum class CheckpointState
  {
    None,      ///< no checkpoint file (or checkpoints off, or setResume (false))
    Resumed,   ///< resumed from it (getResumedFrom)
    Mismatched ///< a file of other inputs or settings (or without its side file): restarted from step 0
  };

  /** \brief Superpoints of the input cloud (indices into it). */
  void setSuperpoints (const std::vector<pcl::PointIndices>& sp) { superpoints_ = sp; }
  /** \brief The training views. */
  void setPosedImages (const io::PosedImageSet& images) { images_ = images; }
  /** \brief Views no loss sees: after training the radiance field's PSNR on them is
    * getHeldoutPsnr (). */
  void setHeldoutImages (const io::PosedImageSet& images) { heldout_ = images; }
  /** \brief The supervision (pyramid, dense or simulated). */
  void setFeatureExtractor (features::FeatureExtractor::ConstPtr e) { extractor_ = std::move (e); }
  /** \brief The schedule and architectures (default: the paper's structure). */
  void setConfig (const language::LanguageTrainerConfig& c) { config_ = c; }
  const language::LanguageTrainerConfig& getConfig () const { return config_; }
  /** \brief Called after every step; returning false stops training early. */
  void setProgressCallback (ProgressCallback cb) { progress_ = std::move (cb); }
  /** \brief Checkpoint file, written every `every` steps before the last (0 = never); see the
    * class comment for when an existing one is resumed. */
  void setCheckpoint (const std::string& path, int every)
  {
    checkpoint_ = path;
    checkpoint_every_ = every;
  }
  /** \brief Whether compute() resumes a matching checkpoint (default true). */
  void setResume (bool resume) { resume_ = resume; }
  /** \brief What identifies the inputs in the checkpoint key in place of the default content
    * description (a pipeline passes its file identities). */
  void setInputIdentity (const std::string& id) { input_identity_ = id; }

  /** \brief Trains and returns the field. Throws InputError for missing or inconsistent inputs. */
  void compute (LanguageField& field);

  /** \brief World scales (metres) the consistency loss used; good query scales for AffinityMerger. */
  const std::vector<float>& getQueryScales () const { return query_scales_; }
  /** \brief Hex key over the inputs, the extractor and the configuration (needs the inputs set). */
  std::string getCheckpointKey ();
  const std::vector<CurvePoint>& getTrainingCurve () const { return curve_; }
  /** \brief Indexed by stage − 1. */
  const std::array<StageStats, 3>& getStageStats () const { return stage_stats_; }
  CheckpointState getCheckpointState () const { return checkpoint_state_; }
  /** \brief The step compute() resumed from (0 when it started over). */
  std::int64_t getResumedFrom () const { return resumed_from_; }
  /** \brief Seconds spent on the features of every view (the trainer's construction). */
  double getFeatureSeconds () const { return feature_seconds_; }
  /** \brief PSNR (dB) of the radiance field on setHeldoutImages; NaN without them. */
  double getHeldoutPsnr () const { return heldout_psnr_; }
  /** \brief Deletes the checkpoint file and its side file. */
  void removeCheckpoint () const;

protected:
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;
  using pcl::PCLBase<PointT>::initCompute;
  using pcl::PCLBase<PointT>::deinitCompute;

  /** The points used (finite ones of indices_) and a superpoint label for each. */
  void trainingPoints (std::vector<Eigen::Vector3f>& pts, std::vector<int>& labels) const;

  std::vector<pcl::PointIndices> superpoints_;
  io::PosedImageSet images_;
  io::PosedImageSet heldout_;
  features::FeatureExtractor::ConstPtr extractor_;
  language::LanguageTrainerConfig config_;
  ProgressCallback progress_;
  std::string checkpoint_;
  int checkpoint_every_ = 0;
  bool resume_ = true;
  std::string input_identity_;
  std::vector<float> query_scales_;
  std::vector<CurvePoint> curve_;
  std::array<StageStats, 3> stage_stats_{};
  CheckpointState checkpoint_state_ = CheckpointState::None;
  std::int64_t resumed_from_ = 0;
  double feature_seconds_ = 0;
  double heldout_psnr_ = std::numeric_limits<double>::quiet_NaN ();
};

namespace language
{
/** \brief The default input description of LanguageFieldEstimator's checkpoint key: points,
  * superpoint labels, and per frame its files (path, size, time), intrinsics and pose. */
std::string
describeTrainingInputs (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& labels,
                        const io::PosedImageSet& images);
} // namespace language

} // namespace spnerf
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl/spnerf/impl/language_field_estimator.hpp>
#endif
