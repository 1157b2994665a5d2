#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/language/ray_sampler.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl
{
namespace spnerf
{
namespace language
{
namespace
{
double
uniform (std::mt19937_64& rng)
{
  return double (rng () >> 11) * (1.0 / 9007199254740992.0); // [0, 1), 53 bits
}
} // namespace

std::vector<int>
sphericalKMeans (const Eigen::MatrixXf& X_in, int k, int iterations, std::uint64_t seed)
{
  const Eigen::Index n = X_in.rows ();
  std::vector<int> assign (std::size_t (n), 0);
  if (n == 0 || k <= 1)
    return assign;
  k = int (std::min<Eigen::Index> (k, n));
  Eigen::MatrixXf X = X_in;
  for (Eigen::Index i = 0; i < n; ++i) {
    const float nr = X.row (i).norm ();
    if (nr > 0.f)
      X.row (i) /= nr;
  }
  // k-means++ on the cosine distance 1 - cos.
  std::mt19937_64 rng (seed ^ 0xA5A5A5A5DEADBEEFull);
  Eigen::MatrixXf Cm (k, X.cols ());
  Cm.row (0) = X.row (Eigen::Index (rng () % std::uint64_t (n)));
  Eigen::VectorXd d2 = Eigen::VectorXd::Constant (n, std::numeric_limits<double>::infinity ());
  for (int c = 1; c < k; ++c) {
    const Eigen::VectorXf sim = X * Cm.row (c - 1).transpose ();
    double total = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      d2[i] = std::min (d2[i], std::max (0.0, 1.0 - double (sim[i])));
      total += d2[i] * d2[i];
    }
    Eigen::Index pick = Eigen::Index (rng () % std::uint64_t (n));
    if (total > 0) {
      double r = uniform (rng) * total;
      for (Eigen::Index i = 0; i < n; ++i) {
        r -= d2[i] * d2[i];
        if (r <= 0) {
          pick = i;
          break;
        }
      }
    }
    Cm.row (c) = X.row (pick);
  }
  for (int it = 0; it < iterations; ++it) {
    const Eigen::MatrixXf sim = X * Cm.transpose (); // n x k
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best;
      sim.row (i).maxCoeff (&best);
      changed |= assign[std::size_t (i)] != int (best) || it == 0;
      assign[std::size_t (i)] = int (best);
    }
    if (!changed)
      break;
    Eigen::MatrixXf sum = Eigen::MatrixXf::Zero (k, X.cols ());
    for (Eigen::Index i = 0; i < n; ++i)
      sum.row (assign[std::size_t (i)]) += X.row (i);
    for (int c = 0; c < k; ++c) {
      const float nr = sum.row (c).norm ();
      if (nr > 0.f) // an emptied cluster keeps its centre
        Cm.row (c) = sum.row (c) / nr;
    }
  }
  return assign;
}

BalancedPixelSampler::BalancedPixelSampler (const io::PosedImageSet& images,
                                            const std::vector<features::ImageFeatures::ConstPtr>& features,
                                            const BalancedSamplingParams& params)
{
  const char* who = "balanced ray sampling";
  require (params.stride >= 1 && params.clusters >= 1 && params.iterations >= 0 && params.power >= 0.f &&
               std::isfinite (params.power),
           who, "stride and clusters must be >= 1, iterations and power >= 0");
  require (features.size () == images.size (), who, "one feature entry per view is needed");
  int D = 0;
  for (const auto& f : features)
    if (f)
      D = f->dim ();
  require (D > 0, who, "no view has features");
  std::vector<float> rows;
  for (std::size_t i = 0; i < images.size (); ++i) {
    if (!features[i])
      continue;
    const io::PinholeCamera& cam = images.frame (i).camera;
    const int S = params.stride;
    for (int y0 = 0; y0 < cam.height; y0 += S)
      for (int x0 = 0; x0 < cam.width; x0 += S) {
        const int w = std::min (S, cam.width - x0), h = std::min (S, cam.height - y0);
        cell_view_.push_back (i);
        cell_u0_.push_back (float (x0));
        cell_v0_.push_back (float (y0));
        cell_w_.push_back (float (w));
        cell_h_.push_back (float (h));
        const std::size_t at = rows.size ();
        rows.resize (at + std::size_t (D));
        features[i]->lookup (float (x0) + 0.5f * float (w - 1), float (y0) + 0.5f * float (h - 1), 0.f,
                             rows.data () + at);
      }
  }
  const Eigen::Index n = Eigen::Index (cell_view_.size ());
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> X (rows.data (), n, D);
  cluster_ = sphericalKMeans (X, params.clusters, params.iterations, params.seed);
  const int k = cluster_.empty () ? 0 : *std::max_element (cluster_.begin (), cluster_.end ()) + 1;
  shares_.assign (std::size_t (k), 0.0);
  // A cell's weight counts its pixels, so that power 0 is uniform over the pixels.
  double px_total = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    px_total += double (cell_w_[std::size_t (i)]) * cell_h_[std::size_t (i)];
  for (Eigen::Index i = 0; i < n; ++i)
    shares_[std::size_t (cluster_[std::size_t (i)])] +=
        double (cell_w_[std::size_t (i)]) * cell_h_[std::size_t (i)] / px_total;
  cdf_.resize (std::size_t (n));
  double acc = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::size_t c = std::size_t (cluster_[std::size_t (i)]);
    acc += double (cell_w_[std::size_t (i)]) * cell_h_[std::size_t (i)] * std::pow (shares_[c], -double (params.power));
    cdf_[std::size_t (i)] = acc;
  }
}

double
BalancedPixelSampler::cellProbability (std::size_t i) const
{
  return (cdf_[i] - (i ? cdf_[i - 1] : 0.0)) / cdf_.back ();
}

BalancedPixelSampler::Pixel
BalancedPixelSampler::sample (std::mt19937_64& rng) const
{
  const double r = uniform (rng) * cdf_.back ();
  const std::size_t i =
      std::min (cdf_.size () - 1, std::size_t (std::upper_bound (cdf_.begin (), cdf_.end (), r) - cdf_.begin ()));
  Pixel p;
  p.view = cell_view_[i];
  p.u = cell_u0_[i] + float (uniform (rng)) * cell_w_[i] - 0.5f;
  p.v = cell_v0_[i] + float (uniform (rng)) * cell_h_[i] - 0.5f;
  return p;
}

} // namespace language
} // namespace spnerf
} // namespace pcl
