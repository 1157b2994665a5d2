/*
 * Tests of the built-in demo scene generator (pcl/spnerf/simulation/synthetic_scene.h).
 */
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

using namespace pcl::spnerf;

namespace
{
simulation::SyntheticSceneConfig
smallConfig (const std::string& layout = "living_room", std::uint64_t seed = 7)
{
  simulation::SyntheticSceneConfig c;
  c.seed = seed;
  c.width = 96;
  c.height = 72;
  c.views = 8;
  c.points = 20000;
  c.layout = layout;
  return c;
}

/** \brief One scene per layout, generated once for the whole test program. */
const simulation::SyntheticScene&
scene (const std::string& layout = "living_room")
{
  if (layout == "office") {
    static const simulation::SyntheticScene office = simulation::generateSyntheticScene (smallConfig ("office"));
    return office;
  }
  static const simulation::SyntheticScene living = simulation::generateSyntheticScene (smallConfig ("living_room"));
  return living;
}

float
median (std::vector<float> v)
{
  if (v.empty ())
    return std::numeric_limits<float>::infinity ();
  std::nth_element (v.begin (), v.begin () + v.size () / 2, v.end ());
  return v[v.size () / 2];
}

Eigen::Vector3f
toCamera (const io::Pose& c2w, const Eigen::Vector3f& x)
{
  const Eigen::Matrix3f R = c2w.block<3, 3> (0, 0);
  return R.transpose () * (x - c2w.block<3, 1> (0, 3));
}

Eigen::Vector3f
toWorld (const io::Pose& c2w, const Eigen::Vector3f& x)
{
  return c2w.block<3, 3> (0, 0) * x + c2w.block<3, 1> (0, 3);
}

/** \brief Inverse-depth bilinear interpolation (exact on planes); false when a neighbour has
  * no depth or the four neighbours are not on one class. */
bool
sampleDepth (const io::DepthImage& d, const io::LabelImage& l, float u, float v, float& z)
{
  const int x0 = static_cast<int> (std::floor (u)), y0 = static_cast<int> (std::floor (v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= d.width || y0 + 1 >= d.height)
    return false;
  const float fx = u - x0, fy = v - y0;
  float inv = 0.f;
  const int lab = l.at (x0, y0);
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const float zz = d.at (x0 + dx, y0 + dy);
      if (zz <= 0.f || l.at (x0 + dx, y0 + dy) != lab)
        return false;
      inv += (dx ? fx : 1.f - fx) * (dy ? fy : 1.f - fy) / zz;
    }
  z = 1.f / inv;
  return true;
}
} // namespace

TEST (SyntheticScene, SizesAndCamera)
{
  const simulation::SyntheticScene& s = scene ();
  const simulation::SyntheticSceneConfig c = smallConfig ();
  ASSERT_EQ (s.views (), 8u);
  ASSERT_EQ (s.rgb.size (), 8u);
  ASSERT_EQ (s.depth.size (), 8u);
  ASSERT_EQ (s.labels.size (), 8u);
  EXPECT_EQ (s.camera.width, 96);
  EXPECT_EQ (s.camera.height, 72);
  EXPECT_FLOAT_EQ (s.camera.fx, 0.8f * 96);
  EXPECT_FLOAT_EQ (s.camera.fy, 0.8f * 96);
  EXPECT_FLOAT_EQ (s.camera.cx, 47.5f);
  EXPECT_FLOAT_EQ (s.camera.cy, 35.5f);
  EXPECT_EQ (s.cloud.size (), static_cast<std::size_t> (c.points));
  EXPECT_EQ (s.cloud.normals.size (), s.cloud.size ());
  EXPECT_EQ (s.cloud.colors.size (), s.cloud.size ());
  EXPECT_EQ (s.cloud.labels.size (), s.cloud.size ());
  EXPECT_GE (s.class_names.size (), 10u);
  EXPECT_LE (s.class_names.size (), 14u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ (s.rgb[i].width, 96);
    EXPECT_EQ (s.depth[i].height, 72);
    // a valid rigid camera-to-world pose, OpenCV axes: the camera looks roughly level
    // (forward z has a small negative world z), and its image "down" points down
    EXPECT_NO_THROW (io::validatePose (s.poses[i], "pose", 1e-4f));
    const Eigen::Vector3f fwd = s.poses[i].block<3, 1> (0, 2), down = s.poses[i].block<3, 1> (0, 1);
    EXPECT_LT (fwd.z (), 0.f);
    EXPECT_GT (fwd.z (), -0.6f);
    EXPECT_LT (down.z (), -0.7f);
    const Eigen::Vector3f t = s.poses[i].block<3, 1> (0, 3);
    EXPECT_GT (t.z (), 1.25f);
    EXPECT_LT (t.z (), 1.65f);
    EXPECT_TRUE ((t.array () > s.room_min.array ()).all () && (t.array () < s.room_max.array ()).all ());
    // every pixel hits something inside the closed room
    for (std::size_t p = 0; p < s.depth[i].data.size (); ++p) {
      ASSERT_GT (s.depth[i].data[p], 0.f);
      ASSERT_GE (s.labels[i].data[p], 0);
    }
  }
  // mesh: labeled, a sensible size, valid indices
  EXPECT_GT (s.mesh.size (), 20000u);
  EXPECT_LT (s.mesh.size (), 200000u);
  EXPECT_EQ (s.mesh.labels.size (), s.mesh.size ());
  EXPECT_EQ (s.mesh.normals.size (), s.mesh.size ());
  for (const auto& t : s.mesh.triangles)
    for (int k = 0; k < 3; ++k)
      ASSERT_LT (static_cast<std::size_t> (t[k]), s.mesh.size ());
}

TEST (SyntheticScene, DefaultMeshSize)
{
  // the mesh does not depend on the image or point settings
  simulation::SyntheticSceneConfig c = smallConfig ();
  c.views = 1;
  c.points = 10;
  c.width = c.height = 8;
  const simulation::SyntheticScene s = simulation::generateSyntheticScene (c);
  EXPECT_EQ (s.mesh.size (), scene ().mesh.size ());
  EXPECT_GT (s.mesh.size (), 50000u);
  EXPECT_LT (s.mesh.size (), 150000u);
}

TEST (SyntheticScene, Deterministic)
{
  const simulation::SyntheticScene again = simulation::generateSyntheticScene (smallConfig ());
  const simulation::SyntheticScene& s = scene ();
  ASSERT_EQ (again.views (), s.views ());
  for (std::size_t i = 0; i < s.views (); ++i) {
    EXPECT_EQ (again.rgb[i].data, s.rgb[i].data);
    EXPECT_EQ (again.depth[i].data, s.depth[i].data);
    EXPECT_EQ (again.labels[i].data, s.labels[i].data);
    EXPECT_TRUE (again.poses[i] == s.poses[i]);
  }
  EXPECT_EQ (again.cloud.positions, s.cloud.positions);
  EXPECT_EQ (again.cloud.colors, s.cloud.colors);
  EXPECT_EQ (again.cloud.labels, s.cloud.labels);
  EXPECT_EQ (again.mesh.positions, s.mesh.positions);
  EXPECT_EQ (again.mesh.triangles, s.mesh.triangles);

  const simulation::SyntheticScene other = simulation::generateSyntheticScene (smallConfig ("living_room", 8));
  EXPECT_NE (other.rgb[0].data, s.rgb[0].data);
  EXPECT_NE (other.cloud.positions, s.cloud.positions);
  EXPECT_FALSE (other.poses[0] == s.poses[0]);
  // the layouts differ
  EXPECT_NE (scene ("office").rgb[0].data, s.rgb[0].data);
}

TEST (SyntheticScene, EveryClassVisible)
{
  for (const std::string layout : {"living_room", "office"}) {
    const simulation::SyntheticScene& s = scene (layout);
    const int nc = static_cast<int> (s.class_names.size ());
    std::vector<std::size_t> in_images (nc, 0), in_cloud (nc, 0), in_mesh (nc, 0);
    for (const io::LabelImage& l : s.labels)
      for (const std::int32_t v : l.data) {
        ASSERT_GE (v, 0);
        ASSERT_LT (v, nc);
        ++in_images[v];
      }
    for (const std::int32_t v : s.cloud.labels) {
      ASSERT_GE (v, 0);
      ASSERT_LT (v, nc);
      ++in_cloud[v];
    }
    for (const std::int32_t v : s.mesh.labels)
      ++in_mesh[v];
    for (int k = 0; k < nc; ++k) {
      EXPECT_GT (in_images[k], 10u) << layout << ": class " << s.class_names[k] << " not in the images";
      EXPECT_GT (in_cloud[k], 20u) << layout << ": class " << s.class_names[k] << " not in the cloud";
      EXPECT_GT (in_mesh[k], 20u) << layout << ": class " << s.class_names[k] << " not in the mesh";
    }
  }
}

TEST (SyntheticScene, DepthReprojectionIsExact)
{
  const simulation::SyntheticScene& s = scene ();
  const io::PinholeCamera& cam = s.camera;
  for (std::size_t i = 0; i + 1 < s.views (); ++i) {
    const std::size_t j = i + 1;
    std::vector<float> err, err_ray;
    for (int y = 0; y < cam.height; y += 2)
      for (int x = 0; x < cam.width; x += 2) {
        const float z = s.depth[i].at (x, y);
        if (z <= 0.f)
          continue;
        const Eigen::Vector3f X =
            toWorld (s.poses[i], cam.backproject (static_cast<float> (x), static_cast<float> (y), z));
        const Eigen::Vector3f pj = toCamera (s.poses[j], X);
        if (pj.z () < 0.1f)
          continue;
        const Eigen::Vector2f uv = cam.project (pj);
        float zj;
        if (!sampleDepth (s.depth[j], s.labels[j], uv.x (), uv.y (), zj))
          continue;
        if (zj < pj.z () - 0.05f)
          continue; // occluded in view j
        err.push_back (std::abs (zj - pj.z ()));
        if (err_ray.size () < 60) {
          // the exact ray through (u, v): a 1x1 camera whose pixel centre is (u, v)
          io::PinholeCamera one = cam;
          one.width = one.height = 1;
          one.cx = cam.cx - uv.x ();
          one.cy = cam.cy - uv.y ();
          io::DepthImage d1;
          simulation::renderSyntheticView (s, one, s.poses[j], nullptr, &d1, nullptr);
          if (std::abs (d1.at (0, 0) - pj.z ()) < 0.05f || d1.at (0, 0) > pj.z ())
            err_ray.push_back (std::abs (d1.at (0, 0) - pj.z ()));
        }
      }
    ASSERT_GT (err.size (), 100u) << "frames " << i << ", " << j;
    EXPECT_LT (median (err), 1e-3f) << "frames " << i << ", " << j;
    ASSERT_GT (err_ray.size (), 30u);
    EXPECT_LT (median (err_ray), 1e-4f) << "frames " << i << ", " << j;
  }
}

TEST (SyntheticScene, CloudLiesOnRenderedSurfaces)
{
  for (const std::string layout : {"living_room", "office"}) {
    const simulation::SyntheticScene& s = scene (layout);
    const io::PinholeCamera& cam = s.camera;
    std::size_t visible = 0, close = 0, same_label = 0, exact_tested = 0, exact_close = 0;
    for (std::size_t v = 0; v < s.views (); v += 2) {
      for (std::size_t i = 0; i < s.cloud.size (); ++i) {
        const Eigen::Vector3f p = toCamera (s.poses[v], s.cloud.positions[i]);
        if (p.z () < 0.1f)
          continue;
        const Eigen::Vector2f uv = cam.project (p);
        const int x = static_cast<int> (std::lround (uv.x ())), y = static_cast<int> (std::lround (uv.y ()));
        if (x < 0 || y < 0 || x >= cam.width || y >= cam.height)
          continue;
        // facing the camera
        const Eigen::Vector3f n = s.poses[v].block<3, 3> (0, 0).transpose () * s.cloud.normals[i];
        if (n.dot (p) > -0.2f * p.norm ())
          continue;
        const float z = s.depth[v].at (x, y);
        if (z < p.z () - 0.05f)
          continue; // occluded
        ++visible;
        // nearest pixel: within a few pixel footprints at grazing angles
        if (std::abs (z - p.z ()) < 0.03f)
          ++close;
        if (s.labels[v].at (x, y) == s.cloud.labels[i])
          ++same_label;
        if (exact_tested < 400 && i % 7 == 0) {
          // the exact ray through the projection: visible points lie on the surface
          io::PinholeCamera one = cam;
          one.width = one.height = 1;
          one.cx = cam.cx - uv.x ();
          one.cy = cam.cy - uv.y ();
          io::DepthImage d1;
          simulation::renderSyntheticView (s, one, s.poses[v], nullptr, &d1, nullptr);
          if (d1.at (0, 0) > p.z () - 0.005f) {
            ++exact_tested;
            exact_close += std::abs (d1.at (0, 0) - p.z ()) < 1e-4f;
          }
        }
      }
    }
    ASSERT_GT (visible, 5000u) << layout;
    EXPECT_GT (static_cast<double> (close) / visible, 0.85) << layout;
    EXPECT_GT (static_cast<double> (same_label) / visible, 0.85) << layout;
    ASSERT_GT (exact_tested, 300u) << layout;
    EXPECT_GT (static_cast<double> (exact_close) / exact_tested, 0.99) << layout;
  }
}

TEST (SyntheticScene, NormalsUnitAndPointsInsideRoom)
{
  const simulation::SyntheticScene& s = scene ();
  const Eigen::Vector3f centre = 0.5f * (s.room_min + s.room_max);
  std::size_t toward_centre = 0, walls = 0;
  for (std::size_t i = 0; i < s.cloud.size (); ++i) {
    ASSERT_NEAR (s.cloud.normals[i].norm (), 1.f, 1e-4f);
    const Eigen::Vector3f& p = s.cloud.positions[i];
    ASSERT_TRUE ((p.array () >= s.room_min.array () - 1e-4f).all () &&
                 (p.array () <= s.room_max.array () + 1e-4f).all ());
    if (s.cloud.labels[i] <= 2) { // wall, floor, ceiling: normals point into the room
      ++walls;
      toward_centre += s.cloud.normals[i].dot (centre - p) > 0.f;
    }
  }
  EXPECT_GT (walls, 5000u);
  EXPECT_EQ (toward_centre, walls);
  for (const auto& n : s.mesh.normals)
    ASSERT_NEAR (n.norm (), 1.f, 1e-4f);
  // triangles wind counter-clockwise seen from outside: the face normal agrees with the
  // vertex normals
  std::size_t agree = 0;
  for (const auto& t : s.mesh.triangles) {
    const Eigen::Vector3f& a = s.mesh.positions[t[0]];
    const Eigen::Vector3f fn = (s.mesh.positions[t[1]] - a).cross (s.mesh.positions[t[2]] - a);
    agree += fn.dot (s.mesh.normals[t[0]] + s.mesh.normals[t[1]] + s.mesh.normals[t[2]]) > 0.f;
  }
  EXPECT_EQ (agree, s.mesh.triangles.size ());
}

TEST (SyntheticScene, WritesReplicaLayout)
{
  const simulation::SyntheticScene& s = scene ();
  const std::string dir = test::makeTempDir ("synthetic_scene") + "/out";
  simulation::writeSyntheticScene (s, dir);
  for (const std::string f : {"cam_params.json", "demo/traj.txt", "demo/results/frame000000.jpg",
                              "demo/results/depth000007.png", "demo/labels/label000007.png", "points.ply",
                              "demo_mesh.ply", "semantic_labels_demo.txt", "class_names.txt", "contact_sheet.png"})
    EXPECT_TRUE (isRegularFile (dir + "/" + f)) << f;
  EXPECT_FALSE (isRegularFile (dir + "/demo/results/frame000008.jpg"));

  const std::string js = readFile (dir + "/cam_params.json");
  EXPECT_NE (js.find ("\"w\": 96"), std::string::npos) << js;
  EXPECT_NE (js.find ("\"scale\": 6553.5"), std::string::npos) << js;

  // traj.txt: one line of 16 numbers per frame, row-major, equal to the poses
  {
    std::istringstream in (readFile (dir + "/demo/traj.txt"));
    std::string line;
    std::size_t rows = 0;
    while (std::getline (in, line)) {
      std::istringstream ls (line);
      std::vector<float> v;
      float f;
      while (ls >> f)
        v.push_back (f);
      ASSERT_EQ (v.size (), 16u);
      for (int k = 0; k < 16; ++k)
        EXPECT_NEAR (v[k], s.poses[rows](k / 4, k % 4), 1e-6f);
      ++rows;
    }
    EXPECT_EQ (rows, s.views ());
  }

  // 16-bit PNGs decode back
  const io::ImageGray16 raw = io::readImageGray16 (dir + "/demo/results/depth000003.png");
  const io::DepthImage d = io::readDepthPNG (dir + "/demo/results/depth000003.png", 6553.5f);
  const io::ImageGray16 lab = io::readImageGray16 (dir + "/demo/labels/label000003.png");
  ASSERT_EQ (raw.width, 96);
  ASSERT_EQ (lab.height, 72);
  for (std::size_t p = 0; p < raw.data.size (); ++p) {
    ASSERT_EQ (raw.data[p], static_cast<std::uint16_t> (std::lround (s.depth[3].data[p] * 6553.5)));
    ASSERT_NEAR (d.data[p], s.depth[3].data[p], 0.6f / 6553.5f);
    ASSERT_EQ (static_cast<int> (lab.data[p]), s.labels[3].data[p] + 1);
  }
  const io::ImageRGB8 jpg = io::readImageRGB8 (dir + "/demo/results/frame000003.jpg");
  ASSERT_EQ (jpg.width, 96);
  double diff = 0.0;
  for (std::size_t p = 0; p < jpg.data.size (); ++p)
    diff += std::abs (static_cast<int> (jpg.data[p]) - static_cast<int> (s.rgb[3].data[p]));
  EXPECT_LT (diff / jpg.data.size (), 6.0);

  // the cloud and its labels
  const io::PlyMesh cloud = io::readPly (dir + "/points.ply");
  ASSERT_EQ (cloud.size (), s.cloud.size ());
  EXPECT_EQ (cloud.labels, s.cloud.labels);
  EXPECT_EQ (cloud.colors, s.cloud.colors);
  EXPECT_EQ (cloud.normals.size (), cloud.size ());
  {
    std::istringstream in (readFile (dir + "/semantic_labels_demo.txt"));
    std::vector<std::int32_t> v;
    int x;
    while (in >> x)
      v.push_back (x);
    EXPECT_EQ (v, s.cloud.labels);
  }
  const io::PlyMesh mesh = io::readPly (dir + "/demo_mesh.ply");
  EXPECT_EQ (mesh.size (), s.mesh.size ());
  EXPECT_EQ (mesh.triangles.size (), s.mesh.triangles.size ());
  EXPECT_EQ (mesh.labels, s.mesh.labels);
  {
    std::istringstream in (readFile (dir + "/class_names.txt"));
    std::vector<std::string> names;
    std::string n;
    while (std::getline (in, n))
      names.push_back (n);
    EXPECT_EQ (names, s.class_names);
  }
  int w, h, ch, bits;
  io::readImageInfo (dir + "/contact_sheet.png", w, h, ch, bits);
  EXPECT_EQ (w, 8 * 162 + 2);
  EXPECT_EQ (h, 122 + 2);
}

TEST (SyntheticScene, SceneNameAndPosedImageSet)
{
  simulation::SyntheticSceneConfig c = smallConfig ("office");
  c.views = 3;
  c.points = 500;
  c.name = "office0";
  const simulation::SyntheticScene s = simulation::generateSyntheticScene (c);
  const std::string dir = test::makeTempDir ("synthetic_scene_name");
  simulation::writeSyntheticScene (s, dir);
  EXPECT_TRUE (isRegularFile (dir + "/office0/traj.txt"));
  EXPECT_TRUE (isRegularFile (dir + "/office0/results/depth000002.png"));
  EXPECT_TRUE (isRegularFile (dir + "/office0_mesh.ply"));
  EXPECT_TRUE (isRegularFile (dir + "/semantic_labels_office0.txt"));

  const io::PosedImageSet set = simulation::toPosedImageSet (s);
  ASSERT_EQ (set.size (), 3u);
  EXPECT_TRUE (set.hasDepth ());
  EXPECT_TRUE (set.hasLabels ());
  EXPECT_EQ (set.frame (1).name, "frame000001");
  EXPECT_TRUE (set.frame (2).c2w == s.poses[2]);
  EXPECT_EQ (set.loadRGB (1).data, s.rgb[1].data);
  EXPECT_EQ (set.loadDepth (2).data, s.depth[2].data);
  EXPECT_EQ (set.loadLabels (0).data, s.labels[0].data);
}

TEST (SyntheticScene, RewriteRemovesStaleFrames)
{
  simulation::SyntheticSceneConfig c = smallConfig ();
  c.points = 200;
  c.views = 5;
  const std::string dir = test::makeTempDir ("synthetic_scene_rewrite");
  simulation::writeSyntheticScene (simulation::generateSyntheticScene (c), dir);
  EXPECT_TRUE (isRegularFile (dir + "/demo/results/frame000004.jpg"));
  c.views = 2;
  simulation::writeSyntheticScene (simulation::generateSyntheticScene (c), dir);
  EXPECT_TRUE (isRegularFile (dir + "/demo/results/frame000001.jpg"));
  for (const std::string f :
       {"demo/results/frame000002.jpg", "demo/results/depth000004.png", "demo/labels/label000003.png"})
    EXPECT_FALSE (isRegularFile (dir + "/" + f)) << f;
  EXPECT_EQ (io::loadScene (dir, io::DatasetFormat::Synthetic).images.size (), 2u);
}

TEST (SyntheticScene, IndependentOfThreadCount)
{
#ifdef _OPENMP
  const int threads = omp_get_max_threads ();
  omp_set_num_threads (1);
  const simulation::SyntheticScene one = simulation::generateSyntheticScene (smallConfig ());
  omp_set_num_threads (std::max (2, threads));
  const simulation::SyntheticScene many = simulation::generateSyntheticScene (smallConfig ());
  omp_set_num_threads (threads);
  for (std::size_t i = 0; i < one.views (); ++i) {
    EXPECT_EQ (one.rgb[i].data, many.rgb[i].data);
    EXPECT_EQ (one.depth[i].data, many.depth[i].data);
  }
  EXPECT_EQ (one.cloud.positions, many.cloud.positions);
#else
  GTEST_SKIP () << "built without OpenMP";
#endif
}

TEST (SyntheticScene, BadConfig)
{
  simulation::SyntheticSceneConfig c = smallConfig ();
  c.layout = "garage";
  EXPECT_THROW (simulation::generateSyntheticScene (c), InputError);
  c = smallConfig ();
  c.views = 0;
  EXPECT_THROW (simulation::generateSyntheticScene (c), InputError);
  c = smallConfig ();
  c.width = -3;
  EXPECT_THROW (simulation::generateSyntheticScene (c), InputError);
}

TEST (SyntheticScene, ReloadsThroughTheReplicaReader)
{
  const simulation::SyntheticScene& s = scene ("office");
  const std::string dir = test::makeTempDir ("synthetic_scene_reload");
  simulation::writeSyntheticScene (s, dir);
  const io::Scene r = io::loadScene (dir, io::DatasetFormat::Synthetic);
  ASSERT_EQ (r.images.size (), s.views ());
  EXPECT_EQ (r.name, "demo");
  EXPECT_TRUE (r.images.hasDepth ());
  EXPECT_TRUE (r.images.hasLabels ());
  const io::Frame& f = r.images.frame (5);
  EXPECT_EQ (f.camera.width, s.camera.width);
  EXPECT_FLOAT_EQ (f.camera.fx, s.camera.fx);
  EXPECT_FLOAT_EQ (f.camera.cy, s.camera.cy);
  EXPECT_TRUE (f.c2w.isApprox (s.poses[5], 1e-6f));
  const io::DepthImage d = r.images.loadDepth (5);
  for (std::size_t p = 0; p < d.data.size (); ++p)
    ASSERT_NEAR (d.data[p], s.depth[5].data[p], 0.6f / 6553.5f);
  EXPECT_EQ (r.images.loadLabels (5).data, s.labels[5].data);
  EXPECT_FALSE (r.cloud_path.empty ());
  EXPECT_FALSE (r.mesh_path.empty ());
  EXPECT_FALSE (r.point_labels_path.empty ());
  EXPECT_FALSE (r.class_names_path.empty ());
  EXPECT_EQ (io::readClassNames (r.class_names_path), s.class_names);
  EXPECT_NE (r.point_labels_path.find ("semantic_labels_demo.txt"), std::string::npos) << r.point_labels_path;
  // the written (quantised) depth reprojects between neighbouring views to well under 1 cm
  const double err = io::depthReprojectionError (r.images, {{0, 1}, {2, 3}, {4, 5}}, 2);
  EXPECT_LT (err, 0.01);
}

TEST (SyntheticScene, ImperfectGeometryStatistics)
{
  // Depth noise σ(z) = depth_noise · z², holes as an exact fraction of the hit pixels, pose
  // jitter of the set size; images rendered from the true poses, so colour and labels are the
  // clean scene's.
  simulation::SyntheticSceneConfig c = smallConfig ();
  c.width = 64;
  c.height = 48;
  c.views = 150;
  c.points = 2000;
  simulation::SyntheticSceneConfig n = c;
  n.depth_noise = 0.01f;
  n.depth_holes = 0.06f;
  n.pose_jitter_translation = 0.02f;
  n.pose_jitter_rotation = 0.8f;
  const simulation::SyntheticScene clean = simulation::generateSyntheticScene (c);
  const simulation::SyntheticScene noisy = simulation::generateSyntheticScene (n);
  ASSERT_EQ (noisy.views (), clean.views ());
  double r = 0, r2 = 0;
  long valid = 0, hits = 0, holes = 0, hole_nbr = 0, hole_nbr_holes = 0;
  for (std::size_t i = 0; i < clean.views (); ++i) {
    EXPECT_EQ (noisy.rgb[i].data, clean.rgb[i].data);
    EXPECT_EQ (noisy.labels[i].data, clean.labels[i].data);
    EXPECT_TRUE (noisy.true_poses[i].isApprox (clean.poses[i], 0.f));
    EXPECT_TRUE (clean.true_poses[i].isApprox (clean.poses[i], 0.f));
    const io::DepthImage& d = noisy.depth[i];
    const io::DepthImage& t = clean.depth[i];
    long view_hits = 0, view_holes = 0;
    for (int y = 0; y < d.height; ++y)
      for (int x = 0; x < d.width; ++x) {
        const float z = t.at (x, y);
        if (!(z > 0.f)) {
          ASSERT_EQ (d.at (x, y), 0.f); // no depth where nothing was hit
          continue;
        }
        ++view_hits;
        if (d.at (x, y) == 0.f) {
          ++view_holes;
          // holes come in blobs: most 4-neighbours of a hole (that hit something) are holes
          for (const auto& o : {std::pair<int, int> (1, 0), {-1, 0}, {0, 1}, {0, -1}}) {
            const int xx = x + o.first, yy = y + o.second;
            if (xx < 0 || yy < 0 || xx >= d.width || yy >= d.height || !(t.at (xx, yy) > 0.f))
              continue;
            ++hole_nbr;
            hole_nbr_holes += d.at (xx, yy) == 0.f;
          }
          continue;
        }
        const double e = (double (d.at (x, y)) - z) / (double (z) * z);
        r += e;
        r2 += e * e;
        ++valid;
      }
    // exactly round(holes · hits) per view
    EXPECT_EQ (view_holes, std::lround (0.06 * double (view_hits)));
    hits += view_hits;
    holes += view_holes;
  }
  ASSERT_GT (valid, 100000);
  const double mean = r / valid, sd = std::sqrt (r2 / valid - mean * mean);
  EXPECT_NEAR (mean, 0.0, 0.0005);
  EXPECT_NEAR (sd, 0.01, 0.0005);
  EXPECT_NEAR (double (holes) / double (hits), 0.06, 0.002);
  EXPECT_GT (double (hole_nbr_holes) / double (hole_nbr), 0.6);
  // pose jitter: per-axis std of the position error and of the rotation error (camera frame)
  double t2 = 0, w2 = 0;
  for (std::size_t i = 0; i < noisy.views (); ++i) {
    const io::Pose& J = noisy.poses[i];
    const io::Pose& T = noisy.true_poses[i];
    t2 += (J.block<3, 1> (0, 3) - T.block<3, 1> (0, 3)).squaredNorm ();
    const Eigen::Matrix3f dR = T.block<3, 3> (0, 0).transpose () * J.block<3, 3> (0, 0);
    const Eigen::AngleAxisf aa (dR);
    w2 += double (aa.angle ()) * aa.angle ();
    EXPECT_NEAR ((J.block<3, 3> (0, 0).transpose () * J.block<3, 3> (0, 0) - Eigen::Matrix3f::Identity ()).norm (), 0.f,
                 1e-5f);
  }
  const double views = double (noisy.views ());
  // 450 samples each: the std estimates are within ~10 % (4 standard errors of 3.3 %)
  EXPECT_NEAR (std::sqrt (t2 / (3 * views)), 0.02, 0.02 * 0.14);
  EXPECT_NEAR (std::sqrt (w2 / (3 * views)) * 180.0 / M_PI, 0.8, 0.8 * 0.14);
  // the same config gives the same scene
  const simulation::SyntheticScene again = simulation::generateSyntheticScene (n);
  EXPECT_EQ (again.depth[3].data, noisy.depth[3].data);
  EXPECT_TRUE (again.poses[7].isApprox (noisy.poses[7], 0.f));
  // the clean streams are untouched: a clean scene's cloud is the same either way
  EXPECT_EQ (noisy.cloud.positions, clean.cloud.positions);
  // bad values
  simulation::SyntheticSceneConfig b = c;
  b.depth_holes = 1.f;
  EXPECT_THROW (simulation::generateSyntheticScene (b), InputError);
  b = c;
  b.pose_jitter_rotation = -1.f;
  EXPECT_THROW (simulation::generateSyntheticScene (b), InputError);
}
