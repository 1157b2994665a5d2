#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/ply.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

using namespace pcl::spnerf;

namespace
{
void
expectInputError (const std::string& bytes, const std::string& needle)
{
  try {
    io::parsePly (bytes, "bad.ply");
    FAIL () << "no exception for: " << needle;
  }
  catch (const InputError& e) {
    const std::string msg = e.what ();
    EXPECT_NE (msg.find ("bad.ply"), std::string::npos) << msg;
    EXPECT_NE (msg.find (needle), std::string::npos) << msg;
  }
}
} // namespace

TEST (Ply, ReadsFixtureMesh)
{
  const io::PlyMesh m = io::readPly (test::sharedPath ("fixtures/superpoints/room.ply"));
  EXPECT_EQ (m.positions.size (), 14930u);
  EXPECT_EQ (m.triangles.size (), 29648u);
  EXPECT_TRUE (m.normals.empty ());
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k)
      ASSERT_LT (t[k], 14930);
}

TEST (Ply, ReadsRealCloudWithNormalsAndColors)
{
  const io::PlyMesh m = io::readPly (test::sharedPath ("data/icl_livingroom/points.ply"));
  EXPECT_EQ (m.positions.size (), 207928u);
  ASSERT_EQ (m.normals.size (), m.positions.size ());
  ASSERT_EQ (m.colors.size (), m.positions.size ());
  // Bounds stated in the data README: x -1.59..2.37, y -1.21..0.43, z 0.78..2.72 m.
  Eigen::Vector3f lo = m.positions[0], hi = m.positions[0];
  for (const auto& p : m.positions) {
    lo = lo.cwiseMin (p);
    hi = hi.cwiseMax (p);
  }
  EXPECT_NEAR (lo.x (), -1.59, 0.01);
  EXPECT_NEAR (hi.x (), 2.37, 0.01);
  EXPECT_NEAR (lo.z (), 0.78, 0.01);
  EXPECT_NEAR (hi.z (), 2.72, 0.01);
  EXPECT_NEAR (m.normals[123].norm (), 1.0, 1e-3);
}

TEST (Ply, DoublePrecisionFragment)
{
  const io::PlyMesh m = io::readPly (test::sharedPath ("data/icl_livingroom/test_fragments/fragment_002.ply"));
  EXPECT_EQ (m.positions.size (), 112698u);
  EXPECT_EQ (m.colors.size (), 112698u);
}

TEST (Ply, RoundTripBinaryAndAscii)
{
  io::PlyMesh m;
  for (int i = 0; i < 5; ++i) {
    m.positions.emplace_back (float (i), 0.5f * i, -1.f * i);
    m.normals.emplace_back (0.f, 0.f, 1.f);
    m.colors.push_back ({std::uint8_t (10 * i), 20, 30});
    m.labels.push_back (i - 1);
  }
  m.extra["confidence"] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f};
  m.triangles.push_back ({0, 1, 2});
  m.triangles.push_back ({2, 3, 4});
  const std::string dir = test::makeTempDir ("ply");
  for (bool binary : {true, false}) {
    io::PlyWriteOptions o;
    o.binary = binary;
    const std::string p = dir + (binary ? "/b.ply" : "/a.ply");
    io::writePly (p, m, o);
    const io::PlyMesh r = io::readPly (p);
    ASSERT_EQ (r.positions.size (), 5u);
    EXPECT_EQ (r.positions[3], m.positions[3]);
    EXPECT_EQ (r.normals[4], m.normals[4]);
    EXPECT_EQ (r.colors[2], m.colors[2]);
    EXPECT_EQ (r.labels, m.labels);
    ASSERT_EQ (r.triangles.size (), 2u);
    EXPECT_EQ (r.triangles[1], m.triangles[1]);
    ASSERT_EQ (r.extra.count ("confidence"), 1u);
    EXPECT_FLOAT_EQ (r.extra.at ("confidence")[4], 0.5f);
  }
}

TEST (Ply, BadInputsGiveClearErrors)
{
  expectInputError ("hello", "not a PLY file");
  expectInputError ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "end_header");
  expectInputError ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "no x/y/z");
  const std::string hdr = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\n"
                          "property float x\nproperty float y\nproperty float z\nend_header\n";
  expectInputError (hdr + std::string (100, '\0'), "more than the file can hold");
  const std::string tri = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                          "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                          "0 0 0\n1 0 0\n0 1 0\n";
  expectInputError (tri + "3 0 1 7\n", "references vertex 7");
  // ASCII integers must be integers of their type (an int32 index of 65 digits, or 2.5, used to
  // pass through a double; fuzz/regressions/fuzz_ply/face_index_beyond_long_long.ply).
  expectInputError (tri + "3 0 1 " + std::string (64, '1') + "\n", "bad int32 value '1111");
  expectInputError (tri + "3 0 1 2.5\n", "bad int32 value '2.5'");
  expectInputError (tri + "3 0 1 nan\n", "bad int32 value 'nan'");
  expectInputError (tri + "256 0 1 2\n", "bad uint8 value '256'");
  // A float64 index list may hold any number; the message prints it as read (casting 1e63 to
  // an integer for the message was UB: float-cast-overflow).
  std::string dbl = tri;
  dbl.replace (dbl.find ("uchar int"), 9, "uchar double");
  expectInputError (dbl + "3 0 1 1e63\n", "references vertex 1e+63");
  expectInputError (dbl + "3 0 1 2.5\n", "references vertex 2.5");
  expectInputError (tri + "4 0 1 2 0\n", "only triangle meshes");
  expectInputError (tri + "3 0 1\n", "ends early");
  expectInputError (tri.substr (0, tri.size () - 6), "truncated");
  EXPECT_THROW (io::readPly ("/nonexistent.ply"), InputError);
}

namespace
{
/** A binary PLY built by hand: n vertices (x y z float, plus a uchar "quality" and a double
  * "w"), then faces as lists with `count_type` counts and int32 indices, in either byte order. */
std::string
binaryPly (bool big_endian, int n, const std::vector<std::vector<std::int64_t>>& faces, const char* index_type = "int")
{
  std::string s = std::string ("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex " + std::to_string (n) +
                  "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar quality\nproperty double w\n"
                  "element face " +
                  std::to_string (faces.size ()) + "\nproperty list uchar " + index_type +
                  " vertex_indices\nend_header\n";
  const auto put = [&] (const void* p, std::size_t k) {
    std::string b (static_cast<const char*> (p), k);
    if (big_endian)
      std::reverse (b.begin (), b.end ());
    s += b;
  };
  for (int i = 0; i < n; ++i) {
    const float xyz[3] = {0.25f * i, 1.0f - 0.5f * i, 3.0f + i * i * 0.125f};
    for (float v : xyz)
      put (&v, 4);
    const std::uint8_t q = static_cast<std::uint8_t> (7 * i);
    put (&q, 1);
    const double w = -1.5 * i;
    put (&w, 8);
  }
  for (const auto& f : faces) {
    const std::uint8_t c = static_cast<std::uint8_t> (f.size ());
    put (&c, 1);
    for (std::int64_t v : f) {
      const std::int32_t i32 = static_cast<std::int32_t> (v);
      const std::uint32_t u32 = static_cast<std::uint32_t> (v);
      if (std::string (index_type) == "uint")
        put (&u32, 4);
      else
        put (&i32, 4);
    }
  }
  return s;
}
} // namespace

TEST (Ply, BinaryFastPathsMatchCheckedReads)
{
  // The binary reader loads fixed-size vertex elements at precomputed offsets and triangle
  // lists directly; anything irregular goes through the checked per-value reads. Both byte
  // orders against values written here; then faces that leave the fast path midway (a quad, a
  // bad index, the end of the file) give the results and messages of the checked reads.
  const int n = 6;
  std::vector<std::vector<std::int64_t>> faces;
  for (int f = 0; f < 40; ++f)
    faces.push_back ({f % n, (f + 1) % n, (f + 3) % n});
  for (bool be : {false, true})
    for (const char* it : {"int", "uint"}) {
      const io::PlyMesh m = io::parsePly (binaryPly (be, n, faces, it), "b.ply");
      ASSERT_EQ (m.positions.size (), std::size_t (n));
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ (m.positions[i], Eigen::Vector3f (0.25f * i, 1.0f - 0.5f * i, 3.0f + i * i * 0.125f)) << i;
        EXPECT_EQ (m.extra.at ("quality")[i], float (7 * i));
        EXPECT_EQ (m.extra.at ("w")[i], float (-1.5 * i));
      }
      ASSERT_EQ (m.triangles.size (), faces.size ());
      for (std::size_t f = 0; f < faces.size (); ++f)
        EXPECT_EQ (m.triangles[f], (std::array<std::int32_t, 3>{std::int32_t (faces[f][0]), std::int32_t (faces[f][1]),
                                                                std::int32_t (faces[f][2])}))
            << f;
    }
  // A quad at face 25: fanned with allow_polygons (faces after it still read), else refused.
  auto q = faces;
  q[25] = {0, 1, 2, 3};
  io::PlyReadOptions ro;
  ro.allow_polygons = true;
  const io::PlyMesh fan = io::parsePly (binaryPly (false, n, q), "q.ply", ro);
  ASSERT_EQ (fan.triangles.size (), faces.size () + 1);
  EXPECT_EQ (fan.triangles[25], (std::array<std::int32_t, 3>{0, 1, 2}));
  EXPECT_EQ (fan.triangles[26], (std::array<std::int32_t, 3>{0, 2, 3}));
  EXPECT_EQ (fan.triangles[27][0], faces[26][0]);
  EXPECT_EQ (fan.triangles.back ()[2], faces.back ()[2]);
  expectInputError (binaryPly (false, n, q), "face 25 has 4 vertices");
  // Bad indices at face 31 (negative, too large, beyond int32 as uint).
  for (const std::int64_t bad : {std::int64_t (-2), std::int64_t (n), std::int64_t (3000000000)}) {
    auto b = faces;
    b[31][1] = bad;
    expectInputError (binaryPly (false, n, b, bad > 2147483647 ? "uint" : "int"), "face 31 references vertex");
  }
  // Truncated inside face 12.
  const std::string full = binaryPly (false, n, faces);
  expectInputError (full.substr (0, full.size () - 27 * 13 - 5), "truncated");
}

TEST (Ply, FileViewReadsAsReadFile)
{
  const std::string dir = test::makeTempDir ("fileview");
  const std::string bytes = binaryPly (false, 4, {{0, 1, 2}});
  writeTextFileAtomic (dir + "/m.ply", bytes);
  writeTextFileAtomic (dir + "/empty", "");
  {
    const FileView v (dir + "/m.ply");
    EXPECT_EQ (std::string (v.bytes ()), bytes);
    const FileView e (dir + "/empty");
    EXPECT_TRUE (e.bytes ().empty ());
  }
  for (const std::string& p : {dir + "/missing.ply", dir}) {
    std::string want, got;
    try {
      readFile (p);
    }
    catch (const InputError& e) {
      want = e.what ();
    }
    try {
      FileView v (p);
    }
    catch (const InputError& e) {
      got = e.what ();
    }
    EXPECT_FALSE (want.empty ());
    EXPECT_EQ (got, want);
  }
  try {
    FileView v (dir + "/m.ply", 10);
    ADD_FAILURE () << "size limit ignored";
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("too large"), std::string::npos) << e.what ();
  }
}

TEST (Ply, TruncatedBinaryFixture)
{
  std::string bytes = readFile (test::sharedPath ("fixtures/superpoints/room.ply"));
  bytes.resize (bytes.size () - 7);
  expectInputError (bytes, "truncated");
}

TEST (PointCloudIO, PcdThroughPcl)
{
  pcl::PointCloud<pcl::PointXYZRGBNormal> c;
  for (int i = 0; i < 10; ++i) {
    pcl::PointXYZRGBNormal p;
    p.x = float (i);
    p.y = 2.f * i;
    p.z = -1.f;
    p.r = std::uint8_t (10 * i);
    p.g = 5;
    p.b = 6;
    p.normal_x = 0.f;
    p.normal_y = 1.f;
    p.normal_z = 0.f;
    c.push_back (p);
  }
  const std::string dir = test::makeTempDir ("pcd");
  pcl::io::savePCDFileBinary (dir + "/c.pcd", c);
  const io::PlyMesh m = io::readPointCloud (dir + "/c.pcd");
  ASSERT_EQ (m.size (), 10u);
  EXPECT_FLOAT_EQ (m.positions[3].y (), 6.f);
  ASSERT_EQ (m.normals.size (), 10u);
  EXPECT_FLOAT_EQ (m.normals[2].y (), 1.f);
  ASSERT_EQ (m.colors.size (), 10u);
  EXPECT_EQ (m.colors[4][0], 40);
  // The same through the PLY path.
  EXPECT_EQ (io::readPointCloud (test::sharedPath ("fixtures/superpoints/room.ply")).size (), 14930u);
  writeTextFileAtomic (dir + "/bad.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\n");
  EXPECT_THROW (io::readPointCloud (dir + "/bad.pcd"), InputError);
  EXPECT_THROW (io::readPointCloud (dir + "/c.xyz"), InputError);
  const std::string bytes = readFile (dir + "/c.pcd");
  writeTextFileAtomic (dir + "/trunc.pcd", bytes.substr (0, bytes.size () - 100));
  EXPECT_THROW (io::readPointCloud (dir + "/trunc.pcd"), InputError);
}
