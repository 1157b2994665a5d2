#include <pcl/spnerf/field/losses.h>
#include <pcl/spnerf/language/consistency_loss.h>

#include <algorithm>
#include <map>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace language
{
SuperpointPairSampler::SuperpointPairSampler (const std::vector<int>& labels)
{
  std::map<int, std::vector<int>> groups;
  for (std::size_t i = 0; i < labels.size (); ++i)
    if (labels[i] >= 0)
      groups[labels[i]].push_back (int (i));
  for (const auto& kv : groups) {
    if (kv.second.size () < 2)
      continue;
    const int start = int (members_.size ());
    members_.insert (members_.end (), kv.second.begin (), kv.second.end ());
    for (int p : kv.second) {
      eligible_.push_back (p);
      start_.push_back (start);
      count_.push_back (int (kv.second.size ()));
    }
  }
}

void
SuperpointPairSampler::sample (std::size_t n, std::mt19937_64& rng, std::vector<int>& first,
                               std::vector<int>& second) const
{
  if (eligible_.empty ())
    return;
  for (std::size_t k = 0; k < n; ++k) {
    // Plain modulo of 64-bit draws: bias < 2^-40 for our sizes, and portable across libraries.
    const std::size_t e = std::size_t (rng () % eligible_.size ());
    const int c = count_[e];
    const int self = int (std::find (members_.begin () + start_[e], members_.begin () + start_[e] + c, eligible_[e]) -
                          (members_.begin () + start_[e]));
    int o = int (rng () % std::uint64_t (c - 1));
    if (o >= self)
      ++o;
    first.push_back (eligible_[e]);
    second.push_back (members_[std::size_t (start_[e] + o)]);
  }
}

template <typename Scalar>
void
normalizeColumns (const field::MatX<Scalar>& x, field::MatX<Scalar>& y, field::VecX<Scalar>& norms)
{
  norms = x.colwise ().norm ().transpose ();
  y.resize (x.rows (), x.cols ());
  for (Eigen::Index c = 0; c < x.cols (); ++c) {
    norms[c] = std::max (norms[c], Scalar (1e-12));
    y.col (c) = x.col (c) / norms[c];
  }
}

template <typename Scalar>
void
normalizeColumnsBackward (const field::MatX<Scalar>& y, const field::VecX<Scalar>& norms, const field::MatX<Scalar>& g,
                          field::MatX<Scalar>& dx)
{
  dx.resize (y.rows (), y.cols ());
  for (Eigen::Index c = 0; c < y.cols (); ++c)
    dx.col (c) = (g.col (c) - y.col (c) * y.col (c).dot (g.col (c))) / norms[c];
}

template <typename Scalar>
Scalar
consistencyLoss (field::LanguageNetwork<Scalar>& net, const field::Mat3X<Scalar>& xi, const field::Mat3X<Scalar>& xj,
                 const std::vector<Scalar>& scales, Scalar delta, Scalar weight, bool backward, bool centered)
{
  const Eigen::Index P = xi.cols ();
  if (xj.cols () != P)
    throw std::invalid_argument ("consistencyLoss: xi and xj must hold the same number of points");
  const Eigen::Index S = Eigen::Index (scales.size ());
  if (P == 0 || S == 0)
    return Scalar (0);
  // Stack the S scales: column k*P + p is pair p at scale k, first and second halves for i and j.
  field::Mat3X<Scalar> x (3, 2 * P * S);
  field::VecX<Scalar> s (2 * P * S);
  for (Eigen::Index k = 0; k < S; ++k) {
    x.middleCols (k * P, P) = xi;
    x.middleCols (S * P + k * P, P) = xj;
    s.segment (k * P, P).setConstant (scales[std::size_t (k)]);
    s.segment (S * P + k * P, P).setConstant (scales[std::size_t (k)]);
  }
  field::LanguageNetworkContext<Scalar> ctx;
  field::MatX<Scalar> raw, f;
  field::VecX<Scalar> norms;
  net.forward (x, s, raw, backward ? &ctx : nullptr);
  // The columns of scale k: [kP, kP + P) (first points) and [SP + kP, SP + kP + P) (second).
  const auto forScale = [P, S] (Eigen::Index k, field::MatX<Scalar>& m, auto&& fn) {
    fn (m.middleCols (k * P, P), m.middleCols (S * P + k * P, P));
  };
  if (centered)
    for (Eigen::Index k = 0; k < S; ++k)
      forScale (k, raw, [P] (auto a, auto b) {
        const field::VecX<Scalar> mu = (a.rowwise ().sum () + b.rowwise ().sum ()) / Scalar (2 * P);
        a.colwise () -= mu;
        b.colwise () -= mu;
      });
  normalizeColumns (raw, f, norms);
  field::MatX<Scalar> gi, gj;
  // pairHuberLoss averages over its P*S columns: (1/P)(1/S) Σ Σ, exactly eq. 4.
  const Scalar L = field::pairHuberLoss<Scalar> (f.leftCols (P * S), f.rightCols (P * S), delta, gi, gj);
  if (backward) {
    field::MatX<Scalar> g (f.rows (), f.cols ());
    g.leftCols (P * S) = weight * gi;
    g.rightCols (P * S) = weight * gj;
    field::MatX<Scalar> draw;
    normalizeColumnsBackward (f, norms, g, draw);
    if (centered)
      for (Eigen::Index k = 0; k < S; ++k)
        forScale (k, draw, [P] (auto a, auto b) {
          const field::VecX<Scalar> m = (a.rowwise ().sum () + b.rowwise ().sum ()) / Scalar (2 * P);
          a.colwise () -= m;
          b.colwise () -= m;
        });
    net.backward (ctx, draw);
  }
  return L;
}

template float
consistencyLoss<float> (field::LanguageNetwork<float>&, const field::Mat3X<float>&, const field::Mat3X<float>&,
                        const std::vector<float>&, float, float, bool, bool);
template double
consistencyLoss<double> (field::LanguageNetwork<double>&, const field::Mat3X<double>&, const field::Mat3X<double>&,
                         const std::vector<double>&, double, double, bool, bool);
template void
normalizeColumns<float> (const field::MatX<float>&, field::MatX<float>&, field::VecX<float>&);
template void
normalizeColumns<double> (const field::MatX<double>&, field::MatX<double>&, field::VecX<double>&);
template void
normalizeColumnsBackward<float> (const field::MatX<float>&, const field::VecX<float>&, const field::MatX<float>&,
                                 field::MatX<float>&);
template void
normalizeColumnsBackward<double> (const field::MatX<double>&, const field::VecX<double>&, const field::MatX<double>&,
                                  field::MatX<double>&);

} // namespace language
} // namespace spnerf
} // namespace pcl
