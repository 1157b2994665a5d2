/*
 * pcl_spnerf — real spherical-harmonics encoding of view directions.
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief Real spherical harmonics up to band degree-1 (degree 4 gives 16 coefficients),
  * orthonormal on the unit sphere: integral of Y_i Y_j over S^2 = delta_ij.
  *   Y_0 = 0.2820948
  *   Y_1..3 = 0.4886025 (-y, z, -x)
  *   Y_4..8 = 1.0925484 xy, -1.0925484 yz, 0.3153916 (2z^2 - x^2 - y^2), -1.0925484 xz, 0.5462742 (x^2 - y^2)
  *   Y_9..15 = -0.5900436 y(3x^2 - y^2), 2.8906114 xyz, -0.4570458 y(4z^2 - x^2 - y^2),
  *             0.3731763 z(2z^2 - 3x^2 - 3y^2), -0.4570458 x(4z^2 - x^2 - y^2), 1.4453057 z(x^2 - y^2),
  *             -0.5900436 x(x^2 - 3y^2)
  * Directions should be unit vectors (the polynomials are evaluated as given; no normalization).
  */
struct SHEncoding
{
  int degree = 4; ///< number of bands, 1..4; outputDims() = degree^2

  int outputDims () const { return degree * degree; }

  /** \brief out (degree^2 x N) = Y(dirs). \param[in] dirs 3 x N unit directions */
  template <typename Scalar>
  void forward (const Mat3X<Scalar>& dirs, MatX<Scalar>& out) const;

  /** \brief ddirs = (dY/ddir)^T dout, the gradient of the polynomials w.r.t. the raw input
    * (not projected onto the sphere's tangent plane). */
  template <typename Scalar>
  void backward (const Mat3X<Scalar>& dirs, const MatX<Scalar>& dout, Mat3X<Scalar>& ddirs) const;
};

} // namespace field
} // namespace spnerf
} // namespace pcl
