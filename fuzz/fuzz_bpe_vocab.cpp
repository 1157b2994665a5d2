// The CLIP BPE merges file (bpe_simple_vocab_16e6.txt.gz; gzip or plain text; clip/tokenizer.h).
#include "fuzz_common.h"

#include <pcl/spnerf/clip/tokenizer.h>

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
    const clip::ClipTokenizer tok = clip::ClipTokenizer::fromBytes (fuzz::bytes (data, size), "fuzz_vocab.txt.gz");
    (void) tok.tokenize ("a photo of a chair, 3 tables & sofa's cushions");
  });
  return 0;
}
