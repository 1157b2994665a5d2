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
  try
  {
    if constexpr (std::is_integral<T>::value && !std::is_same<T, bool>::value)
    {
      // get<int>() of 1e300 or of 2^40 would be undefined / wrap around: range-check first.
      T v{};
      if (!::pcl::spnerf::detail::jsonToInt (j.at (key), v))
        throw std::out_of_range ("not an integer in range");
      return v;
    }
    else
      return j.at (key).get<T> ();
  }
  catch (const std::exception& e)
  {
    throw InputError (context, "bad value for \"" + key + "\": " + j.at (key).dump ());
  }
}

template int jsonGet<int> (const nlohmann::json&, const std::string&, const int&, const std::string&);
template float jsonGet<float> (const nlohmann::json&, const std::string&, const float&, const std::string&);
template double jsonGet<double> (const nlohmann::json&, const std::string&, const double&, const std::string&);
template bool jsonGet<bool> (const nlohmann::json&, const std::string&, const bool&, const std::string&);
template std::string jsonGet<std::string> (const nlohmann::json&, const std::string&, const std::string&,
                                           const std::string&);
template std::uint64_t jsonGet<std::uint64_t> (const nlohmann::json&, const std::string&, const std::uint64_t&,
                                               const std::string&);

namespace bin
{
void
writeU32 (std::ostream& os, std::uint32_t v)
{
  os.write (reinterpret_cast<const char*> (&v), sizeof (v));
}
void
writeU64 (std::ostream& os, std::uint64_t v)
{
  os.write (reinterpret_cast<const char*> (&v), sizeof (v));
}
void
writeString (std::ostream& os, const std::string& s)
{
  writeU64 (os, s.size ());
  os.write (s.data (), static_cast<std::streamsize> (s.size ()));
}
void
writeFloats (std::ostream& os, const float* data, std::size_t n)
{
  os.write (reinterpret_cast<const char*> (data), static_cast<std::streamsize> (n * sizeof (float)));
}
void
writeDoubles (std::ostream& os, const double* data, std::size_t n)
{
  os.write (reinterpret_cast<const char*> (data), static_cast<std::streamsize> (n * sizeof (double)));
}

static void
readExact (std::istream& is, char* dst, std::size_t n, const std::string& source, const char* what)
{
  is.read (dst, static_cast<std::streamsize> (n));
  if (static_cast<std::size_t> (is.gcount ()) != n)
    throw InputError (source, std::string ("truncated file while reading ") + what);
}
std::uint32_t
readU32 (std::istream& is, const std::string& source)
{
  std::uint32_t v = 0;
  readExact (is, reinterpret_cast<char*> (&v), sizeof (v), source, "a 32-bit integer");
  return v;
}
std::uint64_t
readU64 (std::istream& is, const std::string& source)
{
  std::uint64_t v = 0;
  readExact (is, reinterpret_cast<char*> (&v), sizeof (v), source, "a 64-bit integer");
  return v;
}
std::string
readString (std::istream& is, const std::string& source, std::size_t max_len)
{
  const std::uint64_t n = readU64 (is, source);
  if (n > max_len)
    throw InputError (source, "string length " + std::to_string (n) + " is implausible (corrupt file?)");
  std::string s (n, '\0');
  if (n)
    readExact (is, &s[0], n, source, "a string");
  return s;
}
void
readFloats (std::istream& is, float* data, std::size_t n, const std::string& source)
{
  readExact (is, reinterpret_cast<char*> (data), n * sizeof (float), source, "float data");
}
std::uint64_t
remaining (std::istream& is)
{
  constexpr std::uint64_t kUnknown = ~std::uint64_t (0);
  if (!is)
    return kUnknown;
  const std::streampos cur = is.tellg ();
  if (cur == std::streampos (-1))
  {
    is.clear ();
    return kUnknown;
  }
  is.seekg (0, std::ios::end);
  const std::streampos end = is.tellg ();
  is.clear ();
  is.seekg (cur);
  if (end == std::streampos (-1) || end < cur)
    return kUnknown;
  return static_cast<std::uint64_t> (end - cur);
}
void
readDoubles (std::istream& is, double* data, std::size_t n, const std::string& source)
{
  readExact (is, reinterpret_cast<char*> (data), n * sizeof (double), source, "double data");
}
} // namespace bin

} // namespace field
} // namespace spnerf
} // namespace pcl
