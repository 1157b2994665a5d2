#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/ply.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace io
{
namespace
{
enum class PType
{
  I8,
  U8,
  I16,
  U16,
  I32,
  U32,
  F32,
  F64,
  None
};

std::size_t
typeSize (PType t)
{
  switch (t) {
    case PType::I8:
    case PType::U8:
      return 1;
    case PType::I16:
    case PType::U16:
      return 2;
    case PType::I32:
    case PType::U32:
    case PType::F32:
      return 4;
    case PType::F64:
      return 8;
    default:
      return 0;
  }
}

/** Whether v is an integer in the range of the integer type t. */
bool
fitsIntegerType (double v, PType t)
{
  if (!(v == std::floor (v)))
    return false; // NaN, infinities and fractions
  switch (t) {
    case PType::I8:
      return v >= -128 && v <= 127;
    case PType::U8:
      return v >= 0 && v <= 255;
    case PType::I16:
      return v >= -32768 && v <= 32767;
    case PType::U16:
      return v >= 0 && v <= 65535;
    case PType::I32:
      return v >= -2147483648.0 && v <= 2147483647.0;
    case PType::U32:
      return v >= 0 && v <= 4294967295.0;
    default:
      return true;
  }
}

std::string
typeName (PType t)
{
  switch (t) {
    case PType::I8:
      return "int8";
    case PType::U8:
      return "uint8";
    case PType::I16:
      return "int16";
    case PType::U16:
      return "uint16";
    case PType::I32:
      return "int32";
    case PType::U32:
      return "uint32";
    case PType::F32:
      return "float32";
    case PType::F64:
      return "float64";
    default:
      return "unknown";
  }
}

/** A value read from a file, for a message: an integer where it is one that fits, else as read
  * (an ASCII index field may hold any number, NaN included; casting it to an integer is UB). */
std::string
formatValue (double v)
{
  if (std::isfinite (v) && std::abs (v) < 9e15 && v == std::floor (v))
    return std::to_string (static_cast<long long> (v));
  std::ostringstream os;
  os << v;
  return os.str ();
}

PType
parseType (const std::string& s)
{
  if (s == "char" || s == "int8")
    return PType::I8;
  if (s == "uchar" || s == "uint8")
    return PType::U8;
  if (s == "short" || s == "int16")
    return PType::I16;
  if (s == "ushort" || s == "uint16")
    return PType::U16;
  if (s == "int" || s == "int32")
    return PType::I32;
  if (s == "uint" || s == "uint32")
    return PType::U32;
  if (s == "float" || s == "float32")
    return PType::F32;
  if (s == "double" || s == "float64")
    return PType::F64;
  return PType::None;
}

struct Property
{
  std::string name;
  PType type = PType::None;
  bool list = false;
  PType count_type = PType::None;
};

struct Element
{
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

enum class Format
{
  Ascii,
  BinLE,
  BinBE
};

/** One binary value at p (no bounds check: the caller has checked the whole run), as
  * Cursor::read returns it. */
inline double
loadBinary (const char* p, PType t, bool swap)
{
  unsigned char tmp[8];
  const std::size_t n = typeSize (t);
  std::memcpy (tmp, p, n);
  if (swap)
    for (std::size_t i = 0; i < n / 2; ++i)
      std::swap (tmp[i], tmp[n - 1 - i]);
  switch (t) {
    case PType::I8: {
      std::int8_t v;
      std::memcpy (&v, tmp, 1);
      return v;
    }
    case PType::U8:
      return tmp[0];
    case PType::I16: {
      std::int16_t v;
      std::memcpy (&v, tmp, 2);
      return v;
    }
    case PType::U16: {
      std::uint16_t v;
      std::memcpy (&v, tmp, 2);
      return v;
    }
    case PType::I32: {
      std::int32_t v;
      std::memcpy (&v, tmp, 4);
      return v;
    }
    case PType::U32: {
      std::uint32_t v;
      std::memcpy (&v, tmp, 4);
      return v;
    }
    case PType::F32: {
      float v;
      std::memcpy (&v, tmp, 4);
      return v;
    }
    case PType::F64: {
      double v;
      std::memcpy (&v, tmp, 8);
      return v;
    }
    default:
      return std::numeric_limits<double>::quiet_NaN (); // PType::None: never parsed from a header
  }
}

/** Reads values of the body, binary or ASCII, with bounds checks. */
class Cursor
{
public:
  Cursor (std::string_view bytes, std::size_t pos, Format fmt, const std::string& name)
    : b_ (bytes), pos_ (pos), fmt_ (fmt), name_ (name)
  {}

  double read (PType t)
  {
    if (fmt_ == Format::Ascii)
      return readAscii (t);
    const std::size_t n = typeSize (t);
    if (pos_ + n > b_.size ())
      throw InputError (name_, "truncated PLY body (unexpected end of file at byte " + std::to_string (pos_) + ")");
    const double v = loadBinary (b_.data () + pos_, t, fmt_ == Format::BinBE);
    pos_ += n;
    return v;
  }

  std::size_t pos () const { return pos_; }
  std::size_t remaining () const { return b_.size () - pos_; }
  void skip (std::size_t n) { pos_ += n; }

private:
  double readAscii (PType t)
  {
    while (pos_ < b_.size () && std::isspace (static_cast<unsigned char> (b_[pos_])))
      ++pos_;
    if (pos_ >= b_.size ())
      throw InputError (name_, "truncated PLY body (ASCII data ends early)");
    std::size_t end = pos_;
    while (end < b_.size () && !std::isspace (static_cast<unsigned char> (b_[end])))
      ++end;
    const std::string tok (b_.substr (pos_, std::min<std::size_t> (end - pos_, 64)));
    pos_ = end;
    char* e = nullptr;
    const double v = std::strtod (tok.c_str (), &e);
    if (e == tok.c_str () || *e != '\0')
      throw InputError (name_, "bad number '" + tok + "' in ASCII PLY body");
    if (t != PType::F32 && t != PType::F64 && !fitsIntegerType (v, t))
      throw InputError (name_, "bad " + typeName (t) + " value '" + tok + "' in ASCII PLY body");
    return v;
  }

  std::string_view b_;
  std::size_t pos_;
  Format fmt_;
  const std::string& name_;
};

bool
isNormalName (const std::string& n, int axis)
{
  static const char* a[3][2] = {{"nx", "normal_x"}, {"ny", "normal_y"}, {"nz", "normal_z"}};
  return n == a[axis][0] || n == a[axis][1];
}

int
colorAxis (const std::string& n)
{
  if (n == "red" || n == "r" || n == "diffuse_red")
    return 0;
  if (n == "green" || n == "g" || n == "diffuse_green")
    return 1;
  if (n == "blue" || n == "b" || n == "diffuse_blue")
    return 2;
  return -1;
}

bool
isLabelName (const std::string& n)
{
  return n == "label" || n == "objectId" || n == "semantic" || n == "semantic_label" || n == "class" ||
         n == "category_id";
}
} // namespace

PlyMesh
parsePly (std::string_view bytes, const std::string& name, const PlyReadOptions& options)
{
  // ---- header ----
  if (bytes.size () < 4 || bytes.compare (0, 3, "ply") != 0 || (bytes[3] != '\n' && bytes[3] != '\r'))
    throw InputError (name, "not a PLY file (missing 'ply' magic line)");
  const std::size_t hend = bytes.find ("end_header");
  if (hend == std::string::npos || hend > (1u << 20))
    throw InputError (name, "PLY header has no 'end_header' line");
  std::size_t body = hend + 10;
  if (body < bytes.size () && bytes[body] == '\r')
    ++body;
  if (body < bytes.size () && bytes[body] == '\n')
    ++body;
  else if (body < bytes.size ())
    throw InputError (name, "PLY header: 'end_header' is not followed by a newline");

  std::istringstream hs (std::string (bytes.substr (0, hend)));
  std::string line;
  std::getline (hs, line); // "ply"
  Format fmt = Format::Ascii;
  bool have_format = false;
  std::vector<Element> elements;
  int lineno = 1;
  while (std::getline (hs, line)) {
    ++lineno;
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    std::istringstream ls (line);
    std::string kw;
    ls >> kw;
    if (kw.empty () || kw == "comment" || kw == "obj_info")
      continue;
    const std::string where = "PLY header line " + std::to_string (lineno) + " ('" + line.substr (0, 80) + "')";
    if (kw == "format") {
      std::string f, ver;
      ls >> f >> ver;
      if (f == "ascii")
        fmt = Format::Ascii;
      else if (f == "binary_little_endian")
        fmt = Format::BinLE;
      else if (f == "binary_big_endian")
        fmt = Format::BinBE;
      else
        throw InputError (name, where + ": unknown format");
      have_format = true;
    }
    else if (kw == "element") {
      Element e;
      long long count = -1;
      ls >> e.name >> count;
      if (e.name.empty () || !ls || count < 0)
        throw InputError (name, where + ": bad element line");
      e.count = std::size_t (count);
      elements.push_back (e);
    }
    else if (kw == "property") {
      if (elements.empty ())
        throw InputError (name, where + ": property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.list = true;
        p.count_type = parseType (ct);
        p.type = parseType (it);
        if (p.count_type == PType::None || p.type == PType::None || p.count_type == PType::F32 ||
            p.count_type == PType::F64)
          throw InputError (name, where + ": bad list property types");
      }
      else {
        p.type = parseType (t);
        ls >> p.name;
        if (p.type == PType::None)
          throw InputError (name, where + ": unknown property type '" + t + "'");
      }
      if (p.name.empty ())
        throw InputError (name, where + ": property without a name");
      elements.back ().props.push_back (p);
    }
    else
      throw InputError (name, where + ": unknown header keyword");
  }
  if (!have_format)
    throw InputError (name, "PLY header has no 'format' line");

  // ---- body ----
  PlyMesh mesh;
  Cursor cur (bytes, body, fmt, name);
  bool have_vertices = false;
  for (const Element& e : elements) {
    // Minimal bytes per item, to reject counts that cannot fit before allocating.
    std::size_t min_item = 0;
    bool fixed = true;
    for (const Property& p : e.props) {
      if (p.list) {
        min_item += typeSize (p.count_type);
        fixed = false;
      }
      else
        min_item += typeSize (p.type);
    }
    if (fmt == Format::Ascii)
      min_item = std::max<std::size_t> (e.props.size () * 2, 1) / 1; // at least "0 " per value
    if (e.count > 0 && min_item > 0 && e.count > cur.remaining () / min_item)
      throw InputError (name, "element '" + e.name + "' declares " + std::to_string (e.count) +
                                  " items, more than the file can hold (truncated or corrupt PLY)");
    if (e.name == "vertex") {
      have_vertices = true;
      int ix = -1, iy = -1, iz = -1, in[3] = {-1, -1, -1}, ic[3] = {-1, -1, -1}, il = -1;
      for (int k = 0; k < int (e.props.size ()); ++k) {
        const std::string& n = e.props[k].name;
        if (e.props[k].list)
          continue;
        if (n == "x")
          ix = k;
        else if (n == "y")
          iy = k;
        else if (n == "z")
          iz = k;
        else if (isNormalName (n, 0))
          in[0] = k;
        else if (isNormalName (n, 1))
          in[1] = k;
        else if (isNormalName (n, 2))
          in[2] = k;
        else if (colorAxis (n) >= 0)
          ic[colorAxis (n)] = k;
        else if (isLabelName (n) && il < 0)
          il = k;
      }
      if (ix < 0 || iy < 0 || iz < 0)
        throw InputError (name, "PLY vertex element has no x/y/z properties");
      const bool has_n = in[0] >= 0 && in[1] >= 0 && in[2] >= 0;
      const bool has_c = ic[0] >= 0 && ic[1] >= 0 && ic[2] >= 0;
      const bool float_color = has_c && (e.props[ic[0]].type == PType::F32 || e.props[ic[0]].type == PType::F64);
      mesh.positions.resize (e.count);
      if (has_n)
        mesh.normals.resize (e.count);
      if (has_c)
        mesh.colors.resize (e.count);
      if (il >= 0)
        mesh.labels.resize (e.count);
      std::vector<int> extra_slot (e.props.size (), -1);
      std::vector<std::vector<float>*> extra_vec;
      for (int k = 0; k < int (e.props.size ()); ++k) {
        if (e.props[k].list || k == ix || k == iy || k == iz || k == il)
          continue;
        if (has_n && (k == in[0] || k == in[1] || k == in[2]))
          continue;
        if (has_c && (k == ic[0] || k == ic[1] || k == ic[2]))
          continue;
        auto& v = mesh.extra[e.props[k].name];
        v.resize (e.count);
        extra_slot[k] = int (extra_vec.size ());
        extra_vec.push_back (&v);
      }
      std::vector<double> vals (e.props.size ());
      // Binary and fixed-size (no list property): the count check above bounds the whole
      // element, so values are loaded at precomputed offsets without a check per value.
      const bool fast = fmt != Format::Ascii && fixed;
      std::vector<std::size_t> offset (e.props.size (), 0);
      std::size_t stride = 0;
      for (std::size_t k = 0; k < e.props.size (); ++k) {
        offset[k] = stride;
        stride += e.props[k].list ? 0 : typeSize (e.props[k].type);
      }
      const char* const fast_base = fast ? bytes.data () + cur.pos () : nullptr;
      for (std::size_t i = 0; i < e.count; ++i) {
        for (std::size_t k = 0; k < e.props.size (); ++k) {
          const Property& p = e.props[k];
          if (fast)
            vals[k] = loadBinary (fast_base + i * stride + offset[k], p.type, fmt == Format::BinBE);
          else if (p.list) {
            const double c = cur.read (p.count_type);
            if (c < 0 || c > 1e6)
              throw InputError (name, "bad list length in vertex element");
            for (int j = 0; j < int (c); ++j)
              cur.read (p.type);
            vals[k] = 0;
          }
          else
            vals[k] = cur.read (p.type);
        }
        mesh.positions[i] = Eigen::Vector3f (float (vals[ix]), float (vals[iy]), float (vals[iz]));
        if (has_n)
          mesh.normals[i] = Eigen::Vector3f (float (vals[in[0]]), float (vals[in[1]]), float (vals[in[2]]));
        if (has_c)
          for (int a = 0; a < 3; ++a) {
            double v = vals[ic[a]];
            if (float_color)
              v *= 255.0;
            mesh.colors[i][a] =
                std::uint8_t (std::lround (std::min (255.0, std::max (0.0, std::isfinite (v) ? v : 0.0))));
          }
        if (il >= 0) {
          const double v = vals[il];
          mesh.labels[i] = std::isfinite (v) && std::fabs (v) < 2e9 ? std::int32_t (v) : -1;
        }
        for (std::size_t k = 0; k < e.props.size (); ++k)
          if (extra_slot[k] >= 0)
            (*extra_vec[extra_slot[k]])[i] = float (vals[k]);
      }
      if (fast)
        cur.skip (e.count * stride);
    }
    else if (e.name == "face" && options.read_faces) {
      int iv = -1;
      for (int k = 0; k < int (e.props.size ()); ++k)
        if (e.props[k].list && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index"))
          iv = k;
      if (iv < 0 && e.count > 0)
        throw InputError (name, "PLY face element has no vertex_indices list");
      mesh.triangles.reserve (e.count);
      const double nv = double (mesh.positions.size ());
      std::size_t f_begin = 0;
      // Binary faces with only the index list (integer indices): read directly while each face
      // is a triangle with in-range indices and fits in the body; the first face that is not
      // (a polygon, a bad index, the end of the file) and all after it go through the checked
      // loop below, so the results and messages are the same.
      if (fmt != Format::Ascii && iv == 0 && e.props.size () == 1 && e.props[0].type != PType::F32 &&
          e.props[0].type != PType::F64) {
        const Property& p = e.props[0];
        const std::size_t cs = typeSize (p.count_type), is = typeSize (p.type);
        const std::size_t face_bytes = cs + 3 * is;
        const bool swap = fmt == Format::BinBE;
        const char* const data = bytes.data ();
        std::size_t pos = cur.pos ();
        const std::size_t end = bytes.size ();
        const std::int64_t n_vertices = static_cast<std::int64_t> (mesh.positions.size ());
        for (; f_begin < e.count && end - pos >= face_bytes; ++f_begin) {
          if (loadBinary (data + pos, p.count_type, swap) != 3.0)
            break;
          std::int64_t idx[3];
          for (int j = 0; j < 3; ++j)
            idx[j] = static_cast<std::int64_t> (loadBinary (data + pos + cs + j * is, p.type, swap));
          if (idx[0] < 0 || idx[0] >= n_vertices || idx[1] < 0 || idx[1] >= n_vertices || idx[2] < 0 ||
              idx[2] >= n_vertices)
            break;
          mesh.triangles.push_back ({std::int32_t (idx[0]), std::int32_t (idx[1]), std::int32_t (idx[2])});
          pos += face_bytes;
        }
        cur.skip (pos - cur.pos ());
      }
      for (std::size_t f = f_begin; f < e.count; ++f) {
        std::int32_t idx[64];
        int n = 0;
        for (int k = 0; k < int (e.props.size ()); ++k) {
          const Property& p = e.props[k];
          if (!p.list) {
            cur.read (p.type);
            continue;
          }
          const double c = cur.read (p.count_type);
          if (!(c >= 0) || c > 1e6)
            throw InputError (name, "face " + std::to_string (f) + ": bad vertex count");
          if (k != iv) {
            for (int j = 0; j < int (c); ++j)
              cur.read (p.type);
            continue;
          }
          if (c < 3 || (c > 3 && !options.allow_polygons) || c > 64)
            throw InputError (name, "face " + std::to_string (f) + " has " + std::to_string (int (c)) +
                                        " vertices; only triangle meshes are supported");
          n = int (c);
          for (int j = 0; j < n; ++j) {
            const double v = cur.read (p.type);
            if (!(v >= 0 && v < nv && v == std::floor (v)))
              throw InputError (name, "face " + std::to_string (f) + " references vertex " + formatValue (v) +
                                          ", but the mesh has " + std::to_string (mesh.positions.size ()) +
                                          " vertices");
            idx[j] = std::int32_t (v);
          }
        }
        for (int j = 1; j + 1 < n; ++j)
          mesh.triangles.push_back ({idx[0], idx[j], idx[j + 1]});
      }
    }
    else {
      // Skip an element we don't use (edges, materials, or faces when not requested). An
      // element without properties holds no bytes: its count (any size, it is not checked
      // against the file above) must not drive a loop.
      if (e.props.empty ())
        continue;
      for (std::size_t i = 0; i < e.count; ++i)
        for (const Property& p : e.props) {
          if (p.list) {
            const double c = cur.read (p.count_type);
            if (!(c >= 0) || c > 1e6)
              throw InputError (name, "bad list length in element '" + e.name + "'");
            if (fmt != Format::Ascii) {
              const std::size_t skip = std::size_t (c) * typeSize (p.type);
              if (skip > cur.remaining ())
                throw InputError (name, "truncated PLY body in element '" + e.name + "'");
              cur.skip (skip);
            }
            else
              for (int j = 0; j < int (c); ++j)
                cur.read (p.type);
          }
          else
            cur.read (p.type);
        }
    }
  }
  if (!have_vertices)
    throw InputError (name, "PLY file has no vertex element");
  return mesh;
}

PlyMesh
readPly (const std::string& path, const PlyReadOptions& options)
{
  const FileView file (path);
  return parsePly (file.bytes (), path, options);
}

void
writePly (const std::string& path, const PlyMesh& mesh, const PlyWriteOptions& o)
{
  const std::size_t n = mesh.positions.size ();
  const bool wn = o.write_normals && mesh.normals.size () == n && n > 0;
  const bool wc = o.write_colors && mesh.colors.size () == n && n > 0;
  const bool wl = o.write_labels && mesh.labels.size () == n && n > 0;
  std::vector<std::pair<std::string, const std::vector<float>*>> extra;
  if (o.write_extra)
    for (const auto& kv : mesh.extra)
      if (kv.second.size () == n)
        extra.emplace_back (kv.first, &kv.second);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || std::size_t (t[k]) >= n)
        throw InputError (path, "writePly: face index out of range");

  std::ostringstream h;
  h << "ply\nformat " << (o.binary ? "binary_little_endian" : "ascii") << " 1.0\n";
  if (!o.comment.empty ())
    h << "comment " << o.comment << "\n";
  h << "element vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (wn)
    h << "property float nx\nproperty float ny\nproperty float nz\n";
  if (wc)
    h << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (wl)
    h << "property int label\n";
  for (const auto& e : extra)
    h << "property float " << e.first << "\n";
  if (!mesh.triangles.empty ())
    h << "element face " << mesh.triangles.size () << "\nproperty list uchar int vertex_indices\n";
  h << "end_header\n";

  writeFileAtomic (path, [&] (std::ostream& os) {
    const std::string hdr = h.str ();
    os.write (hdr.data (), std::streamsize (hdr.size ()));
    if (o.binary) {
      std::string buf;
      for (std::size_t i = 0; i < n; ++i) {
        auto put = [&] (const void* p, std::size_t s) { buf.append (static_cast<const char*> (p), s); };
        put (mesh.positions[i].data (), 12);
        if (wn)
          put (mesh.normals[i].data (), 12);
        if (wc)
          put (mesh.colors[i].data (), 3);
        if (wl)
          put (&mesh.labels[i], 4);
        for (const auto& e : extra)
          put (&(*e.second)[i], 4);
        if (buf.size () > (1u << 20)) {
          os.write (buf.data (), std::streamsize (buf.size ()));
          buf.clear ();
        }
      }
      for (const auto& t : mesh.triangles) {
        const std::uint8_t three = 3;
        buf.append (reinterpret_cast<const char*> (&three), 1);
        buf.append (reinterpret_cast<const char*> (t.data ()), 12);
        if (buf.size () > (1u << 20)) {
          os.write (buf.data (), std::streamsize (buf.size ()));
          buf.clear ();
        }
      }
      os.write (buf.data (), std::streamsize (buf.size ()));
    }
    else {
      os.precision (9);
      for (std::size_t i = 0; i < n; ++i) {
        os << mesh.positions[i].x () << ' ' << mesh.positions[i].y () << ' ' << mesh.positions[i].z ();
        if (wn)
          os << ' ' << mesh.normals[i].x () << ' ' << mesh.normals[i].y () << ' ' << mesh.normals[i].z ();
        if (wc)
          os << ' ' << int (mesh.colors[i][0]) << ' ' << int (mesh.colors[i][1]) << ' ' << int (mesh.colors[i][2]);
        if (wl)
          os << ' ' << mesh.labels[i];
        for (const auto& e : extra)
          os << ' ' << (*e.second)[i];
        os << '\n';
      }
      for (const auto& t : mesh.triangles)
        os << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    }
  });
}

} // namespace io
} // namespace spnerf
} // namespace pcl
