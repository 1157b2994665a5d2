/*
 * pcl_spnerf — strict, table-driven configuration structs.
 *
 * A configuration struct lists its fields once, in a Table: name, member pointer, doc string
 * and an optional constraint. The table reads the struct from JSON (strictly: an unknown key is
 * an InputError naming the file, the key path and the closest known key; a value of the wrong
 * type is one naming the key and the value), writes it back (every field, defaults filled in),
 * and lists the key paths for the documentation check (tests/test_segment_config.cpp checks
 * doc/parameters.md against them).
 *
 *   Table<MergeConfig> t ({field ("temperature", &MergeConfig::temperature, "tau of eq. 6", positive<float> ()), ...});
 *   t.read (cfg, json, Where{"run.json", "merge"});   // InputError("run.json", "merge.temperatur: unknown key, did you mean merge.temperature?")
 *
 * Value types: bool, int, std::int64_t, std::uint64_t, float, double, std::string, std::vector
 * of those, std::optional of those (unset = "the stage's default", written as null), and nested
 * structs with their own Table (section ()).
 */
#pragma once

#include <pcl/spnerf/common/error.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace config
{
/** \brief Levenshtein distance between a and b. */
std::size_t
editDistance (const std::string& a, const std::string& b);

/** \brief The candidate closest to name when it is a near miss (edit distance <= 2), else "". */
std::string
closestName (const std::string& name, const std::vector<std::string>& candidates);

/** \brief Where a value sits: the file ("run.json"; may be empty) and the key path
  * ("train.language_start"). Errors read "<source>: <path>: <problem>". */
struct Where
{
  std::string source;
  std::string path;

  Where key (const std::string& k) const { return {source, path.empty () ? k : path + "." + k}; }
  Where index (std::size_t i) const { return {source, path + "[" + std::to_string (i) + "]"}; }
  [[noreturn]] void fail (const std::string& problem) const
  {
    throw InputError (source, path.empty () ? problem : path + ": " + problem);
  }
};

/** \brief Reading and writing one value type strictly. */
template <typename T, typename Enable = void>
struct Value;

template <>
struct Value<bool>
{
  static bool read (const nlohmann::json& v, const Where& w)
  {
    if (!v.is_boolean ())
      w.fail ("must be true or false, got " + v.dump ());
    return v.get<bool> ();
  }
  static nlohmann::json write (bool b) { return b; }
  static nlohmann::json fromText (const std::string& t, const Where& w)
  {
    if (t == "true" || t == "1")
      return true;
    if (t == "false" || t == "0")
      return false;
    w.fail ("must be true or false, got \"" + t + "\"");
  }
};

template <typename T>
struct Value<T, std::enable_if_t<std::is_integral<T>::value && !std::is_same<T, bool>::value>>
{
  static T read (const nlohmann::json& v, const Where& w)
  {
    if (!v.is_number_integer ())
      w.fail ("must be an integer, got " + v.dump ());
    if (v.is_number_unsigned ()) {
      const std::uint64_t u = v.get<std::uint64_t> ();
      if (u > std::uint64_t (std::numeric_limits<T>::max ()))
        w.fail ("out of range: " + v.dump ());
      return T (u);
    }
    const std::int64_t x = v.get<std::int64_t> ();
    if (x < 0 && std::is_unsigned<T>::value)
      w.fail ("must be a non-negative integer, got " + v.dump ());
    if (!std::is_unsigned<T>::value &&
        (x < std::int64_t (std::numeric_limits<T>::min ()) || x > std::int64_t (std::numeric_limits<T>::max ())))
      w.fail ("out of range: " + v.dump ());
    return T (x);
  }
  static nlohmann::json write (T x) { return x; }
  static nlohmann::json fromText (const std::string& t, const Where& w)
  {
    std::size_t used = 0;
    try {
      if (!t.empty () && t[0] != '-' && std::is_unsigned<T>::value) {
        const unsigned long long u = std::stoull (t, &used);
        if (used == t.size ())
          return nlohmann::json (std::uint64_t (u));
      }
      else if (!t.empty ()) {
        const long long x = std::stoll (t, &used);
        if (used == t.size ())
          return nlohmann::json (std::int64_t (x));
      }
    }
    catch (const std::exception&) {
    }
    w.fail ("must be an integer, got \"" + t + "\"");
  }
};

template <typename T>
struct Value<T, std::enable_if_t<std::is_floating_point<T>::value>>
{
  static T read (const nlohmann::json& v, const Where& w)
  {
    if (!v.is_number ())
      w.fail ("must be a number, got " + v.dump ());
    const double d = v.get<double> ();
    if (!std::isfinite (d) || std::abs (d) > 1e30)
      w.fail ("must be a finite number, got " + v.dump ());
    return T (d);
  }
  static nlohmann::json write (T x) { return x; }
  static nlohmann::json fromText (const std::string& t, const Where& w)
  {
    std::size_t used = 0;
    try {
      const double d = std::stod (t, &used);
      if (used == t.size () && !t.empty ())
        return nlohmann::json (d);
    }
    catch (const std::exception&) {
    }
    w.fail ("must be a number, got \"" + t + "\"");
  }
};

template <>
struct Value<std::string>
{
  static std::string read (const nlohmann::json& v, const Where& w)
  {
    if (!v.is_string ())
      w.fail ("must be a string, got " + v.dump ());
    return v.get<std::string> ();
  }
  static nlohmann::json write (const std::string& s) { return s; }
  static nlohmann::json fromText (const std::string& t, const Where&) { return t; }
};

template <typename T>
struct Value<std::vector<T>>
{
  static std::vector<T> read (const nlohmann::json& v, const Where& w)
  {
    if (!v.is_array ())
      w.fail ("must be an array, got " + v.dump ());
    std::vector<T> out;
    for (std::size_t i = 0; i < v.size (); ++i)
      out.push_back (Value<T>::read (v[i], w.index (i)));
    return out;
  }
  static nlohmann::json write (const std::vector<T>& x)
  {
    nlohmann::json a = nlohmann::json::array ();
    for (const T& e : x)
      a.push_back (Value<T>::write (e));
    return a;
  }
  /** \brief Comma-separated values ("0.01,0.5"). */
  static nlohmann::json fromText (const std::string& t, const Where& w)
  {
    nlohmann::json a = nlohmann::json::array ();
    std::size_t b = 0;
    while (b <= t.size () && !t.empty ()) {
      const std::size_t e = std::min (t.find (',', b), t.size ());
      a.push_back (Value<T>::fromText (t.substr (b, e - b), w.index (a.size ())));
      b = e + 1;
    }
    return a;
  }
};

/** \brief Unset = the stage's own default (which may depend on the method or the scene); JSON null. */
template <typename T>
struct Value<std::optional<T>>
{
  static std::optional<T> read (const nlohmann::json& v, const Where& w)
  {
    if (v.is_null ())
      return std::nullopt;
    return Value<T>::read (v, w);
  }
  static nlohmann::json write (const std::optional<T>& x) { return x ? Value<T>::write (*x) : nlohmann::json (); }
  static nlohmann::json fromText (const std::string& t, const Where& w) { return Value<T>::fromText (t, w); }
};

/** \brief One field of a struct S: how it is read, written and documented. */
template <typename S>
struct Field
{
  std::string name;
  std::string doc;
  std::function<void (S&, const nlohmann::json&, const Where&, std::set<std::string>*)> read;
  std::function<nlohmann::json (const S&)> write;
  std::function<std::vector<std::string> ()> subkeys; ///< key paths below this field (sections); empty for a value
  /** \brief The JSON value of a text (a command-line option's value); empty for sections. */
  std::function<nlohmann::json (const std::string&, const Where&)> from_text;
  bool flag = false;                ///< a bool value (a command-line flag)
  std::vector<std::string> choices; ///< the values a string may take (oneOf), for help texts and checks
};

/** \brief Whether Value<T> reads a text (a Value specialisation elsewhere may not). */
template <typename T, typename = void>
struct HasFromText : std::false_type
{};
template <typename T>
struct HasFromText<T, std::void_t<decltype (Value<T>::fromText (std::string (), std::declval<const Where&> ()))>>
  : std::true_type
{};

/** \brief Value<T>::fromText as a function, or an empty one. */
template <typename T>
std::function<nlohmann::json (const std::string&, const Where&)>
fromTextOf ()
{
  if constexpr (HasFromText<T>::value)
    return [] (const std::string& t, const Where& w) { return Value<T>::fromText (t, w); };
  else
    return {};
}

/** \brief The text of a value as a command line takes it (from_text's inverse): strings as they
  * are, numbers as JSON writes them, arrays comma-separated. */
std::string
textOf (const nlohmann::json& v);

/** \brief A constraint: "" when x is fine, else the problem ("must be >= 1"). */
template <typename T>
using Check = std::function<std::string (const T&)>;

template <typename T>
Check<T>
atLeast (T lo)
{
  return [lo] (const T& x) { return x >= lo ? std::string () : "must be >= " + nlohmann::json (lo).dump (); };
}

template <typename T>
Check<T>
positive ()
{
  return [] (const T& x) { return x > T (0) ? std::string () : std::string ("must be > 0"); };
}

/** \brief One of the given strings. */
inline Check<std::string>
oneOf (std::vector<std::string> names)
{
  return [names] (const std::string& s) {
    std::string all;
    for (const auto& n : names) {
      if (s == n)
        return std::string ();
      all += (all.empty () ? "\"" : ", \"") + n + "\"";
    }
    return "must be one of " + all + ", got \"" + s + "\"";
  };
}

/** \brief A constraint on std::optional<T>: applies to a set value. */
template <typename T>
Check<std::optional<T>>
ifSet (Check<T> c)
{
  return [c] (const std::optional<T>& x) { return x ? c (*x) : std::string (); };
}

/** \brief A value field: S::*member of type T. */
template <typename S, typename T>
Field<S>
field (std::string name, T S::*member, std::string doc, Check<T> check = {})
{
  Field<S> f;
  f.name = std::move (name);
  f.doc = std::move (doc);
  f.read = [member, check] (S& s, const nlohmann::json& v, const Where& w, std::set<std::string>* given) {
    T x = Value<T>::read (v, w);
    if (check) {
      const std::string problem = check (x);
      if (!problem.empty ())
        w.fail (problem);
    }
    s.*member = std::move (x);
    if (given)
      given->insert (w.path);
  };
  f.write = [member] (const S& s) { return Value<T>::write (s.*member); };
  f.from_text = fromTextOf<T> ();
  f.flag = std::is_same<T, bool>::value;
  return f;
}

/** \brief A string field that takes one of names (checked, and listed in f.choices). */
template <typename S>
Field<S>
choiceField (std::string name, std::string S::*member, std::string doc, std::vector<std::string> names)
{
  Field<S> f = field (std::move (name), member, std::move (doc), oneOf (names));
  f.choices = std::move (names);
  return f;
}

/** \brief The fields of a struct S, listed once. */
template <typename S>
class Table
{
public:
  explicit Table (std::vector<Field<S>> fields) : fields_ (std::move (fields)) {}

  /** \brief Sets the fields j names (an object; null = nothing); the others keep their value.
    * Every key read is added to given (its full path) when given is not null. */
  void read (S& s, const nlohmann::json& j, const Where& w, std::set<std::string>* given = nullptr) const
  {
    if (j.is_null ())
      return;
    if (!j.is_object ())
      w.fail ("must be a JSON object, got " + j.dump ());
    for (const auto& kv : j.items ()) {
      const Field<S>* f = find (kv.key ());
      if (!f) {
        const std::string hint = closestName (kv.key (), names ());
        w.key (kv.key ()).fail ("unknown key" +
                                (hint.empty () ? std::string () : ", did you mean " + w.key (hint).path + "?"));
      }
      f->read (s, kv.value (), w.key (kv.key ()), given);
    }
  }

  /** \brief Every field (defaults filled in); an alias (a field without write) is left out. */
  nlohmann::json write (const S& s) const
  {
    nlohmann::json j = nlohmann::json::object ();
    for (const auto& f : fields_)
      if (f.write)
        j[f.name] = f.write (s);
    return j;
  }

  /** \brief Every key path below the struct ("a", "b.c", ...). */
  std::vector<std::string> keys () const
  {
    std::vector<std::string> out;
    for (const auto& f : fields_) {
      const std::vector<std::string> sub = f.subkeys ? f.subkeys () : std::vector<std::string>{};
      if (sub.empty ())
        out.push_back (f.name);
      for (const auto& k : sub)
        out.push_back (f.name + (k.rfind ("[]", 0) == 0 ? "" : ".") + k); // "grids[].n_levels"
    }
    return out;
  }

  std::vector<std::string> names () const
  {
    std::vector<std::string> out;
    for (const auto& f : fields_)
      out.push_back (f.name);
    return out;
  }

  const std::vector<Field<S>>& fields () const { return fields_; }

  /** \brief The field called name, or null. */
  const Field<S>* find (const std::string& name) const
  {
    for (const auto& f : fields_)
      if (f.name == name)
        return &f;
    return nullptr;
  }

private:
  std::vector<Field<S>> fields_;
};

/** \brief A nested struct member S::*member with its own table. */
template <typename S, typename T>
Field<S>
section (std::string name, T S::*member, const Table<T>& table, std::string doc)
{
  Field<S> f;
  f.name = std::move (name);
  f.doc = std::move (doc);
  const Table<T>* t = &table; // tables are function-local statics
  f.read = [member, t] (S& s, const nlohmann::json& v, const Where& w, std::set<std::string>* given) {
    t->read (s.*member, v, w, given);
  };
  f.write = [member, t] (const S& s) { return t->write (s.*member); };
  f.subkeys = [t] { return t->keys (); };
  return f;
}

/** \brief A value reached through ref (a member of a member, ...): ref (s) is the T to read
  * into and write from. */
template <typename S, typename T>
Field<S>
fieldAt (std::string name, std::function<T&(S&)> ref, std::string doc, Check<T> check = {})
{
  Field<S> f;
  f.name = std::move (name);
  f.doc = std::move (doc);
  f.read = [ref, check] (S& s, const nlohmann::json& v, const Where& w, std::set<std::string>* given) {
    T x = Value<T>::read (v, w);
    if (check) {
      const std::string problem = check (x);
      if (!problem.empty ())
        w.fail (problem);
    }
    ref (s) = std::move (x);
    if (given)
      given->insert (w.path);
  };
  f.write = [ref] (const S& s) { return Value<T>::write (ref (const_cast<S&> (s))); };
  f.from_text = fromTextOf<T> ();
  f.flag = std::is_same<T, bool>::value;
  return f;
}

/** \brief An enum value reached through ref, written as one of the given names. */
template <typename S, typename E>
Field<S>
choice (std::string name, std::function<E&(S&)> ref, std::vector<std::pair<std::string, E>> names, std::string doc)
{
  Field<S> f;
  f.name = std::move (name);
  f.doc = std::move (doc);
  std::vector<std::string> all;
  for (const auto& n : names)
    all.push_back (n.first);
  const Check<std::string> check = oneOf (all);
  f.read = [ref, names, check] (S& s, const nlohmann::json& v, const Where& w, std::set<std::string>* given) {
    const std::string x = Value<std::string>::read (v, w);
    const std::string problem = check (x);
    if (!problem.empty ())
      w.fail (problem);
    for (const auto& n : names)
      if (n.first == x)
        ref (s) = n.second;
    if (given)
      given->insert (w.path);
  };
  f.write = [ref, names] (const S& s) {
    for (const auto& n : names)
      if (n.second == ref (const_cast<S&> (s)))
        return nlohmann::json (n.first);
    return nlohmann::json ();
  };
  f.from_text = [] (const std::string& t, const Where&) { return nlohmann::json (t); };
  f.choices = all;
  return f;
}

/** \brief A key whose value must be the given string (a type tag such as tiny-cuda-nn's
  * "otype"), written as it. */
template <typename S>
Field<S>
constant (std::string name, std::string value, std::string doc)
{
  Field<S> f;
  f.name = std::move (name);
  f.doc = std::move (doc);
  f.read = [value] (S&, const nlohmann::json& v, const Where& w, std::set<std::string>* given) {
    if (Value<std::string>::read (v, w) != value)
      w.fail ("must be \"" + value + "\", got " + v.dump ());
    if (given)
      given->insert (w.path);
  };
  f.write = [value] (const S&) { return nlohmann::json (value); };
  return f;
}

/** \brief A JSON object whose keys are more fields of the same struct (tiny-cuda-nn's
  * "network": {"n_neurons": .., "n_hidden_layers": ..} over flat members). */
template <typename S>
Field<S>
group (std::string name, const Table<S>& table, std::string doc)
{
  Field<S> f;
  f.name = std::move (name);
  f.doc = std::move (doc);
  const Table<S>* t = &table; // tables are function-local statics
  f.read = [t] (S& s, const nlohmann::json& v, const Where& w, std::set<std::string>* given) {
    t->read (s, v, w, given);
  };
  f.write = [t] (const S& s) { return t->write (s); };
  f.subkeys = [t] { return t->keys (); };
  return f;
}

/** \brief Key paths of the leaves of a JSON value (objects recursed; an array of objects as
  * "name[]" with its first element's keys; anything else is a leaf). */
std::vector<std::string>
leafKeys (const nlohmann::json& j);

} // namespace config
} // namespace spnerf
} // namespace pcl
