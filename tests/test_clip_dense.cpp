/*
 * Training-free dense CLIP (maskclip, clearclip, sclip, naclip) against the originals' outputs
 * on two tiny random-weight ViT-B/16-path fixture models and their images
 * (../shared/fixtures/clip_dense/ and ../shared/fixtures/clip_dense_w48/, README.md in each).
 */
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/dense_clip.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/npy.h>

#include "util/clip_test_util.h"
#include "util/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>

using namespace pcl::spnerf;
using namespace pcl::spnerf::clip;

namespace
{
// Both fixture sets' README.md, Tolerances: atol 5e-5 on tokens, attention outputs and all maps
// (their fp32 vs fp64 noise floor is <= 2e-5 with PAMR, <= 1e-5 elsewhere).
constexpr float kTol = 5e-5f;

using test::maxAbs;
using test::npyMatrix;

/// One image of a fixture set (inputs.json).
struct SetImage
{
  std::string key;                    ///< "A", "B"
  std::string file;                   ///< the original image (its size is the output size)
  std::map<int, std::string> resized; ///< short side -> the resized network input PNG
  std::string input224;               ///< the 224 x 224 encoder inputs (.npy, N x 3 x 224 x 224)
  int input224_row = 0;
};

/// A fixture set: its folder, model and images, all read from its inputs.json.
struct FixtureSet
{
  std::string name; ///< folder under fixtures/
  std::string dir;  ///< absolute path
  const ClipModel* model = nullptr;
  std::unique_ptr<ClipModel> owned; ///< the model when it is not the shared tiny one
  std::vector<SetImage> images;

  std::string path (const std::string& f) const { return dir + "/" + f; }
};

const FixtureSet&
fixtureSet (const std::string& name)
{
  static std::map<std::string, std::unique_ptr<FixtureSet>> sets;
  auto& s = sets[name];
  if (s)
    return *s;
  s.reset (new FixtureSet);
  s->name = name;
  s->dir = test::sharedPath ("fixtures/" + name);
  if (name == "clip_dense")
    s->model = &test::tinyClipModel (); // ../clip/tiny_vit_b16/
  else {
    s->owned.reset (new ClipModel (
        ClipModel::load (s->path ("tiny_vit_b16_w48/model.safetensors"), s->path ("tiny_vit_b16_w48/config.json"))));
    s->model = s->owned.get ();
  }
  const auto j = nlohmann::json::parse (readFile (s->path ("inputs.json")));
  for (const auto& im : j["images"]) {
    SetImage si;
    si.key = im["key"].get<std::string> ();
    si.file = s->path (im["file"].get<std::string> ());
    for (const auto& [k, r] : im["resized"].items ())
      si.resized[std::stoi (k.substr (1))] = s->path (r["file"].get<std::string> ());
    si.input224 = s->path (im["input224"]["file"].get<std::string> ());
    si.input224_row = im["input224"]["row"].get<int> ();
    s->images.push_back (si);
  }
  return *s;
}

const std::vector<std::string> kSetNames = {"clip_dense", "clip_dense_w48"};

/// Row `row` of an N x 3 x 224 x 224 input file.
std::vector<float>
input224 (const SetImage& im)
{
  const std::vector<float> all = io::readNpy (im.input224).toFloat ();
  const std::size_t per = 3 * 224 * 224;
  return std::vector<float> (all.begin () + per * im.input224_row, all.begin () + per * (im.input224_row + 1));
}

const DenseMethod kMethods[] = {DenseMethod::MaskClip, DenseMethod::ClearClip, DenseMethod::Sclip, DenseMethod::Naclip};

MatrixRM
normalizeNoEps (const MatrixRM& x)
{
  MatrixRM y = x;
  for (Eigen::Index r = 0; r < y.rows (); ++r)
    y.row (r) /= y.row (r).norm ();
  return y;
}

class ClipDenseSet : public ::testing::TestWithParam<std::string>
{
protected:
  const FixtureSet& set () const { return fixtureSet (GetParam ()); }
  const ClipModel& model () const { return *set ().model; }
  std::string dx (const std::string& f) const { return set ().path (f); }
};
} // namespace

TEST_P (ClipDenseSet, PositionalEmbeddingInterpolation)
{
  const MatrixRM e59 = npyMatrix (dx ("pos_embed_interp_5x9.npy"));
  const MatrixRM e1519 = npyMatrix (dx ("pos_embed_interp_15x19.npy"));
  EXPECT_LE (maxAbs (model ().positionalEmbedding (5, 9), e59), 1e-5f);
  EXPECT_LE (maxAbs (model ().positionalEmbedding (15, 19), e1519), 1e-5f);
  // the native grid is kept as is
  EXPECT_EQ (maxAbs (model ().positionalEmbedding (14, 14), model ().weights ().vision.pos_emb), 0.f);
}

TEST_P (ClipDenseSet, NaclipGaussianBias)
{
  EXPECT_LE (maxAbs (naclipGaussianBias (3, 4, 5.f), npyMatrix (dx ("naclip_gaussian_addition_3x4_std5.npy"))), 1e-6f);
  EXPECT_LE (maxAbs (naclipGaussianBias (5, 7, 5.f), npyMatrix (dx ("naclip_gaussian_addition_5x7_std5.npy"))), 1e-6f);
  EXPECT_LE (maxAbs (naclipGaussianBias (3, 4, 1.f), npyMatrix (dx ("naclip_gaussian_addition_3x4_std1.npy"))), 1e-6f);
}

TEST_P (ClipDenseSet, LastBlockAloneMatchesOriginals)
{
  for (const SetImage& im : set ().images) {
    const MatrixRM x = npyMatrix (dx (im.key + "_last_block_in224.npy"));
    for (DenseMethod m : kMethods) {
      SCOPED_TRACE (im.key + " " + denseMethodName (m));
      const std::string dir = std::string (denseMethodName (m)) + "/" + im.key;
      MatrixRM attn;
      const MatrixRM tok = model ().denseLastBlock (x, 1, 14, 14, m, 5.f, &attn);
      EXPECT_LE (maxAbs (attn, npyMatrix (dx (dir + "_attn_out224.npy"))), kTol);
      EXPECT_LE (maxAbs (tok, npyMatrix (dx (dir + "_tokens224.npy"))), kTol);
    }
  }
}

TEST_P (ClipDenseSet, FullEncoderTokensMatchOriginals)
{
  for (const SetImage& im : set ().images) {
    const std::vector<float> in = input224 (im);
    for (DenseMethod m : kMethods) {
      SCOPED_TRACE (im.key + " " + denseMethodName (m));
      const std::string dir = std::string (denseMethodName (m)) + "/" + im.key;
      DenseTrace tr;
      const MatrixRM tok = model ().denseTokens (in.data (), 1, 224, 224, m, 5.f, &tr);
      EXPECT_LE (maxAbs (tr.last_block_in, npyMatrix (dx (im.key + "_last_block_in224.npy"))), kTol);
      EXPECT_LE (maxAbs (tr.attn_out, npyMatrix (dx (dir + "_attn_out224.npy"))), kTol);
      EXPECT_LE (maxAbs (tok, npyMatrix (dx (dir + "_tokens224.npy"))), kTol);
      EXPECT_LE (maxAbs (normalizeNoEps (tok), npyMatrix (dx (dir + "_tokens224_normalized.npy"))), kTol);
    }
  }
}

namespace
{
struct Variant
{
  const char* folder;
  DenseMethod method;
  bool pamr;
  bool whole;
};
const Variant kVariants[] = {
    {"maskclip", DenseMethod::MaskClip, false, false}, {"clearclip", DenseMethod::ClearClip, false, false},
    {"naclip", DenseMethod::Naclip, true, false},      {"naclip_nopamr", DenseMethod::Naclip, false, false},
    {"naclip_whole", DenseMethod::Naclip, true, true}, {"sclip", DenseMethod::Sclip, false, false}};

DenseClipParams
variantParams (const Variant& v)
{
  DenseClipParams p = DenseClipParams::defaults (v.method);
  p.pamr = v.pamr;
  if (v.whole)
    p.window = 0;
  return p;
}
} // namespace

TEST_P (ClipDenseSet, WholeImageMapsMatchOriginals)
{
  // Every variant folder of the set, both images: the logits map (K x H x W, all pixels) with
  // the set's queries, and the D-d map at the sample pixels, each within kTol.
  const MatrixRM Q = npyMatrix (dx ("queries.npy"));
  const Eigen::Index K = Q.rows ();
  for (const Variant& v : kVariants)
    for (const SetImage& im : set ().images) {
      SCOPED_TRACE (GetParam () + ": " + v.folder + "/" + im.key);
      const DenseClipParams p = variantParams (v);
      const io::ImageRGB8 orig = io::readImageRGB8 (im.file);
      const io::ImageRGB8 net = io::readImageRGB8 (im.resized.at (p.short_side));
      const DenseWindows dw = runDenseClip (model (), net, orig.width, orig.height, p);
      // logits (K, H, W)
      const MatrixRM vals = dw.cells * Q.transpose ();
      const std::vector<float> hwk = dw.map (vals);
      const io::NpyArray ref = io::readNpy (dx (std::string (v.folder) + "/" + im.key + "_slide_logits.npy"));
      ASSERT_EQ (ref.shape, (std::vector<std::int64_t>{K, orig.height, orig.width}));
      const std::vector<float> r = ref.toFloat ();
      float err = 0.f;
      const std::size_t HW = orig.pixels ();
      for (std::size_t pix = 0; pix < HW; ++pix)
        for (Eigen::Index k = 0; k < K; ++k)
          err = std::max (err, std::fabs (hwk[pix * K + k] - r[k * HW + pix]));
      EXPECT_LE (err, kTol);
      std::printf ("%s %s/%s: logits max abs diff %.3g\n", GetParam ().c_str (), v.folder, im.key.c_str (), err);
      // the D-d map at the sample pixels
      const std::vector<std::int64_t> yx = io::readNpy (dx (im.key + "_sample_yx.npy")).toInt64 ();
      const MatrixRM sref = npyMatrix (dx (std::string (v.folder) + "/" + im.key + "_slide_samples.npy"));
      ASSERT_EQ (sref.rows (), static_cast<Eigen::Index> (yx.size () / 2));
      ASSERT_EQ (sref.cols (), dw.dim ());
      MatrixRM s (sref.rows (), sref.cols ());
      if (p.pamr) {
        const std::vector<float> full = dw.map (dw.cells);
        for (Eigen::Index i = 0; i < s.rows (); ++i)
          std::copy_n (full.data () + (yx[2 * i] * orig.width + yx[2 * i + 1]) * s.cols (), s.cols (),
                       s.row (i).data ());
      }
      else {
        for (Eigen::Index i = 0; i < s.rows (); ++i)
          dw.pixel (dw.cells, static_cast<int> (yx[2 * i]), static_cast<int> (yx[2 * i + 1]), s.row (i).data ());
        // the exact per-pixel combination equals the materialised map
        const std::vector<float> full = dw.map (dw.cells);
        float e2 = 0.f;
        for (Eigen::Index i = 0; i < s.rows (); ++i)
          for (Eigen::Index c = 0; c < s.cols (); ++c)
            e2 = std::max (e2, std::fabs (s (i, c) - full[(yx[2 * i] * orig.width + yx[2 * i + 1]) * s.cols () + c]));
        EXPECT_LE (e2, 1e-6f);
      }
      const float es = maxAbs (s, sref);
      EXPECT_LE (es, kTol);
      std::printf ("%s %s/%s: samples max abs diff %.3g\n", GetParam ().c_str (), v.folder, im.key.c_str (), es);
    }
}

TEST_P (ClipDenseSet, BilinearResizeMatchesTheUpscaledPngs)
{
  // The port's own resize against the fixture's Pillow BILINEAR up-scaling (the same
  // half-pixel interpolation as cv2's INTER_LINEAR, different rounding): at most 1 level off.
  for (const SetImage& im : set ().images)
    for (const auto& [side, res] : im.resized) {
      const io::ImageRGB8 a = io::readImageRGB8 (im.file), b = io::readImageRGB8 (res);
      const io::ImageRGB8 r = resizeBilinear (a, b.width, b.height);
      int worst = 0;
      for (std::size_t i = 0; i < r.data.size (); ++i)
        worst = std::max (worst, std::abs (int (r.data[i]) - int (b.data[i])));
      EXPECT_LE (worst, 1) << res;
    }
}

// ---------------------------------------------------------------------------------------------
// A brute-force twin of the whole-image procedure (README.md of the fixtures, Recipe 5-6),
// written out plainly and sharing no code with dense_clip.cpp: the window list, the per-window
// bilinear upsampling, the overlap average, the resize to the output size and PAMR. It starts
// from the unit patch features of the windows (DenseWindows::cells, the encoder's output, which
// the token tests check) and the network input image. NaiveTwinMatchesTheOriginals anchors it
// on the fixtures; the extractor tests below compare the code under test with it.
// ---------------------------------------------------------------------------------------------
namespace
{
/// PyTorch bilinear (align_corners=False) of one axis in double: src = (i + 0.5)·n_in/n_out - 0.5.
void
twinTap (int i, int n_in, int n_out, int& i0, int& i1, double& w1)
{
  double s = (i + 0.5) * n_in / n_out - 0.5;
  if (s < 0.0)
    s = 0.0;
  i0 = std::min (static_cast<int> (s), n_in - 1);
  i1 = std::min (i0 + 1, n_in - 1);
  w1 = s - i0;
}

/// H x W x D map (pixel-major) resized to oh x ow.
std::vector<double>
twinResize (const std::vector<double>& in, int H, int W, int D, int oh, int ow)
{
  std::vector<double> out (static_cast<std::size_t> (oh) * ow * D);
  for (int y = 0; y < oh; ++y) {
    int y0, y1, x0, x1;
    double wy, wx;
    twinTap (y, H, oh, y0, y1, wy);
    for (int x = 0; x < ow; ++x) {
      twinTap (x, W, ow, x0, x1, wx);
      for (int k = 0; k < D; ++k) {
        auto at = [&] (int yy, int xx) { return in[(static_cast<std::size_t> (yy) * W + xx) * D + k]; };
        out[(static_cast<std::size_t> (y) * ow + x) * D + k] =
            (1 - wy) * ((1 - wx) * at (y0, x0) + wx * at (y0, x1)) + wy * ((1 - wx) * at (y1, x0) + wx * at (y1, x1));
      }
    }
  }
  return out;
}

/// pamr.py on an H x W x D map: guide G (3 x H x W), 8 neighbours per dilation at d·(dy, dx)
/// with replicate borders, σ_c the unbiased std of the 9·|dilations| values incl. the centre,
/// softmax over the neighbours of mean_c(-|G - G_n| / (1e-8 + 0.1·σ_c)), then `steps` times
/// M <- Σ_n w_n M_n.
void
twinPamr (const std::vector<double>& G, std::vector<double>& M, int H, int W, int D, int steps,
          const std::vector<int>& dil)
{
  const int dy[8] = {-1, -1, -1, 0, 0, 1, 1, 1}, dxs[8] = {-1, 0, 1, -1, 1, -1, 0, 1};
  const std::size_t N = static_cast<std::size_t> (H) * W;
  std::vector<std::vector<std::pair<std::size_t, double>>> w (N);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      std::vector<std::size_t> nb;
      for (int d : dil)
        for (int k = 0; k < 8; ++k)
          nb.push_back (static_cast<std::size_t> (std::clamp (y + dy[k] * d, 0, H - 1)) * W +
                        std::clamp (x + dxs[k] * d, 0, W - 1));
      const std::size_t p = static_cast<std::size_t> (y) * W + x;
      std::vector<double> logit (nb.size (), 0.0);
      for (int c = 0; c < 3; ++c) {
        const double* g = G.data () + c * N;
        std::vector<double> win;
        for (std::size_t d = 0; d < dil.size (); ++d) {
          win.push_back (g[p]);
          for (int k = 0; k < 8; ++k)
            win.push_back (g[nb[d * 8 + k]]);
        }
        double mean = 0.0, var = 0.0;
        for (double v : win)
          mean += v / win.size ();
        for (double v : win)
          var += (v - mean) * (v - mean) / (win.size () - 1);
        for (std::size_t n = 0; n < nb.size (); ++n)
          logit[n] += -std::fabs (g[p] - g[nb[n]]) / (1e-8 + 0.1 * std::sqrt (var)) / 3.0;
      }
      const double mx = *std::max_element (logit.begin (), logit.end ());
      double sum = 0.0;
      for (double& l : logit)
        sum += (l = std::exp (l - mx));
      for (std::size_t n = 0; n < nb.size (); ++n)
        w[p].emplace_back (nb[n], logit[n] / sum);
    }
  for (int it = 0; it < steps; ++it) {
    std::vector<double> next (M.size (), 0.0);
    for (std::size_t p = 0; p < N; ++p)
      for (const auto& [q, wq] : w[p])
        for (int k = 0; k < D; ++k)
          next[p * D + k] += wq * M[q * D + k];
    M.swap (next);
  }
}

/// The whole-image map of `cells` (one row per window cell, windows in mmseg's order) for the
/// network input `net` and output size out_w x out_h, PAMR when p.pamr: H x W x D, pixel-major.
std::vector<float>
twinMap (const MatrixRM& cells, const io::ImageRGB8& net, int out_w, int out_h, const DenseClipParams& p)
{
  const int H = net.height, W = net.width, D = static_cast<int> (cells.cols ());
  // the windows: h_grids = max(H - crop + stride - 1, 0) // stride + 1, last ones shifted back inside
  std::vector<std::array<int, 4>> win;
  if (p.window == 0)
    win.push_back ({0, H, 0, W});
  else
    for (int i = 0; i <= std::max (H - p.window + p.stride - 1, 0) / p.stride; ++i)
      for (int j = 0; j <= std::max (W - p.window + p.stride - 1, 0) / p.stride; ++j) {
        const int y2 = std::min (i * p.stride + p.window, H), x2 = std::min (j * p.stride + p.window, W);
        win.push_back ({std::max (y2 - p.window, 0), y2, std::max (x2 - p.window, 0), x2});
      }
  std::vector<double> canvas (static_cast<std::size_t> (H) * W * D, 0.0), count (static_cast<std::size_t> (H) * W, 0.0);
  Eigen::Index row = 0;
  for (const auto& w : win) {
    const int h = w[1] - w[0], wd = w[3] - w[2], gr = h / 16, gc = wd / 16; // stride-16 patches
    EXPECT_TRUE (h % 16 == 0 || p.method == DenseMethod::Naclip || p.method == DenseMethod::Sclip);
    std::vector<double> grid (static_cast<std::size_t> (gr) * gc * D);
    for (int a = 0; a < gr * gc; ++a)
      for (int k = 0; k < D; ++k)
        grid[static_cast<std::size_t> (a) * D + k] = cells (row + a, k);
    row += gr * gc;
    const std::vector<double> up = twinResize (grid, gr, gc, D, h, wd);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < wd; ++x) {
        const std::size_t q = static_cast<std::size_t> (w[0] + y) * W + w[2] + x;
        count[q] += 1.0;
        for (int k = 0; k < D; ++k)
          canvas[q * D + k] += up[(static_cast<std::size_t> (y) * wd + x) * D + k];
      }
  }
  EXPECT_EQ (row, cells.rows ());
  for (std::size_t q = 0; q < count.size (); ++q)
    for (int k = 0; k < D; ++k)
      canvas[q * D + k] /= count[q];
  std::vector<double> m = twinResize (canvas, H, W, D, out_h, out_w);
  if (p.pamr) {
    // guide: mmseg-normalised RGB of the network input, resized to the output size
    const double mean[3] = {122.771, 116.746, 104.094}, sd[3] = {68.501, 66.632, 70.323};
    std::vector<double> g (net.pixels () * 3);
    for (std::size_t i = 0; i < net.pixels (); ++i)
      for (int c = 0; c < 3; ++c)
        g[i * 3 + c] = static_cast<float> ((net.data[i * 3 + c] - mean[c]) / sd[c]);
    const std::vector<double> gs = twinResize (g, H, W, 3, out_h, out_w);
    std::vector<double> G (gs.size ());
    for (std::size_t i = 0; i < gs.size () / 3; ++i)
      for (int c = 0; c < 3; ++c)
        G[c * (gs.size () / 3) + i] = gs[i * 3 + c];
    twinPamr (G, m, out_h, out_w, D, p.pamr_steps, p.pamr_dilations);
  }
  return std::vector<float> (m.begin (), m.end ());
}
} // namespace

TEST_P (ClipDenseSet, NaiveTwinMatchesTheOriginals)
{
  // The twin on the code's window features against the originals' D-d maps at the sample pixels.
  for (const char* folder : {"naclip", "naclip_whole", "sclip", "clearclip"})
    for (const SetImage& im : set ().images) {
      SCOPED_TRACE (GetParam () + ": " + folder + "/" + im.key);
      const Variant& v = *std::find_if (std::begin (kVariants), std::end (kVariants),
                                        [&] (const Variant& x) { return std::string (x.folder) == folder; });
      const DenseClipParams p = variantParams (v);
      const io::ImageRGB8 orig = io::readImageRGB8 (im.file), net = io::readImageRGB8 (im.resized.at (p.short_side));
      const DenseWindows dw = runDenseClip (model (), net, orig.width, orig.height, p);
      const std::vector<float> twin = twinMap (dw.cells, net, orig.width, orig.height, p);
      const std::vector<std::int64_t> yx = io::readNpy (dx (im.key + "_sample_yx.npy")).toInt64 ();
      const MatrixRM sref = npyMatrix (dx (std::string (folder) + "/" + im.key + "_slide_samples.npy"));
      float e = 0.f;
      for (Eigen::Index i = 0; i < sref.rows (); ++i)
        for (Eigen::Index k = 0; k < sref.cols (); ++k)
          e = std::max (e, std::fabs (twin[(yx[2 * i] * orig.width + yx[2 * i + 1]) * sref.cols () + k] - sref (i, k)));
      EXPECT_LE (e, kTol);
    }
}

INSTANTIATE_TEST_SUITE_P (Fixtures, ClipDenseSet, ::testing::ValuesIn (kSetNames),
                          [] (const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// ---------------------------------------------------------------------------------------------
// The first set only: batching, windows, parameters
// ---------------------------------------------------------------------------------------------
namespace
{
std::string
dx (const std::string& f)
{
  return test::sharedPath ("fixtures/clip_dense/" + f);
}

const ClipModel&
tinyModel ()
{
  return test::tinyClipModel ();
}
} // namespace

TEST (ClipDense, MaskclipEqualsTheValuePath)
{
  // densePatchFeatures (the project's earlier MaskCLIP) is the maskclip family member.
  const std::vector<float> all = io::readNpy (test::tinyClipPath ("image_input.npy")).toFloat ();
  const std::vector<float> in (all.begin () + 3 * 3 * 224 * 224, all.begin () + 4 * 3 * 224 * 224); // row 3 = A
  const MatrixRM tok = tinyModel ().denseTokens (in.data (), 1, 224, 224, DenseMethod::MaskClip);
  const MatrixRM old = tinyModel ().densePatchFeatures (in.data (), 1);
  EXPECT_LE (maxAbs (tok.bottomRows (196), old), 1e-5f);
}

TEST (ClipDense, BatchedWindowsEqualSinglePasses)
{
  // Several windows of a non-native size in one pass (interpolated positional embedding),
  // batch-parallel and GEMM-parallel, against one window at a time.
  std::mt19937 rng (5);
  std::normal_distribution<float> N;
  const int n = 3, H = 80, W = 112;
  std::vector<float> img (static_cast<std::size_t> (n) * 3 * H * W);
  for (float& v : img)
    v = N (rng);
  ClipModel m = tinyModel ();
  for (DenseMethod meth : kMethods) {
    SCOPED_TRACE (denseMethodName (meth));
    m.setBatchParallel (true);
    const MatrixRM all = m.denseTokens (img.data (), n, H, W, meth);
    m.setBatchParallel (false);
    const MatrixRM all2 = m.denseTokens (img.data (), n, H, W, meth);
    ASSERT_EQ (all.rows (), n * (1 + 5 * 7));
    EXPECT_LE (maxAbs (all, all2), 1e-5f);
    for (int b = 0; b < n; ++b) {
      const MatrixRM one = m.denseTokens (img.data () + static_cast<std::size_t> (b) * 3 * H * W, 1, H, W, meth);
      EXPECT_LE (maxAbs (all.middleRows (b * 36, 36), one), 1e-5f);
    }
  }
}

TEST (ClipDense, SlideWindowsMatchTheFixtureLists)
{
  // inputs.json: naclip/B on 336 x 507, maskclip/B on 448 x 676
  const auto w = slideWindows (507, 336, 224, 112);
  const std::vector<std::array<int, 4>> expect = {{0, 224, 0, 224},     {0, 224, 112, 336},  {112, 336, 0, 224},
                                                  {112, 336, 112, 336}, {224, 448, 0, 224},  {224, 448, 112, 336},
                                                  {283, 507, 0, 224},   {283, 507, 112, 336}};
  EXPECT_EQ (w, expect);
  const auto m = slideWindows (676, 448, 448, 224);
  const std::vector<std::array<int, 4>> expect_m = {{0, 448, 0, 448}, {224, 672, 0, 448}, {228, 676, 0, 448}};
  EXPECT_EQ (m, expect_m);
  const auto a = slideWindows (448, 597, 448, 224);
  const std::vector<std::array<int, 4>> expect_a = {{0, 448, 0, 448}, {0, 448, 149, 597}};
  EXPECT_EQ (a, expect_a);
  EXPECT_EQ (slideWindows (336, 448, 0, 112).size (), 1u);
  // window counts of the issue: 640 x 480 -> 6, 1200 x 680 -> 10 (NACLIP defaults)
  EXPECT_EQ (denseClipWindows (640, 480, DenseClipParams::defaults (DenseMethod::Naclip)), 6);
  EXPECT_EQ (denseClipWindows (1200, 680, DenseClipParams::defaults (DenseMethod::Naclip)), 10);
  int w0 = 0, h0 = 0;
  mmsegResizeSize (160, 120, 336, 2048, w0, h0);
  EXPECT_EQ (w0, 448);
  EXPECT_EQ (h0, 336);
  mmsegResizeSize (100, 151, 448, 2048, w0, h0);
  EXPECT_EQ (w0, 448);
  EXPECT_EQ (h0, 676);
}

TEST (ClipDense, GuideResizeKeepsConstantsExactly)
{
  // Hand values: 2 -> 4 samples of [0, 1]: sources -0.25 (-> 0), 0.25, 0.75, 1.25 (upper tap clamped).
  const float two[2] = {0.f, 1.f};
  EXPECT_EQ (resizeMapBilinear (two, 1, 1, 2, 1, 4), (std::vector<float>{0.f, 0.25f, 0.75f, 1.f}));
  // A constant region stays bit-exactly constant (PyTorch's result; w0·a + w1·a is 1 ulp off for
  // most weights, which PAMR's affinity over a flat region turns into O(1) logits): the flat disc
  // of clip_dense_w48's image B, 336 x 493 -> 120 x 176 (scale 2.8 / 2.80114).
  const float a = (10.f - kMmsegMean[0]) / kMmsegStd[0];
  std::vector<float> flat (3 * 493 * 336, a);
  for (float v : resizeMapBilinear (flat.data (), 3, 493, 336, 176, 120))
    ASSERT_EQ (v, a);
}

TEST (ClipDense, BadParametersAreRefusedNamingTheOption)
{
  DenseClipParams p = DenseClipParams::defaults (DenseMethod::Naclip);
  p.stride = 0;
  try {
    p.validate ("--");
    FAIL ();
  }
  catch (const InputError& e) {
    EXPECT_NE (std::string (e.what ()).find ("--stride"), std::string::npos) << e.what ();
  }
  p = DenseClipParams::defaults (DenseMethod::Naclip);
  const io::ImageRGB8 small (200, 150);
  EXPECT_THROW (runDenseClip (tinyModel (), small, 200, 150, p), InputError); // window 224 > 150
  EXPECT_THROW (parseDenseMethod ("clip", "--dense"), InputError);
  EXPECT_EQ (parseDenseMethod ("sclip", "--dense"), DenseMethod::Sclip);
}

// ---------------------------------------------------------------------------------------------
// The dense extractors: pooled scales against brute-force pooling, exact lazy maps, cache keys
// ---------------------------------------------------------------------------------------------
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/common/binary_io.h>

namespace
{
std::shared_ptr<const ClipModel>
tinyShared ()
{
  return std::shared_ptr<const ClipModel> (&tinyModel (), [] (const ClipModel*) {});
}

/// Brute force: the average of the H x W x D map over each crop's in-image pixels, normalised.
std::vector<float>
naivePool (const std::vector<float>& hwc, int H, int W, int D, const CropLevel& l)
{
  std::vector<float> out (static_cast<std::size_t> (l.nx) * l.ny * D, 0.f);
  for (int gy = 0; gy < l.ny; ++gy)
    for (int gx = 0; gx < l.nx; ++gx) {
      std::vector<double> acc (D, 0.0);
      int n = 0;
      for (int y = gy * l.stride - l.padding; y < gy * l.stride - l.padding + l.kernel; ++y)
        for (int x = gx * l.stride - l.padding; x < gx * l.stride - l.padding + l.kernel; ++x) {
          if (y < 0 || x < 0 || y >= H || x >= W)
            continue;
          ++n;
          for (int k = 0; k < D; ++k)
            acc[k] += hwc[(static_cast<std::size_t> (y) * W + x) * D + k];
        }
      double nrm = 0.0;
      for (int k = 0; k < D; ++k)
        nrm += (acc[k] / n) * (acc[k] / n);
      nrm = std::sqrt (nrm);
      for (int k = 0; k < D; ++k)
        out[(static_cast<std::size_t> (gy) * l.nx + gx) * D + k] = static_cast<float> (acc[k] / n / nrm);
    }
  return out;
}

float
maxAbsVec (const std::vector<float>& a, const std::vector<float>& b)
{
  EXPECT_EQ (a.size (), b.size ());
  float e = 0.f;
  for (std::size_t i = 0; i < std::min (a.size (), b.size ()); ++i)
    e = std::max (e, std::fabs (a[i] - b[i]));
  return a.size () == b.size () ? e : 1e30f;
}

io::ImageRGB8
imageA ()
{
  return io::readImageRGB8 (dx ("images/A_160x120.png"));
}

/// The twin's map of an extractor's view (its network input: the extractor's resize of `img`,
/// checked against Pillow by BilinearResizeMatchesTheUpscaledPngs).
std::vector<float>
twinExtractorMap (const DenseWindows& v, const io::ImageRGB8& img)
{
  return twinMap (v.cells, resizeBilinear (img, v.net_width, v.net_height), img.width, img.height, v.params);
}
} // namespace

TEST (ClipDenseExtractor, PooledScalesEqualBruteForcePooling)
{
  for (DenseMethod m : {DenseMethod::Naclip, DenseMethod::ClearClip}) {
    SCOPED_TRACE (denseMethodName (m));
    DenseClipExtractorParams p = DenseClipExtractorParams::defaults (m);
    const DenseClipFeatureExtractor ex (tinyShared (), "tiny", p);
    const io::ImageRGB8 img = imageA ();
    const DenseWindows v = ex.view (img);
    const std::vector<float> full = twinExtractorMap (v, img);
    const auto f = std::dynamic_pointer_cast<const features::GridImageFeatures> (ex.extractFeatures (img));
    ASSERT_TRUE (f);
    const auto levels = cropLevels (img.width, img.height, 7, 0.05f, 0.5f, 0.5f);
    ASSERT_EQ (f->grids ().size (), levels.size ());
    ASSERT_EQ (f->scales (), features::lerfScales ());
    for (std::size_t s = 0; s < levels.size (); ++s) {
      const std::vector<float> ref = naivePool (full, img.height, img.width, 32, levels[s]);
      EXPECT_LE (maxAbsVec (f->grids ()[s].data, ref), 2e-5f) << "scale " << s;
      // the pooling over a materialised map (the PAMR path) agrees too
      std::vector<float> sums (ref.size (), 0.f);
      poolMapSums (full.data (), img.height, img.width, 32, levels[s], sums.data (), 32);
      for (std::size_t c = 0; c < sums.size () / 32; ++c) {
        float n = 0.f;
        for (int k = 0; k < 32; ++k)
          n += sums[c * 32 + k] * sums[c * 32 + k];
        for (int k = 0; k < 32; ++k)
          sums[c * 32 + k] /= std::sqrt (n);
      }
      EXPECT_LE (maxAbsVec (sums, ref), 2e-5f) << "scale " << s;
      // cell centres are the crop centres
      EXPECT_FLOAT_EQ (f->grids ()[s].origin_x, (levels[s].kernel - 1) / 2.f - levels[s].padding);
    }
  }
}

TEST (ClipDenseExtractor, PamrPooledScalesEqualBruteForce)
{
  DenseClipExtractorParams p = DenseClipExtractorParams::defaults (DenseMethod::Naclip);
  p.dense.pamr = true;
  p.pamr_chunk = 7; // several chunks, one partial
  const DenseClipFeatureExtractor ex (tinyShared (), "tiny", p);
  const io::ImageRGB8 img = imageA ();
  const DenseWindows v = ex.view (img);
  const std::vector<float> full = twinExtractorMap (v, img); // with PAMR
  const auto f = ex.extractImage (img);
  const auto levels = cropLevels (img.width, img.height, 7, 0.05f, 0.5f, 0.5f);
  for (std::size_t s = 0; s < levels.size (); ++s)
    EXPECT_LE (maxAbsVec (f->grids ()[s].data, naivePool (full, img.height, img.width, 32, levels[s])), 2e-5f);
  // single scale with PAMR: the refined map itself every pamr_stride pixels
  p.scales = 0;
  p.pamr_stride = 3;
  const auto g = DenseClipFeatureExtractor (tinyShared (), "tiny", p).extractImage (img);
  ASSERT_EQ (g->grids ().size (), 1u);
  const auto& gr = g->grids ()[0];
  EXPECT_EQ (gr.width, (img.width - 1) / 3 + 1);
  float e = 0.f;
  for (int y = 0; y < gr.height; ++y)
    for (int x = 0; x < gr.width; ++x) {
      const float* ref = full.data () + (static_cast<std::size_t> (3 * y) * img.width + 3 * x) * 32;
      float n = 0.f;
      for (int k = 0; k < 32; ++k)
        n += ref[k] * ref[k];
      for (int k = 0; k < 32; ++k)
        e = std::max (e, std::fabs (gr.cell (x, y, 32)[k] - ref[k] / std::sqrt (n)));
    }
  EXPECT_LE (e, 2e-5f);
}

TEST (ClipDenseExtractor, ExactMapLookupsAndSerialization)
{
  DenseClipExtractorParams p = DenseClipExtractorParams::defaults (DenseMethod::Sclip);
  p.scales = 0;
  const DenseClipFeatureExtractor ex (tinyShared (), "tiny", p);
  const io::ImageRGB8 img = imageA ();
  const DenseWindows v = ex.view (img);
  const std::vector<float> full = twinExtractorMap (v, img);
  const auto f = ex.extractFeatures (img);
  ASSERT_TRUE (std::dynamic_pointer_cast<const DenseMapFeatures> (f));
  EXPECT_EQ (f->scales ().size (), 1u);
  EXPECT_THROW (ex.extractImage (img), std::logic_error);
  auto ref = [&] (int x, int y, int k) { return full[(static_cast<std::size_t> (y) * img.width + x) * 32 + k]; };
  std::vector<float> got (32), want (32);
  float e = 0.f;
  for (const auto& [u, vv] :
       {std::pair<float, float>{0.f, 0.f}, {159.f, 119.f}, {37.f, 81.f}, {37.5f, 81.25f}, {-3.f, 200.f}}) {
    f->lookup (u, vv, 0.f, got.data ());
    const float uc = std::clamp (u, 0.f, 159.f), vc = std::clamp (vv, 0.f, 119.f);
    const int x0 = int (uc), y0 = int (vc), x1 = std::min (x0 + 1, 159), y1 = std::min (y0 + 1, 119);
    const float ax = uc - x0, ay = vc - y0;
    float n = 0.f;
    for (int k = 0; k < 32; ++k) {
      want[k] = (1 - ay) * ((1 - ax) * ref (x0, y0, k) + ax * ref (x1, y0, k)) +
                ay * ((1 - ax) * ref (x0, y1, k) + ax * ref (x1, y1, k));
      n += want[k] * want[k];
    }
    for (int k = 0; k < 32; ++k)
      e = std::max (e, std::fabs (got[k] - want[k] / std::sqrt (n)));
  }
  EXPECT_LE (e, 1e-5f);
  BinaryWriter w;
  ASSERT_TRUE (f->serialize (w));
  BinaryReader r (w.bytes (), "mem");
  const auto back = ex.deserialize (r);
  std::vector<float> a (32), b (32);
  f->lookup (91.3f, 17.8f, 0.f, a.data ());
  back->lookup (91.3f, 17.8f, 0.f, b.data ());
  EXPECT_EQ (a, b);
  // truncated data is refused
  BinaryReader bad (w.bytes ().substr (0, w.bytes ().size () / 2), "mem");
  EXPECT_THROW (ex.deserialize (bad), InputError);
}

TEST (ClipDenseExtractor, IdentityChangesWithEveryParameter)
{
  const DenseClipExtractorParams base = DenseClipExtractorParams::defaults (DenseMethod::Naclip);
  const std::string id0 = DenseClipFeatureExtractor (tinyShared (), "tiny", base).identity ();
  std::vector<std::function<void (DenseClipExtractorParams&)>> changes = {
      [] (auto& p) { p.dense.method = DenseMethod::Sclip; },
      [] (auto& p) { p.dense.short_side = 448; },
      [] (auto& p) { p.dense.long_side = 1024; },
      [] (auto& p) { p.dense.window = 0; },
      [] (auto& p) { p.dense.stride = 100; },
      [] (auto& p) { p.dense.pamr = true; },
      [] (auto& p) { p.dense.gaussian_std = 3.f; },
      [] (auto& p) { p.scales = 3; },
      [] (auto& p) { p.scales = 0; },
      [] (auto& p) { p.min_ratio = 0.1f; },
      [] (auto& p) { p.max_ratio = 0.4f; },
      [] (auto& p) { p.stride_ratio = 0.25f; }};
  std::set<std::string> ids{id0};
  for (const auto& c : changes) {
    DenseClipExtractorParams p = base;
    c (p);
    ids.insert (DenseClipFeatureExtractor (tinyShared (), "tiny", p).identity ());
  }
  EXPECT_EQ (ids.size (), changes.size () + 1);
  // PAMR parameters and the single-scale PAMR stride
  DenseClipExtractorParams q = base;
  q.dense.pamr = true;
  const std::string a = DenseClipFeatureExtractor (tinyShared (), "tiny", q).identity ();
  q.dense.pamr_steps = 5;
  const std::string b = DenseClipFeatureExtractor (tinyShared (), "tiny", q).identity ();
  q.dense.pamr_dilations = {8};
  const std::string c = DenseClipFeatureExtractor (tinyShared (), "tiny", q).identity ();
  q.scales = 0;
  const std::string d = DenseClipFeatureExtractor (tinyShared (), "tiny", q).identity ();
  q.pamr_stride = 2;
  const std::string e = DenseClipFeatureExtractor (tinyShared (), "tiny", q).identity ();
  EXPECT_EQ ((std::set<std::string>{a, b, c, d, e}).size (), 5u);
  EXPECT_NE (id0, DenseClipFeatureExtractor (tinyShared (), "other weights", base).identity ());
  EXPECT_EQ (DenseClipFeatureExtractor (tinyShared (), "tiny", base).name (), "naclip");
  EXPECT_EQ (DenseClipFeatureExtractor (tinyShared (), "tiny", base).forwards (640, 480), 6);
  DenseClipExtractorParams bad = base;
  bad.dense.stride = 0;
  EXPECT_THROW (DenseClipFeatureExtractor (tinyShared (), "tiny", bad), InputError);
}
