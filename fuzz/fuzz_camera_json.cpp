// Camera JSON files: Replica / NICE-SLAM cam_params.json and Open3D intrinsic.json (ICL layout).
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
  fuzz::expectInputErrorOnly ([&] {
    float scale = 0.f;
    (void) io::parseReplicaCamParams (text, "cam_params.json", scale);
  });
  fuzz::expectInputErrorOnly ([&] { (void) io::parseOpen3DIntrinsic (text, "intrinsic.json"); });
  return 0;
}
