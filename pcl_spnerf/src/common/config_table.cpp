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

std::string
kindOf (const nlohmann::json& j)
{
  if (j.is_object ())
    return "a JSON object";
  if (j.is_array ())
    return "an array";
  if (j.is_string ())
    return "a string";
  if (j.is_boolean ())
    return "true or false";
  if (j.is_number_integer ())
    return "an integer";
  if (j.is_number ())
    return "a number";
  return "null";
}

bool
sameKind (const nlohmann::json& user, const nlohmann::json& ref)
{
  if (ref.is_number_integer ())
    return user.is_number_integer ();
  if (ref.is_number ())
    return user.is_number ();
  if (ref.is_object ())
    return user.is_object ();
  if (ref.is_array ())
    return user.is_array ();
  if (ref.is_string ())
    return user.is_string ();
  if (ref.is_boolean ())
    return user.is_boolean ();
  return true;
}
} // namespace

std::vector<std::string>
leafKeys (const nlohmann::json& j)
{
  std::vector<std::string> out;
  leafKeysInto (j, "", out);
  return out;
}

void
checkShape (const nlohmann::json& user, const nlohmann::json& reference, const Where& w, std::set<std::string>* given)
{
  if (!sameKind (user, reference))
    w.fail ("must be " + kindOf (reference) + ", got " + user.dump ());
  if (reference.is_object ()) {
    std::vector<std::string> names;
    for (const auto& kv : reference.items ())
      names.push_back (kv.key ());
    for (const auto& kv : user.items ()) {
      if (!reference.contains (kv.key ())) {
        const std::string hint = closestName (kv.key (), names);
        w.key (kv.key ()).fail ("unknown key" +
                                (hint.empty () ? std::string () : ", did you mean " + w.key (hint).path + "?"));
      }
      checkShape (kv.value (), reference[kv.key ()], w.key (kv.key ()), given);
    }
    return;
  }
  if (reference.is_array () && !reference.empty ()) {
    const bool objects = reference[0].is_object ();
    for (std::size_t i = 0; i < user.size (); ++i)
      if (objects || !sameKind (user[i], reference[0]))
        checkShape (user[i], reference[0], w.index (i), nullptr);
  }
  if (given)
    given->insert (w.path);
}

} // namespace config
} // namespace spnerf
} // namespace pcl
