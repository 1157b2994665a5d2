/*
 * pcl_spnerf — the whole SPNeRF job over a scene folder, as pcl_spnerf_segment runs it:
 * superpoints → features (cached) → training (resumable) → the method's readout → outputs and
 * evaluation.
 *
 * runSegmentation composes the PCL-style stages — SupervoxelGraphCut → LanguageFieldEstimator
 * → LanguageField → AffinityMerger (or a baseline of pipeline/methods.h) — in one short function
 * (src/pipeline/segment_pipeline.cpp; one file per stage beside it), plus the bookkeeping a
 * long job needs: an output folder lock, a manifest of stage keys so that a stage is skipped
 * when nothing it reads changed (src/pipeline/stage.h), atomic outputs, the estimator's
 * checkpoint for --resume, a memory estimate before loading, and the report written once at
 * the end. The run is a RunSpec (run_spec.h), the folder it writes a RunFolder
 * (run_folder.h), its report a RunReport (run_report.h). examples/full_pipeline makes the same
 * stage calls without the bookkeeping and writes the same labels.txt.
 */
#pragma once

#include <pcl/spnerf/pipeline/run_report.h>
#include <pcl/spnerf/pipeline/run_spec.h>

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
struct SegmentResult
{
  std::vector<int> labels; ///< class per cloud point (−1 = none)
  std::vector<std::string> class_names;
  RunReport report; ///< what report.json holds
};

/** \brief Runs the job and writes spec.run.out (see doc/tutorial.md for the files). Progress
  * goes to log. Throws InputError for bad inputs (naming the file), std::runtime_error
  * otherwise; outputs are written atomically, so an interrupted run never leaves a half-written
  * file. With run.demo the demo scene is generated first (run.scene_only: only that); with
  * run.estimate_memory the run stops after the training's memory estimate
  * (report.memory_estimate_mib), nothing trained. */
SegmentResult
runSegmentation (const RunSpec& spec, std::ostream& log);

/** \brief The keys of the cached stages ("superpoints", "train", "embeddings") a run of spec
  * would compute, from what each reads; nothing is computed or written (the scene must exist).
  * A stage whose key is in the run folder's manifest is skipped. */
std::map<std::string, std::string>
stageKeys (const RunSpec& spec, std::ostream& log);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
