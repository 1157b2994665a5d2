// CLIP model configs: open_clip JSON ({"model_cfg": ...} or bare) and Hugging Face CLIPConfig.
#include "fuzz_common.h"

#include <pcl/spnerf/clip/clip_config.h>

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
    const clip::ClipConfig c = clip::parseClipConfig (fuzz::bytes (data, size), "fuzz_config.json");
    (void) c.describe ();
    (void) c.vision.tokens ();
  });
  return 0;
}
