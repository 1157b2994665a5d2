/*
 * pcl_spnerf — spherical-harmonics direction encoding: forward and backward.
 */
#include <pcl/spnerf/field/sh_encoding.h>
#include <pcl/spnerf/common/error.h>

namespace pcl
{
namespace spnerf
{
namespace field
{
namespace
{
constexpr double C0 = 0.28209479177387814;
constexpr double C1 = 0.4886025119029199;
constexpr double C2[5] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005, -1.0925484305920792,
                          0.5462742152960396};
constexpr double C3[7] = {-0.5900435899266435, 2.890611442640554, -0.4570457994644658, 0.3731763325901154,
                          -0.4570457994644658, 1.445305721320277, -0.5900435899266435};
} // namespace

template <typename Scalar>
void
SHEncoding::forward (const Mat3X<Scalar>& dirs, MatX<Scalar>& out) const
{
  require (degree >= 1 && degree <= 4, "sh encoding", "degree must be in [1, 4], got " + std::to_string (degree));
  const Eigen::Index n = dirs.cols ();
  out.resize (outputDims (), n);
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar x = dirs (0, i), y = dirs (1, i), z = dirs (2, i);
    Scalar* o = out.data () + i * out.rows ();
    o[0] = Scalar (C0);
    if (degree < 2)
      continue;
    o[1] = Scalar (-C1) * y;
    o[2] = Scalar (C1) * z;
    o[3] = Scalar (-C1) * x;
    if (degree < 3)
      continue;
    const Scalar xx = x * x, yy = y * y, zz = z * z;
    o[4] = Scalar (C2[0]) * x * y;
    o[5] = Scalar (C2[1]) * y * z;
    o[6] = Scalar (C2[2]) * (2 * zz - xx - yy);
    o[7] = Scalar (C2[3]) * x * z;
    o[8] = Scalar (C2[4]) * (xx - yy);
    if (degree < 4)
      continue;
    o[9] = Scalar (C3[0]) * y * (3 * xx - yy);
    o[10] = Scalar (C3[1]) * x * y * z;
    o[11] = Scalar (C3[2]) * y * (4 * zz - xx - yy);
    o[12] = Scalar (C3[3]) * z * (2 * zz - 3 * xx - 3 * yy);
    o[13] = Scalar (C3[4]) * x * (4 * zz - xx - yy);
    o[14] = Scalar (C3[5]) * z * (xx - yy);
    o[15] = Scalar (C3[6]) * x * (xx - 3 * yy);
  }
}

template <typename Scalar>
void
SHEncoding::backward (const Mat3X<Scalar>& dirs, const MatX<Scalar>& dout, Mat3X<Scalar>& ddirs) const
{
  require (dout.rows () == outputDims () && dout.cols () == dirs.cols (), "sh encoding",
           "backward: dout has the wrong shape");
  const Eigen::Index n = dirs.cols ();
  ddirs.resize (3, n);
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar x = dirs (0, i), y = dirs (1, i), z = dirs (2, i);
    const Scalar xx = x * x, yy = y * y, zz = z * z;
    const Scalar* g = dout.data () + i * dout.rows ();
    Scalar gx = 0, gy = 0, gz = 0;
    if (degree >= 2) {
      gy += Scalar (-C1) * g[1];
      gz += Scalar (C1) * g[2];
      gx += Scalar (-C1) * g[3];
    }
    if (degree >= 3) {
      Scalar k = Scalar (C2[0]) * g[4];
      gx += k * y, gy += k * x;
      k = Scalar (C2[1]) * g[5];
      gy += k * z, gz += k * y;
      k = Scalar (C2[2]) * g[6];
      gx += -2 * k * x, gy += -2 * k * y, gz += 4 * k * z;
      k = Scalar (C2[3]) * g[7];
      gx += k * z, gz += k * x;
      k = Scalar (C2[4]) * g[8];
      gx += 2 * k * x, gy += -2 * k * y;
    }
    if (degree >= 4) {
      Scalar k = Scalar (C3[0]) * g[9];
      gx += 6 * k * x * y, gy += k * (3 * xx - 3 * yy);
      k = Scalar (C3[1]) * g[10];
      gx += k * y * z, gy += k * x * z, gz += k * x * y;
      k = Scalar (C3[2]) * g[11];
      gx += -2 * k * x * y, gy += k * (4 * zz - xx - 3 * yy), gz += 8 * k * y * z;
      k = Scalar (C3[3]) * g[12];
      gx += -6 * k * x * z, gy += -6 * k * y * z, gz += k * (6 * zz - 3 * xx - 3 * yy);
      k = Scalar (C3[4]) * g[13];
      gx += k * (4 * zz - 3 * xx - yy), gy += -2 * k * x * y, gz += 8 * k * x * z;
      k = Scalar (C3[5]) * g[14];
      gx += 2 * k * x * z, gy += -2 * k * y * z, gz += k * (xx - yy);
      k = Scalar (C3[6]) * g[15];
      gx += k * (3 * xx - 3 * yy), gy += -6 * k * x * y;
    }
    ddirs (0, i) = gx;
    ddirs (1, i) = gy;
    ddirs (2, i) = gz;
  }
}

template void
SHEncoding::forward<float> (const Mat3X<float>&, MatX<float>&) const;
template void
SHEncoding::forward<double> (const Mat3X<double>&, MatX<double>&) const;
template void
SHEncoding::backward<float> (const Mat3X<float>&, const MatX<float>&, Mat3X<float>&) const;
template void
SHEncoding::backward<double> (const Mat3X<double>&, const MatX<double>&, Mat3X<double>&) const;

} // namespace field
} // namespace spnerf
} // namespace pcl
