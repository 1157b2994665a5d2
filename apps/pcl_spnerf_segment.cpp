// pcl_spnerf_segment — the main job: a scene folder in, a labeled point cloud out
// (superpoints → features → training → merging → outputs; see doc/tutorial.md). Its options are
// the run specification's "run" and "demo" keys (pipeline/run_spec.h, apps/common/spec_options.h).
#include "common/app_main.h"
#include "spec/spec_options.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/pipeline/run_spec.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>

#include <nlohmann/json.hpp>

#include <iostream>

using namespace pcl::spnerf;
using json = nlohmann::json;

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_segment", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    cli.description ("SPNeRF open-vocabulary 3D segmentation: labels every point of a scene's cloud with one of the "
                     "given classes.\n"
                     "  pcl_spnerf_segment SCENE_DIR --format replica --classes names.txt --out OUT_DIR "
                     "--clip-weights open_clip_model.safetensors\n"
                     "  pcl_spnerf_segment --demo OUT_DIR   (built-in demo scene, simulated features)\n"
                     "Outputs in OUT_DIR: labels.txt, labeled.ply, superpoints.ply, field.bin, embeddings.bin, "
                     "report.json, report.md, renders/. Finished stages are skipped when nothing they read changed. "
                     "Every option is a key of the run specification (doc/parameters.md). "
                     "Exit: 0 ok, 1 runtime failure, 2 usage or bad input.");
    const app::RunSpecOptions options (cli);
    cli.parse (argc, argv);
    const pipeline::RunSpec spec = pipeline::RunSpec::fromJson (options.given (), "command line");
    app::setThreads (spec.run.threads);
    const pipeline::SegmentResult r = pipeline::runSegmentation (spec, std::cout);
    if (!spec.run.estimate_memory.empty ()) {
      const double mib = r.report.memory_estimate_mib.value_or (0.0);
      writeTextFileAtomic (spec.run.estimate_memory, json ({{"memory_estimate_mib", mib},
                                                            {"parts_mib", r.report.memory_estimate_parts_mib},
                                                            {"frames", r.report.inputs.frames},
                                                            {"points", r.report.inputs.points}})
                                                             .dump (2) +
                                                         "\n");
      std::cout << "memory estimate: " << mib << " MiB -> " << spec.run.estimate_memory << "\n";
    }
    return app::kExitOk;
  });
}
