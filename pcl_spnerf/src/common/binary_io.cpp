#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>

#include <zlib.h>

#include <istream>
#include <ostream>
#include <streambuf>

namespace pcl
{
namespace spnerf
{
namespace
{
/** A streambuf that appends to a std::string. */
class AppendBuf : public std::streambuf
{
public:
  explicit AppendBuf (std::string& s) : s_ (s) {}

protected:
  std::streamsize xsputn (const char* p, std::streamsize n) override
  {
    s_.append (p, std::size_t (n));
    return n;
  }
  int_type overflow (int_type c) override
  {
    if (!traits_type::eq_int_type (c, traits_type::eof ()))
      s_.push_back (traits_type::to_char_type (c));
    return traits_type::not_eof (c);
  }

private:
  std::string& s_;
};
} // namespace

void
BinaryWriter::putStream (const std::function<void (std::ostream&)>& write)
{
  AppendBuf sb (buf_);
  std::ostream os (&sb);
  write (os);
  os.flush ();
}

void
BinaryWriter::putSection (const std::function<void (std::ostream&)>& write)
{
  const std::size_t at = buf_.size ();
  put<std::uint64_t> (0); // the length, patched below
  putStream (write);
  const std::uint64_t n = buf_.size () - at - sizeof (std::uint64_t);
  std::memcpy (&buf_[at], &n, sizeof n);
}

void
BinaryReader::fail (const std::string& problem) const
{
  throw InputError (file_, problem);
}

std::uint32_t
crc32Of (const void* data, std::size_t n)
{
  uLong crc = crc32 (0L, Z_NULL, 0);
  const auto* p = static_cast<const Bytef*> (data);
  while (n > 0) {
    const uInt chunk = uInt (std::min<std::size_t> (n, 1u << 30));
    crc = crc32 (crc, p, chunk);
    p += chunk;
    n -= chunk;
  }
  return std::uint32_t (crc);
}

void
writeChecksummedFile (const std::string& path, const char magic[8], std::uint32_t version, const std::string& payload)
{
  writeFileAtomic (path, [&] (std::ostream& os) {
    os.write (magic, 8);
    os.write (reinterpret_cast<const char*> (&version), 4);
    const std::uint64_t n = payload.size ();
    os.write (reinterpret_cast<const char*> (&n), 8);
    os.write (payload.data (), std::streamsize (payload.size ()));
    const std::uint32_t crc = crc32Of (payload.data (), payload.size ());
    os.write (reinterpret_cast<const char*> (&crc), 4);
  });
}

std::string
readChecksummedFile (const std::string& path, const char magic[8], std::uint32_t version, const std::string& what)
{
  return checksummedPayload (readFile (path), path, magic, version, what);
}

std::string
checksummedPayload (const std::string& b, const std::string& path, const char magic[8], std::uint32_t version,
                    const std::string& what)
{
  if (b.size () < 24 || std::memcmp (b.data (), magic, 8) != 0)
    throw InputError (path, "not a " + what + " file (bad magic)");
  std::uint32_t v;
  std::memcpy (&v, b.data () + 8, 4);
  if (v != version)
    throw InputError (path, what + " file of format version " + std::to_string (v) + ", this build reads version " +
                                std::to_string (version) + " (regenerate it)");
  std::uint64_t n;
  std::memcpy (&n, b.data () + 12, 8);
  if (n != b.size () - 24)
    throw InputError (path, "truncated or padded " + what + " file (payload " + std::to_string (n) + " bytes, file " +
                                std::to_string (b.size ()) + " bytes)");
  std::uint32_t crc;
  std::memcpy (&crc, b.data () + 20 + n, 4);
  if (crc != crc32Of (b.data () + 20, n))
    throw InputError (path, "corrupt " + what + " file (checksum mismatch)");
  return b.substr (20, n);
}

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
  if (cur == std::streampos (-1)) {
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
void
writeBytes (std::ostream& os, const void* data, std::size_t n)
{
  os.write (static_cast<const char*> (data), static_cast<std::streamsize> (n));
}
void
readBytes (std::istream& is, void* data, std::size_t n, const std::string& source)
{
  readExact (is, static_cast<char*> (data), n, source, "byte data");
}
} // namespace bin

} // namespace spnerf
} // namespace pcl
