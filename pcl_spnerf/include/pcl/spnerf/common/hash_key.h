/*
 * pcl_spnerf — the hash of the stage and checkpoint keys.
 */
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace pcl
{
namespace spnerf
{
/** \brief FNV-1a 64 of a string, as 16 hex digits (pipeline stage keys, LanguageFieldEstimator's
  * checkpoint key). Changing it would invalidate every finished stage of existing outputs. */
inline std::string
hashKey (const std::string& s)
{
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[20];
  std::snprintf (buf, sizeof buf, "%016llx", static_cast<unsigned long long> (h));
  return buf;
}
} // namespace spnerf
} // namespace pcl
