#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/text_embeddings.h>

#include <algorithm>
#include <cctype>

namespace pcl
{
namespace spnerf
{
namespace merging
{
namespace
{
constexpr char kMagic[8] = {'S', 'P', 'N', 'T', 'E', 'X', 'T', '1'};
constexpr std::uint32_t kVersion = 1;

std::string
lower (std::string s)
{
  std::transform (s.begin (), s.end (), s.begin (), [] (unsigned char c) { return char (std::tolower (c)); });
  return s;
}

void
putMatrix (BinaryWriter& w, const EmbeddingMatrix& m)
{
  w.put<std::int64_t> (m.rows ());
  w.put<std::int64_t> (m.cols ());
  w.putArray (m.data (), std::size_t (m.size ()));
}

EmbeddingMatrix
getMatrix (BinaryReader& r)
{
  const auto rows = r.get<std::int64_t> ();
  const auto cols = r.get<std::int64_t> ();
  if (rows < 0 || cols < 0 || rows > (1 << 20) || cols > (1 << 16))
    r.fail ("bad matrix size");
  const std::vector<float> v = r.getVector<float> ();
  if (std::int64_t (v.size ()) != rows * cols)
    r.fail ("matrix data does not match its size");
  EmbeddingMatrix m (rows, cols);
  std::copy (v.begin (), v.end (), m.data ());
  return m;
}

std::vector<std::string>
getNames (BinaryReader& r)
{
  const auto n = r.get<std::uint64_t> ();
  if (n > (1u << 20))
    r.fail ("too many names");
  std::vector<std::string> names;
  for (std::uint64_t i = 0; i < n; ++i)
    names.push_back (r.getString (1 << 16));
  return names;
}

void
putNames (BinaryWriter& w, const std::vector<std::string>& names)
{
  w.put<std::uint64_t> (names.size ());
  for (const auto& n : names)
    w.putString (n);
}
} // namespace

const std::vector<std::string>&
canonicalNegatives ()
{
  static const std::vector<std::string> n = {"object", "things", "stuff", "texture"};
  return n;
}

int
TextEmbeddings::find (const std::string& text) const
{
  for (std::size_t i = 0; i < names.size (); ++i)
    if (names[i] == text)
      return int (i);
  const std::string l = lower (text);
  for (std::size_t i = 0; i < names.size (); ++i)
    if (lower (names[i]) == l)
      return int (i);
  return -1;
}

void
TextEmbeddings::save (const std::string& path) const
{
  BinaryWriter w;
  w.putString (model);
  putNames (w, names);
  putMatrix (w, classes);
  putNames (w, negative_names);
  putMatrix (w, negatives);
  writeChecksummedFile (path, kMagic, kVersion, w.bytes ());
}

TextEmbeddings
TextEmbeddings::load (const std::string& path)
{
  const std::string payload = readChecksummedFile (path, kMagic, kVersion, "text embeddings");
  BinaryReader r (payload, path);
  TextEmbeddings t;
  t.model = r.getString (1 << 16);
  t.names = getNames (r);
  t.classes = getMatrix (r);
  t.negative_names = getNames (r);
  t.negatives = getMatrix (r);
  if (std::size_t (t.classes.rows ()) != t.names.size () ||
      std::size_t (t.negatives.rows ()) != t.negative_names.size () ||
      (t.negatives.rows () > 0 && t.negatives.cols () != t.classes.cols ()))
    r.fail ("names and embeddings do not match");
  return t;
}

} // namespace merging
} // namespace spnerf
} // namespace pcl
