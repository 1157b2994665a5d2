// .safetensors: 8-byte header length, JSON header, tensor data (clip/safetensors.h).
#include "fuzz_common.h"

#include <pcl/spnerf/clip/safetensors.h>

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
    const clip::SafeTensorsFile f = clip::SafeTensorsFile::fromBytes (fuzz::bytes (data, size), "fuzz.safetensors");
    for (const clip::TensorInfo& t : f.tensors ()) {
      (void) t.shapeString ();
      switch (t.dtype) {
        case clip::TensorDtype::F32:
        case clip::TensorDtype::F64:
        case clip::TensorDtype::F16:
        case clip::TensorDtype::BF16:
          (void) f.toFloat (t.name);
          break;
        default:
          (void) f.toInt64 (t.name);
          break;
      }
    }
  });
  return 0;
}
