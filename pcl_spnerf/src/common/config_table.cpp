#include <pcl/spnerf/common/config_table.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace config
{
std::size_t
editDistance (const std::string& a, const std::string& b)
{
  std::vector<std::size_t> prev (b.size () + 1), cur (b.size () + 1);
  for (std::size_t j = 0; j <= b.size (); ++j)
    prev[j] = j;
  for (std::size_t i = 1; i <= a.size (); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size (); ++j)
      cur[j] = std::min ({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap (prev, cur);
  }
  return prev[b.size ()];
}

std::string
closestName (const std::string& name, const std::vector<std::string>& candidates)
{
  std::string best;
  std::size_t best_d = 3;
  for (const std::string& c : candidates) {
    const std::size_t d = editDistance (name, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string
textOf (const nlohmann::json& v)
{
  if (v.is_string ())
    return v.get<std::string> ();
  if (v.is_array ()) {
    std::string out;
    for (const auto& e : v)
      out += (out.empty () ? "" : ",") + textOf (e);
    return out;
  }
  return v.dump ();
}

namespace
{
void
leafKeysInto (const nlohmann::json& j, const std::string& prefix, std::vector<std::string>& out)
{
  if (j.is_object () && !j.empty ()) {
    for (const auto& kv : j.items ())
      leafKeysInto (kv.value (), prefix.empty () ? kv.key () : prefix + "." + kv.key (), out);
  }
  else if (j.is_array () && !j.empty () && j[0].is_object ())
    leafKeysInto (j[0], prefix + "[]", out);
  else
    out.push_back (prefix);
}

} // namespace

std::vector<std::string>
leafKeys (const nlohmann::json& j)
{
  std::vector<std::string> out;
  leafKeysInto (j, "", out);
  return out;
}

} // namespace config
} // namespace spnerf
} // namespace pcl
