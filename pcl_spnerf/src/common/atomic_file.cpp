#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace pcl
{
namespace spnerf
{
namespace
{
std::atomic<unsigned> g_tmp_counter{0};

void
fsyncPath (const std::string& p)
{
  int fd = ::open (p.c_str (), O_RDONLY);
  if (fd >= 0) {
    ::fsync (fd);
    ::close (fd);
  }
}
} // namespace

AtomicFile::AtomicFile (std::string path) : path_ (std::move (path))
{
  namespace fs = std::filesystem;
  fs::path p (path_);
  const std::string name = p.filename ().string ();
  const fs::path dir = p.has_parent_path () ? p.parent_path () : fs::path (".");
  tmp_ =
      (dir / ("." + name + ".tmp." + std::to_string (::getpid ()) + "." + std::to_string (g_tmp_counter++))).string ();
}

AtomicFile::~AtomicFile ()
{
  if (!committed_)
    std::remove (tmp_.c_str ());
}

void
AtomicFile::commit ()
{
  if (committed_)
    return;
  if (!isRegularFile (tmp_))
    throw std::runtime_error (path_ + ": temporary output " + tmp_ + " was not written");
  fsyncPath (tmp_);
  if (std::rename (tmp_.c_str (), path_.c_str ()) != 0)
    throw std::runtime_error (path_ + ": cannot rename temporary output: " + std::strerror (errno));
  committed_ = true;
  std::filesystem::path p (path_);
  fsyncPath (p.has_parent_path () ? p.parent_path ().string () : std::string ("."));
}

void
writeFileAtomic (const std::string& path, const std::function<void (std::ostream&)>& writer)
{
  AtomicFile f (path);
  {
    std::ofstream os (f.tmpPath (), std::ios::binary | std::ios::trunc);
    if (!os)
      throw std::runtime_error (path + ": cannot open for writing: " + std::strerror (errno));
    writer (os);
    os.flush ();
    if (!os)
      throw std::runtime_error (path + ": write failed (disk full?)");
  }
  f.commit ();
}

void
writeTextFileAtomic (const std::string& path, const std::string& text)
{
  writeFileAtomic (path, [&] (std::ostream& os) { os.write (text.data (), std::streamsize (text.size ())); });
}

std::string
readFile (const std::string& path, std::size_t max_bytes)
{
  if (isDirectory (path))
    throw InputError (path, "is a directory, expected a file");
  std::ifstream is (path, std::ios::binary);
  if (!is)
    throw InputError (path, "cannot open file (missing or unreadable)");
  is.seekg (0, std::ios::end);
  const std::streamoff n = is.tellg ();
  if (n < 0)
    throw InputError (path, "cannot determine file size");
  if (std::size_t (n) > max_bytes)
    throw InputError (path,
                      "file is too large (" + std::to_string (n) + " bytes, limit " + std::to_string (max_bytes) + ")");
  is.seekg (0, std::ios::beg);
  std::string s (std::size_t (n), '\0');
  if (n > 0 && !is.read (&s[0], n))
    throw InputError (path, "read failed");
  return s;
}

FileView::FileView (const std::string& path, std::size_t max_bytes)
{
  struct stat st;
  const int fd = isDirectory (path) ? -1 : ::open (path.c_str (), O_RDONLY);
  if (fd >= 0 && ::fstat (fd, &st) == 0 && S_ISREG (st.st_mode) && st.st_size > 0 &&
      static_cast<std::size_t> (st.st_size) <= max_bytes) {
    int flags = MAP_PRIVATE;
#ifdef MAP_POPULATE
    flags |= MAP_POPULATE;
#endif
    void* m = ::mmap (nullptr, static_cast<std::size_t> (st.st_size), PROT_READ, flags, fd, 0);
    if (m != MAP_FAILED) {
      map_ = m;
      data_ = static_cast<const char*> (m);
      size_ = static_cast<std::size_t> (st.st_size);
    }
  }
  if (fd >= 0)
    ::close (fd);
  if (!map_) { // empty, special or unmappable files, and every error message: as readFile
    copy_ = readFile (path, max_bytes);
    data_ = copy_.data ();
    size_ = copy_.size ();
  }
}

FileView::~FileView ()
{
  if (map_)
    ::munmap (map_, size_);
}

bool
isRegularFile (const std::string& path)
{
  struct stat st;
  return ::stat (path.c_str (), &st) == 0 && S_ISREG (st.st_mode);
}

bool
isDirectory (const std::string& path)
{
  struct stat st;
  return ::stat (path.c_str (), &st) == 0 && S_ISDIR (st.st_mode);
}

std::size_t
fileSize (const std::string& path)
{
  struct stat st;
  if (::stat (path.c_str (), &st) != 0)
    throw InputError (path, "file does not exist");
  return std::size_t (st.st_size);
}

std::string
fileIdentity (const std::string& path)
{
  if (path.empty ())
    return "";
  const std::string abs = std::filesystem::absolute (path).lexically_normal ().string ();
  struct stat st;
  if (::stat (path.c_str (), &st) != 0)
    return abs + ":missing";
  const long long ns = (long long) (st.st_mtim.tv_sec) * 1000000000LL + (long long) (st.st_mtim.tv_nsec);
  return abs + ":" + std::to_string ((long long) (st.st_size)) + ":" + std::to_string (ns);
}

} // namespace spnerf
} // namespace pcl
