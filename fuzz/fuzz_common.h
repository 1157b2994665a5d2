// Shared helpers of the libFuzzer targets (fuzz/fuzz_<name>.cpp).
//
// Every target feeds the input to one or more in-memory parsers. A parser may reject the
// input only with pcl::spnerf::InputError (the documented "bad user file" error); anything
// else -- a crash, an ASan/UBSan report, another exception escaping, a leak, a timeout or an
// allocation over libFuzzer's -rss_limit_mb / -malloc_limit_mb -- is a finding.
#pragma once

#include <pcl/spnerf/common/error.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace fuzz
{
inline std::string
bytes (const std::uint8_t* data, std::size_t size)
{
  return std::string (reinterpret_cast<const char*> (data), size);
}

/** Runs f; InputError is the expected way to reject an input and is swallowed. */
template <typename F>
void
expectInputErrorOnly (F&& f)
{
  try {
    f ();
  }
  catch (const pcl::spnerf::InputError&) {
  }
}
} // namespace fuzz
