#include "spec/spec_options.h"

#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/pipeline/run_spec.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace app
{
namespace
{
template <typename S>
std::string
defaultText (const config::Field<S>& f)
{
  const nlohmann::json v = f.write (S ());
  if (v.is_null () || (v.is_string () && v.get<std::string> ().empty ()))
    return "";
  return config::textOf (v);
}

/** The keys without an option of their own: the positional SCENE_DIR, --demo OUT_DIR. */
bool
handWritten (const std::string& section, const std::string& key)
{
  return section == "run" && (key == "scene_dir" || key == "demo" || key == "out");
}
} // namespace

std::string
RunSpecOptions::optionName (const std::string& key)
{
  std::string n = key.substr (key.find ('.') + 1);
  std::replace (n.begin (), n.end (), '_', '-');
  return "--" + n;
}

RunSpecOptions::RunSpecOptions (CLI::App& cli)
{
  scene_opt_ = cli.add_option ("scene", scene_dir_, "scene folder")->check (CLI::ExistingDirectory);
  demo_opt_ = cli.add_option ("--demo", demo_out_, "generate the built-in demo scene into OUT_DIR/scene and process it")
                  ->type_name ("OUT_DIR");
  auto add = [&] (const std::string& section, const auto& table) {
    for (const auto& f : table.fields ()) {
      if (handWritten (section, f.name) && f.name != "out")
        continue;
      const std::string name = optionName (section + "." + f.name);
      Value& v = values_[name];
      v.section = section;
      v.key = f.name;
      std::string doc = f.doc;
      if (!f.choices.empty ()) {
        std::string c;
        for (const auto& n : f.choices)
          c += (c.empty () ? "" : " | ") + n;
        doc = c + ": " + doc;
      }
      if (f.flag)
        v.option = cli.add_flag (name, v.flag_value, doc);
      else {
        v.option = cli.add_option (name, v.text, doc);
        const std::string d = defaultText (f);
        if (!d.empty ())
          v.option->default_str (d);
      }
    }
  };
  add ("run", pipeline::RunOptions::table ());
  add ("demo", pipeline::DemoOptions::table ());
}

nlohmann::json
RunSpecOptions::given () const
{
  nlohmann::json out = {{"run", nlohmann::json::object ()}, {"demo", nlohmann::json::object ()}};
  for (const auto& kv : values_) {
    const Value& v = kv.second;
    if (v.option->count () == 0)
      continue;
    const config::Where w{"", kv.first};
    auto read = [&] (const auto& table, auto scratch) {
      const auto* f = table.find (v.key);
      const nlohmann::json value = f->flag ? nlohmann::json (v.flag_value) : f->from_text (v.text, w);
      f->read (scratch, value, w, nullptr); // type, range and choices, the error naming the option
      out[v.section][v.key] = value;
    };
    if (v.section == "run")
      read (pipeline::RunOptions::table (), pipeline::RunOptions ());
    else
      read (pipeline::DemoOptions::table (), pipeline::DemoOptions ());
  }
  if (demo_opt_->count ()) {
    if (scene_opt_->count () || values_.at ("--out").option->count ())
      throw CLI::ValidationError ("--demo", "takes the output folder itself; do not also give SCENE_DIR or --out");
    out["run"]["demo"] = true;
    out["run"]["out"] = demo_out_;
  }
  if (scene_opt_->count ())
    out["run"]["scene_dir"] = scene_dir_;
  return out;
}

} // namespace app
} // namespace spnerf
} // namespace pcl
