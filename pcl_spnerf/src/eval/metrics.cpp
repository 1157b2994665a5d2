/*
 * pcl_spnerf — semantic segmentation metrics (see pcl/spnerf/eval/metrics.h).
 */
#include <pcl/spnerf/eval/metrics.h>

#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace eval
{
namespace
{
const double kNaN = std::numeric_limits<double>::quiet_NaN ();

bool
contains (const std::vector<int>& set, int v)
{
  return std::find (set.begin (), set.end (), v) != set.end ();
}

/** numpy's pairwise_sum (loops_utils.h): blocks of <= 128 with 8 partial sums. */
double
pairwiseSum (const double* a, std::size_t n)
{
  if (n < 8) {
    double res = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      res += a[i];
    return res;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j)
      r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8)
      for (int j = 0; j < 8; ++j)
        r[j] += a[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i)
      res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return pairwiseSum (a, n2) + pairwiseSum (a + n2, n - n2);
}

std::string
listToString (const std::vector<int>& v)
{
  std::ostringstream os;
  for (std::size_t i = 0; i < v.size (); ++i)
    os << (i ? " " : "") << v[i];
  return os.str ();
}
} // namespace

Protocol
parseProtocol (const std::string& name)
{
  std::string s = name;
  std::transform (s.begin (), s.end (), s.begin (),
                  [] (unsigned char c) { return static_cast<char> (std::tolower (c)); });
  if (s == "opennerf")
    return Protocol::OpenNeRF;
  if (s == "openscene")
    return Protocol::OpenScene;
  throw InputError ("--protocol", "unknown protocol '" + name + "' (use opennerf or openscene)");
}

std::string
protocolName (Protocol protocol)
{
  return protocol == Protocol::OpenNeRF ? "opennerf" : "openscene";
}

double
numpyMean (const std::vector<double>& values)
{
  if (values.empty ())
    return kNaN;
  return pairwiseSum (values.data (), values.size ()) / static_cast<double> (values.size ());
}

ConfusionMatrix::ConfusionMatrix (int num_classes) : n_ (num_classes)
{
  require (num_classes >= 1, "--num-classes", "must be at least 1, got " + std::to_string (num_classes));
  counts_.assign (static_cast<std::size_t> (n_) * n_, 0);
  no_feature_count_.assign (n_, 0);
}

void
ConfusionMatrix::add (const std::vector<int>& gt, const std::vector<int>& pred, const std::string& source)
{
  if (gt.size () != pred.size ())
    throw InputError (source, "ground truth has " + std::to_string (gt.size ()) + " labels but prediction has " +
                                  std::to_string (pred.size ()));
  // Validate first so that a failed add leaves the matrix unchanged.
  for (std::size_t i = 0; i < gt.size (); ++i) {
    if (contains (ignore_, gt[i]))
      continue;
    if (gt[i] < 0 || gt[i] >= n_)
      throw InputError (source, "line " + std::to_string (i + 1) + ": ground-truth label " + std::to_string (gt[i]) +
                                    " out of range 0.." + std::to_string (n_ - 1) + " and not ignored");
    if (contains (no_feature_, pred[i]))
      continue;
    if (pred[i] < 0 || pred[i] >= n_)
      throw InputError (source, "line " + std::to_string (i + 1) + ": predicted label " + std::to_string (pred[i]) +
                                    " out of range 0.." + std::to_string (n_ - 1));
  }
  for (std::size_t i = 0; i < gt.size (); ++i) {
    if (contains (ignore_, gt[i])) {
      ++ignored_;
      continue;
    }
    if (contains (no_feature_, pred[i])) {
      ++no_feature_count_[gt[i]];
      continue;
    }
    ++counts_[static_cast<std::size_t> (gt[i]) * n_ + pred[i]];
  }
}

void
ConfusionMatrix::merge (const ConfusionMatrix& other, const std::string& source)
{
  require (other.n_ == n_, source, "has " + std::to_string (other.n_) + " classes, expected " + std::to_string (n_));
  for (std::size_t k = 0; k < counts_.size (); ++k)
    counts_[k] += other.counts_[k];
  for (int c = 0; c < n_; ++c)
    no_feature_count_[c] += other.no_feature_count_[c];
  ignored_ += other.ignored_;
}

ConfusionMatrix
ConfusionMatrix::fromCounts (int num_classes, const std::vector<std::int64_t>& counts,
                             const std::vector<std::int64_t>& no_feature, std::int64_t ignored,
                             const std::string& source)
{
  require (num_classes >= 1, source, "needs at least 1 class");
  ConfusionMatrix cm (num_classes);
  require (counts.size () == cm.counts_.size (), source,
           "has " + std::to_string (counts.size ()) + " counts for " + std::to_string (num_classes) +
               " classes (expected " + std::to_string (cm.counts_.size ()) + ")");
  require (no_feature.size () == std::size_t (num_classes), source,
           "has " + std::to_string (no_feature.size ()) + " no-feature counts for " + std::to_string (num_classes) +
               " classes");
  for (std::int64_t v : counts)
    require (v >= 0, source, "negative count " + std::to_string (v));
  for (std::int64_t v : no_feature)
    require (v >= 0, source, "negative no-feature count " + std::to_string (v));
  require (ignored >= 0, source, "negative ignored count");
  cm.counts_ = counts;
  cm.no_feature_count_ = no_feature;
  cm.ignored_ = ignored;
  return cm;
}

ConfusionMatrix
ConfusionMatrix::withNoFeatureAsWrong () const
{
  ConfusionMatrix m = *this;
  for (int c = 0; c < n_; ++c) {
    m.counts_[static_cast<std::size_t> (c) * n_ + (c + 1) % n_] += no_feature_count_[c];
    m.no_feature_count_[c] = 0;
  }
  return m;
}

std::int64_t
ConfusionMatrix::rowSum (int c) const
{
  std::int64_t s = 0;
  for (int j = 0; j < n_; ++j)
    s += at (c, j);
  return s;
}

std::int64_t
ConfusionMatrix::colSum (int c) const
{
  std::int64_t s = 0;
  for (int i = 0; i < n_; ++i)
    s += at (i, c);
  return s;
}

Metrics
computeMetrics (const ConfusionMatrix& counted, Protocol protocol, const std::vector<ClassSplit>& splits)
{
  // OpenNeRF scores a point without a prediction as wrong; OpenScene keeps it apart.
  const ConfusionMatrix cm = protocol == Protocol::OpenNeRF ? counted.withNoFeatureAsWrong () : counted;
  const int n = cm.numClasses ();
  Metrics m;
  m.protocol = protocol;
  m.iou.assign (n, kNaN);
  m.acc.assign (n, kNaN);
  m.gt_count.assign (n, 0);
  for (const auto& s : splits)
    for (int c : s.classes)
      require (c >= 0 && c < n, "split '" + s.name + "'",
               "class " + std::to_string (c) + " out of range 0.." + std::to_string (n - 1));

  for (int c = 0; c < n; ++c) {
    const std::int64_t tp = cm.at (c, c);
    const std::int64_t fn = cm.rowSum (c) - tp;
    const std::int64_t fp = cm.colSum (c) - tp;
    m.gt_count[c] = cm.gtCount (c);
    if (m.gt_count[c] == 0)
      m.absent_from_gt.push_back (c);
    if (m.gt_count[c] == 0 && fp == 0)
      m.absent_everywhere.push_back (c);
    if (protocol == Protocol::OpenNeRF) {
      // get_iou: IoU = tp / (tp + fp + fn), Acc = tp / (tp + fn); 0/0 -> NaN.
      const std::int64_t denom = tp + fp + fn;
      if (denom > 0)
        m.iou[c] = static_cast<double> (tp) / static_cast<double> (denom);
      if (tp + fn > 0)
        m.acc[c] = static_cast<double> (tp) / static_cast<double> (tp + fn);
    }
    else {
      // OpenScene: classes absent from the GT are skipped; Acc divides by all GT points of
      // the class, "no feature" predictions included.
      if (m.gt_count[c] == 0)
        continue;
      m.iou[c] = static_cast<double> (tp) / static_cast<double> (tp + fp + fn);
      m.acc[c] = static_cast<double> (tp) / static_cast<double> (m.gt_count[c]);
    }
  }

  auto means = [&] (const std::vector<int>& classes, double& miou, double& macc) {
    const double k = static_cast<double> (classes.size ());
    if (protocol == Protocol::OpenNeRF) {
      std::vector<double> iou, acc;
      for (int c : classes) {
        iou.push_back (m.iou[c]);
        acc.push_back (m.acc[c]);
      }
      miou = numpyMean (iou);
      macc = numpyMean (acc);
    }
    else {
      // OpenScene accumulates value / N_CLASSES class by class, skipping absent classes.
      miou = 0.0;
      macc = 0.0;
      for (int c : classes) {
        if (std::isnan (m.iou[c]))
          continue;
        miou += m.iou[c] / k;
        macc += m.acc[c] / k;
      }
      if (classes.empty ())
        miou = macc = kNaN;
    }
  };

  std::vector<int> all (n);
  for (int c = 0; c < n; ++c)
    all[c] = c;
  means (all, m.miou, m.macc);
  for (const auto& s : splits) {
    SplitMeans sm{s.name, 0.0, 0.0};
    means (s.classes, sm.miou, sm.macc);
    m.splits.push_back (sm);
  }

  if (protocol == Protocol::OpenNeRF && !m.absent_everywhere.empty ()) {
    m.valid = false;
    m.error = "classes " + listToString (m.absent_everywhere) +
              " are absent from both ground truth and prediction: IoU is 0/0 and the "
              "original OpenNeRF evaluation stops with an error here (TypeError); mIoU and "
              "mAcc are undefined (use the openscene protocol)";
    m.miou = m.macc = kNaN;
    for (auto& s : m.splits)
      s.miou = s.macc = kNaN;
  }
  return m;
}

} // namespace eval
} // namespace spnerf
} // namespace pcl
