// ClipTokenizer::encode / tokenize and the text cleaning (ftfy.fix_text, html.unescape, lower-casing) on
// arbitrary bytes (the text queries users type). Invalid UTF-8 is an InputError("text", ...).
#include "fuzz_common.h"

#include <pcl/spnerf/clip/tokenizer.h>

#include <cstdlib>
#include <memory>

using namespace pcl::spnerf;

namespace
{
std::unique_ptr<clip::ClipTokenizer> tokenizer;
}

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  // The shipped vocabulary (pcl_spnerf/data/ of the source tree, or $PCL_SPNERF_CLIP_VOCAB).
  tokenizer = std::make_unique<clip::ClipTokenizer> ();
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string text = fuzz::bytes (data, size);
  (void) clip::htmlUnescape (text);
  fuzz::expectInputErrorOnly ([&] {
    const auto ids = tokenizer->tokenizeUnpadded (text, 77);
    for (int id : ids)
      (void) tokenizer->token (id);
    (void) tokenizer->tokenize (text, 8);
  });
  return 0;
}
