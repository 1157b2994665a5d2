#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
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
