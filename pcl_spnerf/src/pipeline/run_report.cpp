// report.json and report.md of a run, and their reader: the key names live here.
#include <pcl/spnerf/pipeline/run_report.h>

#include <pcl/spnerf/common/error.h>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using json = nlohmann::json;

namespace
{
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

template <typename T>
void
putIf (json& j, const char* key, const std::optional<T>& v)
{
  if (v)
    j[key] = *v;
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

json
RunReport::toJson () const
{
  json r;
  r["tool"] = "pcl_spnerf_segment";
  r["scene"] = inputs.scene;
  r["format"] = inputs.format;
  r["method"] = method;
  r["recipe"] = recipe;
  r["ablation"] = ablation;
  r["seed"] = seed;
  r["config"] = config;
  r["demo"] = demo;
  if (!demo_scene.is_null ())
    r["demo_scene"] = demo_scene;
  r["warnings"] = warnings;
  if (!notes.empty ())
    r["notes"] = notes;
  // the inputs
  r["points"] = inputs.points;
  r["frames"] = inputs.frames;
  r["cloud"] = inputs.cloud;
  r["classes"] = inputs.classes;
  putIf (r, "heldout_views", inputs.heldout_views);
  // the stages
  json& st = r["stages"] = json::object ();
  for (const auto& kv : stages) {
    json& s = st[kv.first] = {{"seconds", kv.second.seconds}, {"peak_memory_mib", kv.second.peak_memory_mib}};
    putIf (s, "skipped", kv.second.skipped);
    if (!kv.second.key.empty ())
      s["key"] = kv.second.key;
  }
  if (superpoints) {
    r["superpoints"] = superpoints->count;
    st["superpoints"]["max_segment_size"] = superpoints->max_segment_size;
  }
  if (features) {
    r["features"] = features->name;
    r["simulated"] = features->simulated;
    r["feature_identity"] = features->identity;
    if (features->simulated) {
      r["simulated_preset"] = features->simulated_preset;
      r["simulated_params"] = features->simulated_params;
    }
  }
  putIf (r, "memory_estimate_mib", memory_estimate_mib);
  if (!memory_estimate_parts_mib.empty ())
    r["memory_estimate_parts_mib"] = memory_estimate_parts_mib;
  if (train) {
    r["train_config"] = train->config;
    json& s = st["train"];
    s["steps"] = train->steps;
    putIf (s, "steps_this_run", train->steps_this_run);
    putIf (s, "resumed_from", train->resumed_from);
    putIf (s, "feature_seconds", train->feature_seconds);
    if (!train->per_stage.empty ())
      s["per_stage"] = train->per_stage;
    putIf (r, "heldout_psnr", train->heldout_psnr);
  }
  if (!fidelity.is_null ())
    r["fidelity"] = fidelity;
  if (readout)
    r[readout->params_name] = readout->params;
  if (evaluation) {
    json m = metricsToJson (evaluation->metrics, inputs.classes);
    if (evaluation->confusion)
      m["confusion"] = confusionToJson (*evaluation->confusion); // pooled over scenes by pcl_spnerf_batch report
    r["metrics"] = m;
  }
  r["outputs"] = outputs;
  r["renders"] = renders;
  if (!effective_config.is_null ())
    r["effective_config"] = effective_config;
  r["seconds_total"] = seconds_total;
  r["peak_memory_mib"] = peak_memory_mib;
  return r;
}

std::string
RunReport::toMarkdown () const
{
  std::ostringstream md;
  const bool simulated = features && features->simulated;
  md << "# pcl_spnerf segmentation report\n\n";
  if (simulated)
    md << "> **Simulated features.** The supervision came from the simulated CLIP-like extractor "
          "(ground-truth label images turned into features, doc/simulated_features.md), not from CLIP. "
          "These numbers measure the pipeline on a simulation; they are not CLIP results.\n\n";
  md << "| | |\n|---|---|\n";
  md << "| scene | `" << inputs.scene << "` (" << inputs.format << ") |\n";
  md << "| method | " << method << " (training recipe: " << recipe << ", ablation: " << ablation
     << "; doc/baselines.md) |\n";
  md << "| features | " << (features ? features->identity : std::string ()) << " |\n";
  md << "| points / superpoints / views | " << inputs.points << " / " << (superpoints ? superpoints->count : 0) << " / "
     << inputs.frames << " |\n";
  char buf[64];
  std::snprintf (buf, sizeof buf, "%.1f s", seconds_total);
  md << "| wall time | " << buf << " |\n";
  std::snprintf (buf, sizeof buf, "%.0f MiB", peak_memory_mib);
  md << "| peak memory | " << buf << " |\n\n";

  if (!warnings.empty ()) {
    md << "## Warnings\n\n";
    for (const auto& w : warnings)
      md << "- `" << w.substr (0, w.find (':')) << "`" << w.substr (w.find (':')) << "\n";
    md << "\n";
  }

  md << "## Stages\n\n| stage | seconds | peak memory so far (MiB) | |\n|---|---:|---:|---|\n";
  for (const auto& kv : stages) {
    std::snprintf (buf, sizeof buf, "%.2f | %.0f", kv.second.seconds, kv.second.peak_memory_mib);
    md << "| " << kv.first << " | " << buf << " | " << (kv.second.skipped.value_or (false) ? "up to date, skipped" : "")
       << " |\n";
  }
  md << "\n";

  if (evaluation) {
    const eval::Metrics& m = evaluation->metrics;
    auto f = [] (double v) {
      if (!std::isfinite (v))
        return std::string ("–");
      char b[16];
      std::snprintf (b, sizeof b, "%.1f", 100.0 * v);
      return std::string (b);
    };
    md << "## Evaluation (" << eval::protocolName (m.protocol) << " protocol"
       << (simulated ? ", simulated features" : "") << ")\n\n";
    md << "**mIoU " << f (m.miou) << "**, **mAcc " << f (m.macc) << "**\n\n";
    md << "| class | IoU | Acc | GT points |\n|---|---:|---:|---:|\n";
    for (std::size_t c = 0; c < inputs.classes.size (); ++c)
      md << "| " << inputs.classes[c] << " | " << f (m.iou[c]) << " | " << f (m.acc[c]) << " | " << m.gt_count[c]
         << " |\n";
    md << "\nClasses without ground-truth points count as in the OpenNeRF protocol (doc/evaluation.md).\n\n";
  }

  if (fidelity.is_object () && fidelity.contains ("scales")) {
    // How well the field reproduces its own 2D features (merging/fidelity.h).
    auto g = [] (const json& e, const char* k, const char* fmt) {
      if (!e.contains (k) || e[k].is_null ())
        return std::string ("–");
      char b[32];
      std::snprintf (b, sizeof b, fmt, e[k].get<double> ());
      return std::string (b);
    };
    md << "## Field fidelity\n\n";
    md << "How well the trained field reproduces the 2D features it was trained on, on "
       << fidelity.value ("sampled", 0)
       << " points drawn from the cloud: t = the normalised mean of a point's features over the views that see it "
          "(each read at the crop of the scale), f = the field at the point. Cones: 1 = every feature the same "
          "direction. The leave-one-view-out agreement of the 2D features is the ceiling of the arg-max agreement "
          "(doc/field.md, \"Fidelity\").\n\n";
    md << "| scale (m) | points | mean cos(f, t) | cone ‖mean f‖ | cone ‖mean t‖ | arg-max agreement | "
          "2D leave-one-view-out | accuracy f / t |\n|---:|---:|---:|---:|---:|---:|---:|---|\n";
    for (const json& e : fidelity["scales"])
      md << "| " << g (e, "scale", "%.3f") << " | " << e.value ("points", 0) << " | " << g (e, "mean_cos", "%.3f")
         << " | " << g (e, "field_cone", "%.3f") << " | " << g (e, "target_cone", "%.3f") << " | "
         << g (e, "agreement", "%.3f") << " | " << g (e, "loo_agreement", "%.3f") << " | "
         << g (e, "field_accuracy", "%.3f") << " / " << g (e, "target_accuracy", "%.3f") << " |\n";
    md << "\n";
    // Per class (with ground truth): the overall accuracy is the large classes'.
    const json& sc = fidelity["scales"];
    if (!sc.empty () && sc[0].contains ("per_class") &&
        sc[0]["per_class"]["points"].size () == inputs.classes.size ()) {
      md << "Per class at the smallest scale (" << g (sc[0], "scale", "%.3f")
         << " m): the share of its labelled sampled points whose arg-max is the class, and the mean margin "
            "(its score minus the best other class's; > 0 wins), field f / target t:\n\n";
      md << "| class | points | accuracy f / t | margin f / t |\n|---|---:|---|---|\n";
      const json& pc = sc[0]["per_class"];
      auto at = [&] (const char* key, std::size_t c, const char* fmt) {
        if (!pc.contains (key) || pc[key][c].is_null ())
          return std::string ("–");
        char b[24];
        std::snprintf (b, sizeof b, fmt, pc[key][c].get<double> ());
        return std::string (b);
      };
      for (std::size_t c = 0; c < inputs.classes.size (); ++c)
        md << "| " << inputs.classes[c] << " | " << pc["points"][c].get<std::size_t> () << " | "
           << at ("field_accuracy", c, "%.2f") << " / " << at ("target_accuracy", c, "%.2f") << " | "
           << at ("field_margin", c, "%+.3f") << " / " << at ("target_margin", c, "%+.3f") << " |\n";
      md << "\n";
    }
  }

  if (renders.is_object () && !renders.empty ()) {
    md << "## Pictures\n\n";
    for (const auto& kv : renders.items ())
      if (kv.value ().is_string ())
        md << "### " << kv.key () << "\n\n![" << kv.key () << "](" << kv.value ().get<std::string> () << ")\n\n";
  }
  for (const auto& n : notes)
    md << "> " << n << "\n\n";
  return md.str ();
}

RunSummary
readRunSummary (const json& r, const std::string& source)
{
  RunSummary s;
  try {
    require (r.is_object (), source, "expected a JSON object (a pcl_spnerf_segment report)");
    s.method = r.value ("method", "");
    s.features = r.value ("features", "");
    s.simulated = r.value ("simulated", false);
    if (r.contains ("classes"))
      s.classes = r.at ("classes").get<std::vector<std::string>> ();
    s.seconds_total = r.value ("seconds_total", 0.0);
    s.peak_memory_mib = r.value ("peak_memory_mib", 0.0);
    if (r.contains ("merge_params") && r["merge_params"].is_object ()) {
      const json& m = r["merge_params"];
      if (m.contains ("temperature"))
        s.merge_temperature = m["temperature"].get<float> ();
      if (m.contains ("scale_selection"))
        s.merge_scale_selection = m["scale_selection"].get<std::string> ();
      if (m.contains ("calibrated"))
        s.merge_calibrated = m["calibrated"].get<bool> ();
    }
    if (r.contains ("metrics") && r["metrics"].contains ("confusion"))
      s.confusion = confusionFromJson (r["metrics"]["confusion"], source);
  }
  catch (const json::exception& e) {
    throw InputError (source, std::string ("malformed report: ") + e.what ());
  }
  return s;
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
