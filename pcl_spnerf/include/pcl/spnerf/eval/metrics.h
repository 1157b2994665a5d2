/*
 * pcl_spnerf — semantic segmentation metrics: pooled confusion matrix, per-class IoU and
 * accuracy, class means under the OpenNeRF and OpenScene protocols, split means.
 *
 * See doc/evaluation.md for how classes absent from the ground truth enter the means.
 */
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace eval
{
/** \brief Which original evaluation code the means reproduce.
  *
  * - OpenNeRF (`eval_semantics` of opennerf/opennerf): every class is computed, absent
  *   classes give Acc = 0/0 = NaN and the plain mean over all classes becomes NaN; a class
  *   absent from both ground truth and prediction makes the original script crash — here it
  *   is reported through Metrics::valid / Metrics::error instead. The original script takes
  *   only class ids: a point without a prediction ("no feature") counts as wrong here
  *   (ConfusionMatrix::withNoFeatureAsWrong).
  * - OpenScene (`util/metric.py` of pengsongyou/openscene): classes absent from the ground
  *   truth are skipped (NaN in the per-class lists) but the means still divide by the number
  *   of classes, so they contribute 0. "No feature" predictions are dropped from the matrix
  *   but still count in the accuracy denominator (number of GT points of the class).
  */
enum class Protocol
{
  OpenNeRF,
  OpenScene
};

/** \brief Parses "opennerf" / "openscene" (case-insensitive); throws InputError otherwise.
  * \param[in] name protocol name
  */
Protocol
parseProtocol (const std::string& name);

/** \brief Lower-case name of a protocol ("opennerf" / "openscene"). */
std::string
protocolName (Protocol protocol);

/** \brief Pooled confusion matrix: rows = ground truth, columns = prediction, int64 counts.
  *
  * Pool several scenes by calling add() once per scene. Ground-truth labels in the ignore
  * set are skipped whatever is predicted there. Predictions in the "no feature" set are not
  * entered in the matrix, but are counted per ground-truth class (noFeatureCount()) so that
  * the OpenScene accuracy denominator can include them.
  */
class ConfusionMatrix
{
public:
  /** \brief An all-zero matrix.
    * \param[in] num_classes number of classes (labels 0..num_classes-1), at least 1
    */
  explicit ConfusionMatrix (int num_classes);

  /** \brief Ground-truth labels that are skipped (e.g. -1, -2, 256 or 255). */
  void setIgnoreLabels (const std::vector<int>& labels) { ignore_ = labels; }

  /** \brief Prediction labels meaning "no feature" (OpenScene: 256); empty by default. */
  void setNoFeatureLabels (const std::vector<int>& labels) { no_feature_ = labels; }

  /** \brief Accumulates one scene.
    *
    * Throws InputError (naming source) when the sizes differ, or when a non-ignored ground
    * truth label or a prediction (other than a "no feature" label) is outside
    * 0..num_classes-1; the message gives the 1-based line (= index + 1) and the value. On
    * error the matrix is left unchanged.
    * \param[in] gt ground-truth labels
    * \param[in] pred predicted labels, same length
    * \param[in] source name used in error messages (e.g. "a.txt / b.txt")
    */
  void add (const std::vector<int>& gt, const std::vector<int>& pred, const std::string& source = "labels");

  /** \brief Pools another matrix (another scene) into this one: counts, "no feature" counts
    * and ignored points are added. Throws InputError (naming source) when the class counts
    * differ; the matrix is then unchanged.
    * \param[in] other the matrix to add
    * \param[in] source name used in error messages
    */
  void merge (const ConfusionMatrix& other, const std::string& source = "confusion matrix");
  /** \brief A matrix from its counts, as counts(), noFeatureCount() and ignoredCount() give
    * them (a stored report). Throws InputError (naming source) for sizes that do not match
    * num_classes or negative counts.
    */
  static ConfusionMatrix fromCounts (int num_classes, const std::vector<std::int64_t>& counts,
                                     const std::vector<std::int64_t>& no_feature, std::int64_t ignored,
                                     const std::string& source = "confusion matrix");
  /** \brief Number of classes. */
  int numClasses () const { return n_; }

  /** \brief Count of points with ground truth gt predicted as pred. */
  std::int64_t at (int gt, int pred) const { return counts_[static_cast<std::size_t> (gt) * n_ + pred]; }

  /** \brief Row sum: ground-truth points of class c inside the matrix. */
  std::int64_t rowSum (int c) const;

  /** \brief Column sum: points predicted as class c. */
  std::int64_t colSum (int c) const;

  /** \brief Ground-truth points of class c predicted as "no feature". */
  std::int64_t noFeatureCount (int c) const { return no_feature_count_[c]; }

  /** \brief All ground-truth points of class c: rowSum + noFeatureCount. */
  std::int64_t gtCount (int c) const { return rowSum (c) + noFeatureCount (c); }

  /** \brief Ground-truth points skipped because of the ignore set. */
  std::int64_t ignoredCount () const { return ignored_; }

  /** \brief Row-major counts (num_classes x num_classes). */
  const std::vector<std::int64_t>& counts () const { return counts_; }

  /** \brief The matrix with every "no feature" prediction counted as wrong, as the OpenNeRF
    * protocol scores a point without a prediction: one for ground-truth class c becomes a
    * prediction of class (c + 1) mod C (a false negative of c, a false positive of another
    * class; with C = 1 it cannot be wrong and counts as class 0). The no-feature counts are
    * then 0. computeMetrics applies it under Protocol::OpenNeRF. */
  ConfusionMatrix withNoFeatureAsWrong () const;

private:
  int n_;
  std::vector<std::int64_t> counts_;
  std::vector<std::int64_t> no_feature_count_;
  std::int64_t ignored_ = 0;
  std::vector<int> ignore_;
  std::vector<int> no_feature_;
};

/** \brief A named group of classes (e.g. Replica's head / common / tail). */
struct ClassSplit
{
  /** \brief Split name (e.g. "head"). */
  std::string name;
  /** \brief Class ids of the split. */
  std::vector<int> classes;
};

/** \brief Means over one split. */
struct SplitMeans
{
  /** \brief Split name. */
  std::string name;
  /** \brief Mean IoU over the split's classes (same rule as the full mean). */
  double miou;
  /** \brief Mean accuracy over the split's classes. */
  double macc;
};

/** \brief Everything computed from a confusion matrix under one protocol. */
struct Metrics
{
  Protocol protocol = Protocol::OpenNeRF;
  /** \brief False when the protocol's original code fails on this input (OpenNeRF: a class
    * absent from both ground truth and prediction); then miou / macc are NaN. */
  bool valid = true;
  /** \brief Why valid is false (empty otherwise). */
  std::string error;
  /** \brief Per-class IoU; NaN where undefined (OpenNeRF) or skipped (OpenScene). */
  std::vector<double> iou;
  /** \brief Per-class accuracy (recall); NaN where undefined or skipped. */
  std::vector<double> acc;
  /** \brief Ground-truth points per class (including "no feature" predictions). */
  std::vector<std::int64_t> gt_count;
  /** \brief Mean IoU over all classes (protocol rule; NaN when undefined). */
  double miou = 0.0;
  /** \brief Mean accuracy over all classes (protocol rule; NaN when undefined). */
  double macc = 0.0;
  /** \brief Classes with no ground-truth point. */
  std::vector<int> absent_from_gt;
  /** \brief Classes with neither a ground-truth point nor a prediction. */
  std::vector<int> absent_everywhere;
  /** \brief Means per split, in the order the splits were given. */
  std::vector<SplitMeans> splits;
};

/** \brief Computes per-class IoU = TP/(TP+FP+FN), Acc = TP/(TP+FN) and their means over all
  * classes, following the protocol (see Protocol and doc/evaluation.md), including how "no
  * feature" predictions count: OpenNeRF as wrong (withNoFeatureAsWrong), OpenScene dropped from
  * the matrix and kept in the accuracy denominator. This is the one place that decides it: a
  * pipeline run stores the matrix with its points without a prediction as "no feature"
  * (label −1), so any protocol can be applied to it later (pcl_spnerf_batch report).
  * \param[in] cm pooled confusion matrix
  * \param[in] protocol which original code to reproduce
  * \param[in] splits optional class groups for split means (same rule as the full mean,
  *            over the classes of the split)
  */
Metrics
computeMetrics (const ConfusionMatrix& cm, Protocol protocol, const std::vector<ClassSplit>& splits = {});

/** \brief Mean with numpy's summation order (pairwise, 8 partial sums per block), so that
  * results agree bit-for-bit with numpy.mean for the sizes used here. NaN propagates.
  * \param[in] values the values
  */
double
numpyMean (const std::vector<double>& values);

} // namespace eval
} // namespace spnerf
} // namespace pcl
