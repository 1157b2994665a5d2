/*
 * pcl_spnerf — element-wise activations with their derivatives (forward and backward together).
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Element-wise activation functions. */
enum class Activation
{
  kNone,    ///< y = x
  kReLU,    ///< y = max(x, 0), y' = [x > 0]
  kSigmoid, ///< y = 1 / (1 + e^-x), y' = y (1 - y)
  kTruncExp ///< y = e^x, y' taken as e^clamp(x, -15, 15) (instant-ngp's "truncated exponential":
            ///< the forward is exact, the backward is bounded so one huge density cannot blow up Adam)
};

/** \brief "None", "ReLU", "Sigmoid", "TruncExp"/"Exponential" (case-insensitive); InputError otherwise. */
Activation
activationFromString (const std::string& s);
std::string
toString (Activation a);

/** \brief Clamp bound of the truncated-exponential gradient. */
constexpr double kTruncExpClamp = 15.0;

/** \brief y = f(x). */
template <typename Scalar>
inline Scalar
activate (Activation a, Scalar x)
{
  switch (a) {
    case Activation::kReLU:
      return x > Scalar (0) ? x : Scalar (0);
    case Activation::kSigmoid:
      return Scalar (1) / (Scalar (1) + std::exp (-x));
    case Activation::kTruncExp:
      return std::exp (x);
    case Activation::kNone:
    default:
      return x;
  }
}

/** \brief dL/dx given the input x, the output y = f(x) and dL/dy. */
template <typename Scalar>
inline Scalar
activateBackward (Activation a, Scalar x, Scalar y, Scalar dy)
{
  switch (a) {
    case Activation::kReLU:
      return x > Scalar (0) ? dy : Scalar (0);
    case Activation::kSigmoid:
      return dy * y * (Scalar (1) - y);
    case Activation::kTruncExp:
      return dy * std::exp (std::min (std::max (x, Scalar (-kTruncExpClamp)), Scalar (kTruncExpClamp)));
    case Activation::kNone:
    default:
      return dy;
  }
}

} // namespace field
} // namespace spnerf
} // namespace pcl
