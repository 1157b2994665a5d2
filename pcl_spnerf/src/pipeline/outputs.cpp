// Output files of a segmentation run: labels, PLYs, pictures, report.json and report.md.
#include "pipeline_internal.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/viz/render.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
namespace
{
using json = nlohmann::json;

json
nanToNull (double v)
{
  return std::isfinite (v) ? json (v) : json (nullptr);
}

std::string
pct (double v)
{
  if (!std::isfinite (v))
    return "   -  ";
  char b[16];
  std::snprintf (b, sizeof b, "%5.1f%%", 100.0 * v);
  return b;
}

std::string
path (const OutputContext& ctx, const std::string& name)
{
  return (fs::path (ctx.options.out_dir) / name).string ();
}
} // namespace

json
metricsToJson (const eval::Metrics& m, const std::vector<std::string>& names)
{
  json per = json::array ();
  for (std::size_t c = 0; c < names.size (); ++c)
    per.push_back ({{"class", names[c]},
                    {"id", c},
                    {"iou", nanToNull (m.iou[c])},
                    {"acc", nanToNull (m.acc[c])},
                    {"gt_points", m.gt_count[c]}});
  return {{"protocol", eval::protocolName (m.protocol)},
          {"miou", nanToNull (m.miou)},
          {"macc", nanToNull (m.macc)},
          {"valid", m.valid},
          {"per_class", per},
          {"absent_from_gt", m.absent_from_gt}};
}

json
confusionToJson (const eval::ConfusionMatrix& cm)
{
  std::vector<std::int64_t> nf (std::size_t (cm.numClasses ()));
  for (int c = 0; c < cm.numClasses (); ++c)
    nf[std::size_t (c)] = cm.noFeatureCount (c);
  return {
      {"num_classes", cm.numClasses ()}, {"counts", cm.counts ()}, {"no_feature", nf}, {"ignored", cm.ignoredCount ()}};
}

eval::ConfusionMatrix
confusionFromJson (const json& j, const std::string& source)
{
  try {
    require (j.is_object (), source, "metrics.confusion is not an object");
    return eval::ConfusionMatrix::fromCounts (j.at ("num_classes").get<int> (),
                                              j.at ("counts").get<std::vector<std::int64_t>> (),
                                              j.at ("no_feature").get<std::vector<std::int64_t>> (),
                                              j.at ("ignored").get<std::int64_t> (), source + ": metrics.confusion");
  }
  catch (const json::exception& e) {
    throw InputError (source, std::string ("metrics.confusion: ") + e.what ());
  }
}

std::string
formatMetricsTable (const eval::Metrics& m, const std::vector<std::string>& names, bool simulated)
{
  std::ostringstream os;
  os << "[eval] " << eval::protocolName (m.protocol) << " protocol"
     << (simulated ? " — SIMULATED features, not CLIP" : "") << "\n";
  char line[160];
  std::snprintf (line, sizeof line, "       %-16s %8s %8s %10s\n", "class", "IoU", "Acc", "points");
  os << line;
  for (std::size_t c = 0; c < names.size (); ++c) {
    std::snprintf (line, sizeof line, "       %-16s %8s %8s %10lld\n", names[c].c_str (), pct (m.iou[c]).c_str (),
                   pct (m.acc[c]).c_str (), static_cast<long long> (m.gt_count[c]));
    os << line;
  }
  std::snprintf (line, sizeof line, "       %-16s %8s %8s\n", "mean", pct (m.miou).c_str (), pct (m.macc).c_str ());
  os << line;
  return os.str ();
}

void
writeOutputs (const OutputContext& ctx, json& report, std::ostream& log)
{
  const std::size_t n = ctx.cloud.size ();
  {
    std::ostringstream os;
    for (int l : ctx.labels)
      os << l << "\n";
    writeTextFileAtomic (path (ctx, OutputLayout::kLabels), os.str ());
  }
  {
    std::ostringstream os;
    for (const auto& name : ctx.class_names)
      os << name << "\n";
    writeTextFileAtomic (path (ctx, OutputLayout::kClasses), os.str ());
  }
  io::PlyMesh labeled;
  labeled.positions = ctx.cloud.positions;
  labeled.normals = ctx.cloud.normals;
  labeled.labels.assign (ctx.labels.begin (), ctx.labels.end ());
  labeled.colors.resize (n);
  for (std::size_t i = 0; i < n; ++i)
    labeled.colors[i] = ctx.labels[i] < 0 ? std::array<std::uint8_t, 3>{{0, 0, 0}} : viz::classColor (ctx.labels[i]);
  labeled.triangles = ctx.cloud.triangles;
  io::writePly (path (ctx, OutputLayout::kLabeledPly), labeled);

  io::PlyMesh sp;
  sp.positions = ctx.cloud.positions;
  sp.normals = ctx.cloud.normals;
  sp.labels.assign (ctx.superpoints.begin (), ctx.superpoints.end ());
  sp.colors.resize (n);
  for (std::size_t i = 0; i < n; ++i)
    sp.colors[i] =
        ctx.superpoints[i] < 0 ? std::array<std::uint8_t, 3>{{0, 0, 0}} : viz::superpointColor (ctx.superpoints[i]);
  sp.triangles = ctx.cloud.triangles;
  io::writePly (path (ctx, OutputLayout::kSuperpointsPly), sp);

  report["outputs"] = {OutputLayout::kLabels,  OutputLayout::kLabeledPly, OutputLayout::kSuperpointsPly,
                       OutputLayout::kClasses, OutputLayout::kText,       OutputLayout::kReportJson,
                       OutputLayout::kReportMd};
  if (ctx.field)
    report["outputs"].push_back (OutputLayout::kField);
  if (isRegularFile (path (ctx, OutputLayout::kEmbeddings)))
    report["outputs"].push_back (OutputLayout::kEmbeddings);

  if (ctx.options.renders)
    report["renders"] = writeRenders (ctx, log);
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
void
writeReports (const OutputContext& ctx, const json& report)
{
  writeTextFileAtomic (path (ctx, OutputLayout::kReportJson), report.dump (2) + "\n");

  std::ostringstream md;
  const bool simulated = report.value ("simulated", false);
  md << "# pcl_spnerf segmentation report\n\n";
  if (simulated)
    md << "> **Simulated features.** The supervision came from the simulated CLIP-like extractor "
          "(ground-truth label images turned into features, doc/simulated_features.md), not from CLIP. "
          "These numbers measure the pipeline on a simulation; they are not CLIP results.\n\n";
  md << "| | |\n|---|---|\n";
  md << "| scene | `" << report.value ("scene", "") << "` (" << report.value ("format", "") << ") |\n";
  md << "| method | " << report.value ("method", "") << " (training recipe: " << report.value ("recipe", "")
     << ", ablation: " << report.value ("ablation", "") << "; doc/baselines.md) |\n";
  md << "| features | " << report.value ("feature_identity", "") << " |\n";
  md << "| points / superpoints / views | " << report.value ("points", 0) << " / " << report.value ("superpoints", 0)
     << " / " << report.value ("frames", 0) << " |\n";
  char buf[64];
  std::snprintf (buf, sizeof buf, "%.1f s", report.value ("seconds_total", 0.0));
  md << "| wall time | " << buf << " |\n";
  std::snprintf (buf, sizeof buf, "%.0f MiB", report.value ("peak_memory_mib", 0.0));
  md << "| peak memory | " << buf << " |\n\n";

  md << "## Stages\n\n| stage | seconds | |\n|---|---:|---|\n";
  if (report.contains ("stages"))
    for (const auto& kv : report["stages"].items ()) {
      std::snprintf (buf, sizeof buf, "%.2f", kv.value ().value ("seconds", 0.0));
      md << "| " << kv.key () << " | " << buf << " | "
         << (kv.value ().value ("skipped", false) ? "up to date, skipped" : "") << " |\n";
    }
  md << "\n";

  if (report.contains ("metrics")) {
    const json& m = report["metrics"];
    auto f = [] (const json& v) {
      if (v.is_null ())
        return std::string ("–");
      char b[16];
      std::snprintf (b, sizeof b, "%.1f", 100.0 * v.get<double> ());
      return std::string (b);
    };
    md << "## Evaluation (" << m.value ("protocol", "") << " protocol" << (simulated ? ", simulated features" : "")
       << ")\n\n";
    md << "**mIoU " << f (m["miou"]) << "**, **mAcc " << f (m["macc"]) << "**\n\n";
    md << "| class | IoU | Acc | GT points |\n|---|---:|---:|---:|\n";
    for (const auto& c : m["per_class"])
      md << "| " << c.value ("class", "") << " | " << f (c["iou"]) << " | " << f (c["acc"]) << " | "
         << c.value ("gt_points", 0) << " |\n";
    md << "\nClasses without ground-truth points count as in the OpenNeRF protocol (doc/evaluation.md).\n\n";
  }

  if (report.contains ("fidelity") && report["fidelity"].contains ("scales")) {
    // How well the field reproduces its own 2D features (merging/fidelity.h).
    const json& fj = report["fidelity"];
    auto g = [] (const json& e, const char* k, const char* fmt) {
      if (!e.contains (k) || e[k].is_null ())
        return std::string ("–");
      char b[32];
      std::snprintf (b, sizeof b, fmt, e[k].get<double> ());
      return std::string (b);
    };
    md << "## Field fidelity\n\n";
    md << "How well the trained field reproduces the 2D features it was trained on, on " << fj.value ("sampled", 0)
       << " points drawn from the cloud: t = the normalised mean of a point's features over the views that see it "
          "(each read at the crop of the scale), f = the field at the point. Cones: 1 = every feature the same "
          "direction. The leave-one-view-out agreement of the 2D features is the ceiling of the arg-max agreement "
          "(doc/field.md, \"Fidelity\").\n\n";
    md << "| scale (m) | points | mean cos(f, t) | cone ‖mean f‖ | cone ‖mean t‖ | arg-max agreement | "
          "2D leave-one-view-out | accuracy f / t |\n|---:|---:|---:|---:|---:|---:|---:|---|\n";
    for (const json& e : fj["scales"])
      md << "| " << g (e, "scale", "%.3f") << " | " << e.value ("points", 0) << " | " << g (e, "mean_cos", "%.3f")
         << " | " << g (e, "field_cone", "%.3f") << " | " << g (e, "target_cone", "%.3f") << " | "
         << g (e, "agreement", "%.3f") << " | " << g (e, "loo_agreement", "%.3f") << " | "
         << g (e, "field_accuracy", "%.3f") << " / " << g (e, "target_accuracy", "%.3f") << " |\n";
    md << "\n";
  }

  if (report.contains ("renders") && report["renders"].is_object () && !report["renders"].empty ()) {
    md << "## Pictures\n\n";
    for (const auto& kv : report["renders"].items ())
      if (kv.value ().is_string ())
        md << "### " << kv.key () << "\n\n![" << kv.key () << "](" << kv.value ().get<std::string> () << ")\n\n";
  }
  if (report.contains ("notes"))
    for (const auto& n : report["notes"])
      md << "> " << n.get<std::string> () << "\n\n";
  writeTextFileAtomic (path (ctx, OutputLayout::kReportMd), md.str ());
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
