/*
 * pcl_spnerf — neural field core: shared helpers.
 */
#include "../common/json_number.h"
#include <pcl/spnerf/field/field_common.h>
#include <pcl/spnerf/common/error.h>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl
{
namespace spnerf
{
namespace field
{
int
numThreads ()
{
#ifdef _OPENMP
  return omp_get_max_threads ();
#else
  return 1;
#endif
}

template <typename T>
T
jsonGet (const nlohmann::json& j, const std::string& key, const T& def, const std::string& context)
{
  if (!j.is_object () || !j.contains (key))
    return def;
  try {
    if constexpr (std::is_integral<T>::value && !std::is_same<T, bool>::value) {
      // get<int>() of 1e300 or of 2^40 would be undefined / wrap around: range-check first.
      T v{};
      if (!::pcl::spnerf::detail::jsonToInt (j.at (key), v))
        throw std::out_of_range ("not an integer in range");
      return v;
    }
    else
      return j.at (key).get<T> ();
  }
  catch (const std::exception& e) {
    throw InputError (context, "bad value for \"" + key + "\": " + j.at (key).dump ());
  }
}

template int
jsonGet<int> (const nlohmann::json&, const std::string&, const int&, const std::string&);
template float
jsonGet<float> (const nlohmann::json&, const std::string&, const float&, const std::string&);
template double
jsonGet<double> (const nlohmann::json&, const std::string&, const double&, const std::string&);
template bool
jsonGet<bool> (const nlohmann::json&, const std::string&, const bool&, const std::string&);
template std::string
jsonGet<std::string> (const nlohmann::json&, const std::string&, const std::string&, const std::string&);
template std::uint64_t
jsonGet<std::uint64_t> (const nlohmann::json&, const std::string&, const std::uint64_t&, const std::string&);

} // namespace field
} // namespace spnerf
} // namespace pcl
