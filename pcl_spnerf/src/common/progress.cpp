#include <pcl/spnerf/common/progress.h>

#include <algorithm>
#include <cstdio>
#include <ostream>

#include <unistd.h>

namespace pcl
{
namespace spnerf
{
bool
isTerminal (int fd)
{
  return ::isatty (fd) == 1;
}

ProgressBar::ProgressBar (std::ostream& os, std::string label, std::int64_t total, bool terminal)
  : os_ (os), label_ (std::move (label)), total_ (std::max<std::int64_t> (total, 1)), terminal_ (terminal),
    t0_ (std::chrono::steady_clock::now ()), last_draw_ (t0_)
{}

std::string
ProgressBar::formatDuration (double s)
{
  char buf[32];
  const long t = long (s + 0.5);
  if (t >= 3600)
    std::snprintf (buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  else if (t >= 60)
    std::snprintf (buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else
    std::snprintf (buf, sizeof buf, "%lds", t);
  return buf;
}

void
ProgressBar::update (std::int64_t done, const std::string& info)
{
  if (start_done_ < 0)
    start_done_ = done > 0 ? done - 1 : 0; // a resumed run: the ETA counts only this run's pace
  last_done_ = done;
  const auto now = std::chrono::steady_clock::now ();
  if (terminal_) {
    if (std::chrono::duration<double> (now - last_draw_).count () < 0.2 && done < total_)
      return;
    last_draw_ = now;
    draw (done, info, false);
  }
  else {
    const int decile = int (10 * done / total_);
    if (decile == last_decile_)
      return;
    last_decile_ = decile;
    draw (done, info, false);
  }
}

void
ProgressBar::message (const std::string& line)
{
  if (terminal_)
    os_ << "\r\033[K";
  os_ << line << "\n" << std::flush;
  last_draw_ = std::chrono::steady_clock::time_point (); // redraw the bar at the next update
}

void
ProgressBar::finish (const std::string& info)
{
  draw (last_done_, info, true);
}

void
ProgressBar::draw (std::int64_t done, const std::string& info, bool final)
{
  const double elapsed = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0_).count ();
  const double frac = std::min (1.0, double (done) / double (total_));
  const int width = 24, filled = int (frac * width + 0.5);
  std::string bar (std::size_t (filled), '#');
  bar.append (std::size_t (width - filled), '.');
  char head[160];
  std::snprintf (head, sizeof head, "%s [%s] %3d%% %lld/%lld", label_.c_str (), bar.c_str (), int (frac * 100 + 1e-9),
                 static_cast<long long> (done), static_cast<long long> (total_));
  std::string line = head;
  if (!info.empty ())
    line += "  " + info;
  const std::int64_t run = done - std::max<std::int64_t> (start_done_, 0);
  if (final)
    line += "  in " + formatDuration (elapsed);
  else if (run > 0 && done < total_)
    line += "  ETA " + formatDuration (elapsed / double (run) * double (total_ - done));
  if (terminal_)
    os_ << "\r" << line << "\033[K" << (final ? "\n" : "") << std::flush;
  else
    os_ << line << "\n" << std::flush;
}

} // namespace spnerf
} // namespace pcl
