/*
 * pcl_spnerf — .safetensors reader / writer.
 */
#include <pcl/spnerf/clip/safetensors.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <ostream>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace pcl
{
namespace spnerf
{

namespace clip
{
namespace
{
/// Largest JSON header accepted (the format's own reference limit is 100 MB).
constexpr std::uint64_t kMaxHeader = 100ull << 20;

bool
parseDtype (const std::string& s, TensorDtype& d)
{
  static const std::pair<const char*, TensorDtype> table[] = {
      {"F64", TensorDtype::F64}, {"F32", TensorDtype::F32},  {"F16", TensorDtype::F16}, {"BF16", TensorDtype::BF16},
      {"I64", TensorDtype::I64}, {"I32", TensorDtype::I32},  {"I16", TensorDtype::I16}, {"I8", TensorDtype::I8},
      {"U8", TensorDtype::U8},   {"BOOL", TensorDtype::BOOL}};
  for (const auto& e : table)
    if (s == e.first) {
      d = e.second;
      return true;
    }
  return false;
}

template <typename T>
T
ld (const std::uint8_t* p, std::size_t i)
{
  T v;
  std::memcpy (&v, p + i * sizeof (T), sizeof (T));
  return v;
}
} // namespace

std::size_t
tensorDtypeSize (TensorDtype d)
{
  switch (d) {
    case TensorDtype::F64:
    case TensorDtype::I64:
      return 8;
    case TensorDtype::F32:
    case TensorDtype::I32:
      return 4;
    case TensorDtype::F16:
    case TensorDtype::BF16:
    case TensorDtype::I16:
      return 2;
    case TensorDtype::I8:
    case TensorDtype::U8:
    case TensorDtype::BOOL:
      return 1;
  }
  return 1;
}

const char*
tensorDtypeName (TensorDtype d)
{
  switch (d) {
    case TensorDtype::F64:
      return "F64";
    case TensorDtype::F32:
      return "F32";
    case TensorDtype::F16:
      return "F16";
    case TensorDtype::BF16:
      return "BF16";
    case TensorDtype::I64:
      return "I64";
    case TensorDtype::I32:
      return "I32";
    case TensorDtype::I16:
      return "I16";
    case TensorDtype::I8:
      return "I8";
    case TensorDtype::U8:
      return "U8";
    case TensorDtype::BOOL:
      return "BOOL";
  }
  return "?";
}

float
halfToFloat (std::uint16_t h)
{
  const std::uint32_t sign = static_cast<std::uint32_t> (h & 0x8000u) << 16;
  std::uint32_t exp = (h >> 10) & 0x1fu;
  std::uint32_t mant = h & 0x3ffu;
  std::uint32_t u;
  if (exp == 0) {
    if (mant == 0)
      u = sign;
    else { // subnormal: normalise
      exp = 127 - 15 + 1;
      while ((mant & 0x400u) == 0) {
        mant <<= 1;
        --exp;
      }
      mant &= 0x3ffu;
      u = sign | (exp << 23) | (mant << 13);
    }
  }
  else if (exp == 0x1f)
    u = sign | 0x7f800000u | (mant << 13);
  else
    u = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  float f;
  std::memcpy (&f, &u, 4);
  return f;
}

std::size_t
TensorInfo::numel () const
{
  std::size_t n = 1;
  for (const auto d : shape)
    n *= static_cast<std::size_t> (d);
  return n;
}

std::string
TensorInfo::shapeString () const
{
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size (); ++i)
    s += (i ? ", " : "") + std::to_string (shape[i]);
  return s + "]";
}

SafeTensorsFile::SafeTensorsFile (const std::string& path) : path_ (path)
{
  const int fd = ::open (path.c_str (), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw InputError (path, std::string ("cannot open: ") + std::strerror (errno));
  struct stat st;
  if (::fstat (fd, &st) != 0 || !S_ISREG (st.st_mode)) {
    ::close (fd);
    throw InputError (path, "not a regular file");
  }
  const std::size_t size = static_cast<std::size_t> (st.st_size);
  if (size < 8) {
    ::close (fd);
    throw InputError (path, "truncated safetensors file (" + std::to_string (size) +
                                " bytes, shorter than the 8-byte header length)");
  }
  void* m = ::mmap (nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close (fd);
  if (m == MAP_FAILED)
    throw InputError (path, std::string ("cannot memory-map: ") + std::strerror (errno));
  map_ = static_cast<const std::uint8_t*> (m);
  map_size_ = size;
  parse ();
}

SafeTensorsFile
SafeTensorsFile::fromBytes (std::string bytes, const std::string& name)
{
  SafeTensorsFile f;
  f.path_ = name;
  if (bytes.size () < 8)
    throw InputError (name, "truncated safetensors file (" + std::to_string (bytes.size ()) +
                                " bytes, shorter than the 8-byte header length)");
  f.owned_ = std::make_unique<std::string> (std::move (bytes));
  f.map_ = reinterpret_cast<const std::uint8_t*> (f.owned_->data ());
  f.map_size_ = f.owned_->size ();
  f.parse ();
  return f;
}

void
SafeTensorsFile::parse ()
{
  const std::string& path = path_;
  const std::size_t size = map_size_;
  try {
    std::uint64_t hlen = 0;
    for (int i = 0; i < 8; ++i)
      hlen |= static_cast<std::uint64_t> (map_[i]) << (8 * i);
    if (hlen > size - 8)
      throw InputError (path, "safetensors header length " + std::to_string (hlen) + " is larger than the file (" +
                                  std::to_string (size) + " bytes): truncated or not a safetensors file");
    if (hlen > kMaxHeader)
      throw InputError (path, "safetensors header length " + std::to_string (hlen) + " exceeds the 100 MB limit");
    if (hlen < 2)
      throw InputError (path, "safetensors header too short");
    data_start_ = 8 + static_cast<std::size_t> (hlen);
    const std::size_t data_size = size - data_start_;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse (reinterpret_cast<const char*> (map_ + 8),
                                 reinterpret_cast<const char*> (map_ + data_start_));
    }
    catch (const nlohmann::json::exception& e) {
      throw InputError (path, std::string ("bad safetensors JSON header: ") + e.what ());
    }
    if (!j.is_object ())
      throw InputError (path, "bad safetensors JSON header: not an object");
    for (auto it = j.begin (); it != j.end (); ++it) {
      const std::string& key = it.key ();
      const auto& v = it.value ();
      if (key == "__metadata__") {
        if (!v.is_object ())
          throw InputError (path, "__metadata__ must be an object of strings");
        for (auto mt = v.begin (); mt != v.end (); ++mt) {
          if (!mt.value ().is_string ())
            throw InputError (path, "__metadata__ value of '" + mt.key () + "' is not a string");
          metadata_[mt.key ()] = mt.value ().get<std::string> ();
        }
        continue;
      }
      const std::string where = "tensor '" + key + "': ";
      if (!v.is_object () || !v.contains ("dtype") || !v.contains ("shape") || !v.contains ("data_offsets"))
        throw InputError (path, where + "entry needs dtype, shape and data_offsets");
      TensorInfo ti;
      ti.name = key;
      if (!v["dtype"].is_string () || !parseDtype (v["dtype"].get<std::string> (), ti.dtype))
        throw InputError (path, where + "unknown dtype " + v["dtype"].dump ());
      if (!v["shape"].is_array ())
        throw InputError (path, where + "shape is not an array");
      std::size_t n = 1;
      const std::size_t es = tensorDtypeSize (ti.dtype);
      for (const auto& d : v["shape"]) {
        if (!d.is_number_integer () || d.get<std::int64_t> () < 0)
          throw InputError (path, where + "shape entries must be non-negative integers");
        const auto ud = d.get<std::uint64_t> ();
        if (ud != 0 && n > (std::numeric_limits<std::size_t>::max () / es) / ud)
          throw InputError (path, where + "shape too large");
        n *= ud;
        ti.shape.push_back (static_cast<std::int64_t> (ud));
      }
      const auto& off = v["data_offsets"];
      if (!off.is_array () || off.size () != 2 || !off[0].is_number_unsigned () || !off[1].is_number_unsigned ())
        throw InputError (path, where + "data_offsets must be two non-negative integers");
      ti.begin = off[0].get<std::uint64_t> ();
      ti.end = off[1].get<std::uint64_t> ();
      if (ti.begin > ti.end || ti.end > data_size)
        throw InputError (path, where + "data_offsets [" + std::to_string (ti.begin) + ", " + std::to_string (ti.end) +
                                    "] outside the data section (" + std::to_string (data_size) +
                                    " bytes): truncated file?");
      if (ti.end - ti.begin != n * es)
        throw InputError (path, where + "data_offsets span " + std::to_string (ti.end - ti.begin) +
                                    " bytes but dtype x shape needs " + std::to_string (n * es));
      tensors_.push_back (std::move (ti));
    }
    std::sort (tensors_.begin (), tensors_.end (),
               [] (const TensorInfo& a, const TensorInfo& b) { return a.name < b.name; });
    // No overlapping tensors.
    std::vector<std::pair<std::size_t, std::size_t>> spans;
    for (std::size_t i = 0; i < tensors_.size (); ++i) {
      index_[tensors_[i].name] = i;
      if (tensors_[i].end > tensors_[i].begin)
        spans.emplace_back (tensors_[i].begin, tensors_[i].end);
    }
    std::sort (spans.begin (), spans.end ());
    for (std::size_t i = 1; i < spans.size (); ++i)
      if (spans[i].first < spans[i - 1].second)
        throw InputError (path, "overlapping tensor data in the safetensors file");
  }
  catch (...) {
    unmap ();
    throw;
  }
}

void
SafeTensorsFile::unmap ()
{
  if (map_ && !owned_)
    ::munmap (const_cast<std::uint8_t*> (map_), map_size_);
  owned_.reset ();
  map_ = nullptr;
  map_size_ = 0;
}

SafeTensorsFile::~SafeTensorsFile ()
{
  unmap ();
}

SafeTensorsFile::SafeTensorsFile (SafeTensorsFile&& o) noexcept
  : path_ (std::move (o.path_)), owned_ (std::move (o.owned_)), map_ (o.map_), map_size_ (o.map_size_),
    data_start_ (o.data_start_), tensors_ (std::move (o.tensors_)), index_ (std::move (o.index_)),
    metadata_ (std::move (o.metadata_))
{
  o.map_ = nullptr;
  o.map_size_ = 0;
}

SafeTensorsFile&
SafeTensorsFile::operator= (SafeTensorsFile&& o) noexcept
{
  if (this != &o) {
    unmap ();
    path_ = std::move (o.path_);
    owned_ = std::move (o.owned_);
    map_ = o.map_;
    map_size_ = o.map_size_;
    data_start_ = o.data_start_;
    tensors_ = std::move (o.tensors_);
    index_ = std::move (o.index_);
    metadata_ = std::move (o.metadata_);
    o.map_ = nullptr;
    o.map_size_ = 0;
  }
  return *this;
}

bool
SafeTensorsFile::has (const std::string& name) const
{
  return index_.count (name) != 0;
}

const TensorInfo&
SafeTensorsFile::info (const std::string& name) const
{
  const auto it = index_.find (name);
  if (it == index_.end ())
    throw InputError (path_, "no tensor named '" + name + "'");
  return tensors_[it->second];
}

const std::uint8_t*
SafeTensorsFile::raw (const std::string& name) const
{
  return map_ + data_start_ + info (name).begin;
}

void
SafeTensorsFile::toFloat (const std::string& name, float* out) const
{
  const TensorInfo& ti = info (name);
  const std::uint8_t* p = map_ + data_start_ + ti.begin;
  const std::size_t n = ti.numel ();
  switch (ti.dtype) {
    case TensorDtype::F32:
      std::memcpy (out, p, n * 4);
      break;
    case TensorDtype::F64:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<float> (ld<double> (p, i));
      break;
    case TensorDtype::F16:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = halfToFloat (ld<std::uint16_t> (p, i));
      break;
    case TensorDtype::BF16:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = bfloat16ToFloat (ld<std::uint16_t> (p, i));
      break;
    default:
      throw InputError (path_, "tensor '" + name + "' has dtype " + tensorDtypeName (ti.dtype) +
                                   ", expected a floating-point type (F32, F16, BF16, F64)");
  }
}

std::vector<float>
SafeTensorsFile::toFloat (const std::string& name) const
{
  std::vector<float> out (info (name).numel ());
  toFloat (name, out.data ());
  return out;
}

std::vector<std::int64_t>
SafeTensorsFile::toInt64 (const std::string& name) const
{
  const TensorInfo& ti = info (name);
  const std::uint8_t* p = map_ + data_start_ + ti.begin;
  const std::size_t n = ti.numel ();
  std::vector<std::int64_t> out (n);
  for (std::size_t i = 0; i < n; ++i) {
    switch (ti.dtype) {
      case TensorDtype::I64:
        out[i] = ld<std::int64_t> (p, i);
        break;
      case TensorDtype::I32:
        out[i] = ld<std::int32_t> (p, i);
        break;
      case TensorDtype::I16:
        out[i] = ld<std::int16_t> (p, i);
        break;
      case TensorDtype::I8:
        out[i] = ld<std::int8_t> (p, i);
        break;
      case TensorDtype::U8:
      case TensorDtype::BOOL:
        out[i] = p[i];
        break;
      default:
        throw InputError (path_, "tensor '" + name + "' has dtype " + tensorDtypeName (ti.dtype) +
                                     ", expected an integer type");
    }
  }
  return out;
}

std::string
encodeSafeTensors (const std::vector<TensorToWrite>& tensors, const std::map<std::string, std::string>& metadata)
{
  std::vector<const TensorToWrite*> sorted;
  for (const auto& t : tensors)
    sorted.push_back (&t);
  std::sort (sorted.begin (), sorted.end (),
             [] (const TensorToWrite* a, const TensorToWrite* b) { return a->name < b->name; });
  nlohmann::ordered_json h = nlohmann::ordered_json::object ();
  if (!metadata.empty ())
    h["__metadata__"] = metadata;
  std::size_t off = 0;
  for (const auto* t : sorted) {
    std::size_t n = 1;
    for (const auto d : t->shape)
      n *= static_cast<std::size_t> (d);
    const std::size_t bytes = n * tensorDtypeSize (t->dtype);
    h[t->name] = {{"dtype", tensorDtypeName (t->dtype)}, {"shape", t->shape}, {"data_offsets", {off, off + bytes}}};
    off += bytes;
  }
  std::string header = h.dump ();
  while ((8 + header.size ()) % 8 != 0)
    header += ' ';
  std::string out;
  out.reserve (8 + header.size () + off);
  const std::uint64_t hl = header.size ();
  for (int i = 0; i < 8; ++i)
    out += static_cast<char> ((hl >> (8 * i)) & 0xff);
  out += header;
  for (const auto* t : sorted) {
    std::size_t n = 1;
    for (const auto d : t->shape)
      n *= static_cast<std::size_t> (d);
    out.append (static_cast<const char*> (t->data), n * tensorDtypeSize (t->dtype));
  }
  return out;
}

void
writeSafeTensors (const std::string& path, const std::vector<TensorToWrite>& tensors,
                  const std::map<std::string, std::string>& metadata)
{
  const std::string bytes = encodeSafeTensors (tensors, metadata);
  writeFileAtomic (path,
                   [&] (std::ostream& os) { os.write (bytes.data (), static_cast<std::streamsize> (bytes.size ())); });
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
