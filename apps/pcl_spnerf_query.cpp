// pcl_spnerf_query — relevancy of a text query for every point of a processed scene, from the
// cached superpoint embeddings of a pcl_spnerf_segment run (no field evaluation: a matrix product).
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
#include <pcl/spnerf/pipeline/run_folder.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/superpoints/labels.h>
#include <pcl/spnerf/viz/headless_display.h>
#include <pcl/spnerf/viz/render.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

using namespace pcl::spnerf;
using Clock = std::chrono::steady_clock;

namespace
{
double
ms (Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
}
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_query", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    std::string dir, text, out, png, weights, config;
    float threshold = std::numeric_limits<float>::quiet_NaN ();
    cli.description (
        "Relevancy of a text for every point of a scene processed by pcl_spnerf_segment (method spnerf), "
        "from its cached superpoint embeddings; writes a PLY coloured as a heat map (float property "
        "`relevancy`). Class names of the run are answered from the run's own text embeddings; other texts "
        "need the CLIP weights the run used (--clip-weights). Exit: 0 ok, 1 runtime failure, 2 usage or bad "
        "input.");
    cli.add_option ("out_dir", dir, "output folder of pcl_spnerf_segment")->required ()->check (CLI::ExistingDirectory);
    cli.add_option ("text", text, "the query, e.g. \"a red chair\"")->required ();
    cli.add_option ("--out", out, "relevancy PLY to write")->required ();
    cli.add_option ("--threshold", threshold, "points below this relevancy are drawn grey (default: none)");
    cli.add_option ("--png", png, "also render the heat map to this PNG (offscreen)");
    cli.add_option ("--clip-weights", weights, "CLIP weights to encode a text that is not a class name");
    cli.add_option ("--clip-config", config, "CLIP model config (default: beside the weights)");
    cli.parse (argc, argv);

    const auto t_load = Clock::now ();
    using F = pipeline::RunFolder;
    const F folder (dir);
    const std::string emb_path = folder.existing (
        F::kEmbeddings, "the superpoint embeddings: run pcl_spnerf_segment --method spnerf on this folder first");
    const std::string text_path = folder.existing (F::kText, "the run's text embeddings");
    const std::string sp_path = folder.existing (F::kSuperpointsPly, "the run's superpoints");
    merging::SuperpointEmbeddings emb = merging::SuperpointEmbeddings::load (emb_path);
    const merging::TextEmbeddings te = merging::TextEmbeddings::load (text_path);
    io::PlyReadOptions ro;
    ro.read_faces = false;
    const io::PlyMesh sp = io::readPly (sp_path, ro);
    require (sp.labels.size () == sp.size (), sp_path, "has no per-point superpoint `label`");
    require (emb.dim () == te.classes.cols (), emb_path, "embedding dimension differs from the text embeddings'");
    const double load_ms = ms (t_load);

    // The query embedding.
    const auto t_text = Clock::now ();
    merging::EmbeddingMatrix q;
    const int row = te.find (text);
    if (row >= 0)
      q = te.classes.row (row);
    else {
      if (te.model.rfind ("simulated", 0) == 0) {
        std::string names;
        for (const auto& n : te.names)
          names += (names.empty () ? "" : ", ") + n;
        throw InputError (text_path,
                          "this run used SIMULATED features, which have text embeddings only for its classes (" +
                              names + "); \"" + text + "\" needs a run with real CLIP features");
      }
      require (!weights.empty (), "--clip-weights",
               "\"" + text + "\" is not a class of the run; give the CLIP weights the run used to encode it");
      const clip::ClipModel model = clip::ClipModel::load (weights, config);
      q = clip::encodeTexts (model, clip::ClipTokenizer (), {text});
      require (q.cols () == emb.dim (), weights, "the model's embedding dimension differs from the run's");
    }
    const double text_ms = ms (t_text);

    // Superpoint relevancy through the merger's cached embeddings (eq. 6-7, median per superpoint).
    const auto t_query = Clock::now ();
    using PointT = pcl::PointXYZ;
    const pcl::PointCloud<PointT>::Ptr cloud = io::toPointCloud<PointT> (sp);
    int nsp = 0;
    for (std::size_t i = 0; i < sp.size (); ++i)
      nsp = std::max (nsp, sp.labels[i] + 1);
    require (nsp == emb.superpoints (), emb_path,
             "has " + std::to_string (emb.superpoints ()) + " superpoints, " + sp_path + " has " +
                 std::to_string (nsp));
    const std::vector<pcl::PointIndices> clusters = superpoints::labelsToClusters (sp.labels);
    merging::MergeParams mp; // the run's temperature and scale rule (its report)
    const pipeline::RunSummary run = folder.summary ();
    mp.temperature = run.merge_temperature.value_or (mp.temperature);
    if (run.merge_scale_selection.value_or ("best") == "mean")
      mp.scale_selection = merging::ScaleSelection::Mean;
    AffinityMerger<PointT> merger;
    merger.setInputCloud (cloud);
    merger.setSuperpoints (clusters);
    merger.setNegatives (te.negatives);
    merger.setParams (mp);
    merger.setEmbeddings (std::move (emb));
    const std::vector<float> rel = merger.computePointRelevancy (q);
    const double query_ms = ms (t_query);

    float lo = 1.f, hi = 0.f;
    for (float v : rel)
      if (std::isfinite (v)) {
        lo = std::min (lo, v);
        hi = std::max (hi, v);
      }
    if (hi < lo)
      lo = hi = 0.f;
    io::PlyMesh outp;
    outp.positions = sp.positions;
    outp.colors.resize (sp.size ());
    std::vector<float>& relv = outp.extra["relevancy"];
    relv.resize (sp.size ());
    std::size_t above = 0;
    for (std::size_t i = 0; i < sp.size (); ++i) {
      const float v = rel[i];
      relv[i] = std::isfinite (v) ? v : -1.f;
      const bool keep = std::isfinite (v) && !(v < threshold);
      above += keep && std::isfinite (threshold);
      outp.colors[i] = keep ? viz::heatColor ((v - lo) / std::max (hi - lo, 1e-6f)) : viz::Color{{150, 150, 150}};
    }
    io::writePly (out, outp);
    std::printf ("\"%s\"%s: relevancy %.3f..%.3f over %zu points", text.c_str (), row >= 0 ? " (class of the run)" : "",
                 double (lo), double (hi), sp.size ());
    if (std::isfinite (threshold))
      std::printf (", %zu at or above %.3f", above, double (threshold));
    std::printf ("\nload %.1f ms, text %.1f ms, query %.2f ms; wrote %s\n", load_ms, text_ms, query_ms, out.c_str ());

    if (!png.empty ()) {
      viz::HeadlessDisplay display;
      if (!display.available ())
        throw std::runtime_error ("--png: " + display.problem ());
      viz::RenderOptions o;
      o.title = "relevancy of \"" + text + "\"" + (te.model.rfind ("simulated", 0) == 0 ? " (simulated features)" : "");
      std::vector<float> vals (rel.size ());
      for (std::size_t i = 0; i < rel.size (); ++i)
        vals[i] = std::isfinite (rel[i]) ? rel[i] : lo;
      viz::renderHeatmapPNG (sp.positions, vals, lo, std::max (hi, lo + 1e-6f), "relevancy", o, png);
      std::printf ("wrote %s\n", png.c_str ());
    }
    return app::kExitOk;
  });
}
