/*
 * pcl_spnerf — a one-line progress bar with ETA for long stages.
 */
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace pcl
{
namespace spnerf
{
/** \brief "label [#####.....] 41% 1234/3000 <info> ETA 1m23s". On a terminal the line is
  * redrawn in place (at most 5 times a second); otherwise (a log file, a pipe) a line is
  * printed every 10% and no carriage return is ever written. The one progress display of
  * the apps (pcl_spnerf_train, pcl_spnerf_segment); `terminal` is usually isTerminal (fd). */
class ProgressBar
{
public:
  ProgressBar (std::ostream& os, std::string label, std::int64_t total, bool terminal);
  /** \brief done of total finished; info is shown after the counts. */
  void update (std::int64_t done, const std::string& info = "");
  /** \brief Prints a line of its own (e.g. an evaluation result) without breaking the bar: on a
    * terminal the bar line is cleared first and redrawn by the next update. */
  void message (const std::string& line);
  /** \brief Final line (always printed). */
  void finish (const std::string& info = "");

  /** \brief "1h02m", "3m05s", "12s". */
  static std::string formatDuration (double seconds);

private:
  void draw (std::int64_t done, const std::string& info, bool final);
  std::ostream& os_;
  std::string label_;
  std::int64_t total_, start_done_ = -1, last_done_ = 0;
  bool terminal_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point t0_, last_draw_;
};

/** \brief True when the file descriptor is a terminal. */
bool
isTerminal (int fd);

} // namespace spnerf
} // namespace pcl
