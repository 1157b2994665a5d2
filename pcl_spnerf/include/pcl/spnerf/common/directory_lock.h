/*
 * pcl_spnerf — an exclusive lock on an output folder, so two runs never write the same files.
 */
#pragma once

#include <string>

namespace pcl
{
namespace spnerf
{
/** \brief Holds an exclusive flock(2) on DIR/.lock for its lifetime. The kernel drops the lock
  * when the process dies (even by SIGKILL), so a stale lock file never blocks a later run;
  * the file records the owner's pid for the error message. */
class DirectoryLock
{
public:
  /** \brief Creates the folder when needed and takes the lock.
    * \throws InputError naming the folder when another process holds it */
  explicit DirectoryLock (const std::string& dir);
  ~DirectoryLock ();
  DirectoryLock (const DirectoryLock&) = delete;
  DirectoryLock& operator= (const DirectoryLock&) = delete;

private:
  int fd_ = -1;
};

} // namespace spnerf
} // namespace pcl
