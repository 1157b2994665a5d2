// pcl_spnerf_batch — a dataset: one pcl_spnerf_segment run per scene of a manifest, run
// locally by GNU parallel or on a cluster as a Slurm job array, and the dataset-level report
// (pooled confusion matrices). See doc/datasets.md.
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include "batch/batch.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

using namespace pcl::spnerf;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace
{
std::string
selfExe ()
{
  std::error_code ec;
  const fs::path p = fs::read_symlink ("/proc/self/exe", ec);
  if (ec)
    throw std::runtime_error ("cannot find this program's path (/proc/self/exe)");
  return p.string ();
}

/** Runs a command line through the shell; its standard output, or InputError naming what. */
std::string
capture (const std::string& command, const std::string& what, int* rc = nullptr)
{
  FILE* f = ::popen (command.c_str (), "r");
  if (!f)
    throw std::runtime_error ("cannot run " + command);
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread (buf, 1, sizeof buf, f)) > 0)
    out.append (buf, n);
  const int status = ::pclose (f);
  const int code = WIFEXITED (status) ? WEXITSTATUS (status) : 128;
  if (rc)
    *rc = code;
  else if (code != 0)
    throw InputError (what, "failed (exit " + std::to_string (code) + "): " + command);
  return out;
}

bool
onPath (const std::string& program)
{
  int rc = 0;
  capture ("command -v " + program + " >/dev/null 2>&1", program, &rc);
  return rc == 0;
}

std::string
defaultSegment ()
{
  return (fs::path (selfExe ()).parent_path () / "pcl_spnerf_segment").string ();
}

/** The segment program runs the scenes (run, exec, and slurm's estimates and tasks); the report
  * reads the run folders and needs none. */
void
requireSegment (const std::string& segment)
{
  require (access (segment.c_str (), X_OK) == 0, segment, "pcl_spnerf_segment not found or not executable (--segment)");
}

/** The largest memory estimate of the scenes (pcl_spnerf_segment --estimate-memory), MiB;
  * a scene whose estimate fails is reported and left out (its task will fail and be reported). */
double
estimateMemory (const batch::BatchManifest& m, const std::string& segment)
{
  double worst = 0;
  const fs::path dir = fs::path (m.batchDir ()) / "estimates";
  fs::create_directories (dir);
  for (std::size_t i = 0; i < m.scenes.size (); ++i) {
    const std::string out = (dir / (m.scenes[i].name + ".json")).string ();
    const std::string log = (dir / (m.scenes[i].name + ".log")).string ();
    std::vector<std::string> argv = {segment};
    argv.insert (argv.end (), m.scenes[i].args.begin (), m.scenes[i].args.end ());
    argv.insert (argv.end (), {"--estimate-memory", out});
    int rc = 0;
    capture (batch::shellJoin (argv) + " > " + batch::shellJoin ({log}) + " 2>&1", "estimate", &rc);
    if (rc != 0 || !isRegularFile (out)) {
      std::cout << "  " << m.scenes[i].name << ": no memory estimate (exit " << rc << ", see " << log
                << "); its task will report the error\n";
      continue;
    }
    const double mib = json::parse (readFile (out, 1 << 20)).at ("memory_estimate_mib").get<double> ();
    std::cout << "  " << m.scenes[i].name << ": memory estimate " << int (mib) << " MiB\n";
    worst = std::max (worst, mib);
  }
  return worst;
}

/** One line per scene run: what exec prints (GNU parallel collects it) and the sequential run. */
std::string
statusLine (const batch::SceneStatus& s)
{
  return s.name + ": " + (s.skipped ? std::string ("done (skipped, already finished)") : s.status) + " (exit " +
         std::to_string (s.exit_code) + ", " + std::to_string (std::lround (s.seconds)) + " s, log " + s.log + ")" +
         (s.error.empty () ? "" : " " + s.error) + "\n";
}

std::string
sbatchSubmit (const std::vector<std::string>& argv)
{
  std::string id = capture (batch::shellJoin (argv), "sbatch");
  id = id.substr (0, id.find_first_of (";\n"));
  require (!id.empty () && std::all_of (id.begin (), id.end (), ::isdigit), "sbatch",
           "unexpected job id \"" + id + "\"");
  return id;
}
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_batch", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    cli.description (
        "Runs pcl_spnerf_segment over the scenes of a manifest (doc/datasets.md) and reports the dataset:\n"
        "  pcl_spnerf_batch run MANIFEST -j 2        locally (GNU parallel when installed)\n"
        "  pcl_spnerf_batch slurm MANIFEST --submit  a Slurm job array + a dependent report job\n"
        "  pcl_spnerf_batch report MANIFEST          OUTPUT_ROOT/report.{json,md}, per_class_iou.png\n"
        "Exit: 0 ok (run: every scene done), 1 a scene failed or runtime failure, 2 usage or bad input "
        "(a bad manifest is refused before anything runs).");
    cli.require_subcommand (1);
    std::string manifest, segment, protocol = "opennerf", split, time_limit, partition, name;
    int jobs = 2, cpus = 2, max_parallel = 0, index = -1;
    double mem = 0;
    bool force = false, sequential = false, submit = false, no_plot = false, resume = false;

    auto* run = cli.add_subcommand ("run", "run every scene locally, then write the report");
    auto* slurm = cli.add_subcommand ("slurm", "write (and with --submit submit) the Slurm array and report jobs");
    auto* report = cli.add_subcommand ("report", "pool the finished scenes into OUTPUT_ROOT/report.json and report.md");
    auto* exec = cli.add_subcommand ("exec", "run one scene (what run's GNU parallel and each Slurm task call)");
    for (CLI::App* sub : {run, slurm, report, exec}) {
      sub->add_option ("manifest", manifest, "the scene manifest (JSON)")->required ();
      sub->add_option ("--segment", segment, "pcl_spnerf_segment to run (default: beside this program)");
    }
    run->add_option ("-j,--jobs", jobs, "scenes at a time")->capture_default_str ()->check (CLI::Range (1, 1024));
    run->add_flag ("--force", force, "rerun scenes that are done");
    run->add_flag ("--sequential", sequential, "do not use GNU parallel even when it is installed");
    slurm->add_flag ("--submit", submit, "submit the array and the report job (sbatch)");
    slurm->add_option ("--cpus", cpus, "CPUs per task")->capture_default_str ()->check (CLI::Range (1, 4096));
    slurm->add_option ("--mem", mem, "memory per task in MiB (default: the largest scene's estimate x 1.25 + 256)")
        ->check (CLI::PositiveNumber);
    slurm->add_option ("--time", time_limit, "time limit per task (sbatch --time)");
    slurm->add_option ("--partition", partition, "partition (default: the cluster's default)");
    slurm->add_option ("--max-parallel", max_parallel, "tasks running at once (array %N; 0 = no limit)")
        ->check (CLI::Range (0, 100000));
    report->add_option ("--protocol", protocol, "opennerf | openscene")->capture_default_str ();
    report->add_option ("--split", split, "class split JSON (head / common / tail), as pcl_spnerf_eval --split");
    report->add_flag ("--no-plot", no_plot, "do not write per_class_iou.png");
    auto* idx = exec->add_option ("--index", index, "scene index (0-based, Slurm's SLURM_ARRAY_TASK_ID)")
                    ->check (CLI::NonNegativeNumber);
    auto* nm = exec->add_option ("--name", name, "scene name");
    idx->excludes (nm);
    exec->add_flag ("--resume", resume, "continue an interrupted training from its checkpoint");
    exec->add_flag ("--force", force, "rerun the scene even when it is done");
    cli.parse (argc, argv);
    if (segment.empty ())
      segment = defaultSegment ();
    const batch::BatchManifest m = batch::parseBatchManifest (manifest); // in-process, nothing written
    if (!*report)
      requireSegment (segment);

    if (*exec) {
      if (index < 0 && name.empty ())
        throw CLI::ValidationError ("exec", "give --index or --name");
      const std::size_t i = !name.empty () ? m.indexOf (name) : std::size_t (index);
      require (i < m.scenes.size (), "--index",
               std::to_string (i) + " is past the last scene (" + std::to_string (m.scenes.size ()) + " scenes)");
      const batch::SceneStatus s = batch::runScene (m, i, segment, resume, force);
      std::cout << statusLine (s) << std::flush;
      return s.exit_code;
    }
    if (*report) {
      batch::BatchReportOptions ro;
      ro.protocol = protocol;
      ro.split_path = split;
      ro.plot = !no_plot;
      const json r = batch::writeBatchReport (m, ro);
      std::cout << batch::formatBatchTable (r) << "report: " << (fs::path (m.output_root) / "report.md").string ()
                << "\n";
      return app::kExitOk;
    }
    if (*slurm) {
      batch::SlurmOptions so;
      so.cpus_per_task = cpus;
      so.time_limit = time_limit;
      so.partition = partition;
      so.max_parallel = max_parallel;
      so.batch_exe = selfExe ();
      so.segment_exe = fs::absolute (segment).string ();
      if (mem > 0)
        so.mem_mib = mem;
      else {
        std::cout << "[slurm] memory estimates (pcl_spnerf_segment --estimate-memory):\n";
        const double worst = estimateMemory (m, segment);
        require (worst > 0, manifest, "no scene gave a memory estimate; give --mem");
        so.mem_mib = std::ceil (worst * 1.25 + 256);
      }
      const auto scripts = batch::writeSlurmScripts (m, so);
      std::cout << "[slurm] " << m.scenes.size () << " tasks, " << so.cpus_per_task << " CPUs and " << int (so.mem_mib)
                << " MiB each: " << scripts.first << "\n[slurm] report job: " << scripts.second << "\n";
      if (submit) {
        const std::string array = sbatchSubmit ({"sbatch", "--parsable", scripts.first});
        const std::string rep =
            sbatchSubmit ({"sbatch", "--parsable", "--dependency=afterany:" + array, scripts.second});
        const std::string jobs_file = (fs::path (m.batchDir ()) / "slurm" / "jobs.json").string ();
        writeTextFileAtomic (jobs_file, json ({{"array", array}, {"report", rep}}).dump (2) + "\n");
        std::cout << "[slurm] submitted array job " << array << " and report job " << rep << " (afterany:" << array
                  << "); " << jobs_file << "\n";
      }
      else
        std::cout << "[slurm] submit with: sbatch " << scripts.first << " (then the report with "
                  << "--dependency=afterany:<array job id>), or rerun with --submit\n";
      return app::kExitOk;
    }

    // run: GNU parallel drives `pcl_spnerf_batch exec` per scene; without it, one by one.
    fs::create_directories (m.batchDir ());
    std::ostringstream cmds;
    for (const auto& s : m.scenes) {
      std::vector<std::string> a = {segment};
      a.insert (a.end (), s.args.begin (), s.args.end ());
      cmds << batch::shellJoin (a) << "\n";
    }
    writeTextFileAtomic ((fs::path (m.batchDir ()) / "commands.txt").string (), cmds.str ());
    const bool use_parallel = !sequential && onPath ("parallel");
    std::cout << "[batch] " << m.scenes.size () << " scenes -> " << m.output_root << " ("
              << (use_parallel ? "GNU parallel -j " + std::to_string (jobs) : std::string ("one by one")) << ")\n"
              << std::flush;
    if (use_parallel) {
      std::vector<std::string> a = {"parallel",
                                    "--will-cite",
                                    "--halt",
                                    "never",
                                    "-j",
                                    std::to_string (jobs),
                                    "--joblog",
                                    (fs::path (m.batchDir ()) / "joblog.tsv").string (),
                                    "--line-buffer",
                                    selfExe (),
                                    "exec",
                                    m.path,
                                    "--segment",
                                    segment,
                                    "--resume",
                                    "--index",
                                    "{}"};
      if (force)
        a.push_back ("--force");
      a.push_back (":::");
      for (std::size_t i = 0; i < m.scenes.size (); ++i)
        a.push_back (std::to_string (i));
      int rc = 0;
      std::cout << capture (batch::shellJoin (a) + " < /dev/null", "parallel", &rc) << std::flush;
    }
    else
      for (std::size_t i = 0; i < m.scenes.size (); ++i) {
        std::cout << statusLine (batch::runScene (m, i, segment, true, force)) << std::flush;
      }
    const json r = batch::writeBatchReport (m, batch::BatchReportOptions ());
    std::cout << batch::formatBatchTable (r) << "report: " << (fs::path (m.output_root) / "report.md").string ()
              << "\n";
    return r.at ("scenes_failed").get<int> () == 0 ? app::kExitOk : app::kExitFailure;
  });
}
