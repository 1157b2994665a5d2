/*
 * pcl_spnerf — readers for evaluation inputs: per-point label files, Replica class tables,
 * class-name lists and split definitions.
 */
#pragma once

#include <pcl/spnerf/eval/metrics.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace eval
{
/** \brief Reads a label file: one integer per line (surrounding blanks and CR allowed, a
  * final newline optional). Throws InputError naming the file, the line number and the bad
  * token for anything else (empty line, non-integer, out of int range).
  * \param[in] path label file
  */
std::vector<int>
readLabelFile (const std::string& path);

/** \brief Parses label text (same rules as readLabelFile); source names it in errors. */
std::vector<int>
parseLabels (const std::string& text, const std::string& source);

/** \brief The class table of replica_classes.json (OpenNeRF's Replica 51-class set). */
struct ClassTable
{
  int num_classes = 0;
  /** \brief Name per reduced id. */
  std::vector<std::string> names;
  /** \brief Raw id per reduced id. */
  std::vector<int> raw_ids;
  /** \brief raw id -> reduced id, including ignore ids (mapped to ignore_reduced_id). */
  std::map<int, int> raw_to_reduced;
  /** \brief Raw ids that are ignored (e.g. -2, -1, 256). */
  std::vector<int> ignore_raw_ids;
  /** \brief Reduced id of ignored points (51 for Replica). */
  int ignore_reduced_id = -1;
  /** \brief Splits (head / common / tail), in file order. */
  std::vector<ClassSplit> splits;

  /** \brief Maps raw ground-truth ids to reduced ids (ignored raw ids and any id in
    * extra_ignore -> ignore_reduced_id). Throws InputError naming source and the 1-based
    * line of the first raw id not in the table.
    * \param[in] raw raw ids
    * \param[in] source name used in error messages
    * \param[in] extra_ignore further raw ids to ignore
    */
  std::vector<int> mapRawToReduced (const std::vector<int>& raw, const std::string& source,
                                    const std::vector<int>& extra_ignore = {}) const;
};

/** \brief Reads replica_classes.json (keys `classes`, `raw_id_to_reduced_id`,
  * `ignore_raw_ids`, `ignore_reduced_id`, optional `splits`). Throws InputError on missing
  * keys or inconsistent content.
  * \param[in] path the JSON file
  */
ClassTable
readClassTable (const std::string& path);

/** \brief Parses the text of a replica_classes.json (same rules as readClassTable); `source`
  * names it in errors. */
ClassTable
parseClassTable (const std::string& json_text, const std::string& source);

/** \brief Reads a split JSON. Accepted forms, in file order: {"splits": {...}} (as in
  * replica_classes.json) or the inner object directly; each split is either a list of class
  * ids or an object with a `reduced_ids` list. Ids must lie in 0..num_classes-1.
  * \param[in] path the JSON file
  * \param[in] num_classes number of classes
  */
std::vector<ClassSplit>
readSplits (const std::string& path, int num_classes);

/** \brief Reads "id name" lines (replica_class_id_to_names.txt: raw id, then the name, which
  * may contain blanks). Throws InputError with the line number on a malformed line.
  * \param[in] path the text file
  */
std::vector<std::pair<int, std::string>>
readIdNameFile (const std::string& path);

/** \brief Parses "id name" lines (same rules as readIdNameFile); `source` names it in errors. */
std::vector<std::pair<int, std::string>>
parseIdNames (const std::string& text, const std::string& source);

/** \brief Parses split JSON text (same rules as readSplits). */
std::vector<ClassSplit>
parseSplits (const std::string& json_text, const std::string& source, int num_classes);

/** \brief Class names for 0..num_classes-1 from a text file (parsed by io::parseClassNames): either one name per line
  * (line i = class i), or "id name" lines. In the latter case, when table is given the ids
  * are raw ids mapped to reduced ids (ignored ids such as "-1 undefined" are skipped),
  * otherwise they are class ids directly. Classes without a name get "class_<i>".
  * \param[in] path the text file
  * \param[in] num_classes number of classes
  * \param[in] table optional raw->reduced table
  */
std::vector<std::string>
readClassNames (const std::string& path, int num_classes, const ClassTable* table = nullptr);

} // namespace eval
} // namespace spnerf
} // namespace pcl
