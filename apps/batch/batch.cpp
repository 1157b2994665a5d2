/*
 * pcl_spnerf_batch's runner: manifest, one segment run per scene, dataset-level report.
 */
#include "batch/batch.h"

#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/pipeline/run_folder.h>
#include <pcl/spnerf/pipeline/run_report.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/viz/render.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace batch
{
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace
{
using pipeline::RunFolder;
using pipeline::RunSpec;

/** Keys whose value is a file or folder: resolved against the manifest's folder. Those in
  * kMustExist are checked before anything runs (pipeline::RunSpec checks the config file's
  * contents). */
const std::set<std::string> kPathOptions = {"classes",     "cloud",  "gt",           "clip_weights",
                                            "clip_config", "config", "feature_cache"};
const std::set<std::string> kMustExist = {"classes", "cloud", "gt", "clip_weights", "clip_config", "config"};
/** Set by the batch itself, never by a manifest (scene_dir is a scene's "path", demo its "demo"). */
const std::set<std::string> kReserved = {"out",    "demo",  "scene_dir", "estimate_memory",
                                         "resume", "force", "scene_only"};

std::string
dashed (std::string key)
{
  std::replace (key.begin (), key.end (), '_', '-');
  return key;
}

std::string
underscored (std::string key)
{
  std::replace (key.begin (), key.end (), '-', '_');
  return key;
}

std::string
absoluteFrom (const fs::path& base, const std::string& p)
{
  const fs::path q (p);
  return (q.is_absolute () ? q : base / q).lexically_normal ().string ();
}

/** The options of one scene (shared ∪ scene), checked against the run specification's "run"
  * and "demo" tables: {section: {key: value}}. */
struct OptionChecker
{
  std::string manifest;
  fs::path base;

  std::vector<std::string> names () const
  {
    std::vector<std::string> out;
    for (const auto& f : pipeline::RunOptions::table ().fields ())
      if (!kReserved.count (f.name))
        out.push_back (f.name);
    for (const auto& f : pipeline::DemoOptions::table ().fields ())
      out.push_back (f.name);
    return out;
  }

  void add (const std::string& where, const std::string& key, const json& value, json& into) const
  {
    const std::string name = underscored (key);
    const config::Where w{manifest, where + "." + key};
    if (kReserved.count (name))
      w.fail (std::string ("set by pcl_spnerf_batch, not by a manifest") +
              (name == "out" ? " (the output folder is output_root/name)" : "") +
              (name == "demo" ? " (use \"demo\": true in a scene)" : "") +
              (name == "scene_dir" ? " (use \"path\" in a scene)" : ""));
    const char* section = "run";
    const config::Field<pipeline::RunOptions>* rf = pipeline::RunOptions::table ().find (name);
    const config::Field<pipeline::DemoOptions>* df = rf ? nullptr : pipeline::DemoOptions::table ().find (name);
    if (!rf && !df) {
      std::string hint = config::closestName (name, names ());
      if (hint.empty ())
        hint = config::closestName (key, {"output_root", "options", "scenes", "name", "path", "demo"});
      w.fail ("unknown key" + (hint.empty () ? std::string () : ", did you mean " + hint + "?") +
              " (keys are pcl_spnerf_segment's long options)");
    }
    json v = value;
    if (kPathOptions.count (name)) {
      if (!value.is_string () || value.get<std::string> ().empty ())
        w.fail ("expected a path string, got " + value.dump ());
      v = absoluteFrom (base, value.get<std::string> ());
      if (kMustExist.count (name) && !fs::exists (v.get<std::string> ()))
        w.fail (v.get<std::string> () + " does not exist");
    }
    // The value as the option's table reads it: its type, range and choices.
    if (rf) {
      pipeline::RunOptions scratch;
      rf->read (scratch, v, w, nullptr);
    }
    else {
      section = "demo";
      pipeline::DemoOptions scratch;
      df->read (scratch, v, w, nullptr);
    }
    into[section][name] = v;
  }
};

const std::regex kNamePattern ("[A-Za-z0-9][A-Za-z0-9._-]*");

std::string
lastErrorLine (const std::string& log_path)
{
  std::ifstream in (log_path);
  std::string line, last;
  while (std::getline (in, line))
    if (line.find ("error:") != std::string::npos)
      last = line;
  return last;
}

json
numberOrNull (double v)
{
  return std::isfinite (v) ? json (v) : json (nullptr);
}
} // namespace

std::string
BatchManifest::batchDir () const
{
  return (fs::path (output_root) / "batch").string ();
}

std::string
BatchManifest::logPath (std::size_t i) const
{
  return (fs::path (batchDir ()) / "logs" / (scenes.at (i).name + ".log")).string ();
}

std::string
BatchManifest::statusPath (std::size_t i) const
{
  return (fs::path (batchDir ()) / "status" / (scenes.at (i).name + ".json")).string ();
}

std::size_t
BatchManifest::indexOf (const std::string& name) const
{
  for (std::size_t i = 0; i < scenes.size (); ++i)
    if (scenes[i].name == name)
      return i;
  throw InputError (path, "no scene named \"" + name + "\"");
}

std::string
closestName (const std::string& name, const std::vector<std::string>& candidates)
{
  return config::closestName (name, candidates);
}

std::string
shellJoin (const std::vector<std::string>& argv)
{
  std::string out;
  for (const std::string& a : argv) {
    if (!out.empty ())
      out += ' ';
    const bool plain = !a.empty () && std::all_of (a.begin (), a.end (), [] (char c) {
      return std::isalnum (static_cast<unsigned char> (c)) || std::strchr ("-_./=:,+@%", c);
    });
    if (plain) {
      out += a;
      continue;
    }
    out += '\'';
    for (char c : a)
      out += c == '\'' ? std::string ("'\\''") : std::string (1, c);
    out += '\'';
  }
  return out;
}

BatchManifest
parseBatchManifest (const std::string& path)
{
  require (isRegularFile (path), path, "manifest not found");
  json j;
  try {
    j = json::parse (readFile (path, std::size_t (1) << 26));
  }
  catch (const json::exception& e) {
    throw InputError (path, std::string ("not valid JSON: ") + e.what ());
  }
  require (j.is_object (), path, "expected a JSON object {\"output_root\", \"options\", \"scenes\"}");
  for (const auto& kv : j.items ())
    if (kv.key () != "output_root" && kv.key () != "options" && kv.key () != "scenes") {
      const std::string hint = closestName (kv.key (), {"output_root", "options", "scenes"});
      throw InputError (path, kv.key () + ": unknown key" + (hint.empty () ? "" : ", did you mean " + hint + "?") +
                                  " (output_root, options, scenes)");
    }
  BatchManifest m;
  m.path = fs::absolute (path).lexically_normal ().string ();
  const fs::path base = fs::path (m.path).parent_path ();
  require (j.contains ("output_root") && j["output_root"].is_string () &&
               !j["output_root"].get<std::string> ().empty (),
           path, "output_root: required, a folder path string");
  m.output_root = absoluteFrom (base, j["output_root"].get<std::string> ());

  const OptionChecker check{path, base};
  json shared = json::object ();
  if (j.contains ("options")) {
    require (j["options"].is_object (), path, "options: expected an object of pcl_spnerf_segment options");
    for (const auto& kv : j["options"].items ())
      check.add ("options", kv.key (), kv.value (), shared);
  }
  require (j.contains ("scenes") && j["scenes"].is_array () && !j["scenes"].empty (), path,
           "scenes: required, a non-empty array");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < j["scenes"].size (); ++i) {
    const json& s = j["scenes"][i];
    std::string where = "scenes[" + std::to_string (i) + "]";
    require (s.is_object (), path, where + ": expected an object");
    require (s.contains ("name") && s["name"].is_string (), path, where + ".name: required, a string");
    BatchScene sc;
    sc.name = s["name"].get<std::string> ();
    where += " (\"" + sc.name + "\")";
    require (std::regex_match (sc.name, kNamePattern) && sc.name != "batch", path,
             where + ".name: must be a plain folder name (letters, digits, . _ -; not \"batch\")");
    require (seen.insert (sc.name).second, path,
             where + ".name: duplicate; two scenes would write the same folder " +
                 (fs::path (m.output_root) / sc.name).string ());
    const bool has_path = s.contains ("path");
    const bool demo = s.contains ("demo") && s["demo"].is_boolean () && s["demo"].get<bool> ();
    if (s.contains ("demo") && !s["demo"].is_boolean ())
      throw InputError (path, where + ".demo: expected true or false");
    require (has_path != demo, path, where + ": give exactly one of \"path\" (a scene folder) and \"demo\": true");
    json opts = shared;
    std::string scene_dir;
    for (const auto& kv : s.items ()) {
      if (kv.key () == "name" || kv.key () == "demo")
        continue;
      if (kv.key () == "path") {
        require (kv.value ().is_string (), path, where + ".path: expected a folder path string");
        scene_dir = absoluteFrom (base, kv.value ().get<std::string> ());
        require (fs::is_directory (scene_dir), path, where + ".path: scene folder " + scene_dir + " does not exist");
        continue;
      }
      check.add (where, kv.key (), kv.value (), opts);
    }
    sc.out_dir = (fs::path (m.output_root) / sc.name).string ();
    // The run it describes, checked as pcl_spnerf_segment checks it (config file included).
    json run = opts.value ("run", json::object ());
    if (demo) {
      run["demo"] = true;
      run["out"] = sc.out_dir;
      sc.args = {"--demo", sc.out_dir};
    }
    else {
      run["scene_dir"] = scene_dir;
      run["out"] = sc.out_dir;
      sc.args = {scene_dir, "--out", sc.out_dir};
    }
    try {
      sc.spec = RunSpec::fromJson ({{"run", run}, {"demo", opts.value ("demo", json::object ())}}, path + ": " + where);
    }
    catch (const InputError& e) { // one pcl_spnerf_segment would refuse; name the manifest and scene
      const std::string msg = e.what ();
      if (msg.rfind (path, 0) == 0)
        throw;
      throw InputError (path, where + ": " + msg);
    }
    for (const char* section : {"run", "demo"}) {
      const json keys = opts.value (section, json::object ());
      for (const auto& kv : keys.items ()) {
        if (kv.value ().is_boolean ()) {
          if (kv.value ().get<bool> ())
            sc.args.push_back ("--" + dashed (kv.key ()));
          continue;
        }
        sc.args.push_back ("--" + dashed (kv.key ()));
        sc.args.push_back (config::textOf (kv.value ()));
      }
    }
    m.scenes.push_back (std::move (sc));
  }
  return m;
}

json
statusToJson (const SceneStatus& s)
{
  return {{"name", s.name},         {"status", s.status}, {"exit_code", s.exit_code}, {"seconds", s.seconds},
          {"peak_mib", s.peak_mib}, {"log", s.log},       {"error", s.error},         {"command", s.command}};
}

SceneStatus
readSceneStatus (const BatchManifest& m, std::size_t i)
{
  SceneStatus s;
  s.name = m.scenes.at (i).name;
  s.log = m.logPath (i);
  const std::string p = m.statusPath (i);
  if (!isRegularFile (p)) {
    s.status = "missing";
    return s;
  }
  try {
    const json j = json::parse (readFile (p, 1 << 24));
    s.status = j.at ("status").get<std::string> ();
    s.exit_code = j.at ("exit_code").get<int> ();
    s.seconds = j.at ("seconds").get<double> ();
    s.peak_mib = j.at ("peak_mib").get<double> ();
    s.log = j.at ("log").get<std::string> ();
    s.error = j.at ("error").get<std::string> ();
    s.command = j.at ("command").get<std::string> ();
  }
  catch (const json::exception& e) {
    throw InputError (p, std::string ("malformed status file: ") + e.what ());
  }
  return s;
}

SceneStatus
runScene (const BatchManifest& m, std::size_t i, const std::string& segment_exe, bool resume, bool force)
{
  const BatchScene& sc = m.scenes.at (i);
  std::vector<std::string> argv = {segment_exe};
  argv.insert (argv.end (), sc.args.begin (), sc.args.end ());
  const std::string command = shellJoin (argv); // without --resume: the same scene either way
  if (resume)
    argv.push_back ("--resume");
  const SceneStatus before = readSceneStatus (m, i);
  if (!force && before.status == "done" && before.command == command &&
      isRegularFile (RunFolder (sc.out_dir).path (RunFolder::kLabels)) &&
      isRegularFile (RunFolder (sc.out_dir).path (RunFolder::kReportJson))) {
    SceneStatus s = before;
    s.skipped = true;
    return s;
  }
  const std::string log_path = m.logPath (i);
  fs::create_directories (fs::path (log_path).parent_path ());
  fs::create_directories (fs::path (m.statusPath (i)).parent_path ());
  {
    std::ofstream head (log_path, std::ios::app);
    head << "== pcl_spnerf_batch: " << shellJoin (argv) << "\n";
  }
  const auto t0 = std::chrono::steady_clock::now ();
  const pid_t pid = fork ();
  if (pid < 0)
    throw std::runtime_error ("fork failed: " + std::string (std::strerror (errno)));
  if (pid == 0) {
    const int fd = ::open (log_path.c_str (), O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (fd >= 0) {
      dup2 (fd, 1);
      dup2 (fd, 2);
      close (fd);
    }
    const int devnull = ::open ("/dev/null", O_RDONLY);
    if (devnull >= 0) {
      dup2 (devnull, 0);
      close (devnull);
    }
    std::vector<char*> cargv;
    for (std::string& a : argv)
      cargv.push_back (a.data ());
    cargv.push_back (nullptr);
    execv (cargv[0], cargv.data ());
    std::fprintf (stderr, "error: %s: cannot execute: %s\n", cargv[0], std::strerror (errno));
    _exit (127);
  }
  int wstatus = 0;
  struct rusage ru;
  std::memset (&ru, 0, sizeof ru);
  while (wait4 (pid, &wstatus, 0, &ru) < 0)
    if (errno != EINTR)
      throw std::runtime_error ("wait4 failed: " + std::string (std::strerror (errno)));
  SceneStatus s;
  s.name = sc.name;
  s.log = log_path;
  s.command = command;
  s.seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  s.peak_mib = double (ru.ru_maxrss) / 1024.0; // KiB on Linux
  s.exit_code = WIFEXITED (wstatus) ? WEXITSTATUS (wstatus) : 128 + WTERMSIG (wstatus);
  s.status = s.exit_code == 0 ? "done" : "failed";
  if (s.exit_code != 0) {
    s.error = lastErrorLine (log_path);
    if (s.error.empty ())
      s.error = WIFSIGNALED (wstatus) ? "killed by signal " + std::to_string (WTERMSIG (wstatus))
                                      : "exit status " + std::to_string (s.exit_code);
  }
  writeTextFileAtomic (m.statusPath (i), statusToJson (s).dump (2) + "\n");
  return s;
}

std::pair<std::string, std::string>
writeSlurmScripts (const BatchManifest& m, const SlurmOptions& o)
{
  require (o.cpus_per_task >= 1, "--cpus", "must be at least 1");
  require (o.mem_mib > 0, "--mem", "must be positive");
  const fs::path dir = fs::path (m.batchDir ()) / "slurm";
  fs::create_directories (dir);
  const std::string n = std::to_string (m.scenes.size () - 1);
  std::ostringstream a;
  a << "#!/bin/bash\n"
    << "# One task per scene of " << m.path << " (pcl_spnerf_batch slurm). A requeued task resumes\n"
    << "# its training from the checkpoint (--resume); a finished scene is skipped.\n"
    << "#SBATCH --job-name=pcl_spnerf\n"
    << "#SBATCH --array=0-" << n << (o.max_parallel > 0 ? "%" + std::to_string (o.max_parallel) : "") << "\n"
    << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
    << "#SBATCH --mem=" << int (std::ceil (o.mem_mib)) << "M\n"
    << "#SBATCH --requeue\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --output=" << (dir / "task_%a.out").string () << "\n";
  if (!o.time_limit.empty ())
    a << "#SBATCH --time=" << o.time_limit << "\n";
  if (!o.partition.empty ())
    a << "#SBATCH --partition=" << o.partition << "\n";
  a << "export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-" << o.cpus_per_task << "}\n"
    << "exec " << shellJoin ({o.batch_exe, "exec", m.path, "--segment", o.segment_exe, "--resume", "--index"})
    << " \"$SLURM_ARRAY_TASK_ID\"\n";
  std::ostringstream r;
  r << "#!/bin/bash\n"
    << "# Dataset-level report of " << m.path << "; submitted with --dependency=afterany:<array job>.\n"
    << "#SBATCH --job-name=pcl_spnerf_report\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --mem=1024M\n"
    << "#SBATCH --output=" << (dir / "report.out").string () << "\n";
  if (!o.partition.empty ())
    r << "#SBATCH --partition=" << o.partition << "\n";
  r << "exec " << shellJoin ({o.batch_exe, "report", m.path}) << "\n";
  const std::string ap = (dir / "array.sbatch").string (), rp = (dir / "report.sbatch").string ();
  writeTextFileAtomic (ap, a.str ());
  writeTextFileAtomic (rp, r.str ());
  return {ap, rp};
}

json
writeBatchReport (const BatchManifest& m, const BatchReportOptions& o)
{
  const eval::Protocol protocol = eval::parseProtocol (o.protocol);
  std::vector<std::string> class_names;
  std::string names_from;
  std::unique_ptr<eval::ConfusionMatrix> pooled;
  json scenes = json::array ();
  int done = 0;
  for (std::size_t i = 0; i < m.scenes.size (); ++i) {
    const SceneStatus st = readSceneStatus (m, i);
    json row = {{"name", st.name}, {"status", st.status}, {"log", st.log},       {"miou", nullptr},
                {"macc", nullptr}, {"seconds", nullptr},  {"peak_mib", nullptr}, {"reason", nullptr}};
    if (st.status != "missing") {
      row["seconds"] = st.seconds;
      row["peak_mib"] = st.peak_mib;
      row["exit_code"] = st.exit_code;
    }
    if (st.status == "missing") {
      row["status"] = "failed";
      row["reason"] = "not run (no status file " + m.statusPath (i) + ")";
    }
    else if (st.status != "done")
      row["reason"] = st.error.empty () ? "exit status " + std::to_string (st.exit_code) : st.error;
    else {
      const RunFolder folder (m.scenes[i].out_dir);
      const std::string rp = folder.path (RunFolder::kReportJson);
      const pipeline::RunSummary r = folder.summary ();
      if (!r.confusion) {
        row["status"] = "failed";
        row["reason"] = "no ground truth: " + rp + " has no metrics.confusion";
      }
      else {
        const eval::ConfusionMatrix& cm = *r.confusion;
        if (class_names.empty ()) {
          class_names = r.classes;
          names_from = rp;
          pooled = std::make_unique<eval::ConfusionMatrix> (cm.numClasses ());
        }
        require (r.classes == class_names, rp,
                 "its classes differ from those of " + names_from + " (pool scenes of one class list)");
        pooled->merge (cm, rp);
        const eval::Metrics sm = eval::computeMetrics (cm, protocol);
        row["miou"] = numberOrNull (sm.miou);
        row["macc"] = numberOrNull (sm.macc);
        row["seconds_segment"] = r.seconds_total;
        row["peak_mib"] = r.peak_memory_mib;
        ++done;
      }
    }
    scenes.push_back (row);
  }
  json out;
  out["tool"] = "pcl_spnerf_batch report";
  out["manifest"] = m.path;
  out["protocol"] = eval::protocolName (protocol);
  out["scenes"] = scenes;
  out["scenes_done"] = done;
  out["scenes_failed"] = int (m.scenes.size ()) - done;
  json pooled_json = nullptr;
  eval::Metrics pm;
  if (pooled) {
    std::vector<eval::ClassSplit> splits;
    if (!o.split_path.empty ())
      splits = eval::readSplits (o.split_path, pooled->numClasses ());
    pm = eval::computeMetrics (*pooled, protocol, splits);
    pooled_json = pipeline::metricsToJson (pm, class_names);
    pooled_json["confusion"] = pipeline::confusionToJson (*pooled);
    json sp = json::array ();
    for (const auto& s : pm.splits)
      sp.push_back ({{"name", s.name}, {"miou", numberOrNull (s.miou)}, {"macc", numberOrNull (s.macc)}});
    pooled_json["splits"] = sp;
  }
  out["pooled"] = pooled_json;

  fs::create_directories (m.output_root);
  std::ostringstream md;
  md << "# Dataset report\n\n"
     << "Manifest `" << m.path << "`; " << done << " of " << m.scenes.size () << " scenes pooled ("
     << eval::protocolName (protocol) << " protocol, confusion matrices summed over the scenes).\n\n";
  if (pooled) {
    char line[200];
    std::snprintf (line, sizeof line, "**Pooled: mIoU %.2f, mAcc %.2f**\n\n", 100 * pm.miou, 100 * pm.macc);
    md << line;
    for (const auto& s : pm.splits) {
      std::snprintf (line, sizeof line, "- %s: mIoU %.2f, mAcc %.2f\n", s.name.c_str (), 100 * s.miou, 100 * s.macc);
      md << line;
    }
    if (!pm.splits.empty ())
      md << "\n";
  }
  md << "```\n" << formatBatchTable (out) << "```\n\n";
  if (pooled) {
    md << "| class | IoU | Acc | points |\n|---|---:|---:|---:|\n";
    for (std::size_t c = 0; c < class_names.size (); ++c) {
      char line[200];
      std::snprintf (line, sizeof line, "| %s | %.2f | %.2f | %lld |\n", class_names[c].c_str (), 100 * pm.iou[c],
                     100 * pm.acc[c], static_cast<long long> (pm.gt_count[c]));
      md << line;
    }
    if (o.plot) {
      std::vector<float> v;
      for (double x : pm.iou)
        v.push_back (std::isfinite (x) ? float (x) : 0.f);
      const std::string png = (fs::path (m.output_root) / "per_class_iou.png").string ();
      io::writePNG (png,
                    viz::barChart (v, class_names, "pooled per-class IoU (" + eval::protocolName (protocol) + ")"));
      md << "\n![per-class IoU](per_class_iou.png)\n";
      out["plot"] = png;
    }
  }
  writeTextFileAtomic ((fs::path (m.output_root) / "report.md").string (), md.str ());
  writeTextFileAtomic ((fs::path (m.output_root) / "report.json").string (), out.dump (2) + "\n");
  return out;
}

std::string
formatBatchTable (const json& report)
{
  std::ostringstream os;
  char line[512];
  std::snprintf (line, sizeof line, "%-20s %-7s %7s %7s %9s %9s  %s\n", "scene", "status", "mIoU", "mAcc", "seconds",
                 "peak MiB", "reason / log");
  os << line;
  auto pct = [] (const json& v) {
    return v.is_number () ? std::to_string (100 * v.get<double> ()).substr (0, 5) : std::string ("-");
  };
  auto num = [] (const json& v) {
    return v.is_number () ? std::to_string (int (std::lround (v.get<double> ()))) : std::string ("-");
  };
  for (const json& s : report.at ("scenes")) {
    const std::string why =
        s["reason"].is_string () ? s["reason"].get<std::string> () + "  (" + s["log"].get<std::string> () + ")" : "";
    std::snprintf (line, sizeof line, "%-20s %-7s %7s %7s %9s %9s  %s\n", s["name"].get<std::string> ().c_str (),
                   s["status"].get<std::string> ().c_str (), pct (s["miou"]).c_str (), pct (s["macc"]).c_str (),
                   num (s["seconds"]).c_str (), num (s["peak_mib"]).c_str (), why.c_str ());
    os << line;
  }
  if (report.contains ("pooled") && report["pooled"].is_object ()) {
    std::snprintf (line, sizeof line, "%-20s %-7s %7s %7s\n", "pooled", "", pct (report["pooled"]["miou"]).c_str (),
                   pct (report["pooled"]["macc"]).c_str ());
    os << line;
  }
  return os.str ();
}

} // namespace batch
} // namespace spnerf
} // namespace pcl
