/*
 * pcl_spnerf — pinhole camera model and camera-to-world poses (OpenCV axes).
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>

namespace pcl
{
namespace spnerf
{

namespace io
{
/** \brief Pinhole intrinsics in OpenCV pixel convention: the centre of pixel (x, y) is at
  * image coordinates (x, y), so a 640-wide image centred on its middle has cx = 319.5.
  * Camera axes: x right, y down, z forward (the camera looks along +z).
  */
struct PinholeCamera
{
  int width = 0;
  int height = 0;
  float fx = 0.f, fy = 0.f, cx = 0.f, cy = 0.f;

  /** \brief Projects a point in camera coordinates: (fx x/z + cx, fy y/z + cy). */
  Eigen::Vector2f project (const Eigen::Vector3f& p_cam) const
  {
    return {fx * p_cam.x () / p_cam.z () + cx, fy * p_cam.y () / p_cam.z () + cy};
  }

  /** \brief Back-projects pixel (u, v) at metric depth z (along the optical axis). */
  Eigen::Vector3f backproject (float u, float v, float z) const { return {(u - cx) / fx * z, (v - cy) / fy * z, z}; }

  /** \brief Unnormalised camera-frame ray direction through (u, v), with z = 1. */
  Eigen::Vector3f direction (float u, float v) const { return {(u - cx) / fx, (v - cy) / fy, 1.f}; }

  /** \brief The same camera for an image resized to (w, h). */
  PinholeCamera scaled (int w, int h) const;

  /** \brief Throws InputError(source, ...) for non-positive/non-finite focal lengths or sizes. */
  void validate (const std::string& source) const;
};

/** \brief Camera-to-world rigid transform, OpenCV camera axes: X_world = T * X_cam. */
using Pose = Eigen::Matrix4f;

/** \brief Throws InputError(source, problem) when the pose has non-finite entries, a last
  * row other than (0 0 0 1), or a rotation block that is not orthonormal with determinant +1
  * (tolerance `tol` on |R^T R - I| and |det - 1|). */
void
validatePose (const Pose& c2w, const std::string& source, float tol = 1e-3f);

/** \brief Converts a camera-to-world pose from OpenGL/Blender camera axes (x right, y up,
  * z backward: nerfstudio, instant-ngp) to OpenCV axes by flipping the camera's y and z. */
Pose
openGLToOpenCV (const Pose& c2w_gl);

} // namespace io
} // namespace spnerf
} // namespace pcl
