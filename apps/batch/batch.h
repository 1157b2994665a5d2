/*
 * pcl_spnerf_batch's runner (an app-private library, apps/batch/): a scene manifest, one
 * pcl_spnerf_segment run per scene (run by GNU parallel or a Slurm job array, see
 * apps/pcl_spnerf_batch.cpp) and the dataset-level report.
 *
 * The manifest (doc/datasets.md):
 *   {"output_root": "runs/replica",
 *    "options": {"classes": "names.txt", "method": "spnerf", "config": "cfg.json", ...},
 *    "scenes": [{"name": "room0", "path": "/data/Replica", "format": "replica", "scene": "room0"},
 *               {"name": "demo1", "demo": true, "layout": "office", "seed": 3}]}
 * "options" and every scene take the keys of the run specification's "run" and "demo" sections
 * (pipeline::RunSpec: pcl_spnerf_segment's long options, "clip_weights" or "clip-weights"),
 * checked in-process against the same tables; a scene overrides the shared options; relative
 * paths resolve against the manifest's folder. Scene NAME writes OUTPUT_ROOT/NAME — exactly the folder a direct
 * `pcl_spnerf_segment ... --out OUTPUT_ROOT/NAME` would write. The batch's own files live in
 * OUTPUT_ROOT/batch/ (commands, logs, per-scene status, Slurm scripts).
 */
#pragma once

#include <pcl/spnerf/pipeline/run_spec.h>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace batch
{
/** \brief One scene of a manifest, resolved. */
struct BatchScene
{
  std::string name;              ///< folder name under output_root
  std::string out_dir;           ///< OUTPUT_ROOT/NAME (absolute)
  std::vector<std::string> args; ///< pcl_spnerf_segment's arguments (program name not included)
  pipeline::RunSpec spec;        ///< the run they describe, parsed and checked
};

/** \brief A parsed, validated manifest. */
struct BatchManifest
{
  std::string path;        ///< the manifest file (absolute)
  std::string output_root; ///< absolute
  std::vector<BatchScene> scenes;

  std::string batchDir () const;                ///< OUTPUT_ROOT/batch
  std::string logPath (std::size_t i) const;    ///< OUTPUT_ROOT/batch/logs/NAME.log
  std::string statusPath (std::size_t i) const; ///< OUTPUT_ROOT/batch/status/NAME.json
  /** \brief Index of the scene called name; InputError when there is none. */
  std::size_t indexOf (const std::string& name) const;
};

/** \brief Reads and checks a manifest in-process, as pcl_spnerf_segment would check each
  * scene's run (pipeline::RunSpec, its config file included); nothing is written. InputError
  * (naming the manifest, the key path and, for a near miss, the closest known key) for: bad
  * JSON, an unknown or reserved key, a value of the wrong type or range, a missing or duplicate
  * scene name, a name that is not a plain folder name, a scene folder or a named input file
  * that does not exist, an unknown dataset format, a scene that gives both or neither of "path"
  * and "demo", a bad config file, a combination pcl_spnerf_segment refuses.
  * \param[in] path the manifest */
BatchManifest
parseBatchManifest (const std::string& path);

/** \brief The closest name within edit distance 2 (Levenshtein), or "" (error messages). */
std::string
closestName (const std::string& name, const std::vector<std::string>& candidates);

/** \brief A POSIX-shell-quoted command line (for logs and the commands file). */
std::string
shellJoin (const std::vector<std::string>& argv);

/** \brief What runScene() records in OUTPUT_ROOT/batch/status/NAME.json. */
struct SceneStatus
{
  std::string name;
  std::string status; ///< "done", "failed" ("missing" when no status file exists)
  int exit_code = -1;
  double seconds = 0;   ///< wall time of the run
  double peak_mib = 0;  ///< peak resident memory of the segment process (wait4's ru_maxrss)
  std::string log;      ///< the run's log file
  std::string error;    ///< the last "error:" line of the log, when it failed
  std::string command;  ///< the command that ran
  bool skipped = false; ///< this call found the scene finished and ran nothing
};
nlohmann::json
statusToJson (const SceneStatus& s);
/** \brief Reads a status file; a missing file gives status "missing". */
SceneStatus
readSceneStatus (const BatchManifest& m, std::size_t i);

/** \brief Runs scene i: pcl_spnerf_segment with the scene's arguments (plus --resume when
  * asked), stdout and stderr into its log, then writes its status file atomically. A scene
  * whose status is "done" with the same command and whose labels exist is skipped unless
  * force (the segment app itself also skips its finished stages).
  * \param[in] segment_exe path of pcl_spnerf_segment */
SceneStatus
runScene (const BatchManifest& m, std::size_t i, const std::string& segment_exe, bool resume, bool force);

/** \brief Options of the Slurm scripts. */
struct SlurmOptions
{
  int cpus_per_task = 2;
  double mem_mib = 0;      ///< per task (the largest scene's estimate + margin when 0 is given to writeSlurmScripts)
  std::string time_limit;  ///< --time, "" = the partition's default
  std::string partition;   ///< "" = the default partition
  int max_parallel = 0;    ///< array throttle %N (0 = none)
  std::string batch_exe;   ///< pcl_spnerf_batch (absolute)
  std::string segment_exe; ///< pcl_spnerf_segment (absolute)
};

/** \brief The two sbatch scripts: the array (one task per scene, --requeue, each task
  * `pcl_spnerf_batch exec MANIFEST --segment SEGMENT --index $SLURM_ARRAY_TASK_ID --resume`)
  * and the report (`pcl_spnerf_batch report MANIFEST`, to be submitted with
  * --dependency=afterany:ARRAY; it reads the run folders and needs no segment program).
  * Written atomically to OUTPUT_ROOT/batch/slurm/{array,report}.sbatch; returns their paths. */
std::pair<std::string, std::string>
writeSlurmScripts (const BatchManifest& m, const SlurmOptions& o);

/** \brief Options of the dataset-level report. */
struct BatchReportOptions
{
  std::string protocol = "opennerf"; ///< opennerf | openscene (eval::parseProtocol)
  std::string split_path;            ///< class split JSON (eval::readSplits), "" = none
  bool plot = true;                  ///< OUTPUT_ROOT/per_class_iou.png
};

/** \brief Pools the confusion matrices of the finished scenes (each run's report.json
  * metrics.confusion, read through pipeline::RunFolder; points without a prediction are scored
  * as the protocol scores them, eval::computeMetrics) and writes OUTPUT_ROOT/report.json,
  * report.md and the per-class IoU plot. Scenes that failed or have not run are listed with their reason. Returns the JSON:
  * {pooled: {miou, macc, per_class, splits}, scenes: [{name, status, miou, macc, seconds,
  * peak_mib, reason, log}], ...}. */
nlohmann::json
writeBatchReport (const BatchManifest& m, const BatchReportOptions& o);

/** \brief The scene table of a report (name, status, mIoU, mAcc, time, memory, reason). */
std::string
formatBatchTable (const nlohmann::json& report);

} // namespace batch
} // namespace spnerf
} // namespace pcl
