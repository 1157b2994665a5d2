/*
 * pcl_spnerf — images: 8-bit RGB, float depth (metres), int32 labels; PNG/JPEG I/O.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{

namespace io
{
/** \brief A dense row-major image with C interleaved channels. */
template <typename T, int C>
struct Image
{
  int width = 0;
  int height = 0;
  std::vector<T> data; ///< width * height * C values, row-major, channels interleaved

  Image () = default;
  Image (int w, int h, T fill = T ()) : width (w), height (h), data (std::size_t (w) * h * C, fill) {}

  static constexpr int channels = C;
  bool empty () const { return data.empty (); }
  std::size_t pixels () const { return std::size_t (width) * height; }
  T& at (int x, int y, int c = 0) { return data[(std::size_t (y) * width + x) * C + c]; }
  const T& at (int x, int y, int c = 0) const { return data[(std::size_t (y) * width + x) * C + c]; }
};

using ImageRGB8 = Image<std::uint8_t, 3>;    ///< 8-bit sRGB colour
using ImageGray8 = Image<std::uint8_t, 1>;   ///< 8-bit grey
using ImageGray16 = Image<std::uint16_t, 1>; ///< 16-bit grey (raw depth PNGs)
using DepthImage = Image<float, 1>;          ///< metric depth in metres, 0 = no depth
using LabelImage = Image<std::int32_t, 1>;   ///< per-pixel class id, -1 = unlabeled
using ImageRGBf = Image<float, 3>;           ///< float colour in [0, 1]

/** \brief Largest image accepted by the readers (pixels); bigger headers are rejected before
  * any allocation. */
constexpr std::size_t kMaxImagePixels = std::size_t (1) << 28;

/** \brief Reads an 8-bit RGB image (PNG, JPEG, BMP, ...; grey and RGBA are converted).
  * Throws InputError naming the file for a missing, unreadable, truncated or absurdly large
  * image, or a 16-bit image. */
ImageRGB8
readImageRGB8 (const std::string& path);

/** \brief Reads a single-channel 16-bit PNG (depth, labels). An 8-bit or multi-channel file
  * gives an InputError ("expected a 16-bit single-channel PNG"). */
ImageGray16
readImageGray16 (const std::string& path);

/** \brief Reads a 16-bit depth PNG and converts it to metres (value / scale; 0 stays 0). */
DepthImage
readDepthPNG (const std::string& path, float scale);

/** \brief Reads (width, height, channels, bits per channel) from the header without
  * decoding. Throws InputError for a non-image or truncated header. */
void
readImageInfo (const std::string& path, int& width, int& height, int& channels, int& bits);

/** \brief The readers above on file bytes already in memory (`name` is used in errors). */
ImageRGB8
decodeImageRGB8 (const std::string& bytes, const std::string& name);
ImageGray16
decodeImageGray16 (const std::string& bytes, const std::string& name);
void
imageInfoFromBytes (const std::string& bytes, const std::string& name, int& width, int& height, int& channels,
                    int& bits);

/** \brief Writes PNG files (atomically). 16-bit PNGs are written big-endian as the spec says. */
void
writePNG (const std::string& path, const ImageRGB8& img);
void
writePNG (const std::string& path, const ImageGray8& img);
void
writePNG (const std::string& path, const ImageGray16& img);

/** \brief Writes a JPEG (atomically), quality 1..100. */
void
writeJPEG (const std::string& path, const ImageRGB8& img, int quality = 95);

/** \brief Encodes a PNG into memory (8 or 16 bits, 1/3/4 channels, row-major interleaved;
  * 16-bit samples given in host order). */
std::vector<std::uint8_t>
encodePNG (const void* pixels, int width, int height, int channels, int bit_depth);

} // namespace io
} // namespace spnerf
} // namespace pcl
