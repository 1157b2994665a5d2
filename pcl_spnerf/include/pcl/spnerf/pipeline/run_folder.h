/*
 * pcl_spnerf — a run folder (pcl_spnerf_segment's OUT_DIR): the names of its files and a typed
 * reader of what it holds, for the programs that read finished runs (pcl_spnerf_query,
 * pcl_spnerf_view, pcl_spnerf_batch report, examples/query_field).
 */
#pragma once

#include <pcl/spnerf/pipeline/run_report.h>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** \brief The files of a run folder and what its report says. */
class RunFolder
{
public:
  static constexpr const char* kLabels = "labels.txt";
  static constexpr const char* kLabeledPly = "labeled.ply";
  static constexpr const char* kSuperpointsPly = "superpoints.ply";
  static constexpr const char* kField = "field.bin";
  static constexpr const char* kEmbeddings = "embeddings.bin"; ///< superpoint embeddings (queries)
  static constexpr const char* kText = "text_embeddings.bin";  ///< class + negative embeddings
  static constexpr const char* kClasses = "classes.txt";
  static constexpr const char* kReportJson = "report.json";
  static constexpr const char* kReportMd = "report.md";
  static constexpr const char* kRenders = "renders";
  static constexpr const char* kManifest = "stages.json"; ///< the stage keys
  static constexpr const char* kLock = ".lock";
  static constexpr const char* kCache = "cache"; ///< superpoints, features, the training checkpoint

  explicit RunFolder (std::string dir);
  const std::string& dir () const { return dir_; }
  /** \brief dir / name. */
  std::string path (const std::string& name) const;
  /** \brief path (name) when it is a file; else InputError naming it and what it is for. */
  std::string existing (const std::string& name, const std::string& what) const;
  /** \brief The class names of classes.txt (id = line index). */
  std::vector<std::string> classNames () const;
  /** \brief What report.json says (InputError when it is missing or malformed). */
  RunSummary summary () const;

private:
  std::string dir_;
};

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
