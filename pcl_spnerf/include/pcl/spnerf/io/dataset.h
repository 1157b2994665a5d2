/*
 * pcl_spnerf — dataset readers: a scene folder on disk → posed images + scene geometry.
 *
 * Every reader returns cameras as PinholeCamera (OpenCV pixel convention) and poses as
 * camera-to-world matrices in OpenCV axes (x right, y down, z forward), converting from the
 * source's own conventions (see doc/data_formats.md).
 */
#pragma once

#include <pcl/spnerf/io/posed_image_set.h>

#include <map>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace io
{
/** \brief The on-disk layouts pcl_spnerf reads. */
enum class DatasetFormat
{
  Replica,    ///< NICE-SLAM Replica: cam_params.json, <scene>/traj.txt, <scene>/results/
  ICL,        ///< ICL-NUIM / Open3D reconstruction: trajectory.log, image/, depth/ (mm)
  Nerfstudio, ///< nerfstudio / instant-ngp transforms.json (OpenGL camera axes)
  ScanNet,    ///< ScanNet exported: color/, depth/, pose/, intrinsic/, <scene>_vh_clean_2.ply
  Colmap,     ///< COLMAP text model: cameras.txt, images.txt, points3D.txt
  Synthetic   ///< pcl_spnerf's generated demo scene (Replica layout + label images)
};

/** \brief Parses "replica", "icl", "nerfstudio", "scannet", "colmap", "synthetic". */
DatasetFormat
parseDatasetFormat (const std::string& name);

/** \brief Lower-case name of a format. */
std::string
toString (DatasetFormat f);

/** \brief Options common to all readers. */
struct SceneLoadOptions
{
  std::string scene;           ///< scene folder name inside a dataset root (Replica), "" = the only one
  int stride = 1;              ///< keep every stride-th frame
  int max_frames = 0;          ///< keep at most this many frames (0 = all)
  bool validate_images = true; ///< check that every image exists and matches the intrinsics (header only)
};

/** \brief A scene: posed images and, when the dataset has them, its geometry and labels. */
struct Scene
{
  std::string root; ///< the folder that was opened
  std::string name; ///< scene name (e.g. "room0")
  DatasetFormat format = DatasetFormat::Replica;
  PosedImageSet images;
  std::string cloud_path;                     ///< point cloud of the scene (PLY), "" when none
  std::string mesh_path;                      ///< triangle mesh of the scene (PLY), "" when none
  std::string point_labels_path;              ///< per-point/vertex GT labels: .txt (one id per line) or a labelled PLY
  std::string class_names_path;               ///< class names, one per line (id = line index), "" when none
  std::vector<Eigen::Vector3f> sparse_points; ///< COLMAP points3D (world), empty otherwise
  std::vector<std::string> warnings;          ///< non-fatal oddities found while reading

  /** \brief The scene geometry the apps read (the one cloud-path fallback of --cloud): `given`
    * when not empty, else the scene's point cloud, else its mesh; "" when there is none. */
  std::string geometryPath (const std::string& given = "") const
  {
    return !given.empty () ? given : !cloud_path.empty () ? cloud_path : mesh_path;
  }
};

/** \brief Loads a scene in the given format. Throws InputError naming the file and the
  * problem for a missing file, a malformed trajectory/intrinsics file, a frame-count
  * mismatch, a non-finite or non-rigid pose, a non-positive focal length, or an image whose
  * size differs from the intrinsics. */
Scene
loadScene (const std::string& path, DatasetFormat format, const SceneLoadOptions& options = SceneLoadOptions ());

/** \name Individual readers (loadScene dispatches to these). */
///@{
Scene
loadReplica (const std::string& path, const SceneLoadOptions& options);
Scene
loadICL (const std::string& path, const SceneLoadOptions& options);
Scene
loadNerfstudio (const std::string& path, const SceneLoadOptions& options);
Scene
loadScanNet (const std::string& path, const SceneLoadOptions& options);
Scene
loadColmap (const std::string& path, const SceneLoadOptions& options);
///@}

/** \name Trajectory / intrinsics parsers (exposed for tests and fuzzing). */
///@{
/** \brief NICE-SLAM traj.txt: one camera-to-world 4x4 per line, row-major, 16 numbers. */
std::vector<Pose>
parseReplicaTrajectory (const std::string& text, const std::string& name);
/** \brief Open3D / Redwood trajectory.log: "i i i+1" then 4 rows of the 4x4 matrix. */
std::vector<Pose>
parseTrajectoryLog (const std::string& text, const std::string& name);
/** \brief A 4x4 matrix in text (ScanNet pose/intrinsic files). */
Eigen::Matrix4f
parseMatrix4 (const std::string& text, const std::string& name);
///@}

/** \brief In-memory parsers of the other per-format text files (`name` is used in errors, every
  * problem is an InputError naming it). The load* functions above read the files and call
  * these. */
///@{
/** Replica / NICE-SLAM cam_params.json: the camera and the depth scale (PNG units per metre). */
PinholeCamera
parseReplicaCamParams (const std::string& json_text, const std::string& name, float& depth_scale);
/** Open3D PinholeCameraIntrinsic JSON (intrinsic.json of the ICL / Open3D layout). */
PinholeCamera
parseOpen3DIntrinsic (const std::string& json_text, const std::string& name);
/** COLMAP cameras.txt: camera id -> camera (OpenCV pixel centres; distortion refused). */
std::map<long, PinholeCamera>
parseColmapCameras (const std::string& text, const std::string& name);
/** One image entry of COLMAP's images.txt. */
struct ColmapImage
{
  std::string name; ///< NAME column (relative to the images folder)
  long camera_id = 0;
  Pose c2w = Pose::Identity (); ///< camera-to-world, OpenCV axes
  std::size_t line = 0;         ///< 1-based line number in images.txt
};
/** COLMAP images.txt, checked against the cameras of cameras.txt (does not touch the images). */
std::vector<ColmapImage>
parseColmapImages (const std::string& text, const std::string& name, const std::map<long, PinholeCamera>& cameras);
/** nerfstudio / instant-ngp transforms.json given as text; `json_path` is the path it is read
  * from (frame images are resolved, and must exist, relative to its folder). */
Scene
parseNerfstudio (const std::string& json_text, const std::string& json_path, const SceneLoadOptions& options);
///@}

/* Per-point label files (one id per line) are read by eval::readLabelFile (pcl/spnerf/eval/label_io.h). */

/** \brief A parsed class-name file: one name per line, or "<id> <name>" lines. */
struct ClassNameList
{
  struct Entry
  {
    std::size_t line = 0; ///< 1-based line number
    int id = -1;          ///< the id column (with_ids), else the 0-based index of the line
    std::string name;     ///< trimmed; may contain blanks
  };
  bool with_ids = false;                ///< every non-empty line is "<integer id><blanks><name>"
  std::vector<Entry> entries;           ///< the non-empty lines, in file order
  std::vector<std::size_t> empty_lines; ///< 1-based numbers of empty lines before the last entry
  std::size_t first_plain_line = 0;     ///< 1-based line of the first entry that is not "<id> <name>" (0: none)
};

/** \brief The single parser of class-name files (io::readClassNames, eval::readClassNames,
  * eval::parseIdNames, pcl_spnerf_view's classes.txt):
  * lines are trimmed (blanks, CR) and trailing empty lines dropped; the file is in "id name"
  * format (OpenNeRF's replica_class_id_to_names.txt) when every non-empty line starts with an
  * integer followed by blanks and a name, else one name per line.
  * \param[in] text the file contents
  * \param[in] name file name for messages (unused: parsing never fails) */
ClassNameList
parseClassNames (const std::string& text, const std::string& name = "");

/** \brief Reads class names in file order, one per line (a leading "<id> " column, as in
  * OpenNeRF's replica_class_id_to_names.txt, is accepted when every line has one and dropped;
  * eval::readClassNames maps ids instead). Throws InputError on an empty line or an empty
  * file. */
std::vector<std::string>
readClassNames (const std::string& path);

/** \brief Median depth-reprojection error (metres) between frame pairs: valid depth pixels of
  * frame i (every `step`-th pixel) are back-projected, moved to frame j, projected, and
  * compared with frame j's depth at the nearest pixel (pairs with depth jumps > 5 cm
  * ignored). Returns the median over pixels, then over pairs; NaN when no pair overlaps. */
double
depthReprojectionError (const PosedImageSet& images, const std::vector<std::pair<std::size_t, std::size_t>>& pairs,
                        int step = 4);

} // namespace io
} // namespace spnerf
} // namespace pcl
