// Superpoints of a PLY point cloud in a few lines: SupervoxelGraphCut (ScanNet's normal-based
// Felzenszwalb graph cut) over a pcl::PointCloud, one colour per superpoint written back out.
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <cstdio>

int
main (int argc, char** argv)
{
  if (argc != 3) {
    std::fprintf (stderr, "usage: %s in.ply out.ply\n", argv[0]);
    return 2;
  }
  using PointT = pcl::PointXYZRGBNormal;
  pcl::PointCloud<PointT>::Ptr cloud (new pcl::PointCloud<PointT>);
  if (pcl::io::loadPLYFile (argv[1], *cloud) != 0)
    return 2;
  pcl::spnerf::SupervoxelGraphCut<PointT, PointT> cut;
  cut.setInputCloud (cloud);
  cut.setInputNormals (cloud); // the file's nx ny nz (leave out to estimate normals from k neighbours)
  std::vector<pcl::PointIndices> superpoints;
  cut.segment (superpoints);
  for (std::size_t s = 0; s < superpoints.size (); ++s)
    for (int i : superpoints[s].indices) {
      (*cloud)[i].r = std::uint8_t (s * 97 % 256);
      (*cloud)[i].g = std::uint8_t (s * 57 % 256);
      (*cloud)[i].b = std::uint8_t (s * 199 % 256);
    }
  std::printf ("%zu points, %zu superpoints\n", cloud->size (), superpoints.size ());
  return pcl::io::savePLYFileBinary (argv[2], *cloud) == 0 ? 0 : 1;
}
