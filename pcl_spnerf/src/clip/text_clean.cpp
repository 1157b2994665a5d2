/*
 * pcl_spnerf — the CLIP tokenizer's text cleaning, as open_clip does it: ftfy.fix_text (its
 * default fixes), html.unescape twice, whitespace cleaning, str.lower(). doc/clip.md, Tokenizer,
 * lists what is reproduced and what can still differ. The tables come from
 * scripts/make_text_tables.py (Python's unicodedata 14.0, codecs, html.entities).
 */
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/error.h>

#include "utf8.h"

#include <re2/re2.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <unordered_map>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
using U32 = std::u32string;

struct CombiningRun
{
  char32_t first, last;
  unsigned char ccc;
};
struct Decomposition
{
  char32_t cp, first, second;
};
struct Composition
{
  char32_t first, second, composite;
};
struct WidthMapping
{
  char32_t cp, a, b;
};
struct CaseMapping
{
  char32_t cp, lower;
};
struct SingleByteEncoding
{
  const char* name;
  bool sloppy;
  char32_t high[128]; ///< bytes 0x80..0xFF
};
struct Entity
{
  const char* name;
  const char* value;
};

#include "text_tables.inc"

template <typename T, std::size_t N, typename Less>
const T*
findSorted (const T (&table)[N], const T& key, Less less)
{
  const T* it = std::lower_bound (table, table + N, key, less);
  return it != table + N && !less (key, *it) ? it : nullptr;
}

template <std::size_t N>
bool
inSet (const char32_t (&set)[N], char32_t c)
{
  return std::binary_search (set, set + N, c);
}

// ---------------------------------------------------------------------------------------------
// Python's whitespace (str.isspace, re's \s) and str.lower()
// ---------------------------------------------------------------------------------------------
bool
isPythonSpace (char32_t c)
{
  return (c >= 0x09 && c <= 0x0D) || (c >= 0x1C && c <= 0x20) || c == 0x85 || c == 0xA0 || c == 0x1680 ||
         (c >= 0x2000 && c <= 0x200A) || c == 0x2028 || c == 0x2029 || c == 0x202F || c == 0x205F || c == 0x3000;
}

/** str.lower() without the final-sigma rule (Σ always gives σ). */
void
appendLower (U32& out, char32_t c)
{
  if (c < 0x80) {
    out += (c >= 'A' && c <= 'Z') ? c + 32 : c;
    return;
  }
  if (c == 0x130) { // İ -> i + combining dot above
    out += U'i';
    out += 0x307;
    return;
  }
  const CaseMapping* m =
      findSorted (kLower, CaseMapping{c, 0}, [] (const CaseMapping& a, const CaseMapping& b) { return a.cp < b.cp; });
  out += m ? m->lower : c;
}

// ---------------------------------------------------------------------------------------------
// NFC (UAX #15: canonical decomposition, canonical ordering, canonical composition)
// ---------------------------------------------------------------------------------------------
constexpr char32_t kSBase = 0xAC00, kLBase = 0x1100, kVBase = 0x1161, kTBase = 0x11A7;
constexpr int kLCount = 19, kVCount = 21, kTCount = 28, kNCount = kVCount * kTCount, kSCount = kLCount * kNCount;

int
combiningClass (char32_t c)
{
  if (c < 0x300)
    return 0;
  const CombiningRun* it = std::upper_bound (std::begin (kCombining), std::end (kCombining), c,
                                             [] (char32_t x, const CombiningRun& r) { return x < r.first; });
  if (it == std::begin (kCombining))
    return 0;
  --it;
  return c <= it->last ? it->ccc : 0;
}

void
decompose (char32_t c, U32& out)
{
  if (c >= kSBase && c < kSBase + kSCount) {
    const char32_t s = c - kSBase;
    out += kLBase + s / kNCount;
    out += kVBase + (s % kNCount) / kTCount;
    if (s % kTCount)
      out += kTBase + s % kTCount;
    return;
  }
  const Decomposition* d =
      c < 0xC0 ? nullptr
               : findSorted (kDecompositions, Decomposition{c, 0, 0},
                             [] (const Decomposition& a, const Decomposition& b) { return a.cp < b.cp; });
  if (!d) {
    out += c;
    return;
  }
  decompose (d->first, out);
  if (d->second)
    decompose (d->second, out);
}

char32_t
compose (char32_t a, char32_t b)
{
  if (a >= kLBase && a < kLBase + kLCount && b >= kVBase && b < kVBase + kVCount)
    return kSBase + ((a - kLBase) * kVCount + (b - kVBase)) * kTCount;
  if (a >= kSBase && a < kSBase + kSCount && (a - kSBase) % kTCount == 0 && b > kTBase && b < kTBase + kTCount)
    return a + (b - kTBase);
  const Composition* m =
      findSorted (kCompositions, Composition{a, b, 0}, [] (const Composition& x, const Composition& y) {
        return x.first != y.first ? x.first < y.first : x.second < y.second;
      });
  return m ? m->composite : 0;
}

U32
nfc (const U32& s)
{
  U32 d;
  d.reserve (s.size ());
  for (char32_t c : s)
    decompose (c, d);
  // canonical ordering: each run of non-starters sorted by combining class (stable)
  for (std::size_t i = 0; i < d.size ();) {
    if (combiningClass (d[i]) == 0) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < d.size () && combiningClass (d[j]) != 0)
      ++j;
    std::stable_sort (d.begin () + i, d.begin () + j,
                      [] (char32_t x, char32_t y) { return combiningClass (x) < combiningClass (y); });
    i = j;
  }
  if (d.empty ())
    return d;
  // canonical composition: a character composes with the last starter unless blocked
  std::size_t starter = 0, out = 1;
  int last_class = combiningClass (d[0]) == 0 ? 0 : 256; // a leading mark never composes
  for (std::size_t k = 1; k < d.size (); ++k) {
    const char32_t ch = d[k];
    const int cc = combiningClass (ch);
    const char32_t composite = compose (d[starter], ch);
    if (composite && (last_class < cc || last_class == 0)) {
      d[starter] = composite;
      continue;
    }
    if (cc == 0)
      starter = out;
    last_class = cc;
    d[out++] = ch;
  }
  d.resize (out);
  return d;
}

// ---------------------------------------------------------------------------------------------
// html.unescape (Python 3.11), byte-wise on UTF-8
// ---------------------------------------------------------------------------------------------
const Entity*
findEntity (const Entity* begin, const Entity* end, const std::string& name)
{
  const Entity* it = std::lower_bound (
      begin, end, name, [] (const Entity& e, const std::string& n) { return std::strcmp (e.name, n.c_str ()) < 0; });
  return it != end && name == it->name ? it : nullptr;
}

const Entity*
html5Entity (const std::string& name)
{
  return findEntity (std::begin (kHtml5Entities), std::end (kHtml5Entities), name);
}

bool
isDigit (char c)
{
  return c >= '0' && c <= '9';
}
bool
isHex (char c)
{
  return isDigit (c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}
bool
isAsciiAlnum (char c)
{
  return isDigit (c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

/// Python's html._invalid_charrefs (0x00, 0x0D, 0x80-0x9F) and _invalid_codepoints.
bool
invalidCharref (unsigned long cp, std::string& out)
{
  if (cp == 0x00) {
    utf8::append (out, 0xFFFD);
    return true;
  }
  if (cp == 0x0D) {
    out += '\r';
    return true;
  }
  if (cp >= 0x80 && cp <= 0x9F) {
    utf8::append (out, kEncodings[1].high[cp - 0x80]); // windows-1252 (its unassigned bytes: themselves)
    return true;
  }
  return false;
}
bool
invalidCodepoint (unsigned long cp)
{
  if ((cp >= 0x1 && cp <= 0x8) || (cp >= 0xE && cp <= 0x1F) || (cp >= 0x7F && cp <= 0x9F) ||
      (cp >= 0xFDD0 && cp <= 0xFDEF) || cp == 0xB)
    return true;
  return (cp & 0xFFFE) == 0xFFFE && cp <= 0x10FFFF;
}
} // namespace

std::string
htmlUnescape (const std::string& s)
{
  if (s.find ('&') == std::string::npos)
    return s;
  std::string out;
  out.reserve (s.size ());
  std::size_t i = 0;
  while (i < s.size ()) {
    if (s[i] != '&') {
      out += s[i++];
      continue;
    }
    const std::size_t st = i + 1;
    if (st < s.size () && s[st] == '#') {
      // #[0-9]+;? | #[xX][0-9a-fA-F]+;?
      std::size_t j = st + 1;
      bool hex = false;
      if (j < s.size () && (s[j] == 'x' || s[j] == 'X')) {
        hex = true;
        ++j;
      }
      const std::size_t ds = j;
      while (j < s.size () && (hex ? isHex (s[j]) : isDigit (s[j])))
        ++j;
      if (j == ds) { // no digits: not a reference
        out += '&';
        i = st;
        continue;
      }
      unsigned long cp = 0;
      bool huge = false;
      for (std::size_t k = ds; k < j; ++k) {
        const int v = isDigit (s[k]) ? s[k] - '0' : (s[k] | 0x20) - 'a' + 10;
        cp = cp * (hex ? 16 : 10) + static_cast<unsigned long> (v);
        if (cp > 0x10FFFF)
          huge = true, cp = 0x110000;
      }
      if (j < s.size () && s[j] == ';')
        ++j;
      i = j;
      if (!huge && invalidCharref (cp, out))
        continue;
      if (huge || (cp >= 0xD800 && cp <= 0xDFFF)) {
        utf8::append (out, 0xFFFD);
        continue;
      }
      if (invalidCodepoint (cp))
        continue;
      utf8::append (out, static_cast<char32_t> (cp));
      continue;
    }
    // named: [^\t\n\f <&#;]{1,32};?
    std::size_t j = st;
    while (j < s.size () && j - st < 32) {
      const char c = s[j];
      if (c == '\t' || c == '\n' || c == '\f' || c == ' ' || c == '<' || c == '&' || c == '#' || c == ';')
        break;
      ++j;
    }
    if (j == st) {
      out += '&';
      i = st;
      continue;
    }
    const std::size_t end = j < s.size () && s[j] == ';' ? j + 1 : j;
    const std::string ref = s.substr (st, end - st);
    i = end;
    if (const Entity* e = html5Entity (ref)) {
      out += e->value;
      continue;
    }
    // the longest name in the table that the reference starts with (at least 2 characters)
    bool done = false;
    for (std::size_t x = ref.size () - 1; x >= 2; --x)
      if (const Entity* e = html5Entity (ref.substr (0, x))) {
        out += e->value;
        out += ref.substr (x);
        done = true;
        break;
      }
    if (!done) {
      out += '&';
      out += ref;
    }
  }
  return out;
}

namespace
{
// ---------------------------------------------------------------------------------------------
// ftfy 6.3.1 fix_text, default TextFixerConfig
// ---------------------------------------------------------------------------------------------
constexpr int kNumEncodings = static_cast<int> (sizeof (kEncodings) / sizeof (kEncodings[0]));
constexpr int kMacRoman = 8;       // index of "macroman" in kEncodings
constexpr int kMaxIterations = 64; // ftfy loops until nothing changes; a cap keeps hostile input bounded

/** Code point -> byte of each single-byte encoding (the inverse of kEncodings[e].high). */
const std::unordered_map<char32_t, unsigned char>&
encoder (int e)
{
  static const auto maps = [] {
    std::array<std::unordered_map<char32_t, unsigned char>, kNumEncodings> m;
    for (int k = 0; k < kNumEncodings; ++k)
      for (int b = 0x80; b < 0x100; ++b)
        m[std::size_t (k)].emplace (kEncodings[k].high[b - 0x80], static_cast<unsigned char> (b));
    return m;
  }();
  return maps[std::size_t (e)];
}

/** chardata.possible_encoding: every character is one the encoding can give (bytes 0x00-0x19,
  * 0x1B-0x7F as ASCII; 0x1A is U+001A, or U+FFFD in the sloppy ones). */
bool
possibleEncoding (const U32& s, int e)
{
  const SingleByteEncoding& enc = kEncodings[e];
  for (char32_t c : s) {
    if (c < 0x80 && c != 0x1A)
      continue;
    if (c == 0x1A ? !enc.sloppy : (c == 0xFFFD && enc.sloppy))
      continue;
    if (c == 0x1A || !encoder (e).count (c))
      return false;
  }
  return true;
}

std::string
encodeSingleByte (const U32& s, int e)
{
  std::string out;
  out.reserve (s.size ());
  for (char32_t c : s) {
    if (c < 0x80 && !(c == 0x1A && kEncodings[e].sloppy))
      out += static_cast<char> (c);
    else if (c == 0xFFFD && kEncodings[e].sloppy)
      out += '\x1A';
    else
      out += static_cast<char> (encoder (e).at (c));
  }
  return out;
}

bool
isAscii (const U32& s)
{
  return std::all_of (s.begin (), s.end (), [] (char32_t c) { return c < 0x80; });
}

/** badness.is_bad: the text contains a sequence that is much more likely mojibake than intended. */
bool
isBad (const U32& s)
{
  static const std::unique_ptr<RE2> re = [] {
    RE2::Options opt;
    opt.set_encoding (RE2::Options::EncodingUTF8);
    opt.set_max_mem (64 << 20);
    auto r = std::make_unique<RE2> (kBadnessPattern, opt);
    if (!r->ok ())
      throw std::logic_error ("CLIP text cleaning: bad mojibake pattern: " + r->error ());
    return r;
  }();
  return RE2::PartialMatch (utf8::encode (s), *re);
}

inline unsigned
byteAt (const std::string& b, std::size_t k)
{
  return k < b.size () ? static_cast<unsigned char> (b[k]) : 0x100u;
}
inline bool
inRange (unsigned v, unsigned lo, unsigned hi)
{
  return v >= lo && v <= hi;
}
/// [\x80-\x84\x86-\x9f\xa1-\xbf]: a continuation byte other than 0x85 and 0xA0
inline bool
contNotA0 (unsigned v)
{
  return inRange (v, 0x80, 0xBF) && v != 0x85 && v != 0xA0;
}

/** chardata.ALTERED_UTF8_RE at position i: the length of the match (UTF-8 that would be valid
  * with 0xA0 where it has a space), 0 when none. Alternatives in ftfy's order. */
std::size_t
alteredUtf8At (const std::string& b, std::size_t i)
{
  const unsigned b0 = byteAt (b, i), b1 = byteAt (b, i + 1), b2 = byteAt (b, i + 2), b3 = byteAt (b, i + 3);
  if ((b0 == 0xC2 || b0 == 0xC3 || b0 == 0xC5 || b0 == 0xCE || b0 == 0xD0 || b0 == 0xD9) && b1 == 0x20)
    return 2;
  if ((b0 == 0xE2 || b0 == 0xE3) && b1 == 0x20 && contNotA0 (b2))
    return 3;
  if (inRange (b0, 0xE0, 0xE3) && contNotA0 (b1) && b2 == 0x20)
    return 3;
  if (b0 == 0xF0) {
    const bool c1 = inRange (b1, 0x80, 0xBF), c2 = inRange (b2, 0x80, 0xBF), c3 = inRange (b3, 0x80, 0xBF);
    if ((b1 == 0x20 && c2 && c3) || (c1 && b2 == 0x20 && c3) || (c1 && c2 && b3 == 0x20))
      return 4;
  }
  return 0;
}

/** fixes.restore_byte_a0: "\xc3 " not followed by " ", "quele", "quela", "quilo" or "s " becomes
  * "\xc3\xa0 "; then the spaces of every ALTERED_UTF8_RE match become 0xA0. */
std::string
restoreByteA0 (const std::string& in)
{
  std::string b;
  b.reserve (in.size () + 8);
  for (std::size_t i = 0; i < in.size (); ++i) {
    if (byteAt (in, i) == 0xC3 && byteAt (in, i + 1) == 0x20) {
      const std::string rest = in.substr (i + 2, 5);
      const bool keep = rest.compare (0, 1, " ") == 0 || rest.compare (0, 5, "quele") == 0 ||
                        rest.compare (0, 5, "quela") == 0 || rest.compare (0, 5, "quilo") == 0 ||
                        rest.compare (0, 2, "s ") == 0;
      if (!keep) {
        b += "\xC3\xA0 ";
        ++i;
        continue;
      }
    }
    b += in[i];
  }
  for (std::size_t i = 0; i < b.size ();) {
    const std::size_t n = alteredUtf8At (b, i);
    if (n == 0) {
      ++i;
      continue;
    }
    for (std::size_t k = i; k < i + n; ++k)
      if (b[k] == ' ')
        b[k] = '\xA0';
    i += n;
  }
  return b;
}

/** chardata.LOSSY_UTF8_RE at position i (0x1A stands for a byte lost to U+FFFD, '?' sometimes
  * too): the length of the match, 0 when none. Alternatives in ftfy's order. */
std::size_t
lossyUtf8At (const std::string& b, std::size_t i)
{
  const unsigned b0 = byteAt (b, i), b1 = byteAt (b, i + 1), b2 = byteAt (b, i + 2), b3 = byteAt (b, i + 3);
  auto sub = [] (unsigned v) { return v == 0x1A; };
  auto subq = [] (unsigned v) { return v == 0x1A || v == '?'; };
  auto subc = [] (unsigned v) { return v == 0x1A || inRange (v, 0x80, 0xBF); };
  auto subqc = [] (unsigned v) { return v == 0x1A || v == '?' || inRange (v, 0x80, 0xBF); };
  if (inRange (b0, 0xC2, 0xDF) && sub (b1))
    return 2;
  if (inRange (b0, 0xC2, 0xC3) && b1 == '?')
    return 2;
  if (b0 == 0xED && inRange (b1, 0xA0, 0xAF) && byteAt (b, i + 3) == 0xED && inRange (byteAt (b, i + 4), 0xB0, 0xBF)) {
    const unsigned b5 = byteAt (b, i + 5);
    if ((subq (b2) && subqc (b5)) || (subqc (b2) && subq (b5)))
      return 6;
  }
  if (inRange (b0, 0xE0, 0xEF) && ((subq (b1) && subc (b2)) || (subc (b1) && subq (b2))))
    return 3;
  if (inRange (b0, 0xF0, 0xF4) && ((subq (b1) && subc (b2) && subc (b3)) || (subc (b1) && subq (b2) && subc (b3)) ||
                                   (subc (b1) && subc (b2) && subq (b3))))
    return 4;
  if (sub (b0))
    return 1;
  return 0;
}

/** fixes.replace_lossy_sequences: every LOSSY_UTF8_RE match becomes the UTF-8 of U+FFFD. */
std::string
replaceLossySequences (const std::string& b)
{
  std::string out;
  out.reserve (b.size ());
  for (std::size_t i = 0; i < b.size ();) {
    const std::size_t n = lossyUtf8At (b, i);
    if (n == 0)
      out += b[i++];
    else {
      out += "\xEF\xBF\xBD";
      i += n;
    }
  }
  return out;
}

/** fixes.fix_c1_controls: U+0080-U+009F as their sloppy-windows-1252 characters. */
U32
fixC1Controls (const U32& s)
{
  U32 out = s;
  for (char32_t& c : out)
    if (c >= 0x80 && c <= 0x9F)
      c = kEncodings[1].high[c - 0x80];
  return out;
}

bool
hasC1 (const U32& s)
{
  return std::any_of (s.begin (), s.end (), [] (char32_t c) { return c >= 0x80 && c <= 0x9F; });
}

U32
fixEncoding (const U32& s);

/** fixes.decode_inconsistent_utf8: every run of UTF8_DETECTOR_RE — one or more of (a UTF-8 lead
  * character and its continuations, as chardata.UTF8_CLUES characters), not preceded by a strict
  * continuation character — that is shorter than the text and looks bad is fixed on its own. */
U32
decodeInconsistentUtf8 (const U32& s, bool& found)
{
  found = false;
  auto unitAt = [&] (std::size_t i) -> std::size_t {
    auto conts = [&] (std::size_t from, std::size_t n) {
      for (std::size_t k = from; k < from + n; ++k)
        if (k >= s.size () || !inSet (kUtf8Continuation, s[k]))
          return false;
      return true;
    };
    if (inSet (kUtf8FirstOf2, s[i]) && conts (i + 1, 1))
      return 2;
    if (inSet (kUtf8FirstOf3, s[i]) && conts (i + 1, 2))
      return 3;
    if (inSet (kUtf8FirstOf4, s[i]) && conts (i + 1, 3))
      return 4;
    return 0;
  };
  U32 out;
  for (std::size_t i = 0; i < s.size ();) {
    std::size_t j = i;
    if (i == 0 || !inSet (kUtf8ContinuationStrict, s[i - 1]))
      while (j < s.size ()) {
        const std::size_t n = unitAt (j);
        if (n == 0)
          break;
        j += n;
      }
    if (j == i) {
      out += s[i++];
      continue;
    }
    found = true;
    const U32 sub = s.substr (i, j - i);
    out += sub.size () < s.size () && isBad (sub) ? fixEncoding (sub) : sub;
    i = j;
  }
  return out;
}

/** One step of ftfy's _fix_encoding_one_step_and_explain (default config). */
U32
fixEncodingStep (const U32& s)
{
  if (s.empty () || isAscii (s) || !isBad (s))
    return s;
  bool latin1 = false;
  for (int e = 0; e < kNumEncodings; ++e) {
    if (!possibleEncoding (s, e))
      continue;
    latin1 = latin1 || e == 0;
    std::string bytes = encodeSingleByte (s, e);
    // UTF-8 with a space where 0xA0 belonged (not in MacRoman: an en dash and a space)
    if (e != kMacRoman) {
      bool altered = false;
      for (std::size_t i = 0; i < bytes.size () && !altered; ++i)
        altered = alteredUtf8At (bytes, i) > 0;
      if (altered)
        bytes = restoreByteA0 (bytes);
    }
    if (kEncodings[e].sloppy)
      bytes = replaceLossySequences (bytes);
    const bool variants = bytes.find ('\xED') != std::string::npos || bytes.find ('\xC0') != std::string::npos;
    U32 fixed;
    if (utf8::decode (bytes, fixed, variants))
      return fixed;
  }
  bool found = false;
  const U32 inconsistent = decodeInconsistentUtf8 (s, found);
  if (found && inconsistent != s)
    return inconsistent;
  // Latin-1 meant as Windows-1252 (a strict decoder: its 5 unassigned bytes fail)
  if (latin1) {
    U32 fixed = s;
    bool ok = true;
    for (char32_t& c : fixed)
      if (c >= 0x80 && c <= 0x9F) {
        if (c == 0x81 || c == 0x8D || c == 0x8F || c == 0x90 || c == 0x9D)
          ok = false;
        c = kEncodings[1].high[c - 0x80];
      }
    if (ok && fixed != s)
      return fixed;
  }
  if (hasC1 (s))
    return fixC1Controls (s);
  return s;
}

/** ftfy.fix_encoding: steps until nothing changes. */
U32
fixEncoding (const U32& s)
{
  U32 text = s;
  for (int it = 0; it < kMaxIterations; ++it) {
    U32 next = fixEncodingStep (text);
    if (next == text)
      break;
    text.swap (next);
  }
  return text;
}

/** fixes.unescape_html: &#?[0-9A-Za-z]{1,24}; that ftfy's table names, or a numeric reference
  * that html.unescape decodes entirely. */
U32
unescapeHtml (const U32& s)
{
  static const std::unordered_map<std::string, std::string> table = [] {
    std::unordered_map<std::string, std::string> t;
    for (const Entity& e : kHtml5Entities) {
      const std::size_t n = std::strlen (e.name);
      if (n > 0 && e.name[n - 1] == ';')
        t.emplace (std::string ("&") + e.name, e.value);
    }
    for (const Entity& e : kFtfyUpperEntities)
      t.emplace (std::string ("&") + e.name, e.value);
    return t;
  }();
  const std::string in = utf8::encode (s);
  if (in.find ('&') == std::string::npos)
    return s;
  // the length of the reference at i (0: none) and its replacement
  auto match = [&] (std::size_t i, std::string& value) -> std::size_t {
    for (const bool hash : {true, false}) {
      std::size_t j = i + 1;
      if (hash && (j >= in.size () || in[j++] != '#'))
        continue;
      std::size_t k = j;
      while (k < in.size () && isAsciiAlnum (in[k]))
        ++k;
      if (k == j || k - j > 24 || k >= in.size () || in[k] != ';')
        continue;
      const std::string ref = in.substr (i, k + 1 - i);
      const auto it = table.find (ref);
      value = ref;
      if (it != table.end ())
        value = it->second;
      else if (hash) {
        const std::string u = htmlUnescape (ref);
        if (u.find (';') == std::string::npos) // html.unescape decoded all of it
          value = u;
      }
      return k + 1 - i;
    }
    return 0;
  };
  std::string out, value;
  for (std::size_t i = 0; i < in.size ();) {
    const std::size_t n = in[i] == '&' ? match (i, value) : 0;
    if (n == 0)
      out += in[i++];
    else {
      out += value;
      i += n;
    }
  }
  U32 r;
  if (!utf8::decode (out, r))
    throw std::logic_error ("CLIP text cleaning: entity table gave invalid UTF-8");
  return r;
}

/** fixes.remove_terminal_escapes: ESC [ (Unicode digits or ';')* an ASCII letter. */
U32
removeTerminalEscapes (const U32& s)
{
  if (s.find (U'\x1B') == U32::npos)
    return s;
  static const RE2 re ("\\x1B\\[(?:\\p{Nd}|;)*[a-zA-Z]");
  std::string t = utf8::encode (s);
  RE2::GlobalReplace (&t, re, "");
  return utf8::decodeOrThrow (t);
}

const std::pair<char32_t, const char32_t*> kLigatures[] = {
    // fixes.fix_latin_ligatures (chardata.LIGATURES): Latin ligatures and digraphs
    {0x132, U"IJ"},       {0x133, U"ij"},  {0x149, U"\u02BCn"}, {0x1C4, U"D\u017D"}, {0x1C5, U"D\u017E"},
    {0x1C6, U"d\u017E"},  {0x1C7, U"LJ"},  {0x1C8, U"Lj"},      {0x1C9, U"lj"},      {0x1CA, U"NJ"},
    {0x1CB, U"Nj"},       {0x1CC, U"nj"},  {0x1F1, U"DZ"},      {0x1F2, U"Dz"},      {0x1F3, U"dz"},
    {0xFB00, U"ff"},      {0xFB01, U"fi"}, {0xFB02, U"fl"},     {0xFB03, U"ffi"},    {0xFB04, U"ffl"},
    {0xFB05, U"\u017Ft"}, {0xFB06, U"st"}};

/** The character-level fixers of fix_and_explain after fix_encoding, in ftfy's order:
  * fix_c1_controls, fix_latin_ligatures, fix_character_width, uncurl_quotes, fix_line_breaks
  * (fix_surrogates: valid UTF-8 has none), remove_terminal_escapes, remove_control_chars. */
U32
fixCharacters (const U32& in)
{
  const U32 s = fixC1Controls (in);
  U32 lig;
  lig.reserve (s.size ());
  for (char32_t c : s) {
    const auto* l = std::find_if (std::begin (kLigatures), std::end (kLigatures),
                                  [c] (const std::pair<char32_t, const char32_t*>& x) { return x.first == c; });
    if (l != std::end (kLigatures))
      lig += l->second;
    else
      lig += c;
  }
  U32 t;
  t.reserve (lig.size ());
  for (char32_t c : lig) {
    const WidthMapping* w = c == 0x3000 || (c >= 0xFF01 && c <= 0xFFEF)
                                ? findSorted (kWidth, WidthMapping{c, 0, 0},
                                              [] (const WidthMapping& a, const WidthMapping& b) { return a.cp < b.cp; })
                                : nullptr;
    if (!w) {
      t += c;
      continue;
    }
    t += w->a;
    if (w->b)
      t += w->b;
  }
  for (char32_t& c : t) // uncurl_quotes
    if (c == 0x2BC || (c >= 0x2018 && c <= 0x201B))
      c = U'\'';
    else if (c >= 0x201C && c <= 0x201F)
      c = U'"';
  // fix_line_breaks: \r\n, \r, U+2028, U+2029, U+0085 -> \n
  U32 u;
  u.reserve (t.size ());
  for (std::size_t i = 0; i < t.size (); ++i) {
    const char32_t c = t[i];
    if (c == U'\r' && i + 1 < t.size () && t[i + 1] == U'\n')
      continue; // the \n follows
    u += (c == U'\r' || c == 0x2028 || c == 0x2029 || c == 0x85) ? U'\n' : c;
  }
  u = removeTerminalEscapes (u);
  // remove_control_chars
  U32 v;
  v.reserve (u.size ());
  for (char32_t c : u)
    if (!(c <= 0x08 || c == 0x0B || (c >= 0x0E && c <= 0x1F) || c == 0x7F || (c >= 0x206A && c <= 0x206F) ||
          c == 0xFEFF || (c >= 0xFFF9 && c <= 0xFFFC)))
      v += c;
  return v;
}

/** fix_and_explain on one segment: the fixes until nothing changes. */
U32
fixSegment (U32 text, bool unescape)
{
  for (int it = 0; it < kMaxIterations; ++it) {
    const U32 orig = text;
    if (unescape)
      text = unescapeHtml (text);
    text = fixEncoding (text);
    text = fixCharacters (text);
    text = nfc (text);
    if (text == orig)
      break;
  }
  return text;
}
} // namespace

std::string
fixText (const std::string& text)
{
  const U32 s = utf8::decodeOrThrow (text);
  constexpr std::size_t kMaxDecodeLength = 1000000;
  bool unescape = true; // "auto": off from the first segment with a '<' on
  U32 out;
  for (std::size_t pos = 0; pos < s.size ();) {
    std::size_t brk = s.find (U'\n', pos);
    brk = brk == U32::npos ? s.size () : brk + 1;
    brk = std::min (brk, pos + kMaxDecodeLength);
    const U32 segment = s.substr (pos, brk - pos);
    if (segment.find (U'<') != U32::npos)
      unescape = false;
    out += fixSegment (segment, unescape);
    pos = brk;
  }
  return utf8::encode (out);
}

std::string
normalizeNfc (const std::string& text)
{
  return utf8::encode (nfc (utf8::decodeOrThrow (text)));
}

std::string
lowerCase (const std::string& text)
{
  U32 out;
  for (char32_t c : utf8::decodeOrThrow (text))
    appendLower (out, c);
  return utf8::encode (out);
}

std::string
cleanText (const std::string& text)
{
  const U32 u = utf8::decodeOrThrow (htmlUnescape (htmlUnescape (fixText (text))));
  U32 out;
  out.reserve (u.size ());
  bool pending_space = false;
  for (char32_t c : u) {
    if (isPythonSpace (c)) {
      pending_space = !out.empty ();
      continue;
    }
    if (pending_space)
      out += U' ';
    pending_space = false;
    appendLower (out, c);
  }
  return utf8::encode (out);
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
