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
/** \brief Python's html.unescape: named entities (the HTML5 legacy set without ';' and a
  * table of common ones with ';'), decimal and hexadecimal character references (with the
  * HTML5 replacements for invalid code points). Unknown entities are left as they are. */
std::string
htmlUnescape (const std::string& text);

/** \brief open_clip's text cleaning: html.unescape twice, strip, collapse Unicode whitespace
  * runs to one space, Unicode lower-casing (Latin incl. accented, Greek, Cyrillic). Throws
  * InputError("text", ...) for invalid UTF-8. (ftfy.fix_text is not applied: it is the
  * identity on well-formed text.) */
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
