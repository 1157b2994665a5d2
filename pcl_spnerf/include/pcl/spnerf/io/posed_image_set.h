/*
 * pcl_spnerf — a set of posed images, loaded lazily from disk.
 */
#pragma once

#include <pcl/spnerf/io/camera.h>
#include <pcl/spnerf/io/image.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{

namespace io
{
/** \brief One posed view: intrinsics, camera-to-world pose (OpenCV axes) and where its
  * images are. Images are either files (decoded on demand) or held in memory (generated
  * scenes, tests). */
struct Frame
{
  PinholeCamera camera;
  Pose c2w = Pose::Identity ();
  std::string name;           ///< e.g. "frame000012"
  std::string rgb_path;       ///< colour image file (8-bit)
  std::string depth_path;     ///< 16-bit depth PNG, empty when none
  float depth_scale = 1000.f; ///< PNG value / depth_scale = metres
  PinholeCamera depth_camera; ///< intrinsics of the depth image when they differ from `camera`
                              ///< (ScanNet); width 0 = same as camera. Same pose for both.
  std::string label_path;     ///< 16-bit per-pixel class-id PNG (value - 1 = class, 0 = none), empty when none
  std::shared_ptr<const ImageRGB8> rgb;     ///< in-memory colour (takes precedence over rgb_path)
  std::shared_ptr<const DepthImage> depth;  ///< in-memory depth in metres
  std::shared_ptr<const LabelImage> labels; ///< in-memory labels
};

/** \brief Posed images of a scene. Images are not kept in memory: loadRGB / loadDepth
  * decode the file each time (callers cache what they need), so a 200-image scene costs
  * only its metadata until it is used. Every load checks the image size against the
  * frame's intrinsics and throws InputError naming the file on a mismatch. */
class PosedImageSet
{
public:
  using Ptr = std::shared_ptr<PosedImageSet>;
  using ConstPtr = std::shared_ptr<const PosedImageSet>;

  std::size_t size () const { return frames_.size (); }
  bool empty () const { return frames_.empty (); }
  const Frame& frame (std::size_t i) const { return frames_.at (i); }
  Frame& frame (std::size_t i) { return frames_.at (i); }
  const std::vector<Frame>& frames () const { return frames_; }
  void add (Frame f) { frames_.push_back (std::move (f)); }

  /** \brief True when every frame has depth. */
  bool hasDepth () const;
  /** \brief True when every frame has per-pixel labels. */
  bool hasLabels () const;

  /** \brief Decodes frame i's colour image. */
  ImageRGB8 loadRGB (std::size_t i) const;
  /** \brief Decodes frame i's depth in metres (InputError when the frame has none). A depth
    * image with its own intrinsics (depth_camera) is resampled to the colour camera by
    * nearest neighbour along each colour pixel's ray. */
  DepthImage loadDepth (std::size_t i) const;
  /** \brief Decodes frame i's label image (InputError when the frame has none). */
  LabelImage loadLabels (std::size_t i) const;

  /** \brief Checks that every referenced file exists and (cheaply, from the header) that
    * its size matches the intrinsics; throws InputError naming the first bad file. */
  void validate () const;

  /** \brief A subset of frames (e.g. training / held-out views). */
  PosedImageSet subset (const std::vector<std::size_t>& indices) const;

  /** \brief Training and held-out views (defined below the class). */
  struct HoldoutSplit;
  /** \brief The held-out split of pcl_spnerf_train and pcl_spnerf_segment --holdout-every:
    * frame i is held out when i % every == every / 2, the others train.
    * \param[in] every K (>= 1)
    * \param[in] source named in the InputError thrown when either part would be empty */
  HoldoutSplit splitHoldout (int every, const std::string& source) const;

private:
  std::vector<Frame> frames_;
};

struct PosedImageSet::HoldoutSplit
{
  PosedImageSet train;   ///< the other frames
  PosedImageSet heldout; ///< frame i when i % every == every / 2
};

} // namespace io
} // namespace spnerf
} // namespace pcl
