/*
 * pcl_spnerf — NumPy .npy arrays (format versions 1, 2 and 3), little-endian, C order.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{

namespace io
{
/** \brief Element types understood by the .npy reader/writer. */
enum class NpyDtype
{
  Float32, ///< "<f4"
  Float64, ///< "<f8"
  Int64,   ///< "<i8"
  Int32,   ///< "<i4"
  UInt8,   ///< "|u1"
  Bool     ///< "|b1"
};

/** \brief Size of one element of the given type in bytes. */
std::size_t
npyDtypeSize (NpyDtype dtype);

/** \brief The NumPy descr string ("<f4", ...) of a type. */
const char*
npyDtypeDescr (NpyDtype dtype);

/** \brief A dense C-order array read from or written to a .npy file. */
struct NpyArray
{
  NpyDtype dtype = NpyDtype::Float32;
  std::vector<std::int64_t> shape; ///< empty for a 0-d array (one element)
  std::vector<std::uint8_t> bytes; ///< raw little-endian element data

  /** \brief Number of elements (product of the shape; 1 for a 0-d array). */
  std::size_t size () const;

  /** \brief The data as float32 (float32 as is; float64 / integers / bool converted). */
  std::vector<float> toFloat () const;

  /** \brief The data as int64 (integers and bool converted; floating types throw). */
  std::vector<std::int64_t> toInt64 () const;

  /** \brief Typed pointer to the data; the type must match dtype exactly (throws otherwise). */
  template <typename T>
  const T* data () const;
};

/** \brief Parses a .npy image held in memory.
  * \param[in] bytes the file content
  * \param[in] name the file name used in error messages
  * Throws InputError(name, ...) for a bad magic, unsupported version, malformed or unsupported
  * header (Fortran order, big-endian, unknown dtype), or a data size that does not match the
  * shape (truncation or trailing bytes).
  */
NpyArray
parseNpy (const std::string& bytes, const std::string& name);

/** \brief Reads a .npy file (see parseNpy). */
NpyArray
readNpy (const std::string& path);

/** \brief Encodes an array as a .npy (v1 header, or v2 when the header needs it). */
std::string
encodeNpy (NpyDtype dtype, const std::vector<std::int64_t>& shape, const void* data);

/** \brief Writes a .npy file atomically (no partial file on failure).
  * \param[in] path output file
  * \param[in] dtype element type of data
  * \param[in] shape array shape (C order)
  * \param[in] data shape-product elements of type dtype
  */
void
writeNpy (const std::string& path, NpyDtype dtype, const std::vector<std::int64_t>& shape, const void* data);

/** \brief Writes a float32 array. */
inline void
writeNpy (const std::string& path, const std::vector<std::int64_t>& shape, const float* data)
{
  writeNpy (path, NpyDtype::Float32, shape, data);
}

/** \brief Writes an int64 array. */
inline void
writeNpy (const std::string& path, const std::vector<std::int64_t>& shape, const std::int64_t* data)
{
  writeNpy (path, NpyDtype::Int64, shape, data);
}

/** \brief Writes a uint8 array. */
inline void
writeNpy (const std::string& path, const std::vector<std::int64_t>& shape, const std::uint8_t* data)
{
  writeNpy (path, NpyDtype::UInt8, shape, data);
}

} // namespace io
} // namespace spnerf
} // namespace pcl
