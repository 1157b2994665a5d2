/*
 * pcl_spnerf — CLIP BPE tokenizer.
 */
#include <pcl/spnerf/clip/tokenizer.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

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
// UTF-8
// ---------------------------------------------------------------------------------------------
void
appendUtf8 (std::string& out, char32_t c)
{
  if (c < 0x80)
    out += static_cast<char> (c);
  else if (c < 0x800) {
    out += static_cast<char> (0xC0 | (c >> 6));
    out += static_cast<char> (0x80 | (c & 0x3F));
  }
  else if (c < 0x10000) {
    out += static_cast<char> (0xE0 | (c >> 12));
    out += static_cast<char> (0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char> (0x80 | (c & 0x3F));
  }
  else {
    out += static_cast<char> (0xF0 | (c >> 18));
    out += static_cast<char> (0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char> (0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char> (0x80 | (c & 0x3F));
  }
}

std::u32string
decodeUtf8 (const std::string& s)
{
  std::u32string out;
  out.reserve (s.size ());
  std::size_t i = 0;
  const auto bad = [] () { throw InputError ("text", "not valid UTF-8"); };
  while (i < s.size ()) {
    const unsigned char c = static_cast<unsigned char> (s[i]);
    int n = 0;
    char32_t cp = 0;
    if (c < 0x80) {
      cp = c;
      n = 0;
    }
    else if ((c & 0xE0) == 0xC0) {
      cp = c & 0x1F;
      n = 1;
    }
    else if ((c & 0xF0) == 0xE0) {
      cp = c & 0x0F;
      n = 2;
    }
    else if ((c & 0xF8) == 0xF0) {
      cp = c & 0x07;
      n = 3;
    }
    else
      bad ();
    if (n > 0 && i + n >= s.size ())
      bad ();
    for (int k = 1; k <= n; ++k) {
      const unsigned char cc = static_cast<unsigned char> (s[i + k]);
      if ((cc & 0xC0) != 0x80)
        bad ();
      cp = (cp << 6) | (cc & 0x3F);
    }
    if ((n == 1 && cp < 0x80) || (n == 2 && cp < 0x800) || (n == 3 && cp < 0x10000) || cp > 0x10FFFF ||
        (cp >= 0xD800 && cp <= 0xDFFF))
      bad ();
    out += cp;
    i += n + 1;
  }
  return out;
}

std::string
encodeUtf8 (const std::u32string& s)
{
  std::string out;
  out.reserve (s.size ());
  for (char32_t c : s)
    appendUtf8 (out, c);
  return out;
}

// ---------------------------------------------------------------------------------------------
// html.unescape
// ---------------------------------------------------------------------------------------------
struct Entity
{
  const char* name;
  char32_t cp1;
  char32_t cp2;
  bool legacy; ///< also recognised without the trailing ';'
};

// The HTML5 legacy entities (accepted without ';') and common ones that need ';'.
const Entity kEntities[] = {
    {"AElig", 0xC6, 0, true},
    {"AMP", 0x26, 0, true},
    {"Aacute", 0xC1, 0, true},
    {"Acirc", 0xC2, 0, true},
    {"Agrave", 0xC0, 0, true},
    {"Aring", 0xC5, 0, true},
    {"Atilde", 0xC3, 0, true},
    {"Auml", 0xC4, 0, true},
    {"COPY", 0xA9, 0, true},
    {"Ccedil", 0xC7, 0, true},
    {"ETH", 0xD0, 0, true},
    {"Eacute", 0xC9, 0, true},
    {"Ecirc", 0xCA, 0, true},
    {"Egrave", 0xC8, 0, true},
    {"Euml", 0xCB, 0, true},
    {"GT", 0x3E, 0, true},
    {"Iacute", 0xCD, 0, true},
    {"Icirc", 0xCE, 0, true},
    {"Igrave", 0xCC, 0, true},
    {"Iuml", 0xCF, 0, true},
    {"LT", 0x3C, 0, true},
    {"Ntilde", 0xD1, 0, true},
    {"Oacute", 0xD3, 0, true},
    {"Ocirc", 0xD4, 0, true},
    {"Ograve", 0xD2, 0, true},
    {"Oslash", 0xD8, 0, true},
    {"Otilde", 0xD5, 0, true},
    {"Ouml", 0xD6, 0, true},
    {"QUOT", 0x22, 0, true},
    {"REG", 0xAE, 0, true},
    {"THORN", 0xDE, 0, true},
    {"Uacute", 0xDA, 0, true},
    {"Ucirc", 0xDB, 0, true},
    {"Ugrave", 0xD9, 0, true},
    {"Uuml", 0xDC, 0, true},
    {"Yacute", 0xDD, 0, true},
    {"aacute", 0xE1, 0, true},
    {"acirc", 0xE2, 0, true},
    {"acute", 0xB4, 0, true},
    {"aelig", 0xE6, 0, true},
    {"agrave", 0xE0, 0, true},
    {"amp", 0x26, 0, true},
    {"aring", 0xE5, 0, true},
    {"atilde", 0xE3, 0, true},
    {"auml", 0xE4, 0, true},
    {"brvbar", 0xA6, 0, true},
    {"ccedil", 0xE7, 0, true},
    {"cedil", 0xB8, 0, true},
    {"cent", 0xA2, 0, true},
    {"copy", 0xA9, 0, true},
    {"curren", 0xA4, 0, true},
    {"deg", 0xB0, 0, true},
    {"divide", 0xF7, 0, true},
    {"eacute", 0xE9, 0, true},
    {"ecirc", 0xEA, 0, true},
    {"egrave", 0xE8, 0, true},
    {"eth", 0xF0, 0, true},
    {"euml", 0xEB, 0, true},
    {"frac12", 0xBD, 0, true},
    {"frac14", 0xBC, 0, true},
    {"frac34", 0xBE, 0, true},
    {"gt", 0x3E, 0, true},
    {"iacute", 0xED, 0, true},
    {"icirc", 0xEE, 0, true},
    {"iexcl", 0xA1, 0, true},
    {"igrave", 0xEC, 0, true},
    {"iquest", 0xBF, 0, true},
    {"iuml", 0xEF, 0, true},
    {"laquo", 0xAB, 0, true},
    {"lt", 0x3C, 0, true},
    {"macr", 0xAF, 0, true},
    {"micro", 0xB5, 0, true},
    {"middot", 0xB7, 0, true},
    {"nbsp", 0xA0, 0, true},
    {"not", 0xAC, 0, true},
    {"ntilde", 0xF1, 0, true},
    {"oacute", 0xF3, 0, true},
    {"ocirc", 0xF4, 0, true},
    {"ograve", 0xF2, 0, true},
    {"ordf", 0xAA, 0, true},
    {"ordm", 0xBA, 0, true},
    {"oslash", 0xF8, 0, true},
    {"otilde", 0xF5, 0, true},
    {"ouml", 0xF6, 0, true},
    {"para", 0xB6, 0, true},
    {"plusmn", 0xB1, 0, true},
    {"pound", 0xA3, 0, true},
    {"quot", 0x22, 0, true},
    {"raquo", 0xBB, 0, true},
    {"reg", 0xAE, 0, true},
    {"sect", 0xA7, 0, true},
    {"shy", 0xAD, 0, true},
    {"sup1", 0xB9, 0, true},
    {"sup2", 0xB2, 0, true},
    {"sup3", 0xB3, 0, true},
    {"szlig", 0xDF, 0, true},
    {"thorn", 0xFE, 0, true},
    {"times", 0xD7, 0, true},
    {"uacute", 0xFA, 0, true},
    {"ucirc", 0xFB, 0, true},
    {"ugrave", 0xF9, 0, true},
    {"uml", 0xA8, 0, true},
    {"uuml", 0xFC, 0, true},
    {"yacute", 0xFD, 0, true},
    {"yen", 0xA5, 0, true},
    {"yuml", 0xFF, 0, true},
    // Need the ';'.
    {"apos", 0x27, 0, false},
    {"ndash", 0x2013, 0, false},
    {"mdash", 0x2014, 0, false},
    {"lsquo", 0x2018, 0, false},
    {"rsquo", 0x2019, 0, false},
    {"sbquo", 0x201A, 0, false},
    {"ldquo", 0x201C, 0, false},
    {"rdquo", 0x201D, 0, false},
    {"bdquo", 0x201E, 0, false},
    {"hellip", 0x2026, 0, false},
    {"bull", 0x2022, 0, false},
    {"euro", 0x20AC, 0, false},
    {"trade", 0x2122, 0, false},
    {"TRADE", 0x2122, 0, false},
    {"dagger", 0x2020, 0, false},
    {"Dagger", 0x2021, 0, false},
    {"permil", 0x2030, 0, false},
    {"lsaquo", 0x2039, 0, false},
    {"rsaquo", 0x203A, 0, false},
    {"prime", 0x2032, 0, false},
    {"Prime", 0x2033, 0, false},
    {"oline", 0x203E, 0, false},
    {"frasl", 0x2044, 0, false},
    {"larr", 0x2190, 0, false},
    {"uarr", 0x2191, 0, false},
    {"rarr", 0x2192, 0, false},
    {"darr", 0x2193, 0, false},
    {"harr", 0x2194, 0, false},
    {"le", 0x2264, 0, false},
    {"ge", 0x2265, 0, false},
    {"ne", 0x2260, 0, false},
    {"asymp", 0x2248, 0, false},
    {"infin", 0x221E, 0, false},
    {"minus", 0x2212, 0, false},
    {"OElig", 0x152, 0, false},
    {"oelig", 0x153, 0, false},
    {"Scaron", 0x160, 0, false},
    {"scaron", 0x161, 0, false},
    {"Yuml", 0x178, 0, false},
    {"fnof", 0x192, 0, false},
    {"circ", 0x2C6, 0, false},
    {"tilde", 0x2DC, 0, false},
    {"ensp", 0x2002, 0, false},
    {"emsp", 0x2003, 0, false},
    {"thinsp", 0x2009, 0, false},
    {"zwnj", 0x200C, 0, false},
    {"zwj", 0x200D, 0, false},
    {"lrm", 0x200E, 0, false},
    {"rlm", 0x200F, 0, false},
    {"spades", 0x2660, 0, false},
    {"clubs", 0x2663, 0, false},
    {"hearts", 0x2665, 0, false},
    {"diams", 0x2666, 0, false},
    {"check", 0x2713, 0, false},
    {"star", 0x2606, 0, false},
    {"sum", 0x2211, 0, false},
    {"prod", 0x220F, 0, false},
    {"radic", 0x221A, 0, false},
    {"part", 0x2202, 0, false},
    {"nabla", 0x2207, 0, false},
    {"isin", 0x2208, 0, false},
    {"cap", 0x2229, 0, false},
    {"cup", 0x222A, 0, false},
    {"int", 0x222B, 0, false},
    {"there4", 0x2234, 0, false},
    {"sim", 0x223C, 0, false},
    {"equiv", 0x2261, 0, false},
    {"sub", 0x2282, 0, false},
    {"sup", 0x2283, 0, false},
    {"forall", 0x2200, 0, false},
    {"exist", 0x2203, 0, false},
    {"empty", 0x2205, 0, false},
    {"and", 0x2227, 0, false},
    {"or", 0x2228, 0, false},
    {"ang", 0x2220, 0, false},
    {"loz", 0x25CA, 0, false},
    {"lang", 0x27E8, 0, false},
    {"rang", 0x27E9, 0, false},
    {"Tab", 0x9, 0, false},
    {"NewLine", 0xA, 0, false},
    {"excl", 0x21, 0, false},
    {"num", 0x23, 0, false},
    {"dollar", 0x24, 0, false},
    {"percnt", 0x25, 0, false},
    {"lpar", 0x28, 0, false},
    {"rpar", 0x29, 0, false},
    {"ast", 0x2A, 0, false},
    {"plus", 0x2B, 0, false},
    {"comma", 0x2C, 0, false},
    {"period", 0x2E, 0, false},
    {"sol", 0x2F, 0, false},
    {"colon", 0x3A, 0, false},
    {"semi", 0x3B, 0, false},
    {"equals", 0x3D, 0, false},
    {"quest", 0x3F, 0, false},
    {"commat", 0x40, 0, false},
    {"lsqb", 0x5B, 0, false},
    {"lbrack", 0x5B, 0, false},
    {"bsol", 0x5C, 0, false},
    {"rsqb", 0x5D, 0, false},
    {"rbrack", 0x5D, 0, false},
    {"Hat", 0x5E, 0, false},
    {"lowbar", 0x5F, 0, false},
    {"grave", 0x60, 0, false},
    {"lcub", 0x7B, 0, false},
    {"lbrace", 0x7B, 0, false},
    {"verbar", 0x7C, 0, false},
    {"vert", 0x7C, 0, false},
    {"rcub", 0x7D, 0, false},
    {"rbrace", 0x7D, 0, false},
    {"Alpha", 0x391, 0, false},
    {"Beta", 0x392, 0, false},
    {"Gamma", 0x393, 0, false},
    {"Delta", 0x394, 0, false},
    {"Epsilon", 0x395, 0, false},
    {"Zeta", 0x396, 0, false},
    {"Eta", 0x397, 0, false},
    {"Theta", 0x398, 0, false},
    {"Iota", 0x399, 0, false},
    {"Kappa", 0x39A, 0, false},
    {"Lambda", 0x39B, 0, false},
    {"Mu", 0x39C, 0, false},
    {"Nu", 0x39D, 0, false},
    {"Xi", 0x39E, 0, false},
    {"Omicron", 0x39F, 0, false},
    {"Pi", 0x3A0, 0, false},
    {"Rho", 0x3A1, 0, false},
    {"Sigma", 0x3A3, 0, false},
    {"Tau", 0x3A4, 0, false},
    {"Upsilon", 0x3A5, 0, false},
    {"Phi", 0x3A6, 0, false},
    {"Chi", 0x3A7, 0, false},
    {"Psi", 0x3A8, 0, false},
    {"Omega", 0x3A9, 0, false},
    {"alpha", 0x3B1, 0, false},
    {"beta", 0x3B2, 0, false},
    {"gamma", 0x3B3, 0, false},
    {"delta", 0x3B4, 0, false},
    {"epsilon", 0x3B5, 0, false},
    {"zeta", 0x3B6, 0, false},
    {"eta", 0x3B7, 0, false},
    {"theta", 0x3B8, 0, false},
    {"iota", 0x3B9, 0, false},
    {"kappa", 0x3BA, 0, false},
    {"lambda", 0x3BB, 0, false},
    {"mu", 0x3BC, 0, false},
    {"nu", 0x3BD, 0, false},
    {"xi", 0x3BE, 0, false},
    {"omicron", 0x3BF, 0, false},
    {"pi", 0x3C0, 0, false},
    {"rho", 0x3C1, 0, false},
    {"sigmaf", 0x3C2, 0, false},
    {"sigma", 0x3C3, 0, false},
    {"tau", 0x3C4, 0, false},
    {"upsilon", 0x3C5, 0, false},
    {"phi", 0x3C6, 0, false},
    {"chi", 0x3C7, 0, false},
    {"psi", 0x3C8, 0, false},
    {"omega", 0x3C9, 0, false},
    {"thetasym", 0x3D1, 0, false},
    {"piv", 0x3D6, 0, false},
};

const std::unordered_map<std::string, const Entity*>&
entityTable ()
{
  static const std::unordered_map<std::string, const Entity*> table = [] {
    std::unordered_map<std::string, const Entity*> t;
    for (const auto& e : kEntities)
      t[e.name] = &e;
    return t;
  }();
  return table;
}

std::string
entityValue (const Entity* e)
{
  std::string s;
  appendUtf8 (s, e->cp1);
  if (e->cp2)
    appendUtf8 (s, e->cp2);
  return s;
}

bool
invalidCodepoint (unsigned long cp)
{
  if ((cp >= 0x1 && cp <= 0x8) || (cp >= 0xE && cp <= 0x1F) || (cp >= 0x7F && cp <= 0x9F) ||
      (cp >= 0xFDD0 && cp <= 0xFDEF) || cp == 0xB)
    return true;
  return (cp & 0xFFFE) == 0xFFFE && cp <= 0x10FFFF;
}

/// Python's _invalid_charrefs table.
bool
invalidCharref (unsigned long cp, std::string& out)
{
  static const char32_t cp1252[32] = {0x20AC, 0x81,   0x201A, 0x192,  0x201E, 0x2026, 0x2020, 0x2021,
                                      0x2C6,  0x2030, 0x160,  0x2039, 0x152,  0x8D,   0x17D,  0x8F,
                                      0x90,   0x2018, 0x2019, 0x201C, 0x201D, 0x2022, 0x2013, 0x2014,
                                      0x2DC,  0x2122, 0x161,  0x203A, 0x153,  0x9D,   0x17E,  0x178};
  if (cp == 0x00) {
    appendUtf8 (out, 0xFFFD);
    return true;
  }
  if (cp == 0x0D) {
    out += '\r';
    return true;
  }
  if (cp >= 0x80 && cp <= 0x9F) {
    appendUtf8 (out, cp1252[cp - 0x80]);
    return true;
  }
  return false;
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

// ---------------------------------------------------------------------------------------------
// Unicode whitespace and lower-casing
// ---------------------------------------------------------------------------------------------
bool
isSpace (char32_t c)
{
  return (c >= 0x09 && c <= 0x0D) || (c >= 0x1C && c <= 0x20) || c == 0x85 || c == 0xA0 || c == 0x1680 ||
         (c >= 0x2000 && c <= 0x200A) || c == 0x2028 || c == 0x2029 || c == 0x202F || c == 0x205F || c == 0x3000;
}

void
appendLower (std::u32string& out, char32_t c)
{
  if (c < 0x80) {
    out += (c >= 'A' && c <= 'Z') ? c + 32 : c;
    return;
  }
  if ((c >= 0xC0 && c <= 0xDE && c != 0xD7))
    c += 0x20;
  else if (c == 0x130) { // İ -> i + combining dot above
    out += U'i';
    out += 0x307;
    return;
  }
  else if ((c >= 0x100 && c <= 0x137) || (c >= 0x14A && c <= 0x177)) {
    if (c % 2 == 0)
      c += 1;
  }
  else if ((c >= 0x139 && c <= 0x148) || (c >= 0x179 && c <= 0x17E)) {
    if (c % 2 == 1)
      c += 1;
  }
  else if (c == 0x178)
    c = 0xFF;
  else if ((c >= 0x1CD && c <= 0x1DC)) {
    if (c % 2 == 1)
      c += 1;
  }
  else if ((c >= 0x1DE && c <= 0x1EF) || (c >= 0x1F8 && c <= 0x21F) || (c >= 0x222 && c <= 0x233)) {
    if (c % 2 == 0)
      c += 1;
  }
  else if (c >= 0x391 && c <= 0x3AB && c != 0x3A2)
    c += 0x20;
  else if (c == 0x386)
    c = 0x3AC;
  else if (c >= 0x388 && c <= 0x38A)
    c += 37;
  else if (c == 0x38C)
    c = 0x3CC;
  else if (c == 0x38E || c == 0x38F)
    c += 63;
  else if (c >= 0x400 && c <= 0x40F)
    c += 0x50;
  else if (c >= 0x410 && c <= 0x42F)
    c += 0x20;
  else if ((c >= 0x460 && c <= 0x481) || (c >= 0x48A && c <= 0x4BF) || (c >= 0x4D0 && c <= 0x52F)) {
    if (c % 2 == 0)
      c += 1;
  }
  else if ((c >= 0x1E00 && c <= 0x1E95) || (c >= 0x1EA0 && c <= 0x1EFF)) {
    if (c % 2 == 0)
      c += 1;
  }
  else if (c == 0x1E9E)
    c = 0xDF;
  else if (c >= 0xFF21 && c <= 0xFF3A)
    c += 0x20;
  out += c;
}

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
        appendUtf8 (sym[b], static_cast<char32_t> (b));
        order[k++] = b;
      }
    int extra = 0;
    for (int b = 0; b < 256; ++b)
      if (!printable[b]) {
        appendUtf8 (sym[b], static_cast<char32_t> (256 + extra++));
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

std::string
htmlUnescape (const std::string& s)
{
  if (s.find ('&') == std::string::npos)
    return s;
  const auto& table = entityTable ();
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
      std::size_t j = st + 1;
      bool hex = false;
      if (j < s.size () && (s[j] == 'x' || s[j] == 'X')) {
        hex = true;
        ++j;
      }
      const std::size_t ds = j;
      while (j < s.size () && (hex ? isHex (s[j]) : isDigit (s[j])))
        ++j;
      if (j == ds) { // not a character reference ("&#" or "&#x" without digits)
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
      if (huge || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF) {
        appendUtf8 (out, 0xFFFD);
        continue;
      }
      if (invalidCodepoint (cp))
        continue;
      appendUtf8 (out, static_cast<char32_t> (cp));
      continue;
    }
    // Named: [^\t\n\f <&#;]{1,32};?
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
    const std::string name = s.substr (st, j - st);
    const bool semi = j < s.size () && s[j] == ';';
    const std::size_t end = semi ? j + 1 : j;
    const auto it = table.find (name);
    if (it != table.end () && (semi || it->second->legacy)) {
      out += entityValue (it->second);
      i = end;
      continue;
    }
    // Longest legacy prefix (at least 2 characters).
    bool done = false;
    const std::string full = s.substr (st, end - st);
    for (std::size_t x = full.size () - 1; x >= 2; --x) {
      const auto pit = table.find (full.substr (0, x));
      if (pit != table.end () && pit->second->legacy) {
        out += entityValue (pit->second);
        out += full.substr (x);
        done = true;
        break;
      }
    }
    if (!done) {
      out += '&';
      out += full;
    }
    i = end;
  }
  return out;
}

std::string
cleanText (const std::string& text)
{
  const std::string unescaped = htmlUnescape (htmlUnescape (text));
  const std::u32string u = decodeUtf8 (unescaped);
  std::u32string out;
  out.reserve (u.size ());
  bool pending_space = false;
  for (char32_t c : u) {
    if (isSpace (c)) {
      pending_space = !out.empty ();
      continue;
    }
    if (pending_space)
      out += U' ';
    pending_space = false;
    appendLower (out, c);
  }
  return encodeUtf8 (out);
}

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
