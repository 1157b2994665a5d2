// The output writers of a run (outputs.cpp, renders.cpp): labels, PLYs, pictures, reports.
// Not installed.
#pragma once

#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/io/posed_image_set.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/affinity.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/pipeline/run_folder.h>
#include <pcl/spnerf/pipeline/run_report.h>
#include <pcl/spnerf/pipeline/run_spec.h>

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
/** Everything the output writers look at. */
struct OutputContext
{
  const RunSpec& spec;
  const RunFolder& folder;
  const io::PlyMesh& cloud;
  const std::vector<std::string>& class_names;
  const std::vector<int>& gt;          ///< empty without ground truth
  const std::vector<int>& superpoints; ///< per point
  const std::vector<int>& labels;      ///< per point
  const merging::TextEmbeddings& text;
  const LanguageField* field; ///< null for fusion2d
  const io::PosedImageSet* images;
  const nlohmann::json& curve;      ///< training curve entries
  const Eigen::MatrixXf& relevancy; ///< points × classes (empty when the method has none)
};

/** labels.txt, labeled.ply, superpoints.ply, classes.txt and renders/ (report.outputs and
  * report.renders list them). */
void
writeOutputs (const OutputContext& ctx, RunReport& report, std::ostream& log);

/** renders/: the pictures of the run; returns {name: relative path, ...}. Pictures that need
  * an X display are skipped with a note when none can be opened. */
nlohmann::json
writeRenders (const OutputContext& ctx, std::ostream& log);

/** What writeRenders adds to the run's peak memory, MiB: the offscreen GL context and VTK's
  * pipelines (measured: +76 MiB of peak over --no-renders on the demo and on Replica, whatever
  * the feature size), the display server started when there is none (Xvfb, ~75 MiB resident,
  * counted because a cluster counts it against the task), and the views figure's features at
  * the tile size (with a field of `dim` features) with VTK's copies of the cloud, less
  * `reusable_bytes` freed before the pictures (the training's batch buffers), which they reuse.
  * \param[in] camera the first frame's (the views figure's tiles follow it) */
double
rendersMemoryMiB (const io::PinholeCamera& camera, std::size_t points, int dim, bool has_field, double reusable_bytes);

/** report.json and report.md. */
void
writeReports (const RunFolder& folder, const RunReport& report);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
