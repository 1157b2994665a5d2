// Images (io/image.h): header inspection and decoding (stb_image: PNG, JPEG, BMP, ...) as
// 8-bit RGB and as 16-bit single-channel PNG (depth / label images).
#include "fuzz_common.h"

#include <pcl/spnerf/io/image.h>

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
  fuzz::expectInputErrorOnly ([&] {
    int w, h, c, bits;
    io::imageInfoFromBytes (b, "fuzz.png", w, h, c, bits);
  });
  fuzz::expectInputErrorOnly ([&] { (void) io::decodeImageRGB8 (b, "fuzz.png"); });
  fuzz::expectInputErrorOnly ([&] { (void) io::decodeImageGray16 (b, "fuzz.png"); });
  return 0;
}
