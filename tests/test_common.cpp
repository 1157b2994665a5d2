#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/progress.h>
#include <pcl/spnerf/common/resources.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

using namespace pcl::spnerf;

TEST (AtomicFile, AppearsOnlyAfterCommit)
{
  const std::string dir = test::makeTempDir ("atomic");
  const std::string path = dir + "/out.txt";
  {
    AtomicFile f (path);
    std::ofstream (f.tmpPath ()) << "hello";
    EXPECT_FALSE (isRegularFile (path));
    f.commit ();
  }
  EXPECT_TRUE (isRegularFile (path));
  EXPECT_EQ (readFile (path), "hello");
}

TEST (AtomicFile, ExceptionLeavesPreviousFileAndNoTemp)
{
  const std::string dir = test::makeTempDir ("atomic");
  const std::string path = dir + "/out.txt";
  writeTextFileAtomic (path, "old");
  EXPECT_THROW (writeFileAtomic (path,
                                 [] (std::ostream& os) {
                                   os << "partial";
                                   throw std::runtime_error ("boom");
                                 }),
                std::runtime_error);
  EXPECT_EQ (readFile (path), "old");
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator (dir)) {
    (void) e;
    ++n;
  }
  EXPECT_EQ (n, 1) << "temporary file left behind";
}

TEST (ReadFile, MissingFileNamesTheFile)
{
  try {
    readFile ("/nonexistent/dir/file.bin");
    FAIL () << "no exception";
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("/nonexistent/dir/file.bin"), std::string::npos);
  }
}

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) // ASan's allocator ignores mallopt
TEST (Resources, LargeBlocksComeFromTheHeap)
{
  // Default glibc: a 96 MiB block is an mmap of its own (counted in hblkhd).
  ASSERT_TRUE (keepLargeAllocationsInHeap ());
  const std::size_t before = mallinfo2 ().hblkhd;
  std::vector<float> big (std::size_t (24) << 20, 1.f);
  EXPECT_EQ (mallinfo2 ().hblkhd, before) << "the block was mmap'd";
  EXPECT_FLOAT_EQ (big.back (), 1.f);
}
#endif

TEST (BinaryWriter, SectionIsLaidOutAsTheStringOfAStream)
{
  // putSection writes straight into the buffer; its naive twin goes through an ostringstream.
  auto write = [] (std::ostream& os) {
    for (int i = 0; i < 100000; ++i)
      os.write (reinterpret_cast<const char*> (&i), sizeof i);
    os.put ('x');
    os << "tail" << 42;
  };
  std::ostringstream ref (std::ios::binary);
  write (ref);
  BinaryWriter a, b;
  a.put<std::int32_t> (7);
  a.putSection (write);
  a.putSection ([] (std::ostream&) {});
  a.putString ("after");
  b.put<std::int32_t> (7);
  b.putString (ref.str ());
  b.putString ("");
  b.putString ("after");
  ASSERT_EQ (a.bytes ().size (), b.bytes ().size ());
  EXPECT_TRUE (a.bytes () == b.bytes ());
  BinaryReader r (a.bytes (), "mem");
  EXPECT_EQ (r.get<std::int32_t> (), 7);
  EXPECT_EQ (r.getString (), ref.str ());
}

TEST (ProgressBar, NonTerminalPrintsEveryTenthAndAFinalLine)
{
  std::ostringstream os;
  ProgressBar bar (os, "[train]", 100, false);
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
  EXPECT_EQ (ProgressBar::formatDuration (5), "5s");
  EXPECT_EQ (ProgressBar::formatDuration (185), "3m05s");
  EXPECT_EQ (ProgressBar::formatDuration (3720), "1h02m");
}

TEST (ProgressBar, MessagesKeepTheBarAndOnlyTheTerminalGetsCarriageReturns)
{
  for (bool terminal : {false, true}) {
    std::ostringstream os;
    ProgressBar bar (os, "[train]", 50, terminal);
    for (int i = 1; i <= 50; ++i) {
      bar.update (i, "loss 0.1");
      if (i == 25)
        bar.message ("[eval] step 25: held-out PSNR 20.00 dB");
    }
    bar.finish ();
    const std::string out = os.str ();
    EXPECT_EQ (out.find ('\r') != std::string::npos, terminal) << out;
    EXPECT_NE (out.find ("[eval] step 25: held-out PSNR 20.00 dB\n"), std::string::npos) << out;
    if (terminal) {
      // The message clears the bar line first; the final bar line ends the output.
      EXPECT_NE (out.find ("\r\033[K[eval]"), std::string::npos);
      EXPECT_EQ (out.back (), '\n');
    }
    else {
      std::istringstream is (out);
      std::string line;
      int bars = 0;
      while (std::getline (is, line))
        bars += line.rfind ("[train] [", 0) == 0;
      EXPECT_EQ (bars, 11 + 1);
    }
  }
}
