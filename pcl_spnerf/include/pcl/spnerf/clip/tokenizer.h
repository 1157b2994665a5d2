/*
 * pcl_spnerf — CLIP byte-level BPE tokenizer (open_clip SimpleTokenizer).
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace clip
{
/** \brief Python's html.unescape: every named reference of HTML5 (html.entities.html5, the
  * legacy ones also without ';', the longest legacy prefix of an unknown name), decimal and
  * hexadecimal character references with the HTML5 replacements for invalid code points.
  * Byte-wise: text that is not UTF-8 passes through. */
std::string
htmlUnescape (const std::string& text);

/** \brief ftfy.fix_text (ftfy 6.3.1, default configuration) on UTF-8 text, line by line:
  * HTML entities (unless the text has a '<' from that line on), mojibake repair (ftfy's
  * heuristic, the 10 single-byte encodings it re-decodes, 0xA0 restored, lossy sequences,
  * UTF-8 embedded in other text, C1 controls), Latin ligatures, full-/half-width forms, curly
  * quotes, line breaks, terminal escapes, control characters, NFC; repeated until nothing
  * changes. doc/clip.md (Tokenizer) lists what can still differ. Throws InputError("text", ...)
  * for invalid UTF-8. */
std::string
fixText (const std::string& text);

/** \brief Unicode NFC (Python's unicodedata.normalize("NFC"), Unicode 14.0) of UTF-8 text.
  * Throws InputError("text", ...) for invalid UTF-8. */
std::string
normalizeNfc (const std::string& text);

/** \brief Python's str.lower() of UTF-8 text, without its final-sigma rule (Σ always gives σ).
  * Throws InputError("text", ...) for invalid UTF-8. */
std::string
lowerCase (const std::string& text);

/** \brief open_clip's text cleaning (SimpleTokenizer, clean="lower"): fixText (ftfy.fix_text),
  * html.unescape twice, strip, collapse Unicode whitespace runs to one space, str.lower() (without
  * its final-sigma rule). Throws InputError("text", ...) for invalid UTF-8. */
std::string
cleanText (const std::string& text);

/** \brief CLIP's BPE tokenizer with SOT 49406 / EOT 49407, as open_clip's SimpleTokenizer. */
class ClipTokenizer
{
public:
  /** \brief Loads the merges file (bpe_simple_vocab_16e6.txt.gz; gzip or plain text).
    * Throws InputError naming the file when it is missing or malformed. */
  explicit ClipTokenizer (const std::string& vocab_path = defaultVocabPath ());
  /** \brief Builds the tokenizer from the bytes of a merges file already in memory (gzip or
    * plain text, as the file constructor); `name` is used in error messages. */
  static ClipTokenizer fromBytes (const std::string& bytes, const std::string& name);
  ~ClipTokenizer ();
  ClipTokenizer (ClipTokenizer&&) noexcept;
  ClipTokenizer& operator= (ClipTokenizer&&) noexcept;

  /** \brief The vocabulary file shipped with pcl_spnerf: $PCL_SPNERF_CLIP_VOCAB if set, else
    * the compile-time default (PCL_SPNERF_CLIP_VOCAB_PATH, or pcl_spnerf/data/ in the source
    * tree). */
  static std::string defaultVocabPath ();

  static constexpr int kSot = 49406;
  static constexpr int kEot = 49407;

  /** \brief BPE ids of a text, without SOT/EOT. */
  std::vector<int> encode (const std::string& text) const;

  /** \brief SOT + ids + EOT, truncated to context_length (last id forced to EOT), no padding. */
  std::vector<int> tokenizeUnpadded (const std::string& text, int context_length = 77) const;

  /** \brief SOT + ids + EOT, truncated, zero-padded to context_length. */
  std::vector<std::int64_t> tokenize (const std::string& text, int context_length = 77) const;

  /** \brief Several texts: (n, context_length) row-major. */
  std::vector<std::int64_t> tokenize (const std::vector<std::string>& texts, int context_length = 77) const;

  /** \brief The vocabulary string of an id (byte-encoded symbols, "</w>" word ends). */
  const std::string& token (int id) const;

  /** \brief Vocabulary size (49408). */
  int vocabSize () const;

private:
  struct FromText
  {};
  ClipTokenizer (FromText, const std::string& text, const std::string& name);
  void init (const std::string& text, const std::string& vocab_path);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace clip
} // namespace spnerf
} // namespace pcl
