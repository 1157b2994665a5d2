#include <pcl/spnerf/features/feature_extractor.h>

#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace pcl
{
namespace spnerf
{

namespace features
{
std::vector<float>
lerfScales (int n, float lo, float hi)
{
  std::vector<float> s;
  for (int i = 0; i < n; ++i)
    s.push_back (i == 0 || n == 1 ? lo : i == n - 1 ? hi : float (lo + (double (hi) - lo) * i / (n - 1)));
  return s;
}

float
scaleIndex (const std::vector<float>& scales, float scale)
{
  if (scales.size () < 2)
    return 0.f;
  if (!(scale > scales.front ()))
    return 0.f;
  if (scale >= scales.back ())
    return float (scales.size () - 1);
  std::size_t i = 0;
  while (i + 2 < scales.size () && scale > scales[i + 1])
    ++i;
  const float d = scales[i + 1] - scales[i];
  const float t = d > 0.f ? std::clamp ((scale - scales[i]) / d, 0.f, 1.f) : 0.f;
  return float (i) + t;
}

GridImageFeatures::GridImageFeatures (int dim, std::vector<float> scales, std::vector<Grid> grids)
  : dim_ (dim), scales_ (std::move (scales)), grids_ (std::move (grids))
{
  if (dim_ <= 0)
    throw InputError ("GridImageFeatures", "the feature dimension must be positive");
  if (scales_.empty () || scales_.size () != grids_.size ())
    throw InputError ("GridImageFeatures", "one grid per scale is needed");
  for (const auto& g : grids_) {
    // width x height x dim can exceed 2^64 for corrupt (cached) grids and wrap around to the
    // data size: compare cells, which cannot overflow (< 2^62).
    if (g.width <= 0 || g.height <= 0 || g.data.size () % std::size_t (dim_) != 0 ||
        g.data.size () / std::size_t (dim_) != std::uint64_t (g.width) * std::uint64_t (g.height))
      throw InputError ("GridImageFeatures", "grid size does not match its data");
    if (!(g.stride > 0.f) || g.stride_y < 0.f || !std::isfinite (g.stride) || !std::isfinite (g.stride_y))
      throw InputError ("GridImageFeatures", "strides must be positive and finite");
    if (!std::isfinite (g.origin_x) || !std::isfinite (g.origin_y))
      throw InputError ("GridImageFeatures", "the grid origin must be finite");
  }
}

void
GridImageFeatures::lookupScale (int s, float u, float v, float w, float* out) const
{
  const Grid& g = grids_[s];
  const float gx = std::clamp ((u - g.origin_x) / g.stride, 0.f, float (g.width - 1));
  const float gy = std::clamp ((v - g.origin_y) / g.strideY (), 0.f, float (g.height - 1));
  const int x0 = std::min (int (gx), g.width - 1), y0 = std::min (int (gy), g.height - 1);
  const int x1 = std::min (x0 + 1, g.width - 1), y1 = std::min (y0 + 1, g.height - 1);
  const float ax = gx - x0, ay = gy - y0;
  const float wts[4] = {(1 - ax) * (1 - ay) * w, ax * (1 - ay) * w, (1 - ax) * ay * w, ax * ay * w};
  const int cells[4] = {y0 * g.width + x0, y0 * g.width + x1, y1 * g.width + x0, y1 * g.width + x1};
  for (int k = 0; k < 4; ++k) {
    if (wts[k] == 0.f)
      continue;
    const float* src = g.data.data () + std::size_t (cells[k]) * dim_;
    for (int d = 0; d < dim_; ++d)
      out[d] += wts[k] * src[d];
  }
}

void
GridImageFeatures::lookup (float u, float v, float scale_index, float* out) const
{
  std::fill (out, out + dim_, 0.f);
  const int S = int (grids_.size ());
  const float si = std::clamp (scale_index, 0.f, float (S - 1));
  const int s0 = std::min (int (si), S - 1);
  const float w = si - float (s0);
  lookupScale (s0, u, v, 1.f - w, out);
  if (w > 0.f && s0 + 1 < S)
    lookupScale (s0 + 1, u, v, w, out);
  float n = 0.f;
  for (int d = 0; d < dim_; ++d)
    n += out[d] * out[d];
  n = std::sqrt (n);
  if (n > 1e-12f)
    for (int d = 0; d < dim_; ++d)
      out[d] /= n;
}

bool
GridImageFeatures::serialize (BinaryWriter& out) const
{
  out.putString ("grid");
  out.put<std::int32_t> (dim_);
  out.putVector (scales_);
  out.put<std::uint32_t> (std::uint32_t (grids_.size ()));
  for (const Grid& g : grids_) {
    out.put<std::int32_t> (g.width);
    out.put<std::int32_t> (g.height);
    out.put<float> (g.stride);
    out.put<float> (g.stride_y);
    out.put<float> (g.origin_x);
    out.put<float> (g.origin_y);
    out.putVector (g.data);
  }
  return true;
}

std::shared_ptr<const GridImageFeatures>
GridImageFeatures::deserialize (BinaryReader& in)
{
  if (in.getString (64) != "grid")
    in.fail ("not grid features");
  const int dim = in.get<std::int32_t> ();
  std::vector<float> scales = in.getVector<float> (1024);
  const std::uint32_t n = in.get<std::uint32_t> ();
  if (dim <= 0 || n != scales.size ())
    in.fail ("inconsistent grid features (dim " + std::to_string (dim) + ", " + std::to_string (n) + " grids for " +
             std::to_string (scales.size ()) + " scales)");
  std::vector<Grid> grids (n);
  for (Grid& g : grids) {
    g.width = in.get<std::int32_t> ();
    g.height = in.get<std::int32_t> ();
    g.stride = in.get<float> ();
    g.stride_y = in.get<float> ();
    g.origin_x = in.get<float> ();
    g.origin_y = in.get<float> ();
    g.data = in.getVector<float> ();
  }
  try {
    return std::make_shared<const GridImageFeatures> (dim, std::move (scales), std::move (grids));
  }
  catch (const InputError& e) {
    in.fail (e.what ());
  }
}

float
cropIndex (const std::vector<float>& crops, float c)
{
  if (crops.size () < 2 || !(c > crops.front ()))
    return 0.f;
  if (c >= crops.back ())
    return float (crops.size () - 1);
  std::size_t k = 0;
  while (k + 2 < crops.size () && c > crops[k + 1])
    ++k;
  return float (k) + (c - crops[k]) / (crops[k + 1] - crops[k]);
}

std::uint64_t
fnv1a64 (const void* data, std::size_t n, std::uint64_t h)
{
  const auto* p = static_cast<const unsigned char*> (data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

std::string
imageIdentity (const std::string& path, const void* data, std::size_t bytes, int width, int height, int channels)
{
  if (data) {
    char hex[17];
    std::snprintf (hex, sizeof (hex), "%016llx", static_cast<unsigned long long> (fnv1a64 (data, bytes)));
    return "mem:" + std::to_string (width) + "x" + std::to_string (height) + "x" + std::to_string (channels) + ":" +
           hex;
  }
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p = fs::absolute (fs::path (path), ec).lexically_normal ();
  const auto size = fs::file_size (p, ec);
  if (ec || path.empty ())
    throw InputError (path, "cannot identify the image file for the feature cache (missing?)");
  const auto mtime = fs::last_write_time (p, ec);
  if (ec)
    throw InputError (path, "cannot read the modification time: " + ec.message ());
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds> (mtime.time_since_epoch ()).count ();
  return "file:" + p.string () + ":" + std::to_string (size) + ":" + std::to_string (ns);
}

std::string
FeatureExtractor::frameIdentity (const io::PosedImageSet& images, std::size_t i) const
{
  const io::Frame& f = images.frame (i);
  if (f.rgb)
    return "rgb=" + imageIdentity ("", f.rgb->data.data (), f.rgb->data.size (), f.rgb->width, f.rgb->height, 3);
  return "rgb=" + imageIdentity (f.rgb_path);
}

ImageFeatures::ConstPtr
FeatureExtractor::deserialize (BinaryReader& in) const
{
  return GridImageFeatures::deserialize (in);
}

} // namespace features
} // namespace spnerf
} // namespace pcl
