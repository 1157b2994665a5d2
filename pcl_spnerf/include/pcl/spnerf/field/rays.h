/*
 * pcl_spnerf — camera rays in the field's unit cube, ray-box intersection.
 */
#pragma once

#include <pcl/spnerf/field/field_common.h>
#include <pcl/spnerf/io/camera.h>

#include <Eigen/Geometry>

namespace pcl
{
namespace spnerf
{
namespace field
{
/** \brief World -> unit-cube similarity: x_unit = scale * x_world + offset. The field works in
  * [0,1]^3. The scale is uniform so that distances along rays (hence densities) are isotropic;
  * a unit-cube distance t corresponds to t / scale metres. */
struct UnitCubeTransform
{
  float scale = 1.f;
  Eigen::Vector3f offset = Eigen::Vector3f::Zero ();

  /** \brief Fits the box [bmin, bmax] (world) into [margin, 1 - margin]^3, centred, with the
    * largest side setting the scale. Throws InputError for an empty or non-finite box. */
  static UnitCubeTransform fromBounds (const Eigen::Vector3f& bmin, const Eigen::Vector3f& bmax, float margin = 0.05f);

  Eigen::Vector3f toUnit (const Eigen::Vector3f& p_world) const { return scale * p_world + offset; }
  Eigen::Vector3f toWorld (const Eigen::Vector3f& p_unit) const { return (p_unit - offset) / scale; }
  nlohmann::json toJson () const;
  static UnitCubeTransform fromJson (const nlohmann::json& j);
};

/** \brief A batch of rays in unit-cube coordinates. */
struct RayBatch
{
  Mat3X<float> origins;   ///< 3 x R
  Mat3X<float> dirs;      ///< 3 x R, unit length (unit-cube frame)
  VecX<float> t_to_depth; ///< R: world z-depth (metres along the optical axis) = t * t_to_depth

  Eigen::Index size () const { return origins.cols (); }
  void resize (Eigen::Index n)
  {
    origins.resize (3, n);
    dirs.resize (3, n);
    t_to_depth.resize (n);
  }
};

/** \brief Ray through image point (u, v) (OpenCV convention: pixel (x, y) has its centre at
  * (x, y)), camera-to-world pose c2w (OpenCV axes). The direction is
  *   d_world = R * K^-1 (u, v, 1)^T, normalized; origin = camera centre; both mapped to the unit
  * cube. t_to_depth = (K^-1(u,v,1)).z / |K^-1(u,v,1)| / scale converts a unit-cube distance t
  * along the ray into the metric z-depth that depth images store. */
void
pixelRay (const io::PinholeCamera& cam, const io::Pose& c2w, const UnitCubeTransform& tf, float u, float v,
          Eigen::Vector3f& origin, Eigen::Vector3f& dir, float& t_to_depth);

/** \brief Rays for a list of image points uv (2 x R) of one camera. */
void
generateRays (const io::PinholeCamera& cam, const io::Pose& c2w, const UnitCubeTransform& tf,
              const Eigen::Ref<const Eigen::Matrix2Xf>& uv, RayBatch& rays);

/** \brief Slab test: the parameter interval [t_near, t_far] where o + t d lies inside the box.
  * Returns false when the ray misses (or the interval is empty or behind the origin). t_near is
  * clamped to >= 0. Axis-parallel directions (d_a = 0) are handled exactly. */
bool
intersectAabb (const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Eigen::Vector3f& bmin,
               const Eigen::Vector3f& bmax, float& t_near, float& t_far);

/** \brief intersectAabb with [0,1]^3 for every ray; misses get t_near = t_far = 0.
  * \param[in] near_t minimum t (e.g. to skip the camera's own surroundings) */
void
intersectUnitCube (const RayBatch& rays, float near_t, VecX<float>& t_near, VecX<float>& t_far);

} // namespace field
} // namespace spnerf
} // namespace pcl
