/*
 * pcl_spnerf — camera rays and ray-box intersection.
 */
#include <pcl/spnerf/field/rays.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl
{
namespace spnerf
{
namespace field
{
UnitCubeTransform
UnitCubeTransform::fromBounds (const Eigen::Vector3f& bmin, const Eigen::Vector3f& bmax, float margin)
{
  require (bmin.allFinite () && bmax.allFinite (), "scene bounds", "non-finite bounding box");
  require ((bmax - bmin).minCoeff () >= 0.f && (bmax - bmin).maxCoeff () > 0.f, "scene bounds", "empty bounding box");
  require (margin >= 0.f && margin < 0.5f, "scene bounds", "margin must be in [0, 0.5)");
  UnitCubeTransform t;
  t.scale = (1.f - 2.f * margin) / (bmax - bmin).maxCoeff ();
  const Eigen::Vector3f centre = 0.5f * (bmin + bmax);
  t.offset = Eigen::Vector3f::Constant (0.5f) - t.scale * centre;
  return t;
}

nlohmann::json
UnitCubeTransform::toJson () const
{
  return {{"scale", scale}, {"offset", {offset.x (), offset.y (), offset.z ()}}};
}

UnitCubeTransform
UnitCubeTransform::fromJson (const nlohmann::json& j)
{
  UnitCubeTransform t;
  try {
    t.scale = j.at ("scale").get<float> ();
    const auto o = j.at ("offset");
    require (o.is_array () && o.size () == 3, "unit cube transform", "offset must have 3 numbers");
    t.offset = Eigen::Vector3f (o[0].get<float> (), o[1].get<float> (), o[2].get<float> ());
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError ("unit cube transform", std::string ("bad JSON: ") + e.what ());
  }
  require (std::isfinite (t.scale) && t.scale > 0.f && t.offset.allFinite (), "unit cube transform",
           "scale must be positive and finite");
  return t;
}

void
pixelRay (const io::PinholeCamera& cam, const io::Pose& c2w, const UnitCubeTransform& tf, float u, float v,
          Eigen::Vector3f& origin, Eigen::Vector3f& dir, float& t_to_depth)
{
  const Eigen::Vector3f dc = cam.direction (u, v);
  const float len = dc.norm ();
  const Eigen::Vector3f dw = c2w.topLeftCorner<3, 3> () * dc;
  origin = tf.toUnit (c2w.topRightCorner<3, 1> ());
  dir = dw / dw.norm ();
  t_to_depth = dc.z () / len / tf.scale;
}

void
generateRays (const io::PinholeCamera& cam, const io::Pose& c2w, const UnitCubeTransform& tf,
              const Eigen::Ref<const Eigen::Matrix2Xf>& uv, RayBatch& rays)
{
  const Eigen::Index n = uv.cols ();
  rays.resize (n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Vector3f o, d;
    float k;
    pixelRay (cam, c2w, tf, uv (0, i), uv (1, i), o, d, k);
    rays.origins.col (i) = o;
    rays.dirs.col (i) = d;
    rays.t_to_depth (i) = k;
  }
}

bool
intersectAabb (const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& bmin,
               const Eigen::Vector3f& bmax, float& t_near, float& t_far)
{
  float t0 = 0.f, t1 = std::numeric_limits<float>::infinity ();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.f) {
      if (o[a] < bmin[a] || o[a] > bmax[a])
        return false;
      continue;
    }
    const float inv = 1.f / d[a];
    float ta = (bmin[a] - o[a]) * inv, tb = (bmax[a] - o[a]) * inv;
    if (ta > tb)
      std::swap (ta, tb);
    t0 = std::max (t0, ta);
    t1 = std::min (t1, tb);
  }
  t_near = t0;
  t_far = t1;
  return t0 <= t1;
}

void
intersectUnitCube (const RayBatch& rays, float near_t, VecX<float>& t_near, VecX<float>& t_far)
{
  const Eigen::Index n = rays.size ();
  t_near.resize (n);
  t_far.resize (n);
  const Eigen::Vector3f lo = Eigen::Vector3f::Zero (), hi = Eigen::Vector3f::Ones ();
  for (Eigen::Index i = 0; i < n; ++i) {
    float a, b;
    if (intersectAabb (rays.origins.col (i), rays.dirs.col (i), lo, hi, a, b) && b > near_t) {
      t_near (i) = std::max (a, near_t);
      t_far (i) = b;
    }
    else
      t_near (i) = t_far (i) = 0.f;
  }
}

} // namespace field
} // namespace spnerf
} // namespace pcl
