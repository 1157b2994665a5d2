// Stage 1: superpoints (SupervoxelGraphCut) → cache/superpoints.txt.
#include "stages.h"

#include <pcl/Vertices.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/common/progress.h>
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
using Cut = SupervoxelGraphCut<PointT, PointT>;

/** The graph cut over the cloud as the stage runs it: its mesh graph when it has faces, the
  * config's parameters, the library defaults for the others. */
void
configureCut (Cut& cut, const SuperpointsConfig& sp, const Inputs& in)
{
  cut.setInputCloud (in.pcl_cloud);
  if (!in.cloud.normals.empty ())
    cut.setInputNormals (in.pcl_cloud);
  if (in.cloud.hasFaces ()) // flat triangles, not one pcl::Vertices per face (same graph)
    cut.setTriangles (std::make_shared<const Cut::Triangles> (in.cloud.triangles));
  sp.applyTo (cut);
}

/** What the cut computes with: every parameter as the cut holds it. */
json
cutSettings (const Cut& cut, const Inputs& in)
{
  return {{"k_threshold", cut.getKThreshold ()},
          {"min_segment_size", cut.getMinSegmentSize ()},
          {"max_segment_size", cut.getEffectiveMaxSegmentSize ()},
          {"graph", int (cut.getGraph ())},
          {"k", cut.getK ()},
          {"radius", cut.getRadius ()},
          {"normal_k", cut.getNormalK ()},
          {"mesh", in.cloud.hasFaces ()},
          {"normals", !in.cloud.normals.empty ()}};
}

std::vector<int>
computeSuperpoints (Cut& cut, std::size_t n)
{
  std::vector<pcl::PointIndices> clusters;
  cut.segment (clusters);
  std::vector<int> labels (n, -1);
  for (std::size_t s = 0; s < clusters.size (); ++s)
    for (int i : clusters[s].indices)
      labels[std::size_t (i)] = int (s);
  return labels;
}
} // namespace

StageInputs
superpointInputs (const RunSpec& spec, const Inputs& in)
{
  Cut cut;
  configureCut (cut, spec.superpoints, in);
  StageInputs s;
  s.settings = cutSettings (cut, in);
  s.files = {in.cloud_path};
  return s;
}

Superpoints
superpointStage (Job& job, const Inputs& in)
{
  const auto t0 = Clock::now ();
  const std::string cache = job.path ("cache/superpoints.txt");
  Stage<std::vector<int>> stage;
  stage.name = "superpoints";
  Cut cut;
  configureCut (cut, job.spec.superpoints, in);
  const int max_size = cut.getEffectiveMaxSegmentSize ();
  stage.inputs = superpointInputs (job.spec, in);
  stage.outputs = {cache};
  stage.load = [&] (const json& entry) -> std::optional<std::vector<int>> {
    std::vector<int> labels = eval::readLabelFile (cache);
    if (labels.size () != in.cloud.size ())
      return std::nullopt;
    job.log << "[superpoints] up to date (" << entry.value ("count", 0) << " superpoints)\n";
    return labels;
  };
  stage.run = [&] (json& entry) {
    std::vector<int> labels = computeSuperpoints (cut, in.cloud.size ());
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
  sp.key = stage.inputs.key ();
  job.report.superpoints = SuperpointsReport{sp.clusters.size (), max_size};
  return sp;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
