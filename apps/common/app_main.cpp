#include "common/app_main.h"

#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/common/resources.h>

#include <omp.h>

#include <fstream>
#include <iostream>
#include <new>

namespace pcl
{
namespace spnerf
{
namespace app
{
int
run (const std::string& name, int argc, char** argv, const std::function<int (CLI::App&, int, char**)>& body)
{
  CLI::App cli;
  cli.name (name);
  keepLargeAllocationsInHeap (); // batch buffers reused instead of mmap'd and faulted in per step
  try {
    return body (cli, argc, argv);
  }
  catch (const CLI::CallForHelp&) {
    std::cout << cli.help ();
    return kExitOk;
  }
  catch (const CLI::CallForAllHelp&) {
    std::cout << cli.help ("", CLI::AppFormatMode::All);
    return kExitOk;
  }
  catch (const CLI::ParseError& e) {
    std::cerr << name << ": error: " << e.what () << "\n"
              << "Run with --help for usage.\n";
    return kExitBadInput;
  }
  catch (const InputError& e) {
    std::cerr << name << ": error: " << e.what () << "\n";
    return kExitBadInput;
  }
  catch (const std::bad_alloc&) {
    std::cerr << name << ": error: out of memory\n";
    return kExitFailure;
  }
  catch (const std::exception& e) {
    std::cerr << name << ": error: " << e.what () << "\n";
    return kExitFailure;
  }
}

void
setThreads (int threads)
{
  if (threads > 0)
    omp_set_num_threads (threads);
}

double
peakMemoryMiB ()
{
  return pcl::spnerf::peakMemoryMiB ();
}

} // namespace app
} // namespace spnerf
} // namespace pcl
