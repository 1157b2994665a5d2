#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/camera.h>

#include <cmath>
#include <sstream>

namespace pcl
{
namespace spnerf
{

namespace io
{
PinholeCamera
PinholeCamera::scaled (int w, int h) const
{
  PinholeCamera c = *this;
  const float sx = float (w) / float (width), sy = float (h) / float (height);
  c.width = w;
  c.height = h;
  c.fx = fx * sx;
  c.fy = fy * sy;
  // Pixel centres at integer coordinates: u' + 0.5 = (u + 0.5) * s.
  c.cx = (cx + 0.5f) * sx - 0.5f;
  c.cy = (cy + 0.5f) * sy - 0.5f;
  return c;
}

void
PinholeCamera::validate (const std::string& source) const
{
  if (width <= 0 || height <= 0)
    throw InputError (source, "image size must be positive (got " + std::to_string (width) + "x" +
                                  std::to_string (height) + ")");
  if (!(std::isfinite (fx) && std::isfinite (fy) && fx > 0.f && fy > 0.f)) {
    std::ostringstream s;
    s << "focal lengths must be positive and finite (got fx=" << fx << ", fy=" << fy << ")";
    throw InputError (source, s.str ());
  }
  if (!(std::isfinite (cx) && std::isfinite (cy)))
    throw InputError (source, "principal point is not finite");
}

void
validatePose (const Pose& c2w, const std::string& source, float tol)
{
  if (!c2w.allFinite ())
    throw InputError (source, "pose has non-finite entries");
  const Eigen::RowVector4f last = c2w.row (3);
  if ((last - Eigen::RowVector4f (0, 0, 0, 1)).cwiseAbs ().maxCoeff () > 1e-4f)
    throw InputError (source, "pose is not rigid (last row is not 0 0 0 1)");
  const Eigen::Matrix3f R = c2w.topLeftCorner<3, 3> ();
  const float orth = (R.transpose () * R - Eigen::Matrix3f::Identity ()).cwiseAbs ().maxCoeff ();
  const float det = R.determinant ();
  if (orth > tol || std::fabs (det - 1.f) > tol) {
    std::ostringstream s;
    s << "pose is not rigid (rotation block is not orthonormal: |R^T R - I| = " << orth << ", det = " << det << ")";
    throw InputError (source, s.str ());
  }
}

Pose
openGLToOpenCV (const Pose& c2w_gl)
{
  Pose p = c2w_gl;
  p.col (1) *= -1.f;
  p.col (2) *= -1.f;
  return p;
}

} // namespace io
} // namespace spnerf
} // namespace pcl
