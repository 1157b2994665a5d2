/*
 * pcl_spnerf — NumPy .npy reader / writer.
 */
#include <pcl/spnerf/io/npy.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include <cctype>
#include <cstring>
#include <limits>
#include <ostream>

namespace pcl
{
namespace spnerf
{

namespace io
{
namespace
{
const char kMagic[] = "\x93NUMPY";

struct HeaderParser
{
  const std::string& s;
  const std::string& name;
  std::size_t p = 0;

  void skipWs ()
  {
    while (p < s.size () && (s[p] == ' ' || s[p] == '\t' || s[p] == '\n' || s[p] == '\r'))
      ++p;
  }
  [[noreturn]] void fail (const std::string& what) const
  {
    throw InputError (name, "malformed .npy header (" + what + "): " + s);
  }
  void expect (char c)
  {
    skipWs ();
    if (p >= s.size () || s[p] != c)
      fail (std::string ("expected '") + c + "'");
    ++p;
  }
  bool peek (char c)
  {
    skipWs ();
    return p < s.size () && s[p] == c;
  }
  std::string quoted ()
  {
    skipWs ();
    if (p >= s.size () || (s[p] != '\'' && s[p] != '"'))
      fail ("expected a string");
    const char q = s[p++];
    const std::size_t e = s.find (q, p);
    if (e == std::string::npos)
      fail ("unterminated string");
    std::string out = s.substr (p, e - p);
    p = e + 1;
    return out;
  }
  std::string word ()
  {
    skipWs ();
    const std::size_t b = p;
    while (p < s.size () && std::isalnum (static_cast<unsigned char> (s[p])))
      ++p;
    if (b == p)
      fail ("expected a value");
    return s.substr (b, p - b);
  }
};

NpyDtype
parseDescr (const std::string& d, const std::string& name)
{
  if (d == "<f4")
    return NpyDtype::Float32;
  if (d == "<f8")
    return NpyDtype::Float64;
  if (d == "<i8")
    return NpyDtype::Int64;
  if (d == "<i4")
    return NpyDtype::Int32;
  if (d == "|u1" || d == "<u1" || d == "u1")
    return NpyDtype::UInt8;
  if (d == "|b1")
    return NpyDtype::Bool;
  throw InputError (name,
                    "unsupported .npy dtype '" + d + "' (supported: <f4, <f8, <i8, <i4, |u1, |b1; little-endian only)");
}

template <typename T>
bool
dtypeMatches (NpyDtype d);
template <>
bool
dtypeMatches<float> (NpyDtype d)
{
  return d == NpyDtype::Float32;
}
template <>
bool
dtypeMatches<double> (NpyDtype d)
{
  return d == NpyDtype::Float64;
}
template <>
bool
dtypeMatches<std::int64_t> (NpyDtype d)
{
  return d == NpyDtype::Int64;
}
template <>
bool
dtypeMatches<std::int32_t> (NpyDtype d)
{
  return d == NpyDtype::Int32;
}
template <>
bool
dtypeMatches<std::uint8_t> (NpyDtype d)
{
  return d == NpyDtype::UInt8 || d == NpyDtype::Bool;
}

template <typename T>
T
loadAt (const std::uint8_t* p, std::size_t i)
{
  T v;
  std::memcpy (&v, p + i * sizeof (T), sizeof (T));
  return v;
}
} // namespace

std::size_t
npyDtypeSize (NpyDtype dtype)
{
  switch (dtype) {
    case NpyDtype::Float32:
      return 4;
    case NpyDtype::Float64:
      return 8;
    case NpyDtype::Int64:
      return 8;
    case NpyDtype::Int32:
      return 4;
    case NpyDtype::UInt8:
      return 1;
    case NpyDtype::Bool:
      return 1;
  }
  return 1;
}

const char*
npyDtypeDescr (NpyDtype dtype)
{
  switch (dtype) {
    case NpyDtype::Float32:
      return "<f4";
    case NpyDtype::Float64:
      return "<f8";
    case NpyDtype::Int64:
      return "<i8";
    case NpyDtype::Int32:
      return "<i4";
    case NpyDtype::UInt8:
      return "|u1";
    case NpyDtype::Bool:
      return "|b1";
  }
  return "?";
}

std::size_t
NpyArray::size () const
{
  std::size_t n = 1;
  for (const auto d : shape)
    n *= static_cast<std::size_t> (d);
  return n;
}

template <typename T>
const T*
NpyArray::data () const
{
  if (!dtypeMatches<T> (dtype))
    throw std::logic_error (std::string ("NpyArray::data: array holds ") + npyDtypeDescr (dtype));
  return reinterpret_cast<const T*> (bytes.data ());
}
template const float*
NpyArray::data<float> () const;
template const double*
NpyArray::data<double> () const;
template const std::int64_t*
NpyArray::data<std::int64_t> () const;
template const std::int32_t*
NpyArray::data<std::int32_t> () const;
template const std::uint8_t*
NpyArray::data<std::uint8_t> () const;

std::vector<float>
NpyArray::toFloat () const
{
  const std::size_t n = size ();
  std::vector<float> out (n);
  const std::uint8_t* p = bytes.data ();
  for (std::size_t i = 0; i < n; ++i) {
    switch (dtype) {
      case NpyDtype::Float32:
        out[i] = loadAt<float> (p, i);
        break;
      case NpyDtype::Float64:
        out[i] = static_cast<float> (loadAt<double> (p, i));
        break;
      case NpyDtype::Int64:
        out[i] = static_cast<float> (loadAt<std::int64_t> (p, i));
        break;
      case NpyDtype::Int32:
        out[i] = static_cast<float> (loadAt<std::int32_t> (p, i));
        break;
      case NpyDtype::UInt8:
      case NpyDtype::Bool:
        out[i] = p[i];
        break;
    }
  }
  return out;
}

std::vector<std::int64_t>
NpyArray::toInt64 () const
{
  const std::size_t n = size ();
  std::vector<std::int64_t> out (n);
  const std::uint8_t* p = bytes.data ();
  for (std::size_t i = 0; i < n; ++i) {
    switch (dtype) {
      case NpyDtype::Int64:
        out[i] = loadAt<std::int64_t> (p, i);
        break;
      case NpyDtype::Int32:
        out[i] = loadAt<std::int32_t> (p, i);
        break;
      case NpyDtype::UInt8:
      case NpyDtype::Bool:
        out[i] = p[i];
        break;
      default:
        throw std::logic_error ("NpyArray::toInt64: floating-point array");
    }
  }
  return out;
}

NpyArray
parseNpy (const std::string& bytes, const std::string& name)
{
  if (bytes.size () < 10 || std::memcmp (bytes.data (), kMagic, 6) != 0)
    throw InputError (name, "not a .npy file (bad magic or shorter than the preamble)");
  const int major = static_cast<unsigned char> (bytes[6]);
  std::size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char> (bytes[8]) | (static_cast<unsigned char> (bytes[9]) << 8);
    header_start = 10;
  }
  else if (major == 2 || major == 3) {
    if (bytes.size () < 12)
      throw InputError (name, "truncated .npy preamble");
    header_len = 0;
    for (int i = 0; i < 4; ++i)
      header_len |= static_cast<std::size_t> (static_cast<unsigned char> (bytes[8 + i])) << (8 * i);
    header_start = 12;
  }
  else
    throw InputError (name, "unsupported .npy format version " + std::to_string (major));
  if (header_len > bytes.size () - header_start)
    throw InputError (name, "truncated .npy header (header length " + std::to_string (header_len) +
                                " exceeds the file size " + std::to_string (bytes.size ()) + ")");
  const std::string header = bytes.substr (header_start, header_len);

  HeaderParser hp{header, name};
  hp.expect ('{');
  bool have_descr = false, have_fortran = false, have_shape = false;
  NpyArray arr;
  while (!hp.peek ('}')) {
    const std::string key = hp.quoted ();
    hp.expect (':');
    if (key == "descr") {
      arr.dtype = parseDescr (hp.quoted (), name);
      have_descr = true;
    }
    else if (key == "fortran_order") {
      const std::string v = hp.word ();
      if (v == "True")
        throw InputError (name, "Fortran-order .npy arrays are not supported");
      if (v != "False")
        hp.fail ("fortran_order must be True or False");
      have_fortran = true;
    }
    else if (key == "shape") {
      hp.expect ('(');
      while (!hp.peek (')')) {
        const std::string v = hp.word ();
        for (char c : v)
          if (!std::isdigit (static_cast<unsigned char> (c)))
            hp.fail ("shape entries must be non-negative integers");
        if (v.size () > 15)
          hp.fail ("shape entry too large");
        arr.shape.push_back (std::stoll (v));
        if (!hp.peek (','))
          break;
        hp.expect (',');
      }
      hp.expect (')');
      have_shape = true;
    }
    else
      hp.fail ("unknown key '" + key + "'");
    if (!hp.peek (','))
      break;
    hp.expect (',');
  }
  hp.expect ('}');
  if (!have_descr || !have_fortran || !have_shape)
    hp.fail ("missing descr, fortran_order or shape");

  // Element count with overflow checks.
  const std::size_t esize = npyDtypeSize (arr.dtype);
  std::size_t n = 1;
  for (const auto d : arr.shape) {
    const auto ud = static_cast<std::size_t> (d);
    if (ud != 0 && n > std::numeric_limits<std::size_t>::max () / ud / esize)
      throw InputError (name, "shape too large");
    n *= ud;
  }
  const std::size_t data_start = header_start + header_len;
  const std::size_t have = bytes.size () - data_start;
  if (have < n * esize)
    throw InputError (name, "truncated .npy data: shape needs " + std::to_string (n * esize) +
                                " bytes, the file holds " + std::to_string (have));
  if (have > n * esize)
    throw InputError (name, "unexpected " + std::to_string (have - n * esize) + " trailing bytes after the .npy data");
  arr.bytes.assign (bytes.begin () + static_cast<std::ptrdiff_t> (data_start), bytes.end ());
  return arr;
}

NpyArray
readNpy (const std::string& path)
{
  return parseNpy (readFile (path), path);
}

std::string
encodeNpy (NpyDtype dtype, const std::vector<std::int64_t>& shape, const void* data)
{
  std::string dict = std::string ("{'descr': '") + npyDtypeDescr (dtype) + "', 'fortran_order': False, 'shape': (";
  std::size_t n = 1;
  for (std::size_t i = 0; i < shape.size (); ++i) {
    if (shape[i] < 0)
      throw std::invalid_argument ("encodeNpy: negative dimension");
    dict += std::to_string (shape[i]);
    if (shape.size () == 1 || i + 1 < shape.size ())
      dict += shape.size () == 1 ? "," : ", ";
    n *= static_cast<std::size_t> (shape[i]);
  }
  dict += "), }";
  // Pad with spaces so that the data starts at a multiple of 64, ending with '\n'.
  std::size_t pre = 10;
  int major = 1;
  if (dict.size () + 1 + pre > 65535) {
    pre = 12;
    major = 2;
  }
  const std::size_t total = (pre + dict.size () + 1 + 63) / 64 * 64;
  dict.append (total - pre - dict.size () - 1, ' ');
  dict += '\n';
  std::string out (kMagic, 6);
  out += static_cast<char> (major);
  out += '\0';
  const std::size_t hl = dict.size ();
  if (major == 1) {
    out += static_cast<char> (hl & 0xff);
    out += static_cast<char> ((hl >> 8) & 0xff);
  }
  else
    for (int i = 0; i < 4; ++i)
      out += static_cast<char> ((hl >> (8 * i)) & 0xff);
  out += dict;
  out.append (static_cast<const char*> (data), n * npyDtypeSize (dtype));
  return out;
}

void
writeNpy (const std::string& path, NpyDtype dtype, const std::vector<std::int64_t>& shape, const void* data)
{
  const std::string bytes = encodeNpy (dtype, shape, data);
  writeFileAtomic (path,
                   [&] (std::ostream& os) { os.write (bytes.data (), static_cast<std::streamsize> (bytes.size ())); });
}

} // namespace io
} // namespace spnerf
} // namespace pcl
