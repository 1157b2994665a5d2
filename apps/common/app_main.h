/*
 * pcl_spnerf apps — shared entry point: exit codes and error reporting.
 *
 * Exit status (every app): 0 success, 1 runtime failure, 2 usage error or bad input.
 */
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace pcl
{
namespace spnerf
{
namespace app
{
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

/** \brief Runs an app body with the project's error conventions.
  *
  * The body sets up and parses its CLI::App (throwing CLI::ParseError is fine). Help (-h)
  * prints the usage with defaults and returns 0; unknown flags and bad values print the
  * problem and return 2; pcl::spnerf::InputError prints "error: <file>: <problem>" and
  * returns 2; any other exception prints "error: ..." and returns 1.
  */
int
run (const std::string& name, int argc, char** argv, const std::function<int (CLI::App&, int, char**)>& body);

/** \brief Sets the OpenMP thread count (0 = keep the default). */
void
setThreads (int threads);

/** \brief Peak resident memory of this process in MiB (from /proc/self/status VmHWM). */
double
peakMemoryMiB ();

} // namespace app
} // namespace spnerf
} // namespace pcl
