// .npy arrays (io/npy.h parseNpy) and their conversions.
#include "fuzz_common.h"

#include <pcl/spnerf/io/npy.h>

using namespace pcl::spnerf;

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  fuzz::expectInputErrorOnly ([&] {
    const io::NpyArray a = io::parseNpy (fuzz::bytes (data, size), "fuzz.npy");
    (void) a.size ();
    if (a.dtype == io::NpyDtype::Float32 || a.dtype == io::NpyDtype::Float64)
      (void) a.toFloat ();
    else
      (void) a.toInt64 ();
  });
  return 0;
}
