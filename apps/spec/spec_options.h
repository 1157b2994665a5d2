/*
 * pcl_spnerf apps — the command-line options of a run, generated from the run specification:
 * one option per key of pipeline::RunSpec's "run" and "demo" sections (--feature-views for
 * run.feature_views), its doc as the help text, its default shown; the value's type, range and
 * choices are checked by the key's table (an error names the option), so the options and the
 * specification cannot drift apart. pcl_spnerf_segment's only hand-written options are the
 * positional SCENE_DIR (run.scene_dir) and --demo OUT_DIR (run.demo and run.out).
 */
#pragma once

#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <map>
#include <string>

namespace pcl
{
namespace spnerf
{
namespace app
{
class RunSpecOptions
{
public:
  /** \brief Adds the options to cli. */
  explicit RunSpecOptions (CLI::App& cli);
  /** \brief After cli.parse: {"run": {...}, "demo": {...}} with the options that were given,
    * each read through its key's table; InputError ("--name: problem") for a bad value. */
  nlohmann::json given () const;
  /** \brief The option of a key ("run.feature_views" -> "--feature-views"). */
  static std::string optionName (const std::string& key);

private:
  struct Value
  {
    std::string section, key;
    CLI::Option* option = nullptr;
    std::string text;
    bool flag_value = false;
  };
  std::map<std::string, Value> values_; ///< by option name
  std::string scene_dir_, demo_out_;
  CLI::Option* scene_opt_ = nullptr;
  CLI::Option* demo_opt_ = nullptr;
};

} // namespace app
} // namespace spnerf
} // namespace pcl
