/*
 * pcl_spnerf — the one binary I/O layer: versioned, checksummed files (field.bin,
 * embeddings.bin, caches, checkpoints) built in memory with BinaryWriter / BinaryReader, and
 * the stream form of the same little-endian layout (namespace bin) that the field classes'
 * save/load sections use.
 *
 * Layout: 8-byte magic, uint32 version, uint64 payload size, payload, uint32 CRC-32 of the
 * payload. Readers check all of it before parsing the payload, so a file from another
 * version, a truncated file or a corrupt one gives an InputError naming the file.
 */
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <iosfwd>
#include <string>
#include <type_traits>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief Appends little-endian PODs, vectors and strings to a byte buffer. */
class BinaryWriter
{
public:
  template <typename T>
  void put (const T& v)
  {
    static_assert (std::is_trivially_copyable<T>::value, "POD only");
    buf_.append (reinterpret_cast<const char*> (&v), sizeof (T));
  }
  template <typename T>
  void putArray (const T* data, std::size_t n)
  {
    static_assert (std::is_trivially_copyable<T>::value, "POD only");
    put<std::uint64_t> (n);
    if (n)
      buf_.append (reinterpret_cast<const char*> (data), n * sizeof (T));
  }
  template <typename T>
  void putVector (const std::vector<T>& v)
  {
    putArray (v.data (), v.size ());
  }
  void putString (const std::string& s) { putArray (s.data (), s.size ()); }
  /** \brief Appends what `write` puts on a stream, laid out as putString of it (uint64 length,
    * bytes), but written straight into the buffer: no std::ostringstream whose doubling
    * buffer and str() copy would hold the section two or three times over (a checkpoint of
    * the fields with their Adam moments is hundreds of MiB). */
  void putSection (const std::function<void (std::ostream&)>& write);
  /** \brief Appends what `write` puts on a stream as raw bytes (no length), straight into the
    * buffer like putSection. */
  void putStream (const std::function<void (std::ostream&)>& write);
  const std::string& bytes () const { return buf_; }

private:
  std::string buf_;
};

/** \brief Bounds-checked reader over a payload; every failure is an InputError(file, ...). */
class BinaryReader
{
public:
  BinaryReader (const std::string& bytes, std::string file) : b_ (bytes), file_ (std::move (file)) {}

  template <typename T>
  T get ()
  {
    static_assert (std::is_trivially_copyable<T>::value, "POD only");
    need (sizeof (T));
    T v;
    std::memcpy (&v, b_.data () + pos_, sizeof (T));
    pos_ += sizeof (T);
    return v;
  }
  /** \brief Reads an array written by putArray; `max_count` guards absurd sizes. */
  template <typename T>
  std::vector<T> getVector (std::size_t max_count = std::size_t (1) << 34)
  {
    const std::uint64_t n = get<std::uint64_t> ();
    if (n > max_count || n > (b_.size () - pos_) / sizeof (T))
      fail ("array of " + std::to_string (n) + " elements does not fit the file");
    std::vector<T> v (n);
    if (n)
      std::memcpy (v.data (), b_.data () + pos_, n * sizeof (T));
    pos_ += n * sizeof (T);
    return v;
  }
  /** \brief Reads exactly n values into data (after a matching count). */
  template <typename T>
  void getArrayInto (T* data, std::size_t n)
  {
    const std::uint64_t m = get<std::uint64_t> ();
    if (m != n)
      fail ("array has " + std::to_string (m) + " elements, expected " + std::to_string (n));
    need (n * sizeof (T));
    if (n)
      std::memcpy (data, b_.data () + pos_, n * sizeof (T));
    pos_ += n * sizeof (T);
  }
  std::string getString (std::size_t max_len = 1 << 20)
  {
    const auto v = getVector<char> (max_len);
    return std::string (v.begin (), v.end ());
  }
  bool atEnd () const { return pos_ == b_.size (); }
  /** \brief Bytes not read yet: check counts a file announces against it before allocating. */
  std::size_t remaining () const { return b_.size () - pos_; }
  [[noreturn]] void fail (const std::string& problem) const;
  const std::string& file () const { return file_; }

private:
  void need (std::size_t n) const
  {
    if (n > b_.size () - pos_)
      fail ("unexpected end of data (corrupt or truncated file)");
  }
  const std::string& b_;
  std::string file_;
  std::size_t pos_ = 0;
};

/** \brief Writes magic + version + payload + CRC atomically. magic must be 8 characters. */
void
writeChecksummedFile (const std::string& path, const char magic[8], std::uint32_t version, const std::string& payload);

/** \brief Reads and verifies a file written by writeChecksummedFile; returns the payload.
  * Throws InputError(path, ...) for a wrong magic ("not a <what> file"), another version,
  * a size mismatch (truncated) or a checksum mismatch (corrupt). */
std::string
readChecksummedFile (const std::string& path, const char magic[8], std::uint32_t version, const std::string& what);

/** \brief The checks of readChecksummedFile on bytes already in memory (`name` in errors);
  * returns the payload. */
std::string
checksummedPayload (const std::string& bytes, const std::string& name, const char magic[8], std::uint32_t version,
                    const std::string& what);

/** \brief The stream form of BinaryWriter / BinaryReader: host byte order (little-endian on
  * every supported platform; the magic of each file detects a mismatch). writeString is
  * laid out as BinaryWriter::putString (uint64 length, bytes); writeFloats / writeDoubles
  * write raw values without a count. */
namespace bin
{
void
writeU32 (std::ostream& os, std::uint32_t v);
void
writeU64 (std::ostream& os, std::uint64_t v);
void
writeString (std::ostream& os, const std::string& s);
void
writeFloats (std::ostream& os, const float* data, std::size_t n);
void
writeDoubles (std::ostream& os, const double* data, std::size_t n);
void
writeBytes (std::ostream& os, const void* data, std::size_t n);
/** \brief Readers throw InputError(source, "truncated ...") on a short read. */
std::uint32_t
readU32 (std::istream& is, const std::string& source);
std::uint64_t
readU64 (std::istream& is, const std::string& source);
std::string
readString (std::istream& is, const std::string& source, std::size_t max_len = 1u << 24);
void
readFloats (std::istream& is, float* data, std::size_t n, const std::string& source);
void
readDoubles (std::istream& is, double* data, std::size_t n, const std::string& source);
void
readBytes (std::istream& is, void* data, std::size_t n, const std::string& source);
/** \brief Bytes left in a seekable stream (max of uint64 when it cannot tell). Readers check
  * the sizes a header announces against it before allocating. */
std::uint64_t
remaining (std::istream& is);
} // namespace bin

/** \brief CRC-32 (zlib polynomial) of a byte range. */
std::uint32_t
crc32Of (const void* data, std::size_t n);

} // namespace spnerf
} // namespace pcl
