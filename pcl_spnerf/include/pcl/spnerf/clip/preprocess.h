/*
 * pcl_spnerf — CLIP image preprocessing (open_clip eval transform, Pillow-exact bicubic resize).
 */
#pragma once

#include <pcl/spnerf/io/image.h>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace clip
{
/** \brief OPENAI_DATASET_MEAN. */
constexpr float kClipMean[3] = {0.48145466f, 0.4578275f, 0.40821073f};
/** \brief OPENAI_DATASET_STD. */
constexpr float kClipStd[3] = {0.26862954f, 0.26130258f, 0.27577711f};

/** \brief Pillow's BICUBIC resize (antialiased convolution, a = -0.5, 22-bit fixed point,
  * horizontal pass first with a uint8 intermediate); bit-exact against Pillow. An axis whose
  * size does not change is copied. */
io::ImageRGB8
resizeBicubic (const io::ImageRGB8& in, int out_width, int out_height);

/** \brief torchvision Resize(size) output size: short side -> size, long side ->
  * int(size * long / short). */
void
shortestSideSize (int width, int height, int size, int& out_width, int& out_height);

/** \brief Center crop of size x size with torchvision's offsets (round half to even).
  * Throws InputError("image", ...) when the image is smaller than the crop. */
io::ImageRGB8
centerCrop (const io::ImageRGB8& in, int size);

/** \brief Resize shortest side to size (bicubic) then center crop size x size. */
io::ImageRGB8
resizeAndCenterCrop (const io::ImageRGB8& in, int size);

/** \brief (u8 / 255 - mean) / std in float32, written as CHW (3 x H x W). */
void
toNormalizedCHW (const io::ImageRGB8& img, float* chw);

/** \brief The full open_clip eval transform: 3 x size x size float32 (CHW). */
std::vector<float>
preprocessImage (const io::ImageRGB8& img, int size = 224);

/** \brief Reads an image file and preprocesses it (see preprocessImage). */
std::vector<float>
preprocessImageFile (const std::string& path, int size = 224);

} // namespace clip
} // namespace spnerf
} // namespace pcl
