// pcl_spnerf_query — relevancy of text queries for every point of a processed scene, from the
// cached superpoint embeddings of a pcl_spnerf_segment run (no field evaluation: one pass over
// the embeddings). Several texts per call (positional, or one per line with --stdin) share one
// load. The first call on a folder writes query_index.bin (half-precision embeddings, the
// negatives' part of the relevancy, the point -> superpoint map; merging/query_index.h) and
// every later call memory-maps it.
#include "common/app_main.h"

#include <pcl/point_types.h>
#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/text_encoder.h>
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/merging/query_index.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/pipeline/run_folder.h>
#include <pcl/spnerf/superpoints/labels.h>
#include <pcl/spnerf/viz/headless_display.h>
#include <pcl/spnerf/viz/render.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

using namespace pcl::spnerf;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace
{
constexpr const char* kQueryIndex = "query_index.bin";

double
ms (Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
}

/** The k-th output name of n: the name itself for one query, else stem_k.ext. */
std::string
nthPath (const std::string& path, std::size_t k, std::size_t n)
{
  if (path.empty () || n == 1)
    return path;
  const fs::path p (path);
  return (p.parent_path () / (p.stem ().string () + "_" + std::to_string (k) + p.extension ().string ())).string ();
}

bool
newerThan (const std::string& a, const std::vector<std::string>& others)
{
  std::error_code ec;
  const auto ta = fs::last_write_time (a, ec);
  if (ec)
    return false;
  for (const auto& o : others) {
    const auto to = fs::last_write_time (o, ec);
    if (ec || to > ta)
      return false;
  }
  return true;
}

/** The run's merge parameters (temperature, scale selection) from report.json, as the run used. */
merging::MergeParams
runMergeParams (const std::string& dir)
{
  merging::MergeParams mp; // the run's temperature, scale rule and calibration (its report)
  const pipeline::RunFolder folder (dir);
  if (!isRegularFile (folder.path (pipeline::RunFolder::kReportJson)))
    return mp;
  const pipeline::RunSummary run = folder.summary ();
  mp.temperature = run.merge_temperature.value_or (mp.temperature);
  if (run.merge_scale_selection.value_or ("best") == "mean")
    mp.scale_selection = merging::ScaleSelection::Mean;
  mp.calibrated = run.merge_calibrated.value_or (false);
  return mp;
}

/** embeddings.bin, text_embeddings.bin and superpoints.ply, checked against each other. */
struct RunFiles
{
  merging::SuperpointEmbeddings emb;
  io::PlyMesh sp;
};

RunFiles
loadRunFiles (const std::string& emb_path, const std::string& sp_path, const merging::TextEmbeddings& te)
{
  RunFiles f;
  f.emb = merging::SuperpointEmbeddings::load (emb_path);
  io::PlyReadOptions ro;
  ro.read_faces = false;
  f.sp = io::readPly (sp_path, ro);
  require (f.sp.labels.size () == f.sp.size (), sp_path, "has no per-point superpoint `label`");
  require (f.emb.dim () == te.classes.cols (), emb_path, "embedding dimension differs from the text embeddings'");
  int nsp = 0;
  for (std::size_t i = 0; i < f.sp.size (); ++i)
    nsp = std::max (nsp, f.sp.labels[i] + 1);
  require (nsp == f.emb.superpoints (), emb_path,
           "has " + std::to_string (f.emb.superpoints ()) + " superpoints, " + sp_path + " has " +
               std::to_string (nsp));
  return f;
}
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_query", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    std::string dir, out, png, weights, config, labels_out;
    std::vector<std::string> texts;
    bool from_stdin = false, legacy = false;
    float threshold = std::numeric_limits<float>::quiet_NaN ();
    cli.description (
        "Relevancy of texts for every point of a scene processed by pcl_spnerf_segment (method spnerf), from "
        "its cached superpoint embeddings; writes a PLY per text coloured as a heat map (float property "
        "`relevancy`). Several texts (positional, or one per line on stdin with --stdin) share one load; with "
        "more than one, the k-th text (from 0) goes to OUT_k.ply. Class names of the run are answered from the "
        "run's own text embeddings; other texts need the CLIP weights the run used (--clip-weights). The first "
        "call on a folder writes " +
        std::string (kQueryIndex) +
        " (half-precision embeddings, memory-mapped by later calls). Exit: 0 ok, 1 runtime failure, 2 usage or "
        "bad input.");
    cli.add_option ("out_dir", dir, "output folder of pcl_spnerf_segment")->required ()->check (CLI::ExistingDirectory);
    cli.add_option ("text", texts, "the queries, e.g. \"a red chair\" sofa");
    cli.add_flag ("--stdin", from_stdin, "read further texts from standard input, one per line (empty lines skipped)");
    cli.add_option ("--out", out, "relevancy PLY to write (OUT_k.ply for the k-th of several texts)")->required ();
    cli.add_option ("--labels", labels_out,
                    "also write, per point, the index of the most relevant text (-1: in no superpoint)");
    cli.add_option ("--threshold", threshold, "points below this relevancy are drawn grey (default: none)");
    cli.add_option ("--png", png, "also render the heat map to this PNG (offscreen; PNG_k.png for several)");
    cli.add_option ("--clip-weights", weights, "CLIP weights to encode a text that is not a class name");
    cli.add_option ("--clip-config", config, "CLIP model config (default: beside the weights)");
    cli.add_flag ("--legacy", legacy,
                  "answer from embeddings.bin and superpoints.ply in float (the path before the query index; slower, "
                  "for comparison)");
    cli.parse (argc, argv);
    if (from_stdin) {
      std::string line;
      while (std::getline (std::cin, line)) {
        while (!line.empty () && (line.back () == '\r' || line.back () == ' '))
          line.pop_back ();
        if (!line.empty ())
          texts.push_back (line);
      }
    }
    if (texts.empty ())
      throw InputError ("text", "no query text given (positional, or --stdin)");

    const auto t_load = Clock::now ();
    using L = pipeline::RunFolder;
    const std::string emb_path = (fs::path (dir) / L::kEmbeddings).string ();
    const std::string text_path = (fs::path (dir) / L::kText).string ();
    const std::string sp_path = (fs::path (dir) / L::kSuperpointsPly).string ();
    const std::string index_path = (fs::path (dir) / kQueryIndex).string ();
    require (isRegularFile (text_path), text_path, "no text embeddings in this folder");
    const merging::TextEmbeddings te = merging::TextEmbeddings::load (text_path);
    const merging::MergeParams mp = runMergeParams (dir);
    std::vector<std::string> index_sources = {emb_path, text_path, sp_path};
    const std::string report_path = (fs::path (dir) / pipeline::RunFolder::kReportJson).string ();
    if (isRegularFile (report_path)) // the merge's parameters (merge.calibrated changes the index)
      index_sources.push_back (report_path);
    const bool index_fresh = !legacy && isRegularFile (index_path) && newerThan (index_path, index_sources);
    if (!index_fresh) {
      require (isRegularFile (emb_path), emb_path,
               "no superpoint embeddings: run pcl_spnerf_segment --method spnerf on this folder first");
      require (isRegularFile (sp_path), sp_path, "no superpoints in this folder");
    }
    std::unique_ptr<RunFiles> run;
    std::unique_ptr<merging::QueryIndex> index;
    std::string note;
    if (index_fresh)
      index.reset (new merging::QueryIndex (merging::QueryIndex::open (index_path)));
    else {
      run.reset (new RunFiles (loadRunFiles (emb_path, sp_path, te)));
      if (!legacy) {
        std::vector<int> lab (run->sp.labels.begin (), run->sp.labels.end ());
        try {
          const auto t_w = Clock::now ();
          if (mp.calibrated) // merge.calibrated: the index holds the embeddings as the merge read them
            for (merging::EmbeddingMatrix& m : run->emb.per_scale)
              merging::removeSharedComponent (m);
          merging::QueryIndex::write (index_path, run->emb, te.negatives, lab, run->sp.positions);
          index.reset (new merging::QueryIndex (merging::QueryIndex::open (index_path)));
          note = "wrote " + index_path + " (" + std::to_string (fileSize (index_path) >> 20) + " MiB) in " +
                 std::to_string (int (ms (t_w))) + " ms; later calls map it";
          run.reset ();
        }
        catch (const std::exception& e) {
          note = std::string ("could not write the query index (") + e.what () + "); answering from " + emb_path;
        }
      }
    }
    if (index)
      require (index->dim () == te.classes.cols (), index_path,
               "embedding dimension differs from the text embeddings'");
    const double load_ms = ms (t_load);
    if (!note.empty ())
      std::printf ("%s\n", note.c_str ());

    // The query embeddings: class names of the run from its own table, others through CLIP.
    const auto t_text = Clock::now ();
    merging::EmbeddingMatrix Q (Eigen::Index (texts.size ()), te.classes.cols ());
    std::vector<std::string> need;
    std::vector<std::size_t> need_row;
    std::vector<bool> is_class (texts.size ());
    for (std::size_t k = 0; k < texts.size (); ++k) {
      const int row = te.find (texts[k]);
      is_class[k] = row >= 0;
      if (row >= 0)
        Q.row (Eigen::Index (k)) = te.classes.row (row);
      else {
        need.push_back (texts[k]);
        need_row.push_back (k);
      }
    }
    if (!need.empty ()) {
      if (te.model.rfind ("simulated", 0) == 0) {
        std::string names;
        for (const auto& n : te.names)
          names += (names.empty () ? "" : ", ") + n;
        throw InputError (text_path,
                          "this run used SIMULATED features, which have text embeddings only for its classes (" +
                              names + "); \"" + need.front () + "\" needs a run with real CLIP features");
      }
      require (!weights.empty (), "--clip-weights",
               "\"" + need.front () + "\" is not a class of the run; give the CLIP weights the run used to encode it");
      const clip::ClipModel model = clip::ClipModel::load (weights, config);
      const merging::EmbeddingMatrix enc = clip::encodeTexts (model, clip::ClipTokenizer (), need);
      require (enc.cols () == Q.cols (), weights, "the model's embedding dimension differs from the run's");
      for (std::size_t j = 0; j < need.size (); ++j)
        Q.row (Eigen::Index (need_row[j])) = enc.row (Eigen::Index (j));
    }
    const double text_ms = ms (t_text);

    // Superpoint relevancy of every query (eq. 6-7, median per superpoint); per point it is the
    // point's superpoint's value, filled in per text as the outputs are written.
    const auto t_query = Clock::now ();
    Eigen::MatrixXf sp_rel;              // index: superpoints x texts
    std::vector<std::vector<float>> rel; // --legacy: per text, per point
    std::vector<Eigen::Vector3f> legacy_positions;
    const float* positions = nullptr;
    std::size_t n_points = 0;
    if (index) {
      sp_rel = index->superpointRelevancy (Q, mp.temperature, mp.scale_selection);
      positions = index->pointPositions ();
      n_points = index->points ();
    }
    else {
      using PointT = pcl::PointXYZ;
      AffinityMerger<PointT> merger;
      merger.setInputCloud (io::toPointCloud<PointT> (run->sp));
      merger.setSuperpoints (superpoints::labelsToClusters (run->sp.labels));
      merger.setNegatives (te.negatives);
      merger.setParams (mp);
      merger.setEmbeddings (std::move (run->emb));
      rel.resize (texts.size ());
      for (std::size_t k = 0; k < texts.size (); ++k)
        rel[k] = merger.computePointRelevancy (Q.row (Eigen::Index (k)));
      legacy_positions = run->sp.positions;
      positions = legacy_positions.empty () ? nullptr : legacy_positions.front ().data ();
      n_points = legacy_positions.size ();
      static_assert (sizeof (Eigen::Vector3f) == 3 * sizeof (float), "packed positions");
    }
    const double query_ms = ms (t_query);

    // Outputs: one PLY (and PNG) per text, then the arg-max labels.
    const auto t_out = Clock::now ();
    io::PlyMesh outp;
    outp.positions.resize (n_points);
    for (std::size_t i = 0; i < n_points; ++i)
      outp.positions[i] = Eigen::Vector3f (positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
    outp.colors.resize (n_points);
    std::vector<float> rk (n_points);
    for (std::size_t k = 0; k < texts.size (); ++k) {
      if (index)
        index->pointRelevancy (sp_rel, int (k), rk.data ());
      else
        rk = rel[k];
      float lo = 1.f, hi = 0.f;
      for (float v : rk)
        if (std::isfinite (v)) {
          lo = std::min (lo, v);
          hi = std::max (hi, v);
        }
      if (hi < lo)
        lo = hi = 0.f;
      std::vector<float>& relv = outp.extra["relevancy"];
      relv.resize (n_points);
      std::size_t above = 0;
      for (std::size_t i = 0; i < n_points; ++i) {
        const float v = rk[i];
        relv[i] = std::isfinite (v) ? v : -1.f;
        const bool keep = std::isfinite (v) && !(v < threshold);
        above += keep && std::isfinite (threshold);
        outp.colors[i] = keep ? viz::heatColor ((v - lo) / std::max (hi - lo, 1e-6f)) : viz::Color{{150, 150, 150}};
      }
      const std::string out_k = nthPath (out, k, texts.size ());
      io::writePly (out_k, outp);
      std::printf ("\"%s\"%s: relevancy %.3f..%.3f over %zu points", texts[k].c_str (),
                   is_class[k] ? " (class of the run)" : "", double (lo), double (hi), n_points);
      if (std::isfinite (threshold))
        std::printf (", %zu at or above %.3f", above, double (threshold));
      std::printf ("; wrote %s\n", out_k.c_str ());
      if (!png.empty ()) {
        viz::HeadlessDisplay display;
        if (!display.available ())
          throw std::runtime_error ("--png: " + display.problem ());
        viz::RenderOptions o;
        o.title =
            "relevancy of \"" + texts[k] + "\"" + (te.model.rfind ("simulated", 0) == 0 ? " (simulated features)" : "");
        std::vector<float> vals (rk.size ());
        for (std::size_t i = 0; i < rk.size (); ++i)
          vals[i] = std::isfinite (rk[i]) ? rk[i] : lo;
        const std::string png_k = nthPath (png, k, texts.size ());
        viz::renderHeatmapPNG (outp.positions, vals, lo, std::max (hi, lo + 1e-6f), "relevancy", o, png_k);
        std::printf ("wrote %s\n", png_k.c_str ());
      }
    }
    if (!labels_out.empty ()) {
      // Per point the first of the most relevant texts (-1: in no superpoint); from the index
      // per superpoint, as every point of a superpoint has its values.
      const auto argmax = [&] (const auto& value) {
        int best = -1;
        float bv = -1.f;
        for (std::size_t k = 0; k < texts.size (); ++k) {
          const float v = value (k);
          if (std::isfinite (v) && v > bv) {
            bv = v;
            best = int (k);
          }
        }
        return best;
      };
      std::vector<int> sp_best;
      if (index)
        for (int sp = 0; sp < index->superpoints (); ++sp)
          sp_best.push_back (argmax ([&] (std::size_t k) { return sp_rel (sp, Eigen::Index (k)); }));
      std::string txt;
      txt.reserve (n_points * 3);
      for (std::size_t i = 0; i < n_points; ++i) {
        const int l = index ? index->pointLabels ()[i] : 0;
        const int best =
            index ? (l >= 0 ? sp_best[std::size_t (l)] : -1) : argmax ([&] (std::size_t k) { return rel[k][i]; });
        txt += std::to_string (best);
        txt += '\n';
      }
      writeTextFileAtomic (labels_out, txt);
      std::printf ("wrote %s (per point, the index of the most relevant of the %zu texts)\n", labels_out.c_str (),
                   texts.size ());
    }
    std::printf ("load %.1f ms (%s), text %.1f ms, query %.2f ms for %zu texts (%.2f ms each), outputs %.1f ms\n",
                 load_ms, index ? "query index" : "embeddings.bin", text_ms, query_ms, texts.size (),
                 query_ms / double (texts.size ()), ms (t_out));
    return app::kExitOk;
  });
}
