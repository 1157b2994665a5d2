// The superpoint embedding cache (SuperpointEmbeddings::save / load): envelope and payload.
#include "fuzz_common.h"

#include <pcl/spnerf/merging/superpoint_relevancy.h>

using namespace pcl::spnerf;
using merging::SuperpointEmbeddings;

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string b = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] { (void) SuperpointEmbeddings::fromBytes (b, "embeddings.bin"); });
  fuzz::expectInputErrorOnly ([&] {
    const SuperpointEmbeddings e = SuperpointEmbeddings::parsePayload (b, "embeddings.bin");
    (void) e.dim ();
  });
  return 0;
}
