/*
 * pcl_spnerf — losses and their gradients.
 */
#include <pcl/spnerf/field/losses.h>
#include <pcl/spnerf/common/error.h>

#include <cmath>
#include <limits>

namespace pcl
{
namespace spnerf
{
namespace field
{
template <typename Scalar>
Scalar
mseLoss (const MatX<Scalar>& pred, const MatX<Scalar>& target, MatX<Scalar>& grad)
{
  require (pred.rows () == target.rows () && pred.cols () == target.cols (), "mse loss", "shape mismatch");
  const Scalar m = Scalar (std::max<Eigen::Index> (1, pred.size ()));
  grad = (pred - target) * (Scalar (2) / m);
  return (pred - target).squaredNorm () / m;
}

template <typename Scalar>
Scalar
huberLoss (const MatX<Scalar>& pred, const MatX<Scalar>& target, Scalar delta, MatX<Scalar>& grad)
{
  require (pred.rows () == target.rows () && pred.cols () == target.cols (), "huber loss", "shape mismatch");
  require (delta > Scalar (0), "huber loss", "delta must be positive");
  const Scalar m = Scalar (std::max<Eigen::Index> (1, pred.size ()));
  grad.resize (pred.rows (), pred.cols ());
  Scalar L = 0;
  for (Eigen::Index e = 0; e < pred.size (); ++e) {
    const Scalar d = pred (e) - target (e), a = std::abs (d);
    if (a <= delta) {
      L += Scalar (0.5) * d * d;
      grad (e) = d / m;
    }
    else {
      L += delta * (a - Scalar (0.5) * delta);
      grad (e) = (d > 0 ? delta : -delta) / m;
    }
  }
  return L / m;
}

template <typename Scalar>
Scalar
depthLoss (const VecX<Scalar>& pred, const VecX<Scalar>& target, DepthLossType type, VecX<Scalar>& grad)
{
  require (pred.size () == target.size (), "depth loss", "size mismatch");
  grad.setZero (pred.size ());
  Eigen::Index v = 0;
  for (Eigen::Index i = 0; i < target.size (); ++i)
    v += target (i) > Scalar (0);
  if (v == 0)
    return Scalar (0);
  Scalar L = 0;
  for (Eigen::Index i = 0; i < pred.size (); ++i) {
    if (!(target (i) > Scalar (0)))
      continue;
    const Scalar d = pred (i) - target (i);
    if (type == DepthLossType::kL1) {
      L += std::abs (d);
      grad (i) = (d > 0 ? Scalar (1) : (d < 0 ? Scalar (-1) : Scalar (0))) / Scalar (v);
    }
    else {
      L += d * d;
      grad (i) = Scalar (2) * d / Scalar (v);
    }
  }
  return L / Scalar (v);
}

template <typename Scalar>
Scalar
densityLoss (const VecX<Scalar>& density, DensityLossMode mode, Scalar delta, VecX<Scalar>& grad)
{
  const Eigen::Index n = density.size ();
  grad.setZero (n);
  if (n == 0)
    return Scalar (0);
  require (mode == DensityLossMode::kRaw || delta > Scalar (0), "density loss", "delta must be positive");
  Scalar L = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (mode == DensityLossMode::kOccupancy) {
      // 1 - alpha = exp(-sigma delta): L_i = exp(-2 sigma delta), dL_i/dsigma = -2 delta exp(-2 sigma delta)
      const Scalar e = std::exp (Scalar (-2) * density (i) * delta);
      L += e;
      grad (i) = Scalar (-2) * delta * e / Scalar (n);
    }
    else {
      const Scalar r = Scalar (1) - density (i);
      L += r * r;
      grad (i) = Scalar (-2) * r / Scalar (n);
    }
  }
  return L / Scalar (n);
}

template <typename Scalar>
Scalar
pairHuberLoss (const MatX<Scalar>& fi, const MatX<Scalar>& fj, Scalar delta, MatX<Scalar>& gi, MatX<Scalar>& gj)
{
  require (fi.rows () == fj.rows () && fi.cols () == fj.cols (), "pair huber loss", "shape mismatch");
  require (delta > Scalar (0), "pair huber loss", "delta must be positive");
  const Eigen::Index P = fi.cols ();
  gi.setZero (fi.rows (), P);
  gj.setZero (fi.rows (), P);
  if (P == 0)
    return Scalar (0);
  Scalar L = 0;
  for (Eigen::Index p = 0; p < P; ++p) {
    const VecX<Scalar> d = fi.col (p) - fj.col (p);
    const Scalar nd = d.norm ();
    if (nd <= delta) {
      L += Scalar (0.5) * nd * nd;
      gi.col (p) = d / Scalar (P);
    }
    else {
      L += delta * nd - Scalar (0.5) * delta * delta;
      gi.col (p) = d * (delta / nd / Scalar (P));
    }
    gj.col (p) = -gi.col (p);
  }
  return L / Scalar (P);
}

double
psnrFromMse (double mse)
{
  if (mse <= 0)
    return std::numeric_limits<double>::infinity ();
  return -10.0 * std::log10 (mse);
}

#define PCL_SPNERF_INSTANTIATE_LOSSES(S)                                             \
  template S mseLoss<S> (const MatX<S>&, const MatX<S>&, MatX<S>&);                  \
  template S huberLoss<S> (const MatX<S>&, const MatX<S>&, S, MatX<S>&);             \
  template S depthLoss<S> (const VecX<S>&, const VecX<S>&, DepthLossType, VecX<S>&); \
  template S densityLoss<S> (const VecX<S>&, DensityLossMode, S, VecX<S>&);          \
  template S pairHuberLoss<S> (const MatX<S>&, const MatX<S>&, S, MatX<S>&, MatX<S>&);
PCL_SPNERF_INSTANTIATE_LOSSES (float)
PCL_SPNERF_INSTANTIATE_LOSSES (double)
#undef PCL_SPNERF_INSTANTIATE_LOSSES

} // namespace field
} // namespace spnerf
} // namespace pcl
