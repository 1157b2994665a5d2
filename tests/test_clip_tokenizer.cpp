/*
 * CLIP BPE tokenizer against open_clip's own token ids (ftfy.fix_text applied: tokenizer_ftfy_cases.json);
 * the text cleaning against Python's own NFC, str.lower() and html.unescape.
 */
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/npy.h>

#include "util/test_util.h"

#include <gtest/gtest.h>
#include <cstdio>
#include <nlohmann/json.hpp>

using namespace pcl::spnerf;
using pcl::spnerf::clip::ClipTokenizer;

namespace
{
const ClipTokenizer&
tokenizer ()
{
  static const ClipTokenizer tok (test::sharedPath ("fixtures/clip/bpe_simple_vocab_16e6.txt.gz"));
  return tok;
}
} // namespace

TEST (ClipTokenizer, AllFixtureCases)
{
  const auto j = nlohmann::json::parse (readFile (test::sharedPath ("fixtures/clip/tokenizer_cases.json")));
  const int ctx = j["context_length"].get<int> ();
  ASSERT_EQ (ctx, 77);
  int n = 0, failed = 0;
  for (const auto& c : j["cases"]) {
    const std::string text = c["text"].get<std::string> ();
    const std::vector<int> want = c["ids"].get<std::vector<int>> ();
    std::vector<int> got = {ClipTokenizer::kSot};
    const auto body = tokenizer ().encode (text);
    got.insert (got.end (), body.begin (), body.end ());
    got.push_back (ClipTokenizer::kEot);
    if (got != want) {
      ++failed;
      ADD_FAILURE () << "case " << n << " (" << c["category"].get<std::string> () << ") "
                     << nlohmann::json (text).dump () << ": expected " << nlohmann::json (want).dump () << " got "
                     << nlohmann::json (got).dump ();
    }
    const std::vector<int> want77 = c.contains ("ids_context77") ? c["ids_context77"].get<std::vector<int>> () : want;
    EXPECT_EQ (tokenizer ().tokenizeUnpadded (text, ctx), want77) << "case " << n;
    ++n;
  }
  EXPECT_EQ (n, 252);
  EXPECT_EQ (failed, 0);
}

TEST (ClipTokenizer, FtfyCasesMatchOpenClipWithFtfy)
{
  // fixtures/clip/tokenizer_ftfy_cases.json: 120 texts that ftfy.fix_text changes or might
  // (curly quotes, dashes, ligatures, full-width forms, NFD accents, mojibake, HTML entities,
  // symbols), ftfy 6.3.1's output and open_clip v3.3.0's token ids (ftfy + html.unescape twice).
  const auto j = nlohmann::json::parse (readFile (test::sharedPath ("fixtures/clip/tokenizer_ftfy_cases.json")));
  int n = 0, fixed_ok = 0, tokens_ok = 0, changed = 0;
  for (const auto& c : j["cases"]) {
    const std::string text = c["text"].get<std::string> (), want_fixed = c["fixed"].get<std::string> ();
    const std::vector<int> want = c["tokens"].get<std::vector<int>> ();
    changed += want_fixed != text;
    const std::string got_fixed = clip::fixText (text);
    if (got_fixed == want_fixed)
      ++fixed_ok;
    else
      ADD_FAILURE () << "case " << n << " " << nlohmann::json (text).dump () << ": ftfy gives "
                     << nlohmann::json (want_fixed).dump () << ", fixText " << nlohmann::json (got_fixed).dump ();
    const std::vector<int> got = tokenizer ().tokenizeUnpadded (text, 77);
    if (got == want)
      ++tokens_ok;
    else
      ADD_FAILURE () << "case " << n << " " << nlohmann::json (text).dump () << ": expected "
                     << nlohmann::json (want).dump () << " got " << nlohmann::json (got).dump ();
    ++n;
  }
  EXPECT_EQ (n, 120);
  EXPECT_EQ (changed, j["changed_by_ftfy"].get<int> ());
  EXPECT_EQ (fixed_ok, n);
  EXPECT_EQ (tokens_ok, n);
  std::printf ("ftfy cases: fixText = ftfy on %d of %d, token ids = open_clip on %d of %d\n", fixed_ok, n, tokens_ok,
               n);
}

TEST (ClipTokenizer, NfcLowerAndUnescapeMatchPython)
{
  // tests/data/text_reference_cases.json: Python's own unicodedata.normalize("NFC"), str.lower()
  // and html.unescape on inputs that exercise their rules (tests/tools/text_reference_cases.py).
  const auto j = nlohmann::json::parse (readFile (test::testDataPath ("text_reference_cases.json")));
  const auto& all = j["nfc_all_decomposable"];
  EXPECT_TRUE (clip::normalizeNfc (all[0].get<std::string> ()) == all[1].get<std::string> ())
      << "NFC of every decomposable character, decomposed";
  int bad = 0;
  for (const auto& c : j["nfc"])
    if (clip::normalizeNfc (c[0].get<std::string> ()) != c[1].get<std::string> () && ++bad <= 5)
      ADD_FAILURE () << "NFC of " << c[0].dump () << ": Python " << c[1].dump () << ", normalizeNfc "
                     << nlohmann::json (clip::normalizeNfc (c[0].get<std::string> ())).dump ();
  EXPECT_EQ (bad, 0);
  EXPECT_GE (j["nfc"].size (), 300u);
  EXPECT_TRUE (clip::lowerCase (j["lower"][0].get<std::string> ()) == j["lower"][1].get<std::string> ())
      << "str.lower() of every character it changes";
  bad = 0;
  for (const auto& c : j["unescape"])
    if (clip::htmlUnescape (c[0].get<std::string> ()) != c[1].get<std::string> () && ++bad <= 5)
      ADD_FAILURE () << "html.unescape of " << c[0].dump () << ": Python " << c[1].dump () << ", htmlUnescape "
                     << nlohmann::json (clip::htmlUnescape (c[0].get<std::string> ())).dump ();
  EXPECT_EQ (bad, 0);
  EXPECT_GE (j["unescape"].size (), 400u);
}

TEST (ClipTokenizer, TextTokensNpy)
{
  const auto texts = nlohmann::json::parse (readFile (test::sharedPath ("fixtures/clip/tiny_vit_b16/texts.json")))
                         .get<std::vector<std::string>> ();
  const io::NpyArray want = io::readNpy (test::sharedPath ("fixtures/clip/tiny_vit_b16/text_tokens.npy"));
  ASSERT_EQ (want.shape, (std::vector<std::int64_t>{40, 77}));
  EXPECT_EQ (tokenizer ().tokenize (texts, 77), want.toInt64 ());
}

TEST (ClipTokenizer, VocabularyLayout)
{
  const ClipTokenizer& t = tokenizer ();
  EXPECT_EQ (t.vocabSize (), 49408);
  EXPECT_EQ (t.token (0), "!");
  EXPECT_EQ (t.token (256), "!</w>");
  EXPECT_EQ (t.token (49406), "<start_of_text>");
  EXPECT_EQ (t.token (49407), "<end_of_text>");
  EXPECT_EQ (t.tokenize ("", 77)[0], 49406);
  EXPECT_EQ (t.tokenize ("", 77)[1], 49407);
  EXPECT_EQ (t.tokenize ("", 77)[2], 0);
}

TEST (ClipTokenizer, HtmlUnescapeAndCleaning)
{
  using clip::cleanText;
  using clip::htmlUnescape;
  EXPECT_EQ (htmlUnescape ("AT&amp;T &lt;b&gt; &quot;q&quot; &#39; &#x27; &#X41;"), "AT&T <b> \"q\" ' ' A");
  EXPECT_EQ (htmlUnescape ("a&nbsp;b"), "a\xC2\xA0"
                                        "b");
  EXPECT_EQ (htmlUnescape ("&amp"), "&");
  EXPECT_EQ (htmlUnescape ("&copy2024"), "\xC2\xA9"
                                         "2024");
  EXPECT_EQ (htmlUnescape ("&unknownentity;"), "&unknownentity;");
  EXPECT_EQ (htmlUnescape ("&apos; &apos"), "' &apos");
  EXPECT_EQ (htmlUnescape ("&#150;&#0;&#x110000;&#1;"), "\xE2\x80\x93\xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_EQ (htmlUnescape ("& &# &#x;"), "& &# &#x;");
  EXPECT_EQ (cleanText ("  &amp;amp;  A\tB\n\nC&nbsp;D  "), "& a b c d"); // unescaped twice
  EXPECT_EQ (cleanText ("\xC3\x89\xC5\x81\xC3\x86 \xC3\x85NGSTR\xC3\x96M"),
             "\xC3\xA9\xC5\x82\xC3\xA6 \xC3\xA5ngstr\xC3\xB6m");
  EXPECT_THROW (cleanText ("bad \xC3 utf8"), InputError);
}

TEST (ClipTokenizer, TruncationKeepsEot)
{
  std::string text;
  for (int i = 0; i < 100; ++i)
    text += "cat ";
  const auto ids = tokenizer ().tokenize (text, 77);
  ASSERT_EQ (ids.size (), 77u);
  EXPECT_EQ (ids[0], 49406);
  EXPECT_EQ (ids[76], 49407);
  EXPECT_EQ (tokenizer ().tokenizeUnpadded (text, 77).size (), 77u);
}

TEST (ClipTokenizer, MissingOrBadVocabulary)
{
  EXPECT_THROW (ClipTokenizer ("/nonexistent/vocab.txt.gz"), InputError);
  const std::string dir = test::makeTempDir ("clip_tok");
  writeTextFileAtomic (dir + "/v.txt", "header\nh e\n");
  try {
    ClipTokenizer t (dir + "/v.txt");
    ADD_FAILURE () << "no exception";
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("truncated"), std::string::npos) << e.what ();
  }
}

TEST (ClipTokenizer, DefaultVocabularyShipped)
{
  EXPECT_TRUE (isRegularFile (ClipTokenizer::defaultVocabPath ())) << ClipTokenizer::defaultVocabPath ();
  const ClipTokenizer t;
  EXPECT_EQ (t.encode ("a photo of a chair"), tokenizer ().encode ("a photo of a chair"));
}
