// Replays the inputs that once broke a parser (fuzz/regressions/<target>/*) and the seed corpus
// (fuzz/corpus/<target>/*) through the code of the libFuzzer targets (fuzz/fuzz_<target>.cpp,
// compiled into this test with their entry points renamed). A target may only reject an input
// with InputError; a crash, a sanitizer report or any other exception fails the test. This runs
// in every build (the fuzzers themselves need clang: PCL_SPNERF_BUILD_FUZZERS).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#define PCL_SPNERF_FUZZ_TARGET(name)                            \
  extern "C" int name##_one (const std::uint8_t*, std::size_t); \
  extern "C" int name##_init (int*, char***);
#include "fuzz_targets.inc"
#undef PCL_SPNERF_FUZZ_TARGET

namespace
{
namespace fs = std::filesystem;

struct Target
{
  std::string name;
  int (*one) (const std::uint8_t*, std::size_t);
  int (*init) (int*, char***);
};

const std::vector<Target>&
targets ()
{
#define PCL_SPNERF_FUZZ_TARGET(name) {#name, &name##_one, &name##_init},
  static const std::vector<Target> t = {
#include "fuzz_targets.inc"
  };
#undef PCL_SPNERF_FUZZ_TARGET
  return t;
}

std::string
slurp (const fs::path& p)
{
  std::ifstream is (p, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf ();
  return ss.str ();
}

/** Files of fuzz/<kind>/<target>/, sorted. */
std::vector<fs::path>
inputs (const std::string& kind, const std::string& target)
{
  std::vector<fs::path> files;
  const fs::path dir = fs::path (PCL_SPNERF_SOURCE_DIR) / "fuzz" / kind / target;
  if (fs::is_directory (dir))
    for (const auto& e : fs::directory_iterator (dir))
      if (e.is_regular_file () && e.path ().filename ().string ()[0] != '.' && e.path ().filename () != "README.md")
        files.push_back (e.path ());
  std::sort (files.begin (), files.end ());
  return files;
}

void
replay (const std::string& kind, std::size_t* total)
{
  for (const Target& t : targets ()) {
    const auto files = inputs (kind, t.name);
    if (files.empty ())
      continue;
    int argc = 0;
    char** argv = nullptr;
    t.init (&argc, &argv);
    for (const auto& f : files) {
      SCOPED_TRACE (t.name + " <- " + f.string ());
      const std::string b = slurp (f);
      EXPECT_NO_THROW (t.one (reinterpret_cast<const std::uint8_t*> (b.data ()), b.size ()));
      ++*total;
    }
  }
}
} // namespace

TEST (FuzzRegressions, EveryTargetIsRegistered)
{
  EXPECT_GE (targets ().size (), 15u);
}

TEST (FuzzRegressions, CrashInputsAreRejectedCleanly)
{
  std::size_t n = 0;
  replay ("regressions", &n);
  RecordProperty ("inputs", int (n));
  EXPECT_GT (n, 0u) << "fuzz/regressions/ holds no inputs";
}

TEST (FuzzRegressions, SeedCorporaParse)
{
  std::size_t n = 0;
  replay ("corpus", &n);
  EXPECT_GT (n, 0u);
}
