/*
 * pcl_spnerf — whole-image inference of the training-free dense CLIP methods (MaskCLIP,
 * ClearCLIP, SCLIP, NACLIP) exactly as their original code does it (mmseg's slide inference):
 * keep-ratio resize of the short side, mmseg normalisation, sliding windows (all windows of a
 * view in one batched forward), per-window bilinear upsampling (align_corners=False), overlap
 * averaging, bilinear resize to the original size, and NACLIP's PAMR.
 *
 * Reference: ../shared/fixtures/clip_dense/ (README.md: the recipe, METHODS.md: the originals'
 * code with file:line citations); doc/clip.md.
 */
#pragma once

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/io/image.h>

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace clip
{
/** \brief mmseg's SegDataPreProcessor mean / std (RGB, on 0..255), used by all three originals. */
constexpr float kMmsegMean[3] = {122.771f, 116.746f, 104.094f};
constexpr float kMmsegStd[3] = {68.501f, 66.632f, 70.323f};

/** \brief Parameters of the whole-image procedure; defaults() gives each original's. */
struct DenseClipParams
{
  DenseMethod method = DenseMethod::Naclip;
  int short_side = 336; ///< mmcv Resize(scale=(long_side, short_side), keep_ratio=True)
  int long_side = 2048; ///< ... factor min(long_side / long, short_side / short)
  int window = 224;     ///< sliding window side (network input pixels); 0 = one pass over the whole image
  int stride = 112;     ///< window stride
  bool pamr = true;     ///< PAMR post-processing (NACLIP's default)
  int pamr_steps = 10;
  std::vector<int> pamr_dilations = {8, 16};
  float gaussian_std = 5.f; ///< NACLIP's σ

  /** \brief The original's defaults: maskclip / clearclip (ClearCLIP): short side 448, window
    * 448, stride 224, no PAMR; sclip: 336, 224, 112, no PAMR; naclip: 336, 224, 112, PAMR on. */
  static DenseClipParams defaults (DenseMethod m);
  /** \brief InputError naming `prefix + option` (e.g. "--window") for a bad value. */
  void validate (const std::string& prefix = "") const;
  /** \brief Every parameter, for logs and cache keys. */
  std::string describe () const;
};

/** \brief mmcv's keep-ratio resize size: f = min(long_side / max(w, h), short_side / min(w, h)),
  * (int(w·f + 0.5), int(h·f + 0.5)). */
void
mmsegResizeSize (int width, int height, int short_side, int long_side, int& out_width, int& out_height);

/** \brief Half-pixel bilinear resize of an 8-bit image (source (i + 0.5)·in/out - 0.5, negative
  * clamped to 0, upper tap clamped, rounded to nearest): the same interpolation as OpenCV's
  * INTER_LINEAR up to its fixed-point rounding (the originals resize with cv2). */
io::ImageRGB8
resizeBilinear (const io::ImageRGB8& in, int out_width, int out_height);

/** \brief (u8 - kMmsegMean) / kMmsegStd in float32, CHW (3 x H x W). */
void
toMmsegCHW (const io::ImageRGB8& img, float* chw);

/** \brief mmseg slide_inference windows [y1, y2, x1, x2] over an H x W input, row-major:
  * h_grids = max(H - window + stride - 1, 0) / stride + 1, y2 = min(i·stride + window, H),
  * y1 = max(y2 - window, 0) (and x alike). window 0: the single window [0, H, 0, W]. */
std::vector<std::array<int, 4>>
slideWindows (int height, int width, int window, int stride);

/** \brief One output sample of a 1-D PyTorch bilinear resize (align_corners=False): value =
  * w0·in[i0] + w1·in[i1]. */
struct LinearTap
{
  int i0 = 0, i1 = 0;
  float w0 = 1.f, w1 = 0.f;
};

/** \brief The taps of a 1-D bilinear resize from n_in to n_out samples: source
  * (i + 0.5)·(n_in / n_out) - 0.5, negative -> 0, upper tap clamped (PyTorch, float). */
std::vector<LinearTap>
bilinearTaps (int n_in, int n_out);

/** \brief Bilinear resize (PyTorch, align_corners=False) of a C x H x W float map (the PAMR guide).
  * Per axis v = v0 + w1·(v1 - v0) (rows of the two taps first, then between them), so a constant
  * region stays exactly constant, as in PyTorch's resize the originals use; w0·v0 + w1·v1 is up to
  * 1 ulp off there, and PAMR's affinity -|G - G_n| / (1e-8 + 0.1·σ) turns such 1-ulp steps over
  * a flat region (σ ~ 1e-7) into O(1) logits instead of the uniform weights of the original
  * (doc/clip.md, PAMR). */
std::vector<float>
resizeMapBilinear (const float* in, int channels, int height, int width, int out_height, int out_width);

/** \brief PAMR (NACLIP / SCLIP pamr.py) in place on an H x W x C map (pixel-major).
  * \param[in] guide 3 x H x W, CHW (the normalised input resized to the map's size)
  * \param[in,out] map H x W x C
  * Affinity over the 8 neighbours of each dilation (replicate borders): softmax over all of
  * them of mean_c(-|G - G_n| / (1e-8 + 0.1·σ_c)), σ_c the unbiased std of the 3 x 3 x |dilations|
  * window incl. the centre; then `steps` times M <- Σ_n w_n M_n. */
void
pamr (const float* guide, float* map, int channels, int height, int width, int steps,
      const std::vector<int>& dilations);

/** \brief One axis of the (separable, linear) map before PAMR: output pixel -> weighted cells.
  * taps[p] lists (window index along this axis · grid + cell, weight). */
struct AxisWeights
{
  int cells = 0; ///< windows along the axis · grid cells of a window
  std::vector<std::vector<std::pair<int, float>>> taps;
};

/** \brief The dense forward of one view: unit patch features of every window and the
  * geometry that turns them into full-size maps. Without PAMR, map(r, c) =
  * Σ rows.taps[r] Σ cols.taps[c] wr·wc·cell(window (i, j), cell (a, b)): window upsampling, overlap
  * averaging and the resize to the output size are all linear and separable. */
struct DenseWindows
{
  DenseClipParams params;
  int net_width = 0, net_height = 0;       ///< network input (resized image)
  int out_width = 0, out_height = 0;       ///< output size (the original image)
  int grid_rows = 0, grid_cols = 0;        ///< patch grid of one window
  std::vector<std::array<int, 4>> windows; ///< [y1, y2, x1, x2], window (i, j) at i·window_cols + j
  int window_rows = 0, window_cols = 0;
  MatrixRM cells;           ///< (windows · grid_rows · grid_cols, D), each row L2-normalised
  AxisWeights rows;         ///< output row -> (i·grid_rows + a, weight)
  AxisWeights cols;         ///< output column -> (j·grid_cols + b, weight)
  std::vector<float> guide; ///< PAMR guide 3 x out_height x out_width (when params.pamr)

  int dim () const { return static_cast<int> (cells.cols ()); }
  /** \brief Row of `cells` of window (i, j), cell (a, b). */
  Eigen::Index cellRow (int i, int j, int a, int b) const
  {
    return ((static_cast<Eigen::Index> (i) * window_cols + j) * grid_rows + a) * grid_cols + b;
  }
  /** \brief The map before PAMR at output pixel (row, col) of values (cells.rows(), C) (e.g.
    * cells, or cells·Qᵀ): exact, without materialising the map. \param[out] out C floats */
  void pixel (const MatrixRM& values, int row, int col, float* out) const;
  /** \brief The whole map of values (cells.rows(), C), HWC (out_height x out_width x C), PAMR
    * applied when params.pamr. */
  std::vector<float> map (const MatrixRM& values) const;
};

/** \brief Runs a dense method over one view.
  * \param[in] model the CLIP model
  * \param[in] net the network input (already resized: the originals resize with cv2), RGB u8
  * \param[in] out_width,out_height the original image size (output size)
  * \param[in] params the procedure (validated here: InputError naming the parameter) */
DenseWindows
runDenseClip (const ClipModel& model, const io::ImageRGB8& net, int out_width, int out_height,
              const DenseClipParams& params);

/** \brief Number of ViT forwards (windows) for an original image of this size. */
int
denseClipWindows (int width, int height, const DenseClipParams& params);

} // namespace clip
} // namespace spnerf
} // namespace pcl
