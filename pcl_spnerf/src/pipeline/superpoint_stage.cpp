// Stage 1: superpoints (SupervoxelGraphCut) → cache/superpoints.txt.
#include "stages.h"

#include <pcl/Vertices.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/pipeline/progress.h>
#include <pcl/spnerf/superpoints/labels.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <filesystem>
#include <memory>
#include <sstream>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

namespace
{
/** The superpoint stage's parameters in its key: the "superpoints" section as written (so the
  * keys of existing runs stay valid; an unset parameter is the library default). */
std::string
superpointParamsKey (const SegmentConfig& cfg)
{
  return cfg.raw.contains ("superpoints") ? cfg.raw["superpoints"].dump () : json::object ().dump ();
}

std::vector<int>
computeSuperpoints (const SuperpointsConfig& sp, const Inputs& in)
{
  SupervoxelGraphCut<PointT, PointT> cut;
  cut.setInputCloud (in.pcl_cloud);
  if (!in.cloud.normals.empty ())
    cut.setInputNormals (in.pcl_cloud);
  if (in.cloud.hasFaces ()) // flat triangles, not one pcl::Vertices per face (same graph)
    cut.setTriangles (std::make_shared<const SupervoxelGraphCut<PointT, PointT>::Triangles> (in.cloud.triangles));
  sp.applyTo (cut, in.cloud.size (), in.cloud.hasFaces ());
  std::vector<pcl::PointIndices> clusters;
  cut.segment (clusters);
  std::vector<int> labels (in.cloud.size (), -1);
  for (std::size_t s = 0; s < clusters.size (); ++s)
    for (int i : clusters[s].indices)
      labels[std::size_t (i)] = int (s);
  return labels;
}
} // namespace

Superpoints
superpointStage (Job& job, const Inputs& in)
{
  const auto t0 = Clock::now ();
  const std::string cache = job.path ("cache/superpoints.txt");
  Stage<std::vector<int>> stage;
  stage.name = "superpoints";
  const int max_size = job.config.superpoints.effectiveMaxSegmentSize (in.cloud.size (), in.cloud.hasFaces ());
  stage.key = hashKey (fileIdentity (in.cloud_path) + "|" + superpointParamsKey (job.config) +
                       "|mesh=" + std::to_string (in.cloud.hasFaces ()) + "|max=" + std::to_string (max_size));
  stage.outputs = {cache};
  stage.load = [&] (const json& entry) -> std::optional<std::vector<int>> {
    std::vector<int> labels = eval::readLabelFile (cache);
    if (labels.size () != in.cloud.size ())
      return std::nullopt;
    job.log << "[superpoints] up to date (" << entry.value ("count", 0) << " superpoints)\n";
    return labels;
  };
  stage.run = [&] (json& entry) {
    std::vector<int> labels = computeSuperpoints (job.config.superpoints, in);
    std::ostringstream os;
    for (int l : labels)
      os << l << "\n";
    fs::create_directories (fs::path (cache).parent_path ());
    writeTextFileAtomic (cache, os.str ());
    const std::size_t count = superpoints::labelsToClusters (labels).size ();
    entry["count"] = count;
    entry["max_segment_size"] = max_size;
    job.log << "[superpoints] " << count << " superpoints over " << in.cloud.size () << " points ("
            << (in.cloud.hasFaces () ? "mesh graph" : "k-NN graph")
            << (max_size > 0 ? ", at most " + std::to_string (max_size) + " points each" : std::string ()) << ") in "
            << ProgressBar::formatDuration (since (t0)) << "\n";
    return labels;
  };
  Superpoints sp;
  sp.labels = runStage (job, stage);
  sp.clusters = superpoints::labelsToClusters (sp.labels);
  sp.key = stage.key;
  job.report["stages"]["superpoints"]["max_segment_size"] = max_size;
  job.report["superpoints"] = sp.clusters.size ();
  return sp;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
