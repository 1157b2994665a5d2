// nerfstudio / instant-ngp transforms.json (io::parseNerfstudio). Frame images are resolved
// relative to the JSON's folder: a scratch folder made once per process holds r.png (8-bit
// RGB 4x3) and d.png (16-bit 4x3) for the seeds to point at; nothing is written per input.
#include "fuzz_common.h"

#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/image.h>

#include <cstdlib>
#include <filesystem>

#include <unistd.h>

using namespace pcl::spnerf;

namespace
{
std::string dir;
void
cleanup ()
{
  std::error_code ec;
  if (!dir.empty ())
    std::filesystem::remove_all (dir, ec);
}
} // namespace

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  const char* tmp = std::getenv ("TMPDIR");
  dir = std::string (tmp && *tmp ? tmp : "/tmp") + "/pcl_spnerf_fuzz_nerfstudio." + std::to_string (::getpid ());
  std::filesystem::create_directories (dir);
  io::ImageRGB8 rgb (4, 3);
  for (std::size_t i = 0; i < rgb.data.size (); ++i)
    rgb.data[i] = std::uint8_t (i * 7);
  io::writePNG (dir + "/r.png", rgb);
  io::ImageGray16 depth (4, 3);
  for (std::size_t i = 0; i < depth.data.size (); ++i)
    depth.data[i] = std::uint16_t (1000 + i);
  io::writePNG (dir + "/d.png", depth);
  std::atexit (cleanup);
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  fuzz::expectInputErrorOnly ([&] {
    io::SceneLoadOptions o;
    const io::Scene s = io::parseNerfstudio (fuzz::bytes (data, size), dir + "/transforms.json", o);
    (void) s.images.size ();
  });
  return 0;
}
