// The resumable stages of pcl_spnerf_segment: the stage manifest (OUT_DIR/stages.json) and a
// Stage (name, what it reads, outputs, run, load) that is skipped when the key of what it reads
// and its outputs are there. Not installed.
#pragma once

#include <pcl/spnerf/common/hash_key.h>
#include <pcl/spnerf/common/resources.h>
#include <pcl/spnerf/io/posed_image_set.h>
#include <pcl/spnerf/pipeline/run_folder.h>
#include <pcl/spnerf/pipeline/run_report.h>
#include <pcl/spnerf/pipeline/run_spec.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using Clock = std::chrono::steady_clock;

inline double
since (Clock::time_point t0)
{
  return std::chrono::duration<double> (Clock::now () - t0).count ();
}

/** The end of a stage in its record: the seconds since t0 and the peak memory so far. */
inline void
recordStageEnd (StageRecord& rec, Clock::time_point t0)
{
  rec.seconds = since (t0);
  rec.peak_memory_mib = peakMemoryMiB ();
}

/** What a stage reads; the runner hashes it into the stage key (StageInputs::key), so a stage
  * reruns exactly when something it reads changed. */
struct StageInputs
{
  /** Keys of the earlier stages whose outputs it reads ({"superpoints": key, ...}). */
  nlohmann::json upstream = nlohmann::json::object ();
  /** Its effective settings: the values it computes with (defaults filled in, recipes applied). */
  nlohmann::json settings = nlohmann::json::object ();
  /** The files it reads (images, depth, labels, cloud): path, size and modification time. */
  std::vector<std::string> files;
  /** What it reads in memory besides: intrinsics, poses, depth scales (exact values). */
  nlohmann::json values = nlohmann::json::object ();

  /** hashKey of all of the above. */
  std::string key () const;
};

/** The frames a stage reads: every image file (colour, depth, labels) into files, every camera,
  * depth camera, depth scale and pose into values[name] (exact floats). */
void
addFrames (StageInputs& in, const std::string& name, const io::PosedImageSet& images);

/** The stage manifest: stage → {key, ...}; written atomically after each stage. A missing or
  * damaged file is an empty manifest (it only costs recomputation). */
class Manifest
{
public:
  explicit Manifest (std::string path);
  /** The stage's entry has this key and every file exists. */
  bool upToDate (const std::string& stage, const std::string& key, const std::vector<std::string>& files) const;
  nlohmann::json& operator[] (const std::string& stage) { return j_[stage]; }
  const nlohmann::json& get (const std::string& stage) const { return j_.at (stage); }
  void erase (const std::string& stage) { j_.erase (stage); }
  void save () const;

private:
  std::string path_;
  nlohmann::json j_ = nlohmann::json::object ();
};

/** What every stage of one run shares: the specification, the run folder, the manifest, the
  * report being filled and the log. */
struct Job
{
  const RunSpec& spec;
  RunFolder folder;
  Manifest manifest;
  RunReport report;
  std::ostream& log;

  const RunOptions& run () const { return spec.run; }
  /** OUT_DIR / name. */
  std::string path (const std::string& name) const { return folder.path (name); }
};

/** A stage of the job: skipped when the manifest holds its key and its outputs exist (and load
  * can read them), else run; either way report.stages[name] gets its seconds, skipped and key. */
template <typename T>
struct Stage
{
  std::string name;                 ///< manifest entry and report["stages"] name
  StageInputs inputs;               ///< what it reads (its key: inputs.key ())
  std::vector<std::string> outputs; ///< the files it writes
  /** Computes and writes the outputs; may add to its manifest entry (which holds "key"). */
  std::function<T (nlohmann::json& entry)> run;
  /** Reads the outputs of a finished run back (entry: its manifest entry); nullopt when they
    * cannot be used, and the stage runs. */
  std::function<std::optional<T> (const nlohmann::json& entry)> load;
};

/** Runs or loads the stage (--force: always runs); skipped (optional) tells which. The stage key
  * is recorded in its manifest entry and in report["stages"][name]["key"]. */
template <typename T>
T
runStage (Job& job, const Stage<T>& s, bool* skipped = nullptr)
{
  const auto t0 = Clock::now ();
  const std::string key = s.inputs.key ();
  StageRecord& rec = job.report.stages[s.name];
  rec.key = key;
  if (!job.run ().force && job.manifest.upToDate (s.name, key, s.outputs))
    if (std::optional<T> r = s.load (job.manifest.get (s.name))) {
      recordStageEnd (rec, t0);
      rec.skipped = true;
      if (skipped)
        *skipped = true;
      return std::move (*r);
    }
  nlohmann::json entry = {{"key", key}};
  T r = s.run (entry);
  job.manifest[s.name] = entry;
  job.manifest.save ();
  recordStageEnd (rec, t0);
  rec.skipped = false;
  if (skipped)
    *skipped = false;
  return r;
}

/** Times a stage that is not cached (report.stages[name].seconds). */
class StageTimer
{
public:
  StageTimer (Job& job, std::string name) : job_ (job), name_ (std::move (name)), t0_ (Clock::now ()) {}
  ~StageTimer () { recordStageEnd (job_.report.stages[name_], t0_); }
  StageTimer (const StageTimer&) = delete;
  StageTimer& operator= (const StageTimer&) = delete;

private:
  Job& job_;
  std::string name_;
  Clock::time_point t0_;
};

/** Temporary files of atomic writes (".name.tmp.PID.N") left by a killed run; safe to delete
  * while holding the folder's lock. */
void
removeStaleTemporaries (const std::string& dir, std::ostream& log);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
