// merging::TextEmbeddings (text_embeddings.bin): round trip, lookup, corruption; the canonical
// negatives.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/text_embeddings.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace pcl::spnerf;

TEST (TextEmbeddings, RoundTripFindAndCorruption)
{
  merging::TextEmbeddings t;
  t.model = "test-model";
  t.names = {"Chair", "sofa"};
  t.classes = merging::EmbeddingMatrix::Random (2, 8);
  t.negative_names = merging::canonicalNegatives ();
  t.negatives = merging::EmbeddingMatrix::Random (4, 8);
  const std::string path = test::makeTempDir ("text") + "/t.bin";
  t.save (path);
  const merging::TextEmbeddings u = merging::TextEmbeddings::load (path);
  EXPECT_EQ (u.model, t.model);
  EXPECT_EQ (u.names, t.names);
  EXPECT_EQ (u.negative_names, t.negative_names);
  EXPECT_TRUE (u.classes == t.classes);
  EXPECT_TRUE (u.negatives == t.negatives);
  EXPECT_EQ (u.find ("sofa"), 1);
  EXPECT_EQ (u.find ("chair"), 0); // case-insensitive fallback
  EXPECT_EQ (u.find ("lamp"), -1);
  EXPECT_EQ (merging::canonicalNegatives (), (std::vector<std::string>{"object", "things", "stuff", "texture"}));

  std::string bytes = readFile (path);
  bytes[bytes.size () / 2] ^= 0x5a;
  {
    std::ofstream (path, std::ios::binary) << bytes;
  }
  EXPECT_THROW (merging::TextEmbeddings::load (path), InputError);
  {
    std::ofstream (path, std::ios::binary) << bytes.substr (0, 10);
  }
  EXPECT_THROW (merging::TextEmbeddings::load (path), InputError);
}
