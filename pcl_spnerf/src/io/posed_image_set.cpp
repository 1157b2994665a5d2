#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/posed_image_set.h>

#include <cmath>

namespace pcl
{
namespace spnerf
{

namespace io
{
namespace
{
/** The one size check of every image against its intrinsics. */
void
checkDims (int width, int height, const PinholeCamera& cam, const std::string& path)
{
  if (width != cam.width || height != cam.height)
    throw InputError (path, "image is " + std::to_string (width) + "x" + std::to_string (height) +
                                " but the intrinsics say " + std::to_string (cam.width) + "x" +
                                std::to_string (cam.height));
}

template <typename Img>
void
checkSize (const Img& img, const PinholeCamera& cam, const std::string& path)
{
  checkDims (img.width, img.height, cam, path);
}
} // namespace

bool
PosedImageSet::hasDepth () const
{
  if (frames_.empty ())
    return false;
  for (const Frame& f : frames_)
    if (!f.depth && f.depth_path.empty ())
      return false;
  return true;
}

bool
PosedImageSet::hasLabels () const
{
  if (frames_.empty ())
    return false;
  for (const Frame& f : frames_)
    if (!f.labels && f.label_path.empty ())
      return false;
  return true;
}

ImageRGB8
PosedImageSet::loadRGB (std::size_t i) const
{
  const Frame& f = frames_.at (i);
  if (f.rgb) {
    checkSize (*f.rgb, f.camera, f.name);
    return *f.rgb;
  }
  ImageRGB8 img = readImageRGB8 (f.rgb_path);
  checkSize (img, f.camera, f.rgb_path);
  return img;
}

DepthImage
PosedImageSet::loadDepth (std::size_t i) const
{
  const Frame& f = frames_.at (i);
  if (f.depth) {
    checkSize (*f.depth, f.camera, f.name);
    return *f.depth;
  }
  if (f.depth_path.empty ())
    throw InputError (f.name, "frame has no depth image");
  DepthImage d = readDepthPNG (f.depth_path, f.depth_scale);
  if (f.depth_camera.width <= 0) {
    checkSize (d, f.camera, f.depth_path);
    return d;
  }
  checkSize (d, f.depth_camera, f.depth_path);
  const PinholeCamera& c = f.camera;
  const PinholeCamera& dc = f.depth_camera;
  DepthImage out (c.width, c.height, 0.f);
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const int du = int (std::lround ((u - c.cx) / c.fx * dc.fx + dc.cx));
      const int dv = int (std::lround ((v - c.cy) / c.fy * dc.fy + dc.cy));
      if (du >= 0 && dv >= 0 && du < dc.width && dv < dc.height)
        out.at (u, v) = d.at (du, dv);
    }
  return out;
}

LabelImage
PosedImageSet::loadLabels (std::size_t i) const
{
  const Frame& f = frames_.at (i);
  if (f.labels) {
    checkSize (*f.labels, f.camera, f.name);
    return *f.labels;
  }
  if (f.label_path.empty ())
    throw InputError (f.name, "frame has no label image");
  const ImageGray16 raw = readImageGray16 (f.label_path);
  checkSize (raw, f.camera, f.label_path);
  LabelImage l (raw.width, raw.height, -1);
  for (std::size_t k = 0; k < raw.data.size (); ++k)
    l.data[k] = std::int32_t (raw.data[k]) - 1;
  return l;
}

void
PosedImageSet::validate () const
{
  for (const Frame& f : frames_) {
    f.camera.validate (f.name);
    validatePose (f.c2w, f.name);
    auto check = [&] (const std::string& path, int want_bits, const PinholeCamera& cam) {
      if (path.empty ())
        return;
      if (!isRegularFile (path))
        throw InputError (path, "missing image file");
      int w, h, c, bits;
      readImageInfo (path, w, h, c, bits);
      checkDims (w, h, cam, path);
      if (want_bits == 16 && (bits != 16 || c != 1))
        throw InputError (path, "expected a 16-bit single-channel PNG, found " + std::to_string (bits) + "-bit with " +
                                    std::to_string (c) + " channel(s)");
      if (want_bits == 8 && bits != 8)
        throw InputError (path, "expected an 8-bit colour image, found a 16-bit image");
    };
    if (!f.rgb)
      check (f.rgb_path, 8, f.camera);
    if (!f.depth)
      check (f.depth_path, 16, f.depth_camera.width > 0 ? f.depth_camera : f.camera);
    if (!f.labels)
      check (f.label_path, 16, f.camera);
  }
}

PosedImageSet
PosedImageSet::subset (const std::vector<std::size_t>& indices) const
{
  PosedImageSet s;
  for (std::size_t i : indices)
    s.add (frames_.at (i));
  return s;
}

PosedImageSet::HoldoutSplit
PosedImageSet::splitHoldout (int every, const std::string& source) const
{
  if (every < 1)
    throw InputError (source, "holdout_every must be >= 1 (got " + std::to_string (every) + ")");
  std::vector<std::size_t> train_ids, test_ids;
  for (std::size_t i = 0; i < frames_.size (); ++i)
    (i % std::size_t (every) == std::size_t (every / 2) ? test_ids : train_ids).push_back (i);
  if (train_ids.empty () || test_ids.empty ())
    throw InputError (source, "too few frames (" + std::to_string (frames_.size ()) + ") to hold out every " +
                                  std::to_string (every) + "-th one");
  return {subset (train_ids), subset (test_ids)};
}

} // namespace io
} // namespace spnerf
} // namespace pcl
