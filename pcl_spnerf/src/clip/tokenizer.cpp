/*
 * pcl_spnerf — CLIP BPE tokenizer.
 */
#include <pcl/spnerf/clip/tokenizer.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include "utf8.h"

#include <re2/re2.h>
#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
// ---------------------------------------------------------------------------------------------
// Byte encoder (GPT-2 bytes_to_unicode)
// ---------------------------------------------------------------------------------------------
struct ByteEncoder
{
  std::string sym[256]; ///< UTF-8 of each byte's symbol
  int order[256];       ///< the dict order: order[k] = byte of vocabulary id k
  ByteEncoder ()
  {
    int k = 0;
    bool printable[256] = {};
    for (int b = '!'; b <= '~'; ++b)
      printable[b] = true;
    for (int b = 0xA1; b <= 0xAC; ++b)
      printable[b] = true;
    for (int b = 0xAE; b <= 0xFF; ++b)
      printable[b] = true;
    for (int b = 0; b < 256; ++b)
      if (printable[b]) {
        utf8::append (sym[b], static_cast<char32_t> (b));
        order[k++] = b;
      }
    int extra = 0;
    for (int b = 0; b < 256; ++b)
      if (!printable[b]) {
        utf8::append (sym[b], static_cast<char32_t> (256 + extra++));
        order[k++] = b;
      }
  }
};

const ByteEncoder&
byteEncoder ()
{
  static const ByteEncoder e;
  return e;
}

std::string
readMaybeGz (const std::string& path)
{
  if (!isRegularFile (path))
    throw InputError (path, "CLIP BPE vocabulary file not found");
  gzFile f = gzopen (path.c_str (), "rb");
  if (!f)
    throw InputError (path, "cannot open the CLIP BPE vocabulary");
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const int n = gzread (f, buf, sizeof (buf));
    if (n < 0) {
      int err = 0;
      const std::string msg = gzerror (f, &err);
      gzclose (f);
      throw InputError (path, "corrupt gzip data: " + msg);
    }
    if (n == 0)
      break;
    out.append (buf, static_cast<std::size_t> (n));
    if (out.size () > (std::size_t (1) << 28)) {
      gzclose (f);
      throw InputError (path, "vocabulary file too large");
    }
  }
  gzclose (f);
  return out;
}

/** In-memory counterpart of readMaybeGz: gunzips (every member) when the bytes start with the
  * gzip magic, else returns them as they are. */
std::string
gunzipIfNeeded (const std::string& bytes, const std::string& name)
{
  if (bytes.size () < 2 || static_cast<unsigned char> (bytes[0]) != 0x1f ||
      static_cast<unsigned char> (bytes[1]) != 0x8b)
    return bytes;
  std::string out;
  z_stream zs;
  std::memset (&zs, 0, sizeof zs);
  if (inflateInit2 (&zs, 16 + MAX_WBITS) != Z_OK)
    throw std::runtime_error ("CLIP tokenizer: inflateInit2 failed");
  zs.next_in = reinterpret_cast<Bytef*> (const_cast<char*> (bytes.data ()));
  zs.avail_in = static_cast<uInt> (std::min<std::size_t> (bytes.size (), UINT_MAX));
  char buf[1 << 16];
  for (;;) {
    zs.next_out = reinterpret_cast<Bytef*> (buf);
    zs.avail_out = sizeof (buf);
    const int rc = inflate (&zs, Z_NO_FLUSH);
    out.append (buf, sizeof (buf) - zs.avail_out);
    if (out.size () > (std::size_t (1) << 28)) {
      inflateEnd (&zs);
      throw InputError (name, "vocabulary file too large");
    }
    if (rc == Z_STREAM_END) {
      // Another gzip member may follow (as gzread reads them all).
      if (zs.avail_in == 0)
        break;
      if (inflateReset (&zs) != Z_OK)
        break;
      continue;
    }
    if (rc != Z_OK) {
      const std::string msg = zs.msg ? zs.msg : "truncated gzip stream";
      inflateEnd (&zs);
      throw InputError (name, "corrupt gzip data: " + msg);
    }
    if (zs.avail_in == 0 && zs.avail_out != 0) {
      inflateEnd (&zs);
      throw InputError (name, "corrupt gzip data: truncated gzip stream");
    }
  }
  inflateEnd (&zs);
  return out;
}
} // namespace

// ---------------------------------------------------------------------------------------------
// Tokenizer
// ---------------------------------------------------------------------------------------------
struct ClipTokenizer::Impl
{
  std::unordered_map<std::string, int> encoder;
  std::unordered_map<std::string, int> ranks; ///< "a b" -> merge rank
  std::vector<std::string> decoder;
  std::unique_ptr<RE2> pattern;

  void bpe (const std::string& piece, std::vector<int>& ids) const
  {
    const ByteEncoder& be = byteEncoder ();
    std::vector<std::string> word;
    word.reserve (piece.size ());
    for (unsigned char c : piece)
      word.push_back (be.sym[c]);
    if (word.empty ())
      return;
    word.back () += "</w>";
    std::string key;
    while (word.size () > 1) {
      int best = INT_MAX;
      std::size_t best_i = 0;
      for (std::size_t i = 0; i + 1 < word.size (); ++i) {
        key.assign (word[i]).append (" ").append (word[i + 1]);
        const auto it = ranks.find (key);
        if (it != ranks.end () && it->second < best) {
          best = it->second;
          best_i = i;
        }
      }
      if (best == INT_MAX)
        break;
      const std::string first = word[best_i], second = word[best_i + 1];
      std::vector<std::string> merged;
      merged.reserve (word.size ());
      for (std::size_t i = 0; i < word.size ();) {
        if (i + 1 < word.size () && word[i] == first && word[i + 1] == second) {
          merged.push_back (first + second);
          i += 2;
        }
        else
          merged.push_back (word[i++]);
      }
      word.swap (merged);
    }
    for (const auto& w : word) {
      const auto it = encoder.find (w);
      if (it == encoder.end ())
        throw std::logic_error ("CLIP tokenizer: symbol not in vocabulary: " + w);
      ids.push_back (it->second);
    }
  }
};

ClipTokenizer::ClipTokenizer (const std::string& vocab_path) : impl_ (new Impl)
{
  init (readMaybeGz (vocab_path), vocab_path);
}

ClipTokenizer::ClipTokenizer (FromText, const std::string& text, const std::string& name) : impl_ (new Impl)
{
  init (text, name);
}

ClipTokenizer
ClipTokenizer::fromBytes (const std::string& bytes, const std::string& name)
{
  return ClipTokenizer (FromText{}, gunzipIfNeeded (bytes, name), name);
}

void
ClipTokenizer::init (const std::string& text, const std::string& vocab_path)
{
  const ByteEncoder& be = byteEncoder ();
  std::vector<std::string>& dec = impl_->decoder;
  dec.reserve (49408);
  for (int k = 0; k < 256; ++k)
    dec.push_back (be.sym[be.order[k]]);
  for (int k = 0; k < 256; ++k)
    dec.push_back (be.sym[be.order[k]] + "</w>");
  // Lines 1 .. 48894 (line 0 is a header).
  constexpr int kMerges = 49152 - 256 - 2;
  std::size_t pos = text.find ('\n');
  if (pos == std::string::npos)
    throw InputError (vocab_path, "not a CLIP BPE merges file (no lines)");
  ++pos;
  for (int r = 0; r < kMerges; ++r) {
    if (pos >= text.size ())
      throw InputError (vocab_path, "truncated CLIP BPE merges file: " + std::to_string (r) + " merges, expected " +
                                        std::to_string (kMerges));
    std::size_t e = text.find ('\n', pos);
    if (e == std::string::npos)
      e = text.size ();
    std::string line = text.substr (pos, e - pos);
    pos = e + 1;
    if (!line.empty () && line.back () == '\r')
      line.pop_back ();
    const std::size_t sp = line.find (' ');
    if (sp == std::string::npos || sp == 0 || sp + 1 >= line.size () || line.find (' ', sp + 1) != std::string::npos)
      throw InputError (vocab_path, "malformed merge on line " + std::to_string (r + 2) + ": '" + line + "'");
    impl_->ranks.emplace (line, r);
    dec.push_back (line.substr (0, sp) + line.substr (sp + 1));
  }
  dec.push_back ("<start_of_text>");
  dec.push_back ("<end_of_text>");
  impl_->encoder.reserve (dec.size ());
  for (std::size_t i = 0; i < dec.size (); ++i)
    impl_->encoder.emplace (dec[i], static_cast<int> (i));
  RE2::Options opt;
  opt.set_case_sensitive (false);
  opt.set_encoding (RE2::Options::EncodingUTF8);
  impl_->pattern.reset (new RE2 ("(<start_of_text>|<end_of_text>|'s|'t|'re|'ve|'m|'ll|'d|"
                                 "\\p{L}+|\\p{N}|[^\\s\\p{L}\\p{N}]+)",
                                 opt));
  if (!impl_->pattern->ok ())
    throw std::runtime_error ("CLIP tokenizer: bad pattern: " + impl_->pattern->error ());
}

ClipTokenizer::~ClipTokenizer () = default;
ClipTokenizer::ClipTokenizer (ClipTokenizer&&) noexcept = default;
ClipTokenizer&
ClipTokenizer::operator= (ClipTokenizer&&) noexcept = default;

std::string
ClipTokenizer::defaultVocabPath ()
{
  if (const char* env = std::getenv ("PCL_SPNERF_CLIP_VOCAB"))
    if (*env)
      return env;
#ifdef PCL_SPNERF_CLIP_VOCAB_PATH
  // Installed copy (the build system may define this to the install location).
  if (isRegularFile (PCL_SPNERF_CLIP_VOCAB_PATH))
    return PCL_SPNERF_CLIP_VOCAB_PATH;
#endif
#ifdef PCL_SPNERF_CLIP_VOCAB_SOURCE_PATH
  // The source tree's pcl_spnerf/data folder (an absolute path from the build system).
  return PCL_SPNERF_CLIP_VOCAB_SOURCE_PATH;
#else
  // src/clip/tokenizer.cpp -> ../../data/ (the source tree's pcl_spnerf/data folder).
  std::string f = __FILE__;
  for (int k = 0; k < 3; ++k) {
    const std::size_t s = f.find_last_of ('/');
    f = s == std::string::npos ? std::string (".") : f.substr (0, s);
  }
  return f + "/data/bpe_simple_vocab_16e6.txt.gz";
#endif
}

std::vector<int>
ClipTokenizer::encode (const std::string& text) const
{
  const std::string clean = cleanText (text);
  std::vector<int> ids;
  re2::StringPiece input (clean);
  re2::StringPiece piece;
  while (RE2::FindAndConsume (&input, *impl_->pattern, &piece)) {
    if (piece.empty ())
      break;
    if (piece == "<start_of_text>")
      ids.push_back (kSot);
    else if (piece == "<end_of_text>")
      ids.push_back (kEot);
    else
      impl_->bpe (std::string (piece.data (), piece.size ()), ids);
  }
  return ids;
}

std::vector<int>
ClipTokenizer::tokenizeUnpadded (const std::string& text, int context_length) const
{
  if (context_length < 2)
    throw InputError ("context_length", "must be at least 2");
  std::vector<int> ids;
  ids.push_back (kSot);
  const std::vector<int> body = encode (text);
  ids.insert (ids.end (), body.begin (), body.end ());
  ids.push_back (kEot);
  if (static_cast<int> (ids.size ()) > context_length) {
    ids.resize (context_length);
    ids.back () = kEot;
  }
  return ids;
}

std::vector<std::int64_t>
ClipTokenizer::tokenize (const std::string& text, int context_length) const
{
  const std::vector<int> ids = tokenizeUnpadded (text, context_length);
  std::vector<std::int64_t> out (context_length, 0);
  std::copy (ids.begin (), ids.end (), out.begin ());
  return out;
}

std::vector<std::int64_t>
ClipTokenizer::tokenize (const std::vector<std::string>& texts, int context_length) const
{
  std::vector<std::int64_t> out;
  out.reserve (texts.size () * static_cast<std::size_t> (context_length));
  for (const auto& t : texts) {
    const auto row = tokenize (t, context_length);
    out.insert (out.end (), row.begin (), row.end ());
  }
  return out;
}

const std::string&
ClipTokenizer::token (int id) const
{
  if (id < 0 || id >= static_cast<int> (impl_->decoder.size ()))
    throw std::out_of_range ("ClipTokenizer::token: id out of range");
  return impl_->decoder[id];
}

int
ClipTokenizer::vocabSize () const
{
  return static_cast<int> (impl_->decoder.size ());
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
