#include <pcl/spnerf/viz/headless_display.h>
#include <pcl/spnerf/viz/render.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace viz
{
namespace
{
std::string
findInPath (const std::string& exe)
{
  const char* path = std::getenv ("PATH");
  std::istringstream is (path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline (is, dir, ':')) {
    const fs::path p = fs::path (dir.empty () ? "." : dir) / exe;
    if (::access (p.c_str (), X_OK) == 0)
      return p.string ();
  }
  return "";
}
} // namespace

HeadlessDisplay::HeadlessDisplay ()
{
  if (displayAvailable ()) {
    available_ = true;
    return;
  }
  const std::string xvfb = findInPath ("Xvfb");
  if (xvfb.empty ()) {
    problem_ = "no X display and Xvfb is not installed (apt install xvfb, or run under xvfb-run)";
    return;
  }
  const char* d = std::getenv ("DISPLAY");
  had_display_ = d != nullptr;
  if (d)
    old_display_ = d;
  for (int n = 99 + int (::getpid () % 100); n < 99 + 100 + 200; ++n) {
    const std::string lock = "/tmp/.X" + std::to_string (n) + "-lock";
    const std::string sock = "/tmp/.X11-unix/X" + std::to_string (n);
    if (fs::exists (lock) || fs::exists (sock))
      continue;
    const std::string name = ":" + std::to_string (n);
    const pid_t parent = ::getpid ();
    const pid_t pid = ::fork ();
    if (pid < 0)
      break;
    if (pid == 0) {
      ::prctl (PR_SET_PDEATHSIG, SIGTERM); // the server dies with us, even after SIGKILL
      if (::getppid () != parent)
        ::_exit (1);
      const int null = ::open ("/dev/null", O_RDWR);
      if (null >= 0) {
        ::dup2 (null, 0);
        ::dup2 (null, 1);
        ::dup2 (null, 2);
      }
      ::execl (xvfb.c_str (), "Xvfb", name.c_str (), "-screen", "0", "1920x1200x24", "-nolisten", "tcp", "-noreset",
               static_cast<char*> (nullptr));
      ::_exit (127);
    }
    // Wait for the server's socket (up to 10 s) or its exit (display taken: try the next one).
    bool exited = false;
    for (int i = 0; i < 200; ++i) {
      int status = 0;
      if (::waitpid (pid, &status, WNOHANG) == pid) {
        exited = true;
        break;
      }
      if (fs::exists (sock)) {
        ::setenv ("DISPLAY", name.c_str (), 1);
        if (displayAvailable ()) {
          pid_ = pid;
          available_ = true;
          return;
        }
      }
      std::this_thread::sleep_for (std::chrono::milliseconds (50));
    }
    if (!exited) {
      ::kill (pid, SIGTERM);
      ::waitpid (pid, nullptr, 0);
    }
  }
  if (had_display_)
    ::setenv ("DISPLAY", old_display_.c_str (), 1);
  else
    ::unsetenv ("DISPLAY");
  problem_ = "no X display and Xvfb could not be started";
}

HeadlessDisplay::~HeadlessDisplay ()
{
  if (pid_ > 0) {
    ::kill (pid_, SIGTERM);
    ::waitpid (pid_, nullptr, 0);
    if (had_display_)
      ::setenv ("DISPLAY", old_display_.c_str (), 1);
    else
      ::unsetenv ("DISPLAY");
  }
}

} // namespace viz
} // namespace spnerf
} // namespace pcl
