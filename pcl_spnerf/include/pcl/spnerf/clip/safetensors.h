/*
 * pcl_spnerf — .safetensors reader (memory-mapped) and writer.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{

namespace clip
{
/** \brief Element types of the safetensors format. */
enum class TensorDtype
{
  F64,
  F32,
  F16,
  BF16,
  I64,
  I32,
  I16,
  I8,
  U8,
  BOOL
};

/** \brief Bytes per element. */
std::size_t
tensorDtypeSize (TensorDtype dtype);

/** \brief The format's dtype name ("F32", "BF16", ...). */
const char*
tensorDtypeName (TensorDtype dtype);

/** \brief Half precision (IEEE binary16) to float. */
float
halfToFloat (std::uint16_t h);

/** \brief bfloat16 to float. */
inline float
bfloat16ToFloat (std::uint16_t b)
{
  const std::uint32_t u = static_cast<std::uint32_t> (b) << 16;
  float f;
  static_assert (sizeof (f) == 4, "float must be 32-bit");
  __builtin_memcpy (&f, &u, 4);
  return f;
}

/** \brief One tensor entry of a safetensors header. */
struct TensorInfo
{
  std::string name;
  TensorDtype dtype = TensorDtype::F32;
  std::vector<std::int64_t> shape; ///< empty for a scalar
  std::size_t begin = 0;           ///< byte offset in the data section
  std::size_t end = 0;             ///< one past the last byte

  /** \brief Number of elements. */
  std::size_t numel () const;
  /** \brief "[a, b, c]" */
  std::string shapeString () const;
};

/** \brief A read-only view of a .safetensors file.
  *
  * The file is memory-mapped. The 8-byte header length is checked against the file size
  * before anything is allocated, the JSON header is parsed and every entry validated
  * (known dtype, non-negative shape, offsets inside the data section and consistent with
  * dtype x shape, no overlaps). Any problem throws InputError naming the file.
  */
class SafeTensorsFile
{
public:
  /** \brief Opens and validates a file. */
  explicit SafeTensorsFile (const std::string& path);
  /** \brief Validates safetensors bytes already in memory (the object keeps its own copy);
    * `name` is used as the path in error messages. Same checks as the file constructor. */
  static SafeTensorsFile fromBytes (std::string bytes, const std::string& name);
  ~SafeTensorsFile ();
  SafeTensorsFile (const SafeTensorsFile&) = delete;
  SafeTensorsFile& operator= (const SafeTensorsFile&) = delete;
  SafeTensorsFile (SafeTensorsFile&&) noexcept;
  SafeTensorsFile& operator= (SafeTensorsFile&&) noexcept;

  /** \brief The file path. */
  const std::string& path () const { return path_; }
  /** \brief All tensors, sorted by name. */
  const std::vector<TensorInfo>& tensors () const { return tensors_; }
  /** \brief The "__metadata__" string map (may be empty). */
  const std::map<std::string, std::string>& metadata () const { return metadata_; }
  /** \brief True when a tensor of that name exists. */
  bool has (const std::string& name) const;
  /** \brief The entry of a tensor (throws InputError when absent). */
  const TensorInfo& info (const std::string& name) const;
  /** \brief Raw bytes of a tensor (points into the mapping). */
  const std::uint8_t* raw (const std::string& name) const;
  /** \brief A floating-point tensor converted to float32 (F16/BF16/F64 converted; integer
    * tensors throw InputError). */
  std::vector<float> toFloat (const std::string& name) const;
  /** \brief Converts into a caller-provided buffer of info(name).numel() floats. */
  void toFloat (const std::string& name, float* out) const;
  /** \brief An integer tensor as int64. */
  std::vector<std::int64_t> toInt64 (const std::string& name) const;

private:
  SafeTensorsFile () = default;
  void parse ();
  void unmap ();
  std::string path_;
  std::unique_ptr<std::string> owned_; ///< the bytes of fromBytes (no mapping then)
  const std::uint8_t* map_ = nullptr;
  std::size_t map_size_ = 0;
  std::size_t data_start_ = 0;
  std::vector<TensorInfo> tensors_;
  std::map<std::string, std::size_t> index_;
  std::map<std::string, std::string> metadata_;
};

/** \brief A tensor to be written. */
struct TensorToWrite
{
  std::string name;
  TensorDtype dtype = TensorDtype::F32;
  std::vector<std::int64_t> shape;
  const void* data = nullptr; ///< numel x dtype-size bytes
};

/** \brief Encodes tensors in the safetensors layout (header sorted by name, 8-byte padded). */
std::string
encodeSafeTensors (const std::vector<TensorToWrite>& tensors, const std::map<std::string, std::string>& metadata = {});

/** \brief Writes a .safetensors file atomically. */
void
writeSafeTensors (const std::string& path, const std::vector<TensorToWrite>& tensors,
                  const std::map<std::string, std::string>& metadata = {});

} // namespace clip
} // namespace spnerf
} // namespace pcl
