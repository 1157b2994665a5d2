/*
 * pcl_spnerf — CLIP image preprocessing.
 */
#include <pcl/spnerf/clip/preprocess.h>

#include <pcl/spnerf/common/error.h>

#include <cmath>
#include <cstdint>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
constexpr int kPrecisionBits = 32 - 8 - 2;

double
bicubic (double x)
{
  const double a = -0.5;
  if (x < 0.0)
    x = -x;
  if (x < 1.0)
    return ((a + 2.0) * x - (a + 3.0)) * x * x + 1;
  if (x < 2.0)
    return (((x - 5) * x + 8) * x - 4) * a;
  return 0.0;
}

/// Per output index: first input index, count, and fixed-point weights (ksize per row).
struct Coeffs
{
  int ksize = 0;
  std::vector<int> lo, n;
  std::vector<std::int32_t> k;
};

Coeffs
precompute (int in_size, int out_size)
{
  const double scale = static_cast<double> (static_cast<float> (in_size) - 0.f) / out_size;
  const double fs = scale < 1.0 ? 1.0 : scale;
  const double support = 2.0 * fs;
  Coeffs c;
  c.ksize = static_cast<int> (std::ceil (support)) * 2 + 1;
  c.lo.resize (out_size);
  c.n.resize (out_size);
  c.k.assign (static_cast<std::size_t> (out_size) * c.ksize, 0);
  std::vector<double> w (c.ksize);
  for (int i = 0; i < out_size; ++i) {
    const double center = (i + 0.5) * scale;
    const double ss = 1.0 / fs;
    int xmin = static_cast<int> (center - support + 0.5);
    if (xmin < 0)
      xmin = 0;
    int xmax = static_cast<int> (center + support + 0.5);
    if (xmax > in_size)
      xmax = in_size;
    xmax -= xmin;
    double ww = 0.0;
    for (int x = 0; x < xmax; ++x) {
      w[x] = bicubic ((x + xmin - center + 0.5) * ss);
      ww += w[x];
    }
    for (int x = 0; x < xmax; ++x) {
      const double v = ww != 0.0 ? w[x] / ww : w[x];
      c.k[static_cast<std::size_t> (i) * c.ksize + x] =
          v < 0 ? static_cast<std::int32_t> (-0.5 + v * (1 << kPrecisionBits))
                : static_cast<std::int32_t> (0.5 + v * (1 << kPrecisionBits));
    }
    c.lo[i] = xmin;
    c.n[i] = xmax;
  }
  return c;
}

inline std::uint8_t
clip8 (std::int32_t v)
{
  if (v >= (1 << kPrecisionBits << 8))
    return 255;
  if (v <= 0)
    return 0;
  return static_cast<std::uint8_t> (v >> kPrecisionBits);
}
} // namespace

io::ImageRGB8
resizeBicubic (const io::ImageRGB8& in, int ow, int oh)
{
  if (in.width <= 0 || in.height <= 0 || ow <= 0 || oh <= 0)
    throw InputError ("image", "cannot resize an empty image or to an empty size");
  io::ImageRGB8 cur = in;
  if (ow != in.width) {
    const Coeffs c = precompute (in.width, ow);
    io::ImageRGB8 out (ow, in.height);
#pragma omp parallel for schedule(static) if (in.height > 64)
    for (int y = 0; y < in.height; ++y)
      for (int x = 0; x < ow; ++x) {
        const std::int32_t* k = &c.k[static_cast<std::size_t> (x) * c.ksize];
        for (int ch = 0; ch < 3; ++ch) {
          std::int32_t ss = 1 << (kPrecisionBits - 1);
          for (int j = 0; j < c.n[x]; ++j)
            ss += static_cast<std::int32_t> (cur.at (c.lo[x] + j, y, ch)) * k[j];
          out.at (x, y, ch) = clip8 (ss);
        }
      }
    cur = std::move (out);
  }
  if (oh != in.height) {
    const Coeffs c = precompute (in.height, oh);
    io::ImageRGB8 out (cur.width, oh);
#pragma omp parallel for schedule(static) if (oh > 64)
    for (int y = 0; y < oh; ++y) {
      const std::int32_t* k = &c.k[static_cast<std::size_t> (y) * c.ksize];
      for (int x = 0; x < cur.width; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          std::int32_t ss = 1 << (kPrecisionBits - 1);
          for (int j = 0; j < c.n[y]; ++j)
            ss += static_cast<std::int32_t> (cur.at (x, c.lo[y] + j, ch)) * k[j];
          out.at (x, y, ch) = clip8 (ss);
        }
    }
    cur = std::move (out);
  }
  return cur;
}

void
shortestSideSize (int w, int h, int size, int& ow, int& oh)
{
  if (w <= h) {
    ow = size;
    oh = static_cast<int> (static_cast<double> (size) * h / w);
  }
  else {
    oh = size;
    ow = static_cast<int> (static_cast<double> (size) * w / h);
  }
}

io::ImageRGB8
centerCrop (const io::ImageRGB8& in, int size)
{
  if (in.width < size || in.height < size)
    throw InputError ("image", "image " + std::to_string (in.width) + "x" + std::to_string (in.height) +
                                   " is smaller than the crop " + std::to_string (size));
  const int left = static_cast<int> (std::nearbyint ((in.width - size) / 2.0));
  const int top = static_cast<int> (std::nearbyint ((in.height - size) / 2.0));
  io::ImageRGB8 out (size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      for (int c = 0; c < 3; ++c)
        out.at (x, y, c) = in.at (left + x, top + y, c);
  return out;
}

io::ImageRGB8
resizeAndCenterCrop (const io::ImageRGB8& in, int size)
{
  if (in.width <= 0 || in.height <= 0)
    throw InputError ("image", "empty image");
  int ow = 0, oh = 0;
  shortestSideSize (in.width, in.height, size, ow, oh);
  return centerCrop (resizeBicubic (in, ow, oh), size);
}

void
toNormalizedCHW (const io::ImageRGB8& img, float* chw)
{
  const std::size_t n = img.pixels ();
  for (int c = 0; c < 3; ++c) {
    const float m = kClipMean[c], s = kClipStd[c];
    float* dst = chw + c * n;
    for (std::size_t i = 0; i < n; ++i) {
      const float v = static_cast<float> (img.data[i * 3 + c]) / 255.f;
      dst[i] = (v - m) / s;
    }
  }
}

std::vector<float>
preprocessImage (const io::ImageRGB8& img, int size)
{
  const io::ImageRGB8 crop = resizeAndCenterCrop (img, size);
  std::vector<float> out (static_cast<std::size_t> (3) * size * size);
  toNormalizedCHW (crop, out.data ());
  return out;
}

std::vector<float>
preprocessImageFile (const std::string& path, int size)
{
  const io::ImageRGB8 img = io::readImageRGB8 (path);
  try {
    return preprocessImage (img, size);
  }
  catch (const InputError& e) {
    throw InputError (path, e.what ());
  }
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
