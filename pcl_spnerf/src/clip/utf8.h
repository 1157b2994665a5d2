/*
 * pcl_spnerf — UTF-8 <-> code points for the CLIP text code (private header of src/clip/).
 */
#pragma once

#include <pcl/spnerf/common/error.h>

#include <string>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace utf8
{
/** \brief Appends the UTF-8 encoding of code point c (c <= U+10FFFF). */
inline void
append (std::string& out, char32_t c)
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

/** \brief The code points of strict UTF-8 (Unicode Table 3-7: no overlong forms, no
  * surrogates, at most U+10FFFF); false at the first invalid or truncated sequence.
  * \param[in] java_variants also accept what ftfy's "utf-8-variants" codec does: C0 80 for U+0000
  *            and a CESU-8 surrogate pair ED A0-AF xx ED B0-BF xx for one supplementary code point */
inline bool
decode (const std::string& s, std::u32string& out, bool java_variants = false)
{
  out.clear ();
  out.reserve (s.size ());
  const std::size_t n = s.size ();
  auto at = [&] (std::size_t k) { return static_cast<unsigned char> (s[k]); };
  auto cont = [&] (std::size_t k, unsigned lo = 0x80, unsigned hi = 0xBF) {
    return k < n && at (k) >= lo && at (k) <= hi;
  };
  for (std::size_t i = 0; i < n;) {
    const unsigned b = at (i);
    if (b < 0x80) {
      out += static_cast<char32_t> (b);
      ++i;
    }
    else if (java_variants && b == 0xC0 && cont (i + 1, 0x80, 0x80)) {
      out += U'\0';
      i += 2;
    }
    else if (java_variants && b == 0xED && cont (i + 1, 0xA0, 0xAF) && cont (i + 2) && i + 3 < n &&
             at (i + 3) == 0xED && cont (i + 4, 0xB0, 0xBF) && cont (i + 5)) {
      out += static_cast<char32_t> (0x10000 + ((at (i + 1) & 0x0F) << 16) + ((at (i + 2) & 0x3F) << 10) +
                                    ((at (i + 4) & 0x0F) << 6) + (at (i + 5) & 0x3F));
      i += 6;
    }
    else if (b >= 0xC2 && b <= 0xDF && cont (i + 1)) {
      out += static_cast<char32_t> (((b & 0x1F) << 6) | (at (i + 1) & 0x3F));
      i += 2;
    }
    else if (b >= 0xE0 && b <= 0xEF && cont (i + 1, b == 0xE0 ? 0xA0 : 0x80, b == 0xED ? 0x9F : 0xBF) && cont (i + 2)) {
      out += static_cast<char32_t> (((b & 0x0F) << 12) | ((at (i + 1) & 0x3F) << 6) | (at (i + 2) & 0x3F));
      i += 3;
    }
    else if (b >= 0xF0 && b <= 0xF4 && cont (i + 1, b == 0xF0 ? 0x90 : 0x80, b == 0xF4 ? 0x8F : 0xBF) && cont (i + 2) &&
             cont (i + 3)) {
      out += static_cast<char32_t> (((b & 0x07) << 18) | ((at (i + 1) & 0x3F) << 12) | ((at (i + 2) & 0x3F) << 6) |
                                    (at (i + 3) & 0x3F));
      i += 4;
    }
    else
      return false;
  }
  return true;
}

/** \brief decode(), InputError("text", "not valid UTF-8") when invalid. */
inline std::u32string
decodeOrThrow (const std::string& s)
{
  std::u32string out;
  if (!decode (s, out))
    throw InputError ("text", "not valid UTF-8");
  return out;
}

/** \brief The UTF-8 encoding of code points. */
inline std::string
encode (const std::u32string& s)
{
  std::string out;
  out.reserve (s.size ());
  for (char32_t c : s)
    append (out, c);
  return out;
}
} // namespace utf8
} // namespace clip
} // namespace spnerf
} // namespace pcl
