// COLMAP text model: cameras.txt and images.txt. The input is used as cameras.txt; then as
// images.txt against a fixed camera 1; and, when it holds a line "%%", the part before it is
// cameras.txt and the part after it images.txt.
#include "fuzz_common.h"

#include <pcl/spnerf/io/dataset.h>

using namespace pcl::spnerf;

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string text = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] { (void) io::parseColmapCameras (text, "cameras.txt"); });
  fuzz::expectInputErrorOnly ([&] {
    std::map<long, io::PinholeCamera> cams;
    io::PinholeCamera c;
    c.width = 64;
    c.height = 48;
    c.fx = c.fy = 50.f;
    c.cx = 31.5f;
    c.cy = 23.5f;
    cams[1] = c;
    (void) io::parseColmapImages (text, "images.txt", cams);
  });
  const std::size_t sep = text.find ("\n%%\n");
  if (sep != std::string::npos)
    fuzz::expectInputErrorOnly ([&] {
      const auto cams = io::parseColmapCameras (text.substr (0, sep), "cameras.txt");
      (void) io::parseColmapImages (text.substr (sep + 4), "images.txt", cams);
    });
  return 0;
}
