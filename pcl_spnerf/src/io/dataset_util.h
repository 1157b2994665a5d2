// Private helpers shared by the dataset readers (not installed).
#pragma once

#include <pcl/spnerf/io/dataset.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace io
{
namespace detail
{
/** The first candidate that is a regular file, or "". */
std::string
firstExisting (const std::vector<std::filesystem::path>& candidates);

/** Applies stride / max_frames, checks the scene has frames and validates the images. */
void
finishScene (Scene& s, const SceneLoadOptions& o);

/** Parses a JSON file; InputError naming the file on a syntax error. */
nlohmann::json
parseJsonFile (const std::string& path, std::size_t max_bytes = std::size_t (1) << 30);

/** Parses JSON text; InputError naming `name` on a syntax error. */
nlohmann::json
parseJsonText (const std::string& text, const std::string& name);
} // namespace detail
} // namespace io
} // namespace spnerf
} // namespace pcl
