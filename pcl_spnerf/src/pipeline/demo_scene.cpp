// The demo scene of a run (run.demo): generated into OUT_DIR/scene unless the same scene is
// already there.
#include "stages.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>

#include <filesystem>
#include <ostream>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

json
demoSceneJson (const simulation::SyntheticSceneConfig& cfg)
{
  return {{"seed", cfg.seed},
          {"width", cfg.width},
          {"height", cfg.height},
          {"views", cfg.views},
          {"points", cfg.points},
          {"layout", cfg.layout},
          {"name", cfg.name},
          {"depth_noise", cfg.depth_noise},
          {"depth_holes", cfg.depth_holes},
          {"pose_jitter_translation", cfg.pose_jitter_translation},
          {"pose_jitter_rotation", cfg.pose_jitter_rotation},
          {"version", 2}};
}

void
ensureDemoScene (const std::string& dir, const simulation::SyntheticSceneConfig& cfg, std::ostream& log)
{
  // Regenerating would change every file time and so invalidate the finished stages.
  const json key = demoSceneJson (cfg);
  const std::string stamp = (fs::path (dir) / "demo_scene.json").string ();
  if (isRegularFile (stamp)) {
    try {
      if (json::parse (readFile (stamp, 1 << 20)) == key) {
        log << "[demo] scene up to date in " << dir << "\n";
        return;
      }
    }
    catch (const std::exception&) {
    }
  }
  log << "[demo] generating the demo scene (" << cfg.layout << ", " << cfg.views << " views " << cfg.width << "x"
      << cfg.height << ", " << cfg.points << " points, seed " << cfg.seed << ") into " << dir << std::endl;
  simulation::writeSyntheticScene (simulation::generateSyntheticScene (cfg), dir);
  writeTextFileAtomic (stamp, key.dump (2) + "\n");
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
