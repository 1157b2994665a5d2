/*
 * pcl_spnerf — PLY reading and writing (ASCII, binary little/big endian).
 *
 * A small, strict reader that validates every count against the file size before
 * allocating, so a truncated or hostile file gives an InputError and never a crash. It keeps
 * what pcl_spnerf needs from a scan or mesh: positions, normals, colours, a per-vertex label
 * (ScanNet's `label`, or `objectId` / `semantic` / `class`) and triangles.
 */
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace pcl
{
namespace spnerf
{
namespace io
{
/** \brief What a PLY file holds, as pcl_spnerf uses it. */
struct PlyMesh
{
  std::vector<Eigen::Vector3f> positions;             ///< x y z (float32; doubles converted)
  std::vector<Eigen::Vector3f> normals;               ///< nx ny nz, empty when absent
  std::vector<std::array<std::uint8_t, 3>> colors;    ///< red green blue, empty when absent
  std::vector<std::int32_t> labels;                   ///< per-vertex label, empty when absent
  std::vector<std::array<std::int32_t, 3>> triangles; ///< faces in file order, empty when none
  std::map<std::string, std::vector<float>> extra;    ///< other scalar vertex properties

  std::size_t size () const { return positions.size (); }
  bool hasFaces () const { return !triangles.empty (); }
};

/** \brief Options of readPly. */
struct PlyReadOptions
{
  bool read_faces = true;      ///< skip the face element when false (faster for clouds)
  bool allow_polygons = false; ///< fan-triangulate faces with more than 3 vertices instead of failing
};

/** \brief Reads a PLY file. Throws InputError naming the file for: a missing file, a bad
  * header, no x/y/z, a truncated body, an out-of-range face index, a face that is not a
  * triangle (unless allow_polygons), counts that cannot fit the file size. */
PlyMesh
readPly (const std::string& path, const PlyReadOptions& options = PlyReadOptions ());

/** \brief Parses PLY bytes already in memory (`name` is used in error messages). */
PlyMesh
parsePly (std::string_view bytes, const std::string& name, const PlyReadOptions& options = PlyReadOptions ());

/** \brief Options of writePly. */
struct PlyWriteOptions
{
  bool binary = true;        ///< binary little endian, else ASCII
  bool write_normals = true; ///< when present
  bool write_colors = true;  ///< when present
  bool write_labels = true;  ///< as `int label` when present
  bool write_extra = true;   ///< the `extra` float properties
  std::string comment = "written by pcl_spnerf";
};

/** \brief Writes a PLY file atomically (temporary name, then rename). */
void
writePly (const std::string& path, const PlyMesh& mesh, const PlyWriteOptions& options = PlyWriteOptions ());

} // namespace io
} // namespace spnerf
} // namespace pcl

namespace pcl
{
namespace spnerf
{
namespace io
{
/** \brief Reads a point cloud or mesh by extension: `.ply` through readPly, `.pcd` through
  * PCL's PCD reader (x y z, and normal_x.., rgb/rgba, label when the file has them; no faces).
  * Throws InputError naming the file for an unknown extension or an unreadable file. */
PlyMesh
readPointCloud (const std::string& path, const PlyReadOptions& options = PlyReadOptions ());
} // namespace io
} // namespace spnerf
} // namespace pcl
