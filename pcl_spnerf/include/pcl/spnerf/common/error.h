/*
 * pcl_spnerf — error types shared by every module.
 */
#pragma once

#include <stdexcept>
#include <string>

namespace pcl
{
namespace spnerf
{
/** \brief Bad user input: a missing, malformed, truncated or inconsistent file, or a bad
  * parameter value. Apps map it to exit status 2. The message always names the file (or
  * the parameter) and the problem: "<file>: <problem>".
  */
class InputError : public std::runtime_error
{
public:
  /** \brief Error about a file.
    * \param[in] file the offending file (or parameter name)
    * \param[in] problem what is wrong with it
    */
  InputError (const std::string& file, const std::string& problem)
    : std::runtime_error (file.empty () ? problem : file + ": " + problem), file_ (file)
  {}

  /** \brief The file (or parameter) the error is about; may be empty. */
  const std::string& file () const noexcept { return file_; }

private:
  std::string file_;
};

/** \brief Throws InputError(file, problem) when cond is false. */
inline void
require (bool cond, const std::string& file, const std::string& problem)
{
  if (!cond)
    throw InputError (file, problem);
}

} // namespace spnerf
} // namespace pcl
