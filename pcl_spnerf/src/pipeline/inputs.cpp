// The scene: its frames, cloud, class names and ground truth (first stage of the job).
#include "stages.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/io/ply.h>

#include <filesystem>
#include <limits>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
Inputs
readInputs (const RunSpec& spec, std::ostream& log)
{
  const RunOptions& o = spec.run;
  Inputs in;
  io::SceneLoadOptions load;
  load.scene = o.scene;
  load.stride = o.stride;
  load.max_frames = o.max_frames;
  in.scene = io::loadScene (o.scene_dir, io::parseDatasetFormat (o.format), load);
  require (!in.scene.images.empty (), o.scene_dir, "the scene has no frames");
  in.cloud_path = in.scene.geometryPath (o.cloud);
  require (!in.cloud_path.empty (), o.scene_dir, "no point cloud or mesh found in the scene; pass --cloud");
  require (isRegularFile (in.cloud_path), in.cloud_path, "point cloud file not found");
  in.cloud = io::readPointCloud (in.cloud_path);
  require (in.cloud.size () >= 2, in.cloud_path, "the cloud has fewer than 2 points");
  const std::string classes = !o.classes.empty () ? o.classes : in.scene.class_names_path;
  require (!classes.empty (), o.scene_dir, "no class names: pass --classes names.txt (one name per line)");
  in.class_names = io::readClassNames (classes);
  require (!in.class_names.empty (), classes, "no class names in the file");

  // Ground truth: an explicit file, else the cloud's own labels, else the scene's label file.
  const int n = int (in.cloud.size ());
  if (!o.gt.empty ()) {
    in.gt = eval::readLabelFile (o.gt);
    in.gt_source = o.gt;
  }
  else if (!in.cloud.labels.empty ()) {
    in.gt.assign (in.cloud.labels.begin (), in.cloud.labels.end ());
    in.gt_source = in.cloud_path + " (label)";
  }
  else if (!in.scene.point_labels_path.empty () && fs::path (in.scene.point_labels_path).extension () == ".txt") {
    std::vector<int> g = eval::readLabelFile (in.scene.point_labels_path);
    if (int (g.size ()) == n) {
      in.gt = std::move (g);
      in.gt_source = in.scene.point_labels_path;
    }
    else
      log << "note: " << in.scene.point_labels_path << " has " << g.size () << " labels for " << n
          << " points; not evaluating\n";
  }
  if (!in.gt.empty ())
    require (int (in.gt.size ()) == n, in.gt_source,
             "has " + std::to_string (in.gt.size ()) + " labels for a cloud of " + std::to_string (n) + " points");

  in.pcl_cloud = io::toPointCloud<pcl::PointXYZRGBNormal> (in.cloud);
  if (o.holdout_every > 0) { // as pcl_spnerf_train (PosedImageSet::splitHoldout)
    auto split = in.scene.images.splitHoldout (o.holdout_every, "--holdout-every");
    in.heldout = std::move (split.heldout);
    in.scene.images = std::move (split.train);
  }
  return in;
}

Inputs
loadInputs (Job& job)
{
  std::ostream& log = job.log;
  const StageTimer timer (job, "load");
  Inputs in = readInputs (job.spec, log);
  InputsReport& r = job.report.inputs;
  r.scene = job.run ().scene_dir;
  r.format = io::toString (io::parseDatasetFormat (job.run ().format));
  if (job.run ().holdout_every > 0)
    r.heldout_views = in.heldout.size ();
  r.points = in.cloud.size ();
  r.frames = in.scene.images.size ();
  r.cloud = in.cloud_path;
  r.classes = in.class_names;
  log << "[load] " << in.scene.images.size () << " views " << in.scene.images.frame (0).camera.width << "x"
      << in.scene.images.frame (0).camera.height << ", " << in.cloud.size () << " points ("
      << fs::path (in.cloud_path).filename ().string () << "), " << in.class_names.size () << " classes"
      << (in.gt.empty () ? ", no ground truth" : ", ground truth from " + in.gt_source) << "\n";
  return in;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
