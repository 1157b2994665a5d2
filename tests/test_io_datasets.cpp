// Dataset readers on the shared real samples (Replica room0 mini, ICL-NUIM living room),
// plus nerfstudio / COLMAP files derived from them, and every bad-input case.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/image.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

using namespace pcl::spnerf;
namespace fs = std::filesystem;

namespace
{
const std::string kReplica = test::sharedPath ("data/replica_room0_mini");
const std::string kICL = test::sharedPath ("data/icl_livingroom");

template <typename F>
std::string
expectInputError (F&& f, const std::string& file_needle, const std::string& problem_needle)
{
  try {
    f ();
  }
  catch (const InputError& e) {
    const std::string m = e.what ();
    EXPECT_NE (m.find (file_needle), std::string::npos) << "message does not name the file: " << m;
    EXPECT_NE (m.find (problem_needle), std::string::npos) << "message does not state the problem: " << m;
    return m;
  }
  ADD_FAILURE () << "no InputError (expected '" << problem_needle << "')";
  return "";
}

/** A tiny Replica-layout scene: 3 frames of 16x12. */
std::string
makeMiniReplica (const std::string& tag)
{
  const std::string root = test::makeTempDir (tag);
  fs::create_directories (root + "/sc/results");
  writeTextFileAtomic (root + "/cam_params.json",
                       R"({"camera": {"w":16,"h":12,"fx":10.0,"fy":10.0,"cx":7.5,"cy":5.5,"scale":6553.5}})");
  std::string traj;
  for (int i = 0; i < 3; ++i) {
    io::ImageRGB8 rgb (16, 12, std::uint8_t (40 * i));
    io::ImageGray16 d (16, 12, std::uint16_t (6553 + i));
    char buf[64];
    std::snprintf (buf, sizeof buf, "/sc/results/frame%06d.jpg", i);
    io::writeJPEG (root + buf, rgb);
    std::snprintf (buf, sizeof buf, "/sc/results/depth%06d.png", i);
    io::writePNG (root + buf, d);
    traj += "1 0 0 " + std::to_string (0.1 * i) + " 0 1 0 0 0 0 1 0 0 0 0 1\n";
  }
  writeTextFileAtomic (root + "/sc/traj.txt", traj);
  return root;
}
} // namespace

// ---------------------------------------------------------------------------------------
TEST (Replica, RealSampleKnownValues)
{
  const io::Scene s = io::loadScene (kReplica, io::DatasetFormat::Replica);
  EXPECT_EQ (s.name, "room0");
  ASSERT_EQ (s.images.size (), 20u);
  const io::Frame& f = s.images.frame (0);
  EXPECT_EQ (f.camera.width, 1200);
  EXPECT_EQ (f.camera.height, 680);
  EXPECT_FLOAT_EQ (f.camera.fx, 600.f);
  EXPECT_FLOAT_EQ (f.camera.cy, 339.5f);
  // traj.txt line 0 (camera-to-world, row-major).
  EXPECT_NEAR (f.c2w (0, 0), -0.32056962f, 1e-6);
  EXPECT_NEAR (f.c2w (0, 3), 3.45298742f, 1e-6);
  EXPECT_NEAR (f.c2w (2, 1), -0.88105234f, 1e-6);
  EXPECT_NEAR (f.c2w (1, 3), 0.45461101f, 1e-6);
  EXPECT_TRUE (s.images.hasDepth ());
  // Depth PNG value 29050 at (600, 340) (decoded independently) / 6553.5.
  const io::DepthImage d = s.images.loadDepth (0);
  EXPECT_NEAR (d.at (600, 340), 29050.f / 6553.5f, 1e-5);
  EXPECT_NEAR (d.at (100, 50), 9070.f / 6553.5f, 1e-5);
  // A colour pixel (libjpeg-turbo's djpeg gives (72,64,61); decoders may differ by a few levels).
  const io::ImageRGB8 rgb = s.images.loadRGB (0);
  EXPECT_NEAR (rgb.at (600, 340, 0), 72, 4);
  EXPECT_NEAR (rgb.at (600, 340, 1), 64, 4);
  EXPECT_NEAR (rgb.at (100, 50, 0), 218, 4);
  EXPECT_NEAR (rgb.at (100, 50, 2), 165, 4);
  EXPECT_EQ (fs::path (s.cloud_path).filename (), "points.ply");
}

TEST (Replica, SceneFolderFindsCamParamsInParent)
{
  const io::Scene s = io::loadScene (kReplica + "/room0", io::DatasetFormat::Replica);
  EXPECT_EQ (s.images.size (), 20u);
  EXPECT_EQ (s.name, "room0");
  EXPECT_FALSE (s.cloud_path.empty ());
}

TEST (Replica, DepthReprojectionUnderOneCentimetre)
{
  const io::Scene s = io::loadScene (kReplica, io::DatasetFormat::Replica);
  const double e = io::depthReprojectionError (s.images, {{0, 1}, {0, 5}, {5, 15}, {10, 19}}, 4);
  EXPECT_LT (e, 0.01);
  // The same check with the poses inverted (a wrong convention) must fail it.
  io::PosedImageSet wrong = s.images;
  for (std::size_t i = 0; i < wrong.size (); ++i)
    wrong.frame (i).c2w = wrong.frame (i).c2w.inverse ().eval ();
  EXPECT_GT (io::depthReprojectionError (wrong, {{0, 5}, {5, 15}}, 4), 0.02);
}

TEST (Replica, StrideAndMaxFrames)
{
  io::SceneLoadOptions o;
  o.stride = 3;
  o.max_frames = 4;
  const io::Scene s = io::loadScene (kReplica, io::DatasetFormat::Replica, o);
  ASSERT_EQ (s.images.size (), 4u);
  EXPECT_EQ (s.images.frame (1).name, "frame000003");
}

// ---------------------------------------------------------------------------------------
TEST (ICL, RealSampleKnownValues)
{
  const io::Scene s = io::loadScene (kICL, io::DatasetFormat::ICL);
  ASSERT_EQ (s.images.size (), 211u);
  const io::Frame& f0 = s.images.frame (0);
  EXPECT_EQ (f0.camera.width, 640);
  EXPECT_FLOAT_EQ (f0.camera.fx, 525.f);
  EXPECT_FLOAT_EQ (f0.camera.cx, 319.5f);
  EXPECT_TRUE (f0.c2w.isApprox (io::Pose::Identity (), 1e-6f));
  const io::Frame& f1 = s.images.frame (1);
  EXPECT_NEAR (f1.c2w (0, 2), 0.00415030f, 1e-7);
  EXPECT_NEAR (f1.c2w (1, 3), -0.02351636f, 1e-7);
  const io::DepthImage d = s.images.loadDepth (0);
  EXPECT_NEAR (d.at (320, 240), 2.198f, 1e-6); // PNG 2198 mm
  EXPECT_EQ (d.at (10, 10), 0.f);
  const io::ImageRGB8 rgb = s.images.loadRGB (0);
  EXPECT_NEAR (rgb.at (10, 10, 0), 176, 4);
  EXPECT_NEAR (rgb.at (10, 10, 2), 254, 4);
  EXPECT_FALSE (s.cloud_path.empty ());
  EXPECT_FALSE (s.mesh_path.empty ());
}

TEST (ICL, DepthReprojectionUnderOneCentimetre)
{
  const io::Scene s = io::loadScene (kICL, io::DatasetFormat::ICL);
  const double e = io::depthReprojectionError (s.images, {{0, 5}, {50, 55}, {100, 110}, {30, 60}}, 4);
  EXPECT_LT (e, 0.01);
}

// ---------------------------------------------------------------------------------------
// nerfstudio: a transforms.json written from the ICL poses in OpenGL axes and nerfstudio's
// pixel convention must come back as the same OpenCV cameras (and pass the depth check).
TEST (Nerfstudio, TransformsFromRealPosesRoundTrip)
{
  const io::Scene icl = io::loadScene (kICL, io::DatasetFormat::ICL);
  const std::string dir = test::makeTempDir ("ns");
  std::ostringstream js;
  js << std::setprecision (10);
  js << "{\"fl_x\": 525.0, \"fl_y\": 525.0, \"cx\": 320.0, \"cy\": 240.0, \"w\": 640, \"h\": 480,"
     << " \"depth_unit_scale_factor\": 0.001, \"frames\": [";
  const std::vector<std::size_t> ids = {0, 5, 50, 55};
  for (std::size_t k = 0; k < ids.size (); ++k) {
    const io::Frame& f = icl.images.frame (ids[k]);
    io::Pose gl = f.c2w;
    gl.col (1) *= -1.f;
    gl.col (2) *= -1.f;
    js << (k ? "," : "") << "{\"file_path\": \"" << f.rgb_path << "\", \"depth_file_path\": \"" << f.depth_path
       << "\", \"transform_matrix\": [";
    for (int r = 0; r < 4; ++r) {
      js << (r ? "," : "") << "[";
      for (int c = 0; c < 4; ++c)
        js << (c ? "," : "") << gl (r, c);
      js << "]";
    }
    js << "]}";
  }
  js << "]}";
  writeTextFileAtomic (dir + "/transforms.json", js.str ());
  const io::Scene s = io::loadScene (dir, io::DatasetFormat::Nerfstudio);
  ASSERT_EQ (s.images.size (), 4u);
  EXPECT_FLOAT_EQ (s.images.frame (0).camera.cx, 319.5f);
  EXPECT_TRUE (s.images.frame (2).c2w.isApprox (icl.images.frame (50).c2w, 1e-5f));
  EXPECT_LT (io::depthReprojectionError (s.images, {{0, 1}, {2, 3}}, 4), 0.01);

  // camera_angle_x form (instant-ngp), shared intrinsics, no extension in file_path.
  const std::string dir2 = test::makeTempDir ("ngp");
  io::writeJPEG (dir2 + "/r_0.jpg", io::ImageRGB8 (64, 48, 100));
  writeTextFileAtomic (dir2 + "/transforms.json", "{\"camera_angle_x\": 1.0, \"frames\": [{\"file_path\": \"./r_0\", "
                                                  "\"transform_matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}");
  const io::Scene n = io::loadScene (dir2, io::DatasetFormat::Nerfstudio);
  ASSERT_EQ (n.images.size (), 1u);
  EXPECT_NEAR (n.images.frame (0).camera.fx, 0.5 * 64 / std::tan (0.5), 1e-3);
  EXPECT_EQ (n.images.frame (0).camera.width, 64);
  // OpenGL identity = camera looking down -z with y up → OpenCV y and z flipped.
  EXPECT_FLOAT_EQ (n.images.frame (0).c2w (1, 1), -1.f);
  EXPECT_FLOAT_EQ (n.images.frame (0).c2w (2, 2), -1.f);
}

// ---------------------------------------------------------------------------------------
// COLMAP: a text model written from ICL poses (world-to-camera quaternions, pixel centres at
// +0.5) with 2D observations of back-projected depth points; the reader's cameras must
// reproject the 3D points onto their observations.
TEST (Colmap, TextModelFromRealPoses)
{
  const io::Scene icl = io::loadScene (kICL, io::DatasetFormat::ICL);
  const std::string dir = test::makeTempDir ("colmap");
  fs::create_directories (dir + "/sparse/0");
  fs::create_directories (dir + "/images");
  const std::vector<std::size_t> ids = {0, 30, 60};
  std::ostringstream cams, imgs, pts;
  cams << "# Camera list\n1 PINHOLE 640 480 525 525 320 240\n";
  imgs << std::setprecision (12);
  pts << std::setprecision (12);
  const io::DepthImage d0 = icl.images.loadDepth (0);
  std::vector<Eigen::Vector3f> world;
  for (int v = 40; v < 440; v += 80)
    for (int u = 40; u < 600; u += 80)
      if (d0.at (u, v) > 0.f)
        world.push_back (
            (icl.images.frame (0).c2w * icl.images.frame (0).camera.backproject (u, v, d0.at (u, v)).homogeneous ())
                .head<3> ());
  for (std::size_t k = 0; k < ids.size (); ++k) {
    const io::Frame& f = icl.images.frame (ids[k]);
    fs::copy_file (f.rgb_path, dir + "/images/" + fs::path (f.rgb_path).filename ().string ());
    const Eigen::Matrix4d w2c = f.c2w.cast<double> ().inverse ();
    const Eigen::Quaterniond q (Eigen::Matrix3d (w2c.topLeftCorner<3, 3> ()));
    imgs << (k + 1) << " " << q.w () << " " << q.x () << " " << q.y () << " " << q.z () << " " << w2c (0, 3) << " "
         << w2c (1, 3) << " " << w2c (2, 3) << " 1 " << fs::path (f.rgb_path).filename ().string () << "\n\n";
  }
  for (std::size_t i = 0; i < world.size (); ++i)
    pts << i + 1 << " " << world[i].x () << " " << world[i].y () << " " << world[i].z () << " 128 128 128 0.5\n";
  writeTextFileAtomic (dir + "/sparse/0/cameras.txt", cams.str ());
  writeTextFileAtomic (dir + "/sparse/0/images.txt", "# Image list\n" + imgs.str ());
  writeTextFileAtomic (dir + "/sparse/0/points3D.txt", pts.str ());

  const io::Scene s = io::loadScene (dir, io::DatasetFormat::Colmap);
  ASSERT_EQ (s.images.size (), 3u);
  ASSERT_EQ (s.sparse_points.size (), world.size ());
  EXPECT_FLOAT_EQ (s.images.frame (0).camera.cx, 319.5f);
  for (std::size_t k = 0; k < ids.size (); ++k)
    EXPECT_TRUE (s.images.frame (k).c2w.isApprox (icl.images.frame (ids[k]).c2w, 1e-5f)) << k;
  // Points seen from frame 0 project back onto the pixel they came from.
  const io::Frame& f = s.images.frame (0);
  std::size_t n = 0;
  for (int v = 40; v < 440; v += 80)
    for (int u = 40; u < 600; u += 80)
      if (d0.at (u, v) > 0.f) {
        const Eigen::Vector3f pc = (f.c2w.inverse () * s.sparse_points[n].homogeneous ()).head<3> ();
        const Eigen::Vector2f px = f.camera.project (pc);
        EXPECT_NEAR (px.x (), u, 1e-2);
        EXPECT_NEAR (px.y (), v, 1e-2);
        ++n;
      }
}

TEST (Colmap, DistortedCameraRejected)
{
  const std::string dir = test::makeTempDir ("colmap_bad");
  writeTextFileAtomic (dir + "/cameras.txt", "1 OPENCV 640 480 500 500 320 240 0.1 0 0 0\n");
  writeTextFileAtomic (dir + "/images.txt", "");
  expectInputError ([&] { io::loadScene (dir, io::DatasetFormat::Colmap); }, "cameras.txt", "distortion");
}

// ---------------------------------------------------------------------------------------
// Bad input: every case names the file and the problem.
TEST (BadInput, MissingFolderAndFiles)
{
  expectInputError ([] { io::loadScene ("/nonexistent/scene", io::DatasetFormat::Replica); }, "/nonexistent/scene",
                    "does not exist");
  const std::string root = makeMiniReplica ("bad_missing");
  fs::remove (root + "/cam_params.json");
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "cam_params.json", "missing");
  expectInputError ([&] { io::parseDatasetFormat ("kitti"); }, "--format", "unknown dataset format");
}

TEST (BadInput, TrajectoryWithWrongRowCount)
{
  const std::string root = makeMiniReplica ("bad_rows");
  writeTextFileAtomic (root + "/sc/traj.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "traj.txt", "has 2 poses but");
  writeTextFileAtomic (root + "/sc/traj.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n");
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "traj.txt", "expected 16 numbers");
}

TEST (BadInput, NonFiniteAndNonRigidPoses)
{
  const std::string root = makeMiniReplica ("bad_pose");
  const std::string ok = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
  writeTextFileAtomic (root + "/sc/traj.txt", ok + "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n" + ok);
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "traj.txt (frame 1)", "non-finite");
  writeTextFileAtomic (root + "/sc/traj.txt", ok + ok + "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "traj.txt (frame 2)", "not rigid");
  expectInputError ([] { io::parseTrajectoryLog ("0 0 1\n1 0 0 0\n0 1 0 0\n", "t.log"); }, "t.log", "truncated");
}

TEST (BadInput, BadFocalLength)
{
  const std::string root = makeMiniReplica ("bad_focal");
  writeTextFileAtomic (root + "/cam_params.json",
                       R"({"camera": {"w":16,"h":12,"fx":0.0,"fy":10.0,"cx":7.5,"cy":5.5,"scale":6553.5}})");
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "cam_params.json", "focal");
  writeTextFileAtomic (root + "/cam_params.json", R"({"camera": {"w":16,"h":12,"fx":-3})");
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "cam_params.json", "invalid JSON");
}

TEST (BadInput, ImageSizeDiffersFromIntrinsics)
{
  const std::string root = makeMiniReplica ("bad_size");
  io::writeJPEG (root + "/sc/results/frame000001.jpg", io::ImageRGB8 (20, 12, 0));
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "frame000001.jpg",
                    "image is 20x12 but the intrinsics say 16x12");
}

TEST (BadInput, TruncatedImages)
{
  const std::string root = makeMiniReplica ("bad_trunc");
  for (const char* f : {"/sc/results/frame000002.jpg", "/sc/results/depth000001.png"}) {
    const std::string p = root + f;
    std::string bytes = readFile (p);
    fs::copy_file (p, p + ".orig");
    writeTextFileAtomic (p, bytes.substr (0, bytes.size () / 2));
    expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, f, "truncated");
    fs::rename (p + ".orig", p);
  }
  EXPECT_NO_THROW (io::loadScene (root, io::DatasetFormat::Replica));
}

TEST (BadInput, JpegFillBytesBeforeStartMarker)
{
  // stb_image reads any number of 0xFF fill bytes before SOI (fuzz/regressions/fuzz_image/
  // jpeg_fill_bytes_before_soi_dht_257_codes.jpg): such a file must decode as the plain one, and
  // the Huffman-table check must still see its tables.
  const std::string root = makeMiniReplica ("jpeg_fill");
  const std::string plain = readFile (root + "/sc/results/frame000001.jpg");
  const std::string filled = std::string (80, '\xFF') + plain;
  const io::ImageRGB8 a = io::decodeImageRGB8 (plain, "plain.jpg");
  const io::ImageRGB8 b = io::decodeImageRGB8 (filled, "filled.jpg");
  EXPECT_EQ (a.width, b.width);
  EXPECT_EQ (a.height, b.height);
  EXPECT_EQ (a.data, b.data);

  const std::size_t dht = filled.find ("\xFF\xC4");
  ASSERT_NE (dht, std::string::npos);
  std::string bad = filled;
  for (std::size_t i = 0; i < 16; ++i) // 16 code counts of 0x20: 512 codes in one table
    bad[dht + 5 + i] = '\x20';
  expectInputError ([&] { io::decodeImageRGB8 (bad, "fill_dht.jpg"); }, "fill_dht.jpg", "Huffman table");
}

TEST (BadInput, PngWithEmptyDataChunk)
{
  // A zero-length IDAT before the image data is legal PNG; stb_image 2.27 would memcpy it to a
  // null pointer (fuzz/regressions/fuzz_image/png_empty_first_idat_chunk.png). It must decode
  // as the file without it.
  const std::string root = makeMiniReplica ("png_empty_idat");
  const std::string plain = readFile (root + "/sc/results/depth000001.png");
  const std::size_t idat = plain.find ("IDAT");
  ASSERT_NE (idat, std::string::npos);
  const std::string empty_chunk ("\0\0\0\0IDAT\x35\xAF\x06\x1E", 12); // length 0, CRC of "IDAT"
  const std::string with_empty = plain.substr (0, idat - 4) + empty_chunk + plain.substr (idat - 4);
  const io::ImageGray16 a = io::decodeImageGray16 (plain, "plain.png");
  const io::ImageGray16 b = io::decodeImageGray16 (with_empty, "empty_idat.png");
  EXPECT_EQ (a.width, b.width);
  EXPECT_EQ (a.data, b.data);
}

TEST (BadInput, PngChunkLongerThanTheFile)
{
  // fuzz/regressions/fuzz_image/png_idat_length_past_end_of_file.png: stb_image would grow its
  // buffer to the declared length (2 GiB for a 116-byte file) before reading.
  const std::string root = makeMiniReplica ("png_long_chunk");
  std::string bytes = readFile (root + "/sc/results/depth000001.png");
  const std::size_t idat = bytes.find ("IDAT");
  ASSERT_NE (idat, std::string::npos);
  bytes.replace (idat - 4, 4, std::string ("\x67\x00\x00\x1c", 4));
  expectInputError ([&] { io::decodeImageGray16 (bytes, "long_chunk.png"); }, "long_chunk.png",
                    "declares 1728053276 bytes");
}

TEST (BadInput, DepthWithWrongBitDepth)
{
  const std::string root = makeMiniReplica ("bad_bits");
  io::writePNG (root + "/sc/results/depth000000.png", io::ImageGray8 (16, 12, 5));
  expectInputError ([&] { io::loadScene (root, io::DatasetFormat::Replica); }, "depth000000.png", "16-bit");
  expectInputError ([&] { io::readDepthPNG (root + "/sc/results/depth000000.png", 1000.f); }, "depth000000.png",
                    "16-bit");
}

TEST (LabelFiles, ReplicaGroundTruthAndClassNames)
{
  const auto labels = eval::readLabelFile (test::sharedPath ("data/replica_labels/semantic_labels_room0.txt"));
  EXPECT_EQ (labels.size (), 954492u);
  const auto names = io::readClassNames (test::sharedPath ("data/replica_labels/replica_class_id_to_names.txt"));
  ASSERT_EQ (names.size (), 52u);
  EXPECT_EQ (names[0], "undefined");
  const std::string dir = test::makeTempDir ("labels");
  writeTextFileAtomic (dir + "/l.txt", "1\n2\nx3\n");
  expectInputError ([&] { eval::readLabelFile (dir + "/l.txt"); }, "l.txt", "line 3");
}

// ---------------------------------------------------------------------------------------
// ScanNet export layout (tests/data/scannet_mini, made from ICL frames 0, 5, 10).
TEST (ScanNet, MiniFixtureKnownValuesAndDepthCheck)
{
  const io::Scene s = io::loadScene (test::testDataPath ("scannet_mini/scene0000_00"), io::DatasetFormat::ScanNet);
  ASSERT_EQ (s.images.size (), 3u);
  const io::Frame& f = s.images.frame (1);
  EXPECT_EQ (f.camera.width, 320);
  EXPECT_FLOAT_EQ (f.camera.fx, 262.5f);
  EXPECT_FLOAT_EQ (f.camera.cx, 159.5f);
  EXPECT_EQ (f.depth_camera.width, 160);
  EXPECT_FLOAT_EQ (f.depth_camera.cx, 79.375f);
  const io::Scene icl = io::loadScene (kICL, io::DatasetFormat::ICL);
  EXPECT_TRUE (f.c2w.isApprox (icl.images.frame (5).c2w, 1e-6f));
  // Depth is resampled to the colour camera: pixel (160, 120) of the colour image sees the
  // ICL depth pixel (320, 240) up to the nearest-neighbour grid of the depth image.
  const io::DepthImage d = s.images.loadDepth (0);
  EXPECT_EQ (d.width, 320);
  EXPECT_NEAR (d.at (160, 120), icl.images.loadDepth (0).at (320, 240), 0.02);
  EXPECT_LT (io::depthReprojectionError (s.images, {{0, 1}, {1, 2}, {0, 2}}, 2), 0.01);
  EXPECT_FALSE (s.mesh_path.empty ());
  EXPECT_FALSE (s.point_labels_path.empty ());
}

TEST (ScanNet, MissingPoseIsAnError)
{
  const std::string dir = test::makeTempDir ("scannet_bad");
  fs::copy (test::testDataPath ("scannet_mini/scene0000_00"), dir + "/scene0000_00", fs::copy_options::recursive);
  fs::remove (dir + "/scene0000_00/pose/2.txt");
  expectInputError ([&] { io::loadScene (dir + "/scene0000_00", io::DatasetFormat::ScanNet); }, "pose/2.txt",
                    "missing pose");
}
