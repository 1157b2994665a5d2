// Evaluation label inputs (eval/label_io.h): per-point label files (ScanNet / Replica
// semantic_labels_*.txt), replica_classes.json, split JSON and "id name" class lists.
#include "fuzz_common.h"

#include <pcl/spnerf/eval/label_io.h>

using namespace pcl::spnerf;

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string text = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] { (void) eval::parseLabels (text, "labels.txt"); });
  fuzz::expectInputErrorOnly ([&] { (void) eval::parseIdNames (text, "id_to_names.txt"); });
  fuzz::expectInputErrorOnly ([&] { (void) eval::parseSplits (text, "splits.json", 51); });
  fuzz::expectInputErrorOnly ([&] {
    const eval::ClassTable t = eval::parseClassTable (text, "replica_classes.json");
    (void) t.mapRawToReduced (t.raw_ids, "labels.txt", {-1});
  });
  return 0;
}
