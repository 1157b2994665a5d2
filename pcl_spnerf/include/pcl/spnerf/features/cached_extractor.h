/*
 * pcl_spnerf — an on-disk cache in front of any FeatureExtractor.
 */
#pragma once

#include <pcl/spnerf/features/feature_extractor.h>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{

namespace features
{
/** \brief A FeatureExtractor decorator that stores the features of each frame in a cache
  * folder, so that CLIP features (minutes per scene) are computed once per image.
  *
  * extract(images, i) reads `<cache_dir>/<name>_<hash>.feat` when it exists and is valid, else
  * computes the features with the inner extractor and writes that file atomically
  * (writeChecksummedFile: magic, format version, payload size, CRC-32). The hash — and the
  * strings stored in the file, compared on reading — cover the cache format version
  * (kFormatVersion), the inner extractor's identity() (model and every parameter) and its
  * frameIdentity(images, i) (by default the image file's absolute path, size and modification
  * time, or a hash of an in-memory image), so changed settings or a changed image never reuse
  * a stale entry. A cached result is bit-identical to a fresh one.
  *
  * An entry that is truncated, corrupt, of another format version or for another key is
  * recomputed and overwritten (Invalid::Recompute, the default; the reason is kept in
  * warnings()), or reported as an InputError naming the file (Invalid::Throw). Features
  * whose type cannot be serialised (ImageFeatures::serialize returns false) are returned
  * without caching.
  *
  * Thread safety: extract() may be called concurrently from several threads (and processes)
  * on different frames or the same frame; writes go to unique temporary files renamed into
  * place, so a reader sees either no file or a complete one.
  */
class CachedFeatureExtractor : public FeatureExtractor
{
public:
  /** \brief Version of the cache file format (in the file header and in every key). */
  static constexpr std::uint32_t kFormatVersion = 1;

  /** \brief What to do with an unreadable or inconsistent cache file. */
  enum class Invalid
  {
    Recompute, ///< recompute and overwrite it (reason in warnings())
    Throw      ///< throw InputError naming the file and the problem
  };

  /** \brief Counters of extract() outcomes. */
  struct Stats
  {
    std::size_t hits = 0;     ///< read from the cache
    std::size_t computed = 0; ///< computed by the inner extractor (misses and rejected entries)
    std::size_t rejected = 0; ///< existing cache files that were invalid
  };

  /** \param[in] inner the extractor whose results are cached
    * \param[in] cache_dir folder for the cache files (created when missing)
    * \param[in] invalid handling of invalid cache files */
  CachedFeatureExtractor (FeatureExtractor::ConstPtr inner, std::string cache_dir,
                          Invalid invalid = Invalid::Recompute);

  /** \brief The inner extractor's name, identity, dim and scales: caching does not change the features. */
  std::string name () const override { return inner_->name (); }
  std::string identity () const override { return inner_->identity (); }
  int dim () const override { return inner_->dim (); }
  std::vector<float> scales () const override { return inner_->scales (); }
  ImageFeatures::ConstPtr extract (const io::PosedImageSet& images, std::size_t i) const override;
  std::string frameIdentity (const io::PosedImageSet& images, std::size_t i) const override
  {
    return inner_->frameIdentity (images, i);
  }
  ImageFeatures::ConstPtr deserialize (BinaryReader& in) const override { return inner_->deserialize (in); }

  /** \brief The cache file for frame i (whether or not it exists). */
  std::string cachePath (const io::PosedImageSet& images, std::size_t i) const;
  const FeatureExtractor::ConstPtr& inner () const { return inner_; }
  const std::string& cacheDir () const { return dir_; }
  Stats stats () const;
  /** \brief Rejected cache files and failed cache writes ("<file>: <problem>"), oldest first
    * (at most 100). A failed write does not fail extract(). */
  std::vector<std::string> warnings () const;

private:
  std::string pathFor (const std::string& identity, const std::string& frame) const;
  void warn (std::string message) const;
  FeatureExtractor::ConstPtr inner_;
  std::string dir_;
  Invalid invalid_;
  mutable std::atomic<std::size_t> hits_{0}, computed_{0}, rejected_{0};
  mutable std::mutex mutex_;
  mutable std::vector<std::string> warnings_;
};

} // namespace features
} // namespace spnerf
} // namespace pcl
