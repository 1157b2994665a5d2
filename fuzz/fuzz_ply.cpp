// PLY (ASCII, binary little / big endian): io::parsePly with and without faces / polygons.
#include "fuzz_common.h"

#include <pcl/spnerf/io/ply.h>

using namespace pcl::spnerf;

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string b = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] { (void) io::parsePly (b, "fuzz.ply"); });
  fuzz::expectInputErrorOnly ([&] {
    io::PlyReadOptions o;
    o.allow_polygons = true;
    (void) io::parsePly (b, "fuzz.ply", o);
  });
  fuzz::expectInputErrorOnly ([&] {
    io::PlyReadOptions o;
    o.read_faces = false;
    (void) io::parsePly (b, "fuzz.ply", o);
  });
  return 0;
}
