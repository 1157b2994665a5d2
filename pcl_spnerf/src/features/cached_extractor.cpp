#include <pcl/spnerf/features/cached_extractor.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace pcl
{
namespace spnerf
{

namespace features
{
namespace
{
constexpr char kMagic[8] = {'S', 'P', 'N', 'F', 'E', 'A', 'T', 'C'};

std::string
safeName (const std::string& s)
{
  std::string o;
  for (char c : s)
    o += (std::isalnum (static_cast<unsigned char> (c)) || c == '-' || c == '_') ? c : '_';
  return o.empty () ? "features" : o.substr (0, 40);
}
} // namespace

CachedFeatureExtractor::CachedFeatureExtractor (FeatureExtractor::ConstPtr inner, std::string cache_dir,
                                                Invalid invalid)
  : inner_ (std::move (inner)), dir_ (std::move (cache_dir)), invalid_ (invalid)
{
  if (!inner_)
    throw std::invalid_argument ("CachedFeatureExtractor: no inner extractor");
  if (dir_.empty ())
    throw InputError ("feature cache", "no cache folder given");
  std::error_code ec;
  std::filesystem::create_directories (dir_, ec);
  if (!isDirectory (dir_))
    throw InputError (dir_, "cannot create the feature cache folder" + (ec ? ": " + ec.message () : std::string ()));
}

std::string
CachedFeatureExtractor::cachePath (const io::PosedImageSet& images, std::size_t i) const
{
  return pathFor (inner_->identity (), inner_->frameIdentity (images, i));
}

std::string
CachedFeatureExtractor::pathFor (const std::string& identity, const std::string& frame) const
{
  const std::string key = "v" + std::to_string (kFormatVersion) + "\n" + identity + "\n" + frame;
  char hex[17];
  std::snprintf (hex, sizeof (hex), "%016llx", static_cast<unsigned long long> (fnv1a64 (key.data (), key.size ())));
  return dir_ + "/" + safeName (inner_->name ()) + "_" + hex + ".feat";
}

ImageFeatures::ConstPtr
CachedFeatureExtractor::extract (const io::PosedImageSet& images, std::size_t i) const
{
  const std::string identity = inner_->identity ();
  const std::string frame = inner_->frameIdentity (images, i);
  const std::string path = pathFor (identity, frame);
  if (isRegularFile (path)) {
    try {
      const std::string payload = readChecksummedFile (path, kMagic, kFormatVersion, "feature cache");
      BinaryReader in (payload, path);
      if (in.getString () != identity)
        in.fail ("cache entry of another extractor (identity differs)");
      if (in.getString () != frame)
        in.fail ("cache entry of another image (frame identity differs)");
      ImageFeatures::ConstPtr f = inner_->deserialize (in);
      if (!f || !in.atEnd ())
        in.fail ("trailing data after the features");
      if (f->dim () != inner_->dim ())
        in.fail ("features of dimension " + std::to_string (f->dim ()) + ", the extractor gives " +
                 std::to_string (inner_->dim ()));
      ++hits_;
      return f;
    }
    catch (const std::exception& e) {
      ++rejected_;
      std::string problem = e.what ();
      if (problem.compare (0, path.size () + 2, path + ": ") == 0)
        problem = problem.substr (path.size () + 2);
      if (invalid_ == Invalid::Throw)
        throw InputError (path, "invalid feature cache file: " + problem + " (delete it to recompute the features)");
      warn (path + ": invalid feature cache file, recomputed: " + problem);
    }
  }
  ImageFeatures::ConstPtr f = inner_->extract (images, i);
  ++computed_;
  BinaryWriter out;
  out.putString (identity);
  out.putString (frame);
  if (f && f->serialize (out)) {
    try {
      writeChecksummedFile (path, kMagic, kFormatVersion, out.bytes ());
    }
    catch (const std::exception& e) {
      warn (std::string ("feature cache not written: ") + e.what ());
    }
  }
  return f;
}

void
CachedFeatureExtractor::warn (std::string message) const
{
  std::lock_guard<std::mutex> lock (mutex_);
  if (warnings_.size () < 100)
    warnings_.push_back (std::move (message));
}

CachedFeatureExtractor::Stats
CachedFeatureExtractor::stats () const
{
  Stats s;
  s.hits = hits_.load ();
  s.computed = computed_.load ();
  s.rejected = rejected_.load ();
  return s;
}

std::vector<std::string>
CachedFeatureExtractor::warnings () const
{
  std::lock_guard<std::mutex> lock (mutex_);
  return warnings_;
}

} // namespace features
} // namespace spnerf
} // namespace pcl
