/*
 * pcl_spnerf_eval — semantic segmentation metrics (mIoU / mAcc, per class, per split) from
 * per-point label files, pooled over scenes, under the OpenNeRF or OpenScene protocol.
 *
 * Exit status: 0 ok; 1 the protocol cannot produce the means (OpenNeRF with a class absent
 * from both ground truth and prediction: the JSON is still written, with "status": "error");
 * 2 usage or bad input (mismatched line counts, non-integer labels, labels out of range):
 * nothing is written.
 */
#include "common/app_main.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/eval/metrics.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace
{
using namespace pcl::spnerf;
using namespace pcl::spnerf::eval;

std::string
percent (double v)
{
  if (std::isnan (v))
    return "nan";
  char buf[32];
  std::snprintf (buf, sizeof (buf), "%.2f%%", 100.0 * v);
  return buf;
}

/** One top-level key per line; matrices one row per line (compact but readable). */
std::string
dumpReadable (const nlohmann::ordered_json& j)
{
  std::string out = "{\n";
  bool first = true;
  for (auto it = j.begin (); it != j.end (); ++it) {
    if (!first)
      out += ",\n";
    first = false;
    out += " " + nlohmann::ordered_json (it.key ()).dump () + ": ";
    const auto& v = it.value ();
    if (v.is_array () && !v.empty () && v[0].is_array ()) {
      out += "[\n";
      for (std::size_t i = 0; i < v.size (); ++i)
        out += "  " + v[i].dump () + (i + 1 < v.size () ? ",\n" : "\n");
      out += " ]";
    }
    else
      out += v.dump ();
  }
  return out + "\n}\n";
}

int
body (CLI::App& cli, int argc, char** argv)
{
  std::vector<std::string> gt_files, pred_files;
  int num_classes = 0;
  std::vector<int> ignore, no_feature;
  std::string names_file, split_file, raw_ids_file, json_file, protocol_name = "opennerf";
  cli.description ("Semantic segmentation metrics (pooled confusion matrix, IoU, Acc, mIoU, "
                   "mAcc). One label per line; give --gt/--pred once per scene.");
  cli.add_option ("--gt", gt_files, "ground-truth label file (repeat per scene)")->required ();
  cli.add_option ("--pred", pred_files, "prediction label file, same order as --gt")->required ();
  cli.add_option ("--num-classes", num_classes, "number of classes (default: from --raw-ids)");
  cli.add_option ("--ignore", ignore,
                  "ground-truth values to ignore (default: opennerf -1 -2 256, openscene 255); "
                  "with --raw-ids they apply to the raw ids, and the table's ignore ids are "
                  "always ignored");
  cli.add_option ("--no-feature", no_feature,
                  "openscene only: predictions meaning 'no feature' (default 256): dropped "
                  "from the matrix, counted in the accuracy denominator");
  cli.add_option ("--class-names", names_file,
                  "class names: one per line, or 'id name' lines (raw ids with --raw-ids)");
  cli.add_option ("--split", split_file, "split JSON (e.g. replica_classes.json 'splits') for head/common/tail means");
  cli.add_option ("--protocol", protocol_name, "opennerf (default) or openscene")->capture_default_str ();
  cli.add_option ("--raw-ids", raw_ids_file,
                  "replica_classes.json: ground truth holds raw Replica ids, mapped to "
                  "reduced ids");
  cli.add_option ("--json", json_file, "output JSON file")->required ();
  cli.parse (argc, argv);

  const Protocol protocol = parseProtocol (protocol_name);
  require (gt_files.size () == pred_files.size (), "--gt/--pred",
           "got " + std::to_string (gt_files.size ()) + " --gt but " + std::to_string (pred_files.size ()) +
               " --pred files");

  ClassTable table;
  const bool raw = !raw_ids_file.empty ();
  if (raw) {
    table = readClassTable (raw_ids_file);
    if (num_classes == 0)
      num_classes = table.num_classes;
    require (num_classes == table.num_classes, "--num-classes",
             std::to_string (num_classes) + " disagrees with " + raw_ids_file + " (" +
                 std::to_string (table.num_classes) + " classes)");
  }
  require (num_classes >= 1, "--num-classes", "required (a positive number) without --raw-ids");

  if (cli.count ("--ignore") == 0)
    ignore = protocol == Protocol::OpenNeRF ? std::vector<int>{-1, -2, 256} : std::vector<int>{255};
  if (protocol == Protocol::OpenNeRF)
    require (no_feature.empty (), "--no-feature",
             "not part of the opennerf protocol (its script cannot take such predictions)");
  else if (cli.count ("--no-feature") == 0)
    no_feature = {256};

  ConfusionMatrix cm (num_classes);
  cm.setIgnoreLabels (raw ? std::vector<int>{table.ignore_reduced_id} : ignore);
  cm.setNoFeatureLabels (no_feature);
  std::int64_t num_points = 0;
  for (std::size_t s = 0; s < gt_files.size (); ++s) {
    std::vector<int> gt = readLabelFile (gt_files[s]);
    const std::vector<int> pred = readLabelFile (pred_files[s]);
    require (gt.size () == pred.size (), gt_files[s],
             std::to_string (gt.size ()) + " lines but " + pred_files[s] + " has " + std::to_string (pred.size ()));
    if (raw)
      gt = table.mapRawToReduced (gt, gt_files[s], ignore);
    cm.add (gt, pred, gt_files[s] + " / " + pred_files[s]);
    num_points += static_cast<std::int64_t> (gt.size ());
  }

  std::vector<std::string> names;
  if (!names_file.empty ())
    names = readClassNames (names_file, num_classes, raw ? &table : nullptr);
  else if (raw)
    names = table.names;
  else
    for (int c = 0; c < num_classes; ++c)
      names.push_back ("class_" + std::to_string (c));
  const std::vector<ClassSplit> splits =
      split_file.empty () ? std::vector<ClassSplit>{} : readSplits (split_file, num_classes);

  const Metrics m = computeMetrics (cm, protocol, splits);

  // Table.
  std::size_t width = 5;
  for (const auto& n : names)
    width = std::max (width, n.size ());
  std::printf ("protocol %s, %zu scene(s), %lld points, %lld ignored\n", protocolName (protocol).c_str (),
               gt_files.size (), static_cast<long long> (num_points), static_cast<long long> (cm.ignoredCount ()));
  std::printf ("%-*s  %8s  %8s  %10s\n", static_cast<int> (width), "class", "IoU", "Acc", "GT points");
  for (int c = 0; c < num_classes; ++c)
    std::printf ("%-*s  %8s  %8s  %10lld\n", static_cast<int> (width), names[c].c_str (), percent (m.iou[c]).c_str (),
                 percent (m.acc[c]).c_str (), static_cast<long long> (m.gt_count[c]));
  for (const auto& s : m.splits)
    std::printf ("%-*s  %8s  %8s\n", static_cast<int> (width), s.name.c_str (), percent (s.miou).c_str (),
                 percent (s.macc).c_str ());
  std::printf ("mIoU %s  mAcc %s  (mean over all %d classes)\n", percent (m.miou).c_str (), percent (m.macc).c_str (),
               num_classes);
  if (!m.absent_from_gt.empty ())
    std::printf ("note: %zu class(es) absent from the ground truth (%s protocol: %s)\n", m.absent_from_gt.size (),
                 protocolName (protocol).c_str (),
                 protocol == Protocol::OpenNeRF ? "IoU 0 if predicted, Acc NaN" : "skipped, contribute 0 to the means");

  // JSON.
  nlohmann::ordered_json j;
  j["protocol"] = protocolName (protocol);
  j["status"] = m.valid ? "ok" : "error";
  if (!m.valid)
    j["error"] = m.error;
  j["num_classes"] = num_classes;
  j["num_scenes"] = gt_files.size ();
  j["num_points"] = num_points;
  j["num_ignored_gt_points"] = cm.ignoredCount ();
  std::int64_t nf = 0;
  for (int c = 0; c < num_classes; ++c)
    nf += cm.noFeatureCount (c);
  j["num_no_feature_predictions"] = nf;
  j["miou"] = m.miou;
  j["macc"] = m.macc;
  j["class_names"] = names;
  j["per_class_iou"] = m.iou;
  j["per_class_acc"] = m.acc;
  j["per_class_gt_count"] = m.gt_count;
  j["classes_absent_from_gt"] = m.absent_from_gt;
  j["classes_absent_from_gt_and_prediction"] = m.absent_everywhere;
  nlohmann::ordered_json conf = nlohmann::ordered_json::array ();
  for (int g = 0; g < num_classes; ++g) {
    std::vector<std::int64_t> row (num_classes);
    for (int p = 0; p < num_classes; ++p)
      row[p] = cm.at (g, p);
    conf.push_back (row);
  }
  j["confusion"] = conf;
  j["confusion_orientation"] = "rows = ground truth, columns = prediction";
  if (!splits.empty ()) {
    nlohmann::ordered_json js = nlohmann::ordered_json::object ();
    for (std::size_t s = 0; s < splits.size (); ++s)
      js[splits[s].name] = {{"miou", m.splits[s].miou}, {"macc", m.splits[s].macc}, {"classes", splits[s].classes}};
    j["splits"] = js;
  }
  writeTextFileAtomic (json_file, dumpReadable (j));

  if (!m.valid) {
    std::cerr << "pcl_spnerf_eval: error: " << m.error << "\n";
    return app::kExitFailure;
  }
  return app::kExitOk;
}
} // namespace

int
main (int argc, char** argv)
{
  return pcl::spnerf::app::run ("pcl_spnerf_eval", argc, argv, body);
}
