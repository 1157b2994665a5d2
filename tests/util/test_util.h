/*
 * Shared helpers for the test suite: where the data lives, temporary folders.
 */
#pragma once

#include <string>

namespace pcl
{
namespace spnerf
{
namespace test
{
/** \brief The shared real data / fixtures folder (../shared by default), with a subpath. */
std::string
sharedPath (const std::string& sub = "");

/** \brief tests/data in the repository, with a subpath. */
std::string
testDataPath (const std::string& sub = "");

/** \brief A fresh empty temporary directory, unique per call (under the build tree). */
std::string
makeTempDir (const std::string& tag);

/** \brief Path of an app binary built in this tree (apps/<name>). */
std::string
appPath (const std::string& name);

} // namespace test
} // namespace spnerf
} // namespace pcl
