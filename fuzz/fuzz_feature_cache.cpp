// The feature cache (features/cached_extractor.h): the payload of a <name>_<hash>.feat file --
// identity string, frame string, then the inner extractor's serialized features -- fed to the
// deserializers of the grid features (FeatureExtractor default) and of the simulated
// extractor, and the deserialized features are looked up (what the cache's users do next).
// The checksummed envelope is the same as field.bin's (fuzz_language_field covers it).
#include "fuzz_common.h"

#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/features/cached_extractor.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>

#include <memory>
#include <vector>

using namespace pcl::spnerf;

namespace
{
std::unique_ptr<simulation::SimulatedFeatureExtractor> simulated;

void
use (const features::ImageFeatures::ConstPtr& f)
{
  if (!f)
    return;
  const int d = f->dim ();
  if (d <= 0 || d > (1 << 16))
    return;
  std::vector<float> out (static_cast<std::size_t> (d));
  const float n = float (f->scales ().size ());
  for (float u : {0.f, 3.5f, 1e4f, -2.f})
    for (float v : {0.f, 2.f, 1e4f})
      for (float s : {0.f, 0.5f * n, n - 1.f})
        f->lookup (u, v, s, out.data ());
}
} // namespace

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  simulation::SimulatedFeatureParams p;
  p.dim = 8;
  simulated = std::make_unique<simulation::SimulatedFeatureExtractor> (3, p);
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string b = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] {
    BinaryReader in (b, "cache.feat");
    (void) in.getString ();
    (void) in.getString ();
    use (simulated->deserialize (in));
  });
  fuzz::expectInputErrorOnly ([&] {
    BinaryReader in (b, "cache.feat");
    (void) in.getString ();
    (void) in.getString ();
    use (features::GridImageFeatures::deserialize (in));
  });
  fuzz::expectInputErrorOnly ([&] {
    BinaryReader in (b, "cache.feat");
    use (simulated->deserialize (in));
  });
  return 0;
}
