/*
 * pcl_spnerf — readers for evaluation inputs (see pcl/spnerf/eval/label_io.h).
 */
#include <pcl/spnerf/eval/label_io.h>

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/dataset.h>

#include "../common/json_number.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <set>
#include <string_view>

namespace pcl
{
namespace spnerf
{
namespace eval
{
namespace
{
using ordered_json = nlohmann::ordered_json;

bool
isBlank (char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/** Splits text into lines (without the newline); a final newline does not add a line. */
std::vector<std::string_view>
splitLines (const std::string& text)
{
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size ()) {
    std::size_t end = text.find ('\n', start);
    if (end == std::string::npos)
      end = text.size ();
    lines.emplace_back (text.data () + start, end - start);
    start = end + 1;
  }
  return lines;
}

std::string_view
trim (std::string_view s)
{
  while (!s.empty () && isBlank (s.front ()))
    s.remove_prefix (1);
  while (!s.empty () && isBlank (s.back ()))
    s.remove_suffix (1);
  return s;
}

bool
parseInt (std::string_view s, int& value)
{
  if (s.empty ())
    return false;
  const char* b = s.data ();
  const char* e = s.data () + s.size ();
  if (*b == '+')
    ++b;
  auto res = std::from_chars (b, e, value);
  return res.ec == std::errc () && res.ptr == e && b != e;
}

std::string
shown (std::string_view s)
{
  std::string t (s.substr (0, 40));
  return "'" + t + (s.size () > 40 ? "...'" : "'");
}

ordered_json
parseJson (const std::string& text, const std::string& path)
{
  try {
    return ordered_json::parse (text);
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (path, std::string ("invalid JSON: ") + e.what ());
  }
}

int
jsonInt (const ordered_json& v, const std::string& path, const std::string& what)
{
  int out = 0;
  // get<int>() would silently wrap 2^32 + 5 to 5: range-checked.
  if (!v.is_number_integer () || !::pcl::spnerf::detail::jsonToInt (v, out))
    throw InputError (path, what + " must be an integer (in the int range), got " + v.dump ());
  return out;
}

std::vector<ClassSplit>
splitsFromJson (const ordered_json& obj, const std::string& path, int num_classes)
{
  if (!obj.is_object ())
    throw InputError (path, "'splits' must be an object of name -> class ids");
  std::vector<ClassSplit> out;
  for (auto it = obj.begin (); it != obj.end (); ++it) {
    const ordered_json* ids = &it.value ();
    if (ids->is_object ()) {
      if (!ids->contains ("reduced_ids"))
        throw InputError (path, "split '" + it.key () + "' has no 'reduced_ids' list");
      ids = &(*ids)["reduced_ids"];
    }
    if (!ids->is_array ())
      throw InputError (path, "split '" + it.key () + "' must be a list of class ids");
    ClassSplit s;
    s.name = it.key ();
    for (const auto& v : *ids) {
      const int c = jsonInt (v, path, "class id in split '" + it.key () + "'");
      if (c < 0 || c >= num_classes)
        throw InputError (path, "split '" + it.key () + "': class " + std::to_string (c) + " out of range 0.." +
                                    std::to_string (num_classes - 1));
      s.classes.push_back (c);
    }
    if (s.classes.empty ())
      throw InputError (path, "split '" + it.key () + "' is empty");
    out.push_back (std::move (s));
  }
  return out;
}
} // namespace

std::vector<int>
parseLabels (const std::string& text, const std::string& source)
{
  std::vector<int> labels;
  labels.reserve (text.size () / 2);
  const auto lines = splitLines (text);
  for (std::size_t i = 0; i < lines.size (); ++i) {
    const std::string_view tok = trim (lines[i]);
    int v = 0;
    if (tok.empty ())
      throw InputError (source,
                        "line " + std::to_string (i + 1) + ": empty line (expected one integer label per line)");
    if (!parseInt (tok, v))
      throw InputError (source, "line " + std::to_string (i + 1) + ": " + shown (tok) + " is not an integer label");
    labels.push_back (v);
  }
  return labels;
}

std::vector<int>
readLabelFile (const std::string& path)
{
  return parseLabels (readFile (path), path);
}

std::vector<int>
ClassTable::mapRawToReduced (const std::vector<int>& raw, const std::string& source,
                             const std::vector<int>& extra_ignore) const
{
  std::vector<int> out (raw.size ());
  for (std::size_t i = 0; i < raw.size (); ++i) {
    if (std::find (extra_ignore.begin (), extra_ignore.end (), raw[i]) != extra_ignore.end ()) {
      out[i] = ignore_reduced_id;
      continue;
    }
    const auto it = raw_to_reduced.find (raw[i]);
    if (it == raw_to_reduced.end ())
      throw InputError (source, "line " + std::to_string (i + 1) + ": raw class id " + std::to_string (raw[i]) +
                                    " is not in the class table");
    out[i] = it->second;
  }
  return out;
}

ClassTable
readClassTable (const std::string& path)
{
  return parseClassTable (readFile (path), path);
}

ClassTable
parseClassTable (const std::string& text, const std::string& path)
{
  const ordered_json j = parseJson (text, path);
  if (!j.is_object ())
    throw InputError (path, "expected a JSON object");
  for (const char* key : {"classes", "raw_id_to_reduced_id", "ignore_reduced_id"})
    if (!j.contains (key))
      throw InputError (path, std::string ("missing key '") + key + "'");
  ClassTable t;
  const auto& classes = j["classes"];
  if (!classes.is_array () || classes.empty ())
    throw InputError (path, "'classes' must be a non-empty list");
  t.num_classes = static_cast<int> (classes.size ());
  t.names.resize (t.num_classes);
  t.raw_ids.assign (t.num_classes, 0);
  std::vector<bool> seen (t.num_classes, false);
  for (const auto& c : classes) {
    if (!c.is_object () || !c.contains ("reduced_id") || !c.contains ("raw_id") || !c.contains ("name") ||
        !c["name"].is_string ())
      throw InputError (path, "each entry of 'classes' needs reduced_id, raw_id and name");
    const int r = jsonInt (c["reduced_id"], path, "reduced_id");
    if (r < 0 || r >= t.num_classes || seen[r])
      throw InputError (path, "reduced_id " + std::to_string (r) + " out of range or repeated");
    seen[r] = true;
    t.raw_ids[r] = jsonInt (c["raw_id"], path, "raw_id");
    t.names[r] = c["name"].get<std::string> ();
  }
  if (j.contains ("num_classes") && jsonInt (j["num_classes"], path, "num_classes") != t.num_classes)
    throw InputError (path, "'num_classes' disagrees with the length of 'classes'");
  t.ignore_reduced_id = jsonInt (j["ignore_reduced_id"], path, "ignore_reduced_id");
  if (j.contains ("ignore_raw_ids")) {
    if (!j["ignore_raw_ids"].is_array ())
      throw InputError (path, "'ignore_raw_ids' must be a list");
    for (const auto& v : j["ignore_raw_ids"])
      t.ignore_raw_ids.push_back (jsonInt (v, path, "ignore_raw_ids entry"));
  }
  const auto& map = j["raw_id_to_reduced_id"];
  if (!map.is_object ())
    throw InputError (path, "'raw_id_to_reduced_id' must be an object");
  for (auto it = map.begin (); it != map.end (); ++it) {
    int raw = 0;
    if (!parseInt (it.key (), raw))
      throw InputError (path, "raw_id_to_reduced_id: key '" + it.key () + "' is not an integer");
    const int red = jsonInt (it.value (), path, "raw_id_to_reduced_id[" + it.key () + "]");
    if (red != t.ignore_reduced_id && (red < 0 || red >= t.num_classes))
      throw InputError (path, "raw_id_to_reduced_id[" + it.key () + "] = " + std::to_string (red) +
                                  " is neither a class nor the ignore id");
    t.raw_to_reduced[raw] = red;
  }
  for (int raw : t.ignore_raw_ids)
    t.raw_to_reduced[raw] = t.ignore_reduced_id;
  for (int r = 0; r < t.num_classes; ++r) {
    const auto it = t.raw_to_reduced.find (t.raw_ids[r]);
    if (it == t.raw_to_reduced.end () || it->second != r)
      throw InputError (path, "class '" + t.names[r] + "': raw id " + std::to_string (t.raw_ids[r]) +
                                  " does not map to reduced id " + std::to_string (r));
  }
  if (j.contains ("splits"))
    t.splits = splitsFromJson (j["splits"], path, t.num_classes);
  return t;
}

std::vector<ClassSplit>
readSplits (const std::string& path, int num_classes)
{
  return parseSplits (readFile (path), path, num_classes);
}

std::vector<ClassSplit>
parseSplits (const std::string& text, const std::string& path, int num_classes)
{
  const ordered_json j = parseJson (text, path);
  if (j.is_object () && j.contains ("splits"))
    return splitsFromJson (j["splits"], path, num_classes);
  return splitsFromJson (j, path, num_classes);
}

std::vector<std::pair<int, std::string>>
readIdNameFile (const std::string& path)
{
  return parseIdNames (readFile (path), path);
}

std::vector<std::pair<int, std::string>>
parseIdNames (const std::string& text, const std::string& path)
{
  // io::parseClassNames detects the "id name" format; here every line must have it.
  const io::ClassNameList list = io::parseClassNames (text, path);
  std::vector<std::pair<int, std::string>> out;
  for (const auto& e : list.entries) {
    if (!list.with_ids)
      if (e.line == list.first_plain_line)
        throw InputError (path,
                          "line " + std::to_string (e.line) + ": " + shown (e.name) + " is not '<integer id> <name>'");
    out.emplace_back (e.id, e.name);
  }
  return out;
}

std::vector<std::string>
readClassNames (const std::string& path, int num_classes, const ClassTable* table)
{
  // The format detection and parsing are io::parseClassNames'; this maps the ids.
  const io::ClassNameList list = io::parseClassNames (readFile (path), path);
  std::vector<std::string> names (num_classes);
  if (list.with_ids) {
    for (const auto& e : list.entries) {
      int c = e.id;
      if (table) {
        const auto it = table->raw_to_reduced.find (e.id);
        if (it == table->raw_to_reduced.end () || it->second == table->ignore_reduced_id)
          continue;
        c = it->second;
      }
      if (c < 0 || c >= num_classes)
        continue;
      names[c] = e.name;
    }
  }
  else {
    if (!list.empty_lines.empty ())
      throw InputError (path, "line " + std::to_string (list.empty_lines.front ()) + ": empty class name");
    if (static_cast<int> (list.entries.size ()) > num_classes)
      throw InputError (path, std::to_string (list.entries.size ()) + " names for " + std::to_string (num_classes) +
                                  " classes");
    for (const auto& e : list.entries)
      names[e.id] = e.name;
  }
  for (int c = 0; c < num_classes; ++c)
    if (names[c].empty ())
      names[c] = "class_" + std::to_string (c);
  return names;
}

} // namespace eval
} // namespace spnerf
} // namespace pcl
