// Example: open a dataset with pcl_spnerf's readers and print its cameras.
//   load_scene SCENE_DIR FORMAT      (FORMAT: replica|icl|nerfstudio|scannet|colmap|synthetic)
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>

#include <iostream>

int
main (int argc, char** argv)
{
  if (argc != 3) {
    std::cerr << "usage: load_scene SCENE_DIR FORMAT\n";
    return 2;
  }
  try {
    const auto scene = pcl::spnerf::io::loadScene (argv[1], pcl::spnerf::io::parseDatasetFormat (argv[2]));
    const auto& f = scene.images.frame (0);
    std::cout << scene.name << ": " << scene.images.size () << " frames " << f.camera.width << "x" << f.camera.height
              << ", fx " << f.camera.fx << ", depth " << (scene.images.hasDepth () ? "yes" : "no") << "\n"
              << "first camera-to-world pose:\n"
              << f.c2w << "\n";
  }
  catch (const pcl::spnerf::InputError& e) {
    std::cerr << "error: " << e.what () << "\n";
    return 2;
  }
  return 0;
}
