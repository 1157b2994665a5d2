/*
 * pcl_spnerf — an X display for offscreen VTK rendering on machines without one.
 */
#pragma once

#include <string>

namespace pcl
{
namespace spnerf
{
namespace viz
{
/** \brief Makes sure VTK can render: when no X display can be opened and `Xvfb` is installed,
  * starts a private Xvfb server on a free display number, points DISPLAY at it for this
  * process and stops it again in the destructor (the server also dies with this process).
  * Debian's VTK needs an X display even for offscreen rendering; this is what `xvfb-run`
  * does, built in so that headless runs still get their pictures. */
class HeadlessDisplay
{
public:
  HeadlessDisplay ();
  ~HeadlessDisplay ();
  HeadlessDisplay (const HeadlessDisplay&) = delete;
  HeadlessDisplay& operator= (const HeadlessDisplay&) = delete;

  /** \brief A display can be used (an existing one, or the started Xvfb). */
  bool available () const { return available_; }
  /** \brief This object started Xvfb. */
  bool started () const { return pid_ > 0; }
  /** \brief Why no display is available (empty when one is). */
  const std::string& problem () const { return problem_; }

private:
  int pid_ = -1;
  bool available_ = false;
  bool had_display_ = false;
  std::string old_display_, problem_;
};

} // namespace viz
} // namespace spnerf
} // namespace pcl
