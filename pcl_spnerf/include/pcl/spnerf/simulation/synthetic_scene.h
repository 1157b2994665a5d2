/*
 * pcl_spnerf — the built-in demo scene (module simulation): a procedural, labeled indoor room rendered by CPU
 * ray casting into posed RGB / depth / label images, plus a labeled point cloud and mesh.
 *
 * Everything is deterministic from the seed (own PCG32 generator and hand-written
 * distributions, no std::*_distribution), so two runs with the same configuration give
 * identical pixels and points on the same build.
 */
#pragma once

#include <pcl/spnerf/io/camera.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/io/posed_image_set.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace simulation
{
/** \brief Parameters of the procedural demo scene. */
struct SyntheticSceneConfig
{
  std::uint64_t seed = 7;             ///< everything random (placement jitter, colours, camera path) derives from it
  int width = 320;                    ///< image width in pixels
  int height = 240;                   ///< image height in pixels
  int views = 60;                     ///< number of posed views on the camera loop
  int points = 100000;                ///< number of points of the labeled cloud
  std::string layout = "living_room"; ///< "living_room" or "office" (different furniture placement)
  std::string name = "demo";          ///< scene name: folder "<name>/", mesh "<name>_mesh.ply"
  float mesh_resolution = 0.04f;      ///< target edge length of the tessellated mesh (m)
  /// Imperfect geometry (doc/simulated_features.md, "Imperfect geometry"); all 0 = exact.
  /// The images are rendered from the true poses; the depth the scene hands out carries the
  /// noise and holes, and the poses it hands out (SyntheticScene::poses, traj.txt) the jitter.
  float depth_noise = 0.f;             ///< depth noise std at 1 m (m); grows as z²: σ(z) = depth_noise · z²
  float depth_holes = 0.f;             ///< fraction of the hit pixels of each view without depth (blobs)
  float pose_jitter_translation = 0.f; ///< std of the camera position error per axis (m)
  float pose_jitter_rotation = 0.f;    ///< std of the camera rotation error per axis (degrees)
};

/** \brief Analytic primitive shapes of the scene. */
enum class SyntheticShape : std::uint8_t
{
  Box,       ///< oriented box, half extents `half`
  Ellipsoid, ///< semi-axes `half` (a sphere when all equal)
  Cylinder   ///< closed cylinder along local z, radius half.x (= half.y), half height half.z
};

/** \brief Procedural textures (albedo functions of the local surface coordinates). */
enum class SyntheticTexture : std::uint8_t
{
  Plain,    ///< `color` with a faint noise
  Wood,     ///< grain stripes along local x between `color` and `color2`
  Planks,   ///< floor planks: wood grain plus plank seams
  Checker,  ///< square tiles of size `scale` alternating `color` / `color2`
  Noise,    ///< value noise between `color` and `color2` at frequency 1 / `scale`
  Fabric,   ///< fine woven pattern
  Painting, ///< a procedural picture on the local +y face, frame colour `color2`
  Emissive  ///< a light source: ignores shading
};

/** \brief One analytic primitive: world point p maps to local q = R^T (p - center). */
struct SyntheticPrimitive
{
  SyntheticShape shape = SyntheticShape::Box;
  Eigen::Matrix3f R = Eigen::Matrix3f::Identity (); ///< local-to-world rotation
  Eigen::Vector3f center = Eigen::Vector3f::Zero ();
  Eigen::Vector3f half = Eigen::Vector3f::Constant (0.5f);
  int label = 0; ///< class id (index in class_names)
  SyntheticTexture texture = SyntheticTexture::Plain;
  Eigen::Vector3f color = Eigen::Vector3f::Constant (0.7f);  ///< linear albedo in [0, 1]
  Eigen::Vector3f color2 = Eigen::Vector3f::Constant (0.5f); ///< second texture colour
  float scale = 0.1f;                                        ///< texture scale (m)
  std::uint32_t texture_seed = 0;                            ///< varies the noise between primitives
  Eigen::Vector3f aabb_min = Eigen::Vector3f::Zero ();       ///< world bounds (filled by the generator)
  Eigen::Vector3f aabb_max = Eigen::Vector3f::Zero ();
};

/** \brief A generated scene, in memory. */
struct SyntheticScene
{
  std::string name = "demo";
  std::string layout;
  std::vector<std::string> class_names;                ///< class id = index
  std::vector<SyntheticPrimitive> primitives;          ///< the analytic scene
  Eigen::Vector3f room_min = Eigen::Vector3f::Zero (); ///< inner room bounds (world, z up)
  Eigen::Vector3f room_max = Eigen::Vector3f::Zero ();
  io::PinholeCamera camera;           ///< shared intrinsics
  float depth_scale = 6553.5f;        ///< depth PNG value / depth_scale = metres
  std::vector<io::Pose> poses;        ///< camera-to-world, OpenCV axes, as handed out (jittered)
  std::vector<io::Pose> true_poses;   ///< the poses the views were rendered from
  std::vector<io::ImageRGB8> rgb;     ///< per view
  std::vector<io::DepthImage> depth;  ///< per view, metres along the optical axis, 0 = no hit or hole
                                      ///< (with the config's depth noise and holes)
  std::vector<io::LabelImage> labels; ///< per view, class id, -1 = no hit
  io::PlyMesh cloud;                  ///< labeled point cloud: positions, normals, colors, labels
  io::PlyMesh mesh;                   ///< labeled triangle mesh: positions, normals, colors, labels, triangles

  std::size_t views () const { return poses.size (); }
};

/** \brief The class names of the demo scene (class id = index). */
std::vector<std::string>
syntheticClassNames ();

/** \brief Generates the scene: primitives, camera path, rendered views, cloud and mesh.
  * \param[in] config the parameters; throws InputError("synthetic scene", ...) for bad ones
  */
SyntheticScene
generateSyntheticScene (const SyntheticSceneConfig& config);

/** \brief Renders one view of the scene's primitives by ray casting (OpenMP over rows).
  * \param[in] scene the scene (its primitives are used)
  * \param[in] camera the intrinsics
  * \param[in] c2w camera-to-world pose (OpenCV axes)
  * \param[out] rgb colour, may be null
  * \param[out] depth metric depth along the optical axis (0 = no hit), may be null
  * \param[out] labels class ids (-1 = no hit), may be null
  */
void
renderSyntheticView (const SyntheticScene& scene, const io::PinholeCamera& camera, const io::Pose& c2w,
                     io::ImageRGB8* rgb, io::DepthImage* depth, io::LabelImage* labels);

/** \brief A grid of downscaled views so a person can look at the scene.
  * \param[in] scene the scene with rendered views
  * \param[in] columns thumbnails per row
  * \param[in] thumb_width thumbnail width (pixels)
  * \param[in] thumb_height thumbnail height (pixels)
  */
io::ImageRGB8
makeContactSheet (const SyntheticScene& scene, int columns = 8, int thumb_width = 160, int thumb_height = 120);

/** \brief Writes the scene in the Replica (NICE-SLAM) layout plus label files:
  * \code
  * dir/cam_params.json, dir/<name>/traj.txt, dir/<name>/results/frame%06d.jpg,
  * dir/<name>/results/depth%06d.png, dir/<name>/labels/label%06d.png, dir/points.ply,
  * dir/<name>_mesh.ply, dir/semantic_labels_<name>.txt, dir/class_names.txt,
  * dir/contact_sheet.png
  * \endcode
  * Directories are created as needed; every file is written atomically.
  * \param[in] scene the generated scene
  * \param[in] dir the output dataset root
  */
void
writeSyntheticScene (const SyntheticScene& scene, const std::string& dir);

/** \brief The views as in-memory frames (rgb, depth, labels shared, named "frame%06d"). */
io::PosedImageSet
toPosedImageSet (const SyntheticScene& scene);

} // namespace simulation
} // namespace spnerf
} // namespace pcl
