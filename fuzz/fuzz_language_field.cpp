// field.bin (LanguageField::save / load): the checksummed envelope, and the payload parser
// fed directly (the fuzzer cannot forge the CRC, so the payload is fuzzed on its own too).
#include "fuzz_common.h"

#include <pcl/spnerf/language_field.h>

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
  fuzz::expectInputErrorOnly ([&] { (void) LanguageField::fromBytes (b, "field.bin"); });
  fuzz::expectInputErrorOnly ([&] { (void) LanguageField::parsePayload (b, "field.bin"); });
  return 0;
}
