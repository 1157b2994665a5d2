// Builds tests/data/scannet_mini: a tiny ScanNet-export-layout scene made from 3 ICL-NUIM
// living-room frames (CC BY 3.0). Colour is box-downsampled 2x (320x240), depth is sampled
// every 4th pixel (160x120) with its own intrinsics, exactly as ScanNet's color/depth
// resolutions differ. The mesh is the part of the ICL TSDF mesh inside a small box, with a
// per-vertex label (1 = floor-like, 2 = wall-like, 0 = other, from the normal).
// Build and run (from the repository root, after building the library):
//   g++ -std=c++17 -O2 -Ipcl_spnerf/include -I/usr/include/eigen3 tests/tools/make_scannet_mini.cpp \
//       -Lbuild/pcl_spnerf -lpcl_spnerf -Wl,-rpath,build/pcl_spnerf -o /tmp/make_scannet_mini
//   /tmp/make_scannet_mini ../shared/data/icl_livingroom tests/data/scannet_mini/scene0000_00
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

using namespace pcl::spnerf;
namespace fs = std::filesystem;

static std::string
mat4 (const Eigen::Matrix4f& m)
{
  std::ostringstream s;
  s.precision (9);
  for (int r = 0; r < 4; ++r)
    s << m (r, 0) << " " << m (r, 1) << " " << m (r, 2) << " " << m (r, 3) << "\n";
  return s.str ();
}

int
main (int argc, char** argv)
{
  const io::Scene icl = io::loadScene (argv[1], io::DatasetFormat::ICL);
  const fs::path out = argv[2];
  for (const char* d : {"color", "depth", "pose", "intrinsic"})
    fs::create_directories (out / d);
  const io::PinholeCamera& c = icl.images.frame (0).camera;
  Eigen::Matrix4f Kc = Eigen::Matrix4f::Identity (), Kd = Eigen::Matrix4f::Identity ();
  Kc (0, 0) = c.fx / 2;
  Kc (1, 1) = c.fy / 2;
  Kc (0, 2) = (c.cx - 0.5f) / 2;
  Kc (1, 2) = (c.cy - 0.5f) / 2;
  Kd (0, 0) = c.fx / 4;
  Kd (1, 1) = c.fy / 4;
  Kd (0, 2) = (c.cx - 2.f) / 4;
  Kd (1, 2) = (c.cy - 2.f) / 4;
  writeTextFileAtomic ((out / "intrinsic/intrinsic_color.txt").string (), mat4 (Kc));
  writeTextFileAtomic ((out / "intrinsic/intrinsic_depth.txt").string (), mat4 (Kd));
  const int ids[3] = {0, 5, 10};
  for (int k = 0; k < 3; ++k) {
    const io::ImageRGB8 rgb = icl.images.loadRGB (ids[k]);
    io::ImageRGB8 small (320, 240);
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x)
        for (int ch = 0; ch < 3; ++ch)
          small.at (x, y, ch) = std::uint8_t ((rgb.at (2 * x, 2 * y, ch) + rgb.at (2 * x + 1, 2 * y, ch) +
                                               rgb.at (2 * x, 2 * y + 1, ch) + rgb.at (2 * x + 1, 2 * y + 1, ch) + 2) /
                                              4);
    const io::ImageGray16 raw = io::readImageGray16 (icl.images.frame (ids[k]).depth_path);
    io::ImageGray16 d (160, 120);
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 160; ++x)
        d.at (x, y) = raw.at (4 * x + 2, 4 * y + 2);
    io::writeJPEG ((out / "color" / (std::to_string (k) + ".jpg")).string (), small, 92);
    io::writePNG ((out / "depth" / (std::to_string (k) + ".png")).string (), d);
    writeTextFileAtomic ((out / "pose" / (std::to_string (k) + ".txt")).string (),
                         mat4 (icl.images.frame (ids[k]).c2w));
  }
  // Crop of the ICL mesh: triangles whose vertices all lie in a box in front of frame 0.
  const io::PlyMesh m = io::readPly (icl.mesh_path);
  const Eigen::Vector3f lo (-0.35f, -0.6f, 1.8f), hi (0.25f, 0.45f, 2.8f);
  std::vector<int> remap (m.size (), -1);
  io::PlyMesh crop;
  for (const auto& t : m.triangles) {
    bool inside = true;
    for (int k = 0; k < 3; ++k)
      inside = inside && (m.positions[t[k]].array () >= lo.array ()).all () &&
               (m.positions[t[k]].array () <= hi.array ()).all ();
    if (!inside)
      continue;
    std::array<std::int32_t, 3> nt;
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = int (crop.positions.size ());
        crop.positions.push_back (m.positions[t[k]]);
        crop.colors.push_back (m.colors[t[k]]);
      }
      nt[k] = remap[t[k]];
    }
    crop.triangles.push_back (nt);
  }
  // Labels from the accumulated vertex normals (world "down" is +y in ICL).
  std::vector<Eigen::Vector3f> n (crop.size (), Eigen::Vector3f::Zero ());
  for (const auto& t : crop.triangles) {
    const Eigen::Vector3f fn =
        (crop.positions[t[1]] - crop.positions[t[0]]).cross (crop.positions[t[2]] - crop.positions[t[0]]);
    for (int k = 0; k < 3; ++k)
      n[t[k]] += fn;
  }
  io::PlyMesh labels = crop;
  labels.labels.resize (crop.size ());
  for (std::size_t i = 0; i < crop.size (); ++i) {
    const Eigen::Vector3f u = n[i].normalized ();
    labels.labels[i] = std::fabs (u.y ()) > 0.9f ? 1 : std::fabs (u.y ()) < 0.2f ? 2 : 0;
  }
  labels.triangles.clear ();
  io::writePly ((out / "scene0000_00_vh_clean_2.ply").string (), crop);
  io::writePly ((out / "scene0000_00_vh_clean_2.labels.ply").string (), labels);
  std::printf ("scannet_mini: %zu vertices, %zu triangles\n", crop.size (), crop.triangles.size ());
  return 0;
}
