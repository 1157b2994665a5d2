#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>

#include <zlib.h>

namespace pcl
{
namespace spnerf
{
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

} // namespace spnerf
} // namespace pcl
