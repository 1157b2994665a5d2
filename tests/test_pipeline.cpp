// Pieces of the segmentation pipeline that the app tests do not isolate: the output-folder
// lock, the text-embedding file, the progress bar, method / ablation names.
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/pipeline/progress.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>
#include <pcl/spnerf/pipeline/text_embeddings.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using namespace pcl::spnerf;

TEST (DirectoryLock, SecondHolderIsRefusedUntilTheFirstReleases)
{
  const std::string dir = test::makeTempDir ("lock") + "/out";
  {
    DirectoryLock a (dir); // creates the folder
    EXPECT_TRUE (isDirectory (dir));
    try {
      DirectoryLock b (dir);
      FAIL () << "a second lock on the same folder was granted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("another run is using this output folder"), std::string::npos);
      EXPECT_NE (std::string (e.what ()).find (dir), std::string::npos);
    }
  }
  EXPECT_NO_THROW (DirectoryLock c (dir)); // released with the first holder
}

TEST (TextEmbeddings, RoundTripFindAndCorruption)
{
  pipeline::TextEmbeddings t;
  t.model = "test-model";
  t.names = {"Chair", "sofa"};
  t.classes = merging::EmbeddingMatrix::Random (2, 8);
  t.negative_names = pipeline::canonicalNegatives ();
  t.negatives = merging::EmbeddingMatrix::Random (4, 8);
  const std::string path = test::makeTempDir ("text") + "/t.bin";
  t.save (path);
  const pipeline::TextEmbeddings u = pipeline::TextEmbeddings::load (path);
  EXPECT_EQ (u.model, t.model);
  EXPECT_EQ (u.names, t.names);
  EXPECT_EQ (u.negative_names, t.negative_names);
  EXPECT_TRUE (u.classes == t.classes);
  EXPECT_TRUE (u.negatives == t.negatives);
  EXPECT_EQ (u.find ("sofa"), 1);
  EXPECT_EQ (u.find ("chair"), 0); // case-insensitive fallback
  EXPECT_EQ (u.find ("lamp"), -1);
  EXPECT_EQ (pipeline::canonicalNegatives (), (std::vector<std::string>{"object", "things", "stuff", "texture"}));

  std::string bytes = readFile (path);
  bytes[bytes.size () / 2] ^= 0x5a;
  { std::ofstream (path, std::ios::binary) << bytes; }
  EXPECT_THROW (pipeline::TextEmbeddings::load (path), InputError);
  { std::ofstream (path, std::ios::binary) << bytes.substr (0, 10); }
  EXPECT_THROW (pipeline::TextEmbeddings::load (path), InputError);
}

TEST (ProgressBar, NonTerminalPrintsEveryTenthAndAFinalLine)
{
  std::ostringstream os;
  pipeline::ProgressBar bar (os, "[train]", 100, false);
  for (int i = 1; i <= 100; ++i)
    bar.update (i, "psnr 20.0");
  bar.finish ();
  std::istringstream is (os.str ());
  std::string line;
  int lines = 0;
  bool eta = false, done = false;
  while (std::getline (is, line)) {
    ++lines;
    EXPECT_EQ (line.rfind ("[train] [", 0), 0u) << line;
    eta |= line.find ("ETA") != std::string::npos;
    done |= line.find ("100% 100/100") != std::string::npos && line.find (" in ") != std::string::npos;
  }
  EXPECT_EQ (lines, 11 + 1); // 0%..100% in tenths (the first update is at 1%), then the final line
  EXPECT_TRUE (eta);
  EXPECT_TRUE (done);
  EXPECT_EQ (pipeline::ProgressBar::formatDuration (5), "5s");
  EXPECT_EQ (pipeline::ProgressBar::formatDuration (185), "3m05s");
  EXPECT_EQ (pipeline::ProgressBar::formatDuration (3720), "1h02m");
}

TEST (Pipeline, MethodAndAblationNames)
{
  for (const char* m : {"spnerf", "pointwise", "render-project", "fusion2d"})
    EXPECT_EQ (pipeline::methodName (pipeline::parseMethod (m)), m);
  EXPECT_THROW (pipeline::parseMethod ("lerf"), InputError);
  for (const char* a : {"none", "no-affinity", "no-consistency", "no-both"})
    EXPECT_EQ (pipeline::ablationName (pipeline::parseAblation (a)), a);
  EXPECT_TRUE (pipeline::parseAblation ("no-both").no_affinity);
  EXPECT_TRUE (pipeline::parseAblation ("no-both").no_consistency);
  EXPECT_THROW (pipeline::parseAblation ("without"), InputError);
}

TEST (Pipeline, MissingInputsAreInputErrorsAndLeaveNoOutputs)
{
  const std::string root = test::makeTempDir ("pipeline_bad");
  pipeline::SegmentOptions o;
  o.scene_dir = root + "/no_such_scene";
  o.format = io::DatasetFormat::Replica;
  o.out_dir = root + "/out";
  std::ostringstream log;
  EXPECT_THROW (pipeline::runSegmentation (o, log), InputError);
  EXPECT_FALSE (isRegularFile (o.out_dir + "/labels.txt"));
  EXPECT_FALSE (isRegularFile (o.out_dir + "/report.json"));
  o.out_dir.clear ();
  EXPECT_THROW (pipeline::runSegmentation (o, log), InputError);
}
