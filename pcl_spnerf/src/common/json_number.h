// Private helper (not installed): JSON number -> integer without undefined behaviour.
// nlohmann's get<int>() static_casts a float (1e300, NaN, inf) or a large integer to int,
// which is undefined (float) or silently wraps (integer) for values out of range.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace pcl
{
namespace spnerf
{
namespace detail
{
/** \brief True and `out` set when v (nlohmann::json or ordered_json) is an integer, or an
  * integral float, representable in T. */
template <typename T, typename Json>
bool
jsonToInt (const Json& v, T& out)
{
  static_assert (std::is_integral<T>::value && !std::is_same<T, bool>::value, "integer types only");
  using L = std::numeric_limits<T>;
  if (v.is_number_unsigned ()) {
    const std::uint64_t u = v.template get<std::uint64_t> ();
    if (u > static_cast<std::uint64_t> (L::max ()))
      return false;
    out = static_cast<T> (u);
    return true;
  }
  if (v.is_number_integer ()) {
    const std::int64_t i = v.template get<std::int64_t> ();
    if (i < 0 && !L::is_signed)
      return false;
    if (L::is_signed && (i < static_cast<std::int64_t> (L::min ()) || i > static_cast<std::int64_t> (L::max ())))
      return false;
    out = static_cast<T> (i);
    return true;
  }
  if (v.is_number_float ()) {
    const double d = v.template get<double> ();
    // 2^63 and 2^64 are exact doubles; the bounds below keep the cast defined.
    if (!std::isfinite (d) || std::floor (d) != d || d < static_cast<double> (L::min ()) ||
        d >= static_cast<double> (L::max ()) + 1.0)
      return false;
    out = static_cast<T> (d);
    return true;
  }
  return false;
}
} // namespace detail
} // namespace spnerf
} // namespace pcl
