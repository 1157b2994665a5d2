/*
 * pcl_spnerf — crash-safe output files: write to a temporary name, then rename.
 */
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace pcl
{
namespace spnerf
{
/** \brief A file that appears under its final name only once it is complete.
  *
  * Writers write to tmpPath() (same directory, so the rename is atomic on POSIX), then call
  * commit(), which flushes the data to disk and renames it over the final path. If the
  * object is destroyed without commit() (an exception, an early return), the temporary file
  * is removed, so no partial output is ever left under the final name.
  */
class AtomicFile
{
public:
  explicit AtomicFile (std::string path);
  ~AtomicFile ();
  AtomicFile (const AtomicFile&) = delete;
  AtomicFile& operator= (const AtomicFile&) = delete;

  /** \brief The temporary path to write to (".<name>.tmp.<pid>.<n>" beside the target). */
  const std::string& tmpPath () const { return tmp_; }
  /** \brief The final path. */
  const std::string& path () const { return path_; }
  /** \brief fsync the temporary file and rename it to the final path (throws on failure). */
  void commit ();

private:
  std::string path_;
  std::string tmp_;
  bool committed_ = false;
};

/** \brief Writes a file atomically through a std::ostream callback (binary mode).
  * \param[in] path final file name
  * \param[in] writer fills the stream; an exception aborts and removes the temporary file
  */
void
writeFileAtomic (const std::string& path, const std::function<void (std::ostream&)>& writer);

/** \brief Writes a string to a file atomically. */
void
writeTextFileAtomic (const std::string& path, const std::string& text);

/** \brief Reads a whole file into a string; throws InputError naming the file when it cannot
  * be opened or read, or is larger than max_bytes. */
std::string
readFile (const std::string& path, std::size_t max_bytes = std::size_t (1) << 34);

/** \brief A whole file, read-only, without a copy where the system allows: memory-mapped
  * (the pages of the page cache, mapped in one call), else read as readFile does. Same
  * checks and messages as readFile. The file must not be truncated while the view lives.
  */
class FileView
{
public:
  explicit FileView (const std::string& path, std::size_t max_bytes = std::size_t (1) << 34);
  ~FileView ();
  FileView (const FileView&) = delete;
  FileView& operator= (const FileView&) = delete;

  /** \brief The file's bytes. */
  std::string_view bytes () const { return {data_, size_}; }

private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  void* map_ = nullptr; ///< the mapping (null when read into copy_)
  std::string copy_;
};

/** \brief True when the path exists and is a regular file. */
bool
isRegularFile (const std::string& path);

/** \brief True when the path exists and is a directory. */
bool
isDirectory (const std::string& path);

/** \brief Size of a file in bytes (throws InputError if it does not exist). */
std::size_t
fileSize (const std::string& path);

/** \brief What a cache key records of an input file: its absolute path, size and modification
  * time (nanoseconds), "path:size:mtime"; a missing file gives "path:missing", an empty path
  * "". A changed file changes every key built on it (the pipeline's stage keys,
  * LanguageFieldEstimator's checkpoint key). */
std::string
fileIdentity (const std::string& path);

} // namespace spnerf
} // namespace pcl
