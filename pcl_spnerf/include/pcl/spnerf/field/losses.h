/*
 * pcl_spnerf — training losses with their gradients (value and gradient side by side).
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>

#include <string>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief L = (1/M) sum_e (p_e - y_e)^2 over all M = rows x cols elements; grad = dL/dp = 2 (p - y) / M.
  * \param[in] pred predictions \param[in] target targets (same shape) \param[out] grad (resized) */
template <typename Scalar>
Scalar
mseLoss (const MatX<Scalar>& pred, const MatX<Scalar>& target, MatX<Scalar>& grad);

/** \brief Element-wise Huber, mean over elements: with d = p - y,
  *   h(d) = 0.5 d^2 if |d| <= delta, else delta (|d| - 0.5 delta);  h'(d) = clamp(d, -delta, delta). */
template <typename Scalar>
Scalar
huberLoss (const MatX<Scalar>& pred, const MatX<Scalar>& target, Scalar delta, MatX<Scalar>& grad);

/** \brief Depth loss over rays with valid ground truth (target > 0; others get zero gradient):
  * L1: (1/V) sum |p - y| (subgradient 0 at equality); MSE: (1/V) sum (p - y)^2. V = number valid
  * (L = 0 when V = 0). */
enum class DepthLossType
{
  kL1,
  kMSE
};
template <typename Scalar>
Scalar
depthLoss (const VecX<Scalar>& pred, const VecX<Scalar>& target, DepthLossType type, VecX<Scalar>& grad);

/** \brief What sigma(p) means in the density loss of eq. 5, L = (1/N) sum_i (1 - sigma(p_i))^2.
  *
  * kOccupancy (default): sigma(p) := alpha(p) = 1 - exp(-density(p) * delta), the opacity of one
  * ray-marching step of length delta at p. Then L = (1/N) sum exp(-2 density delta), which is
  * monotone: it only ever pushes density up at cloud points and saturates once the point is opaque.
  * kRaw: the literal density. With a truncated-exp density, density = 1 is an arbitrary scale (per
  * unit of the normalised cube, opacity 1 - e^{-delta} ~ delta over a step: nearly transparent),
  * and (1 - density)^2 pulls surface densities, which must be >> 1/delta to be opaque, DOWN towards
  * 1, fighting the photometric loss. kRaw is kept for comparison / paper-literal runs.
  */
enum class DensityLossMode
{
  kOccupancy,
  kRaw
};

/** \brief Density loss (eq. 5) at N cloud points. \param[in] density N densities at the points
  * \param[in] delta step length for kOccupancy \param[out] grad dL/ddensity (N) */
template <typename Scalar>
Scalar
densityLoss (const VecX<Scalar>& density, DensityLossMode mode, Scalar delta, VecX<Scalar>& grad);

/** \brief Huber loss on vector pairs (consistency loss L_c, eq. 3-4): d = f_i - f_j,
  *   h = 0.5 |d|^2 if |d| <= delta, else delta |d| - 0.5 delta^2,   L = (1/P) sum over the P pairs.
  * dh/df_i = d (quadratic) or delta d / |d| (linear) and dh/df_j = -dh/df_i.
  * \param[in] fi D x P \param[in] fj D x P \param[out] gi dL/dfi \param[out] gj dL/dfj */
template <typename Scalar>
Scalar
pairHuberLoss (const MatX<Scalar>& fi, const MatX<Scalar>& fj, Scalar delta, MatX<Scalar>& gi, MatX<Scalar>& gj);

/** \brief PSNR in dB of a mean squared error on [0,1] values: -10 log10(mse). */
double
psnrFromMse (double mse);

} // namespace field
} // namespace spnerf
} // namespace pcl
