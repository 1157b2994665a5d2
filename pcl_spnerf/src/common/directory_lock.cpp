#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace pcl
{
namespace spnerf
{
DirectoryLock::DirectoryLock (const std::string& dir)
{
  std::error_code ec;
  std::filesystem::create_directories (dir, ec);
  require (!ec, dir, "cannot create the folder: " + ec.message ());
  const std::string path = (std::filesystem::path (dir) / ".lock").string ();
  fd_ = ::open (path.c_str (), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  require (fd_ >= 0, path, std::string ("cannot open the lock file: ") + std::strerror (errno));
  if (::flock (fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {0};
    const ssize_t n = ::pread (fd_, buf, sizeof buf - 1, 0);
    ::close (fd_);
    fd_ = -1;
    std::string owner = n > 0 ? std::string (buf, std::size_t (n)) : std::string ("?");
    while (!owner.empty () && (owner.back () == '\n' || owner.back () == ' '))
      owner.pop_back ();
    throw InputError (dir,
                      "another run is using this output folder (pid " + owner + "); wait for it or use another folder");
  }
  const std::string pid = std::to_string (::getpid ()) + "\n";
  if (::ftruncate (fd_, 0) == 0)
    (void) !::pwrite (fd_, pid.data (), pid.size (), 0);
}

DirectoryLock::~DirectoryLock ()
{
  if (fd_ >= 0) {
    ::flock (fd_, LOCK_UN);
    ::close (fd_);
  }
}

} // namespace spnerf
} // namespace pcl
