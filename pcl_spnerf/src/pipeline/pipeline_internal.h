// Private pieces of the segmentation pipeline (segment_pipeline.cpp): metrics in the report and
// the output writers. Not installed.
#pragma once

#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/io/posed_image_set.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/affinity.h>
#include <pcl/spnerf/pipeline/segment_config.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>
#include <pcl/spnerf/pipeline/text_embeddings.h>

#include <nlohmann/json.hpp>

#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
/** The metrics as report.json holds them. */
nlohmann::json
metricsToJson (const eval::Metrics& m, const std::vector<std::string>& names);

/** A confusion matrix as report.json holds it (metrics.confusion): {num_classes, counts
  * (row-major, rows = ground truth), no_feature, ignored}. */
nlohmann::json
confusionToJson (const eval::ConfusionMatrix& cm);

/** Reads what confusionToJson wrote; InputError naming source when it is malformed. */
eval::ConfusionMatrix
confusionFromJson (const nlohmann::json& j, const std::string& source);

/** The per-class table printed at the end of a run. */
std::string
formatMetricsTable (const eval::Metrics& m, const std::vector<std::string>& names, bool simulated);

/** Everything the output writers look at. */
struct OutputContext
{
  const SegmentOptions& options;
  const SegmentConfig& config;
  const io::PlyMesh& cloud;
  const std::vector<std::string>& class_names;
  const std::vector<int>& gt;          ///< empty without ground truth
  const std::vector<int>& superpoints; ///< per point
  const std::vector<int>& labels;      ///< per point
  const TextEmbeddings& text;
  const LanguageField* field; ///< null for fusion2d
  const io::PosedImageSet* images;
  const nlohmann::json& curve;      ///< training curve entries
  const Eigen::MatrixXf& relevancy; ///< points × classes (empty when the method has none)
};

/** labels.txt, labeled.ply, superpoints.ply, classes.txt and renders/ (pictures are listed in
  * report["renders"]). */
void
writeOutputs (const OutputContext& ctx, nlohmann::json& report, std::ostream& log);

/** renders/: the pictures of the run; returns {name: relative path, ...}. Pictures that need
  * an X display are skipped with a note when none can be opened. */
nlohmann::json
writeRenders (const OutputContext& ctx, std::ostream& log);

/** report.json and report.md. */
void
writeReports (const OutputContext& ctx, const nlohmann::json& report);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
