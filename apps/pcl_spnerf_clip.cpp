// pcl_spnerf_clip — CLIP image / text features from an open_clip (or HF) .safetensors checkpoint.
#include "common/app_main.h"

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/dense_clip.h>
#include <pcl/spnerf/clip/feature_extractor.h>
#include <pcl/spnerf/clip/preprocess.h>
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/npy.h>

#include <chrono>
#include <iostream>
#include <sstream>

using namespace pcl::spnerf;

namespace
{
/// --dense mode: the whole-image map of a training-free dense CLIP method, exactly where the
/// originals hand it to their post-processing (doc/clip.md).
struct DenseArgs
{
  std::string method, image, network_input, queries, samples, pamr;
  int short_side = -1, window = -1, stride = -1;
};

void
runDense (const std::string& weights, const std::string& config, const std::string& out, const DenseArgs& a,
          bool verbose)
{
  using namespace pcl::spnerf::clip;
  const DenseMethod m = a.method == "default" ? kDefaultDenseMethod : parseDenseMethod (a.method, "--dense");
  DenseClipParams p =
      a.method == "default" ? DenseClipExtractorParams::defaults (m).dense : DenseClipParams::defaults (m);
  if (a.short_side >= 0)
    p.short_side = a.short_side;
  if (a.window >= 0)
    p.window = a.window;
  if (a.stride >= 0)
    p.stride = a.stride;
  if (!a.pamr.empty ()) {
    if (a.pamr != "on" && a.pamr != "off")
      throw InputError ("--pamr", "must be on or off, got \"" + a.pamr + "\"");
    p.pamr = a.pamr == "on";
  }
  p.validate ("--");
  if (a.image.empty ())
    throw InputError ("--image", "--dense needs one --image (its size is the output size)");
  if (a.queries.empty () == a.samples.empty ())
    throw InputError ("--queries", "--dense needs exactly one of --queries Q.npy and --samples YX.npy");
  const io::ImageRGB8 img = io::readImageRGB8 (a.image);
  int nw = 0, nh = 0;
  mmsegResizeSize (img.width, img.height, p.short_side, p.long_side, nw, nh);
  io::ImageRGB8 net;
  if (!a.network_input.empty ()) {
    net = io::readImageRGB8 (a.network_input);
    if (net.width != nw || net.height != nh)
      throw InputError ("--network-input", a.network_input + " is " + std::to_string (net.width) + " x " +
                                               std::to_string (net.height) + "; the --short-side " +
                                               std::to_string (p.short_side) + " resize of --image is " +
                                               std::to_string (nw) + " x " + std::to_string (nh));
  }
  else
    net = resizeBilinear (img, nw, nh);
  if (p.window > std::min (net.width, net.height))
    throw InputError ("--window", std::to_string (p.window) + " is larger than the network input " +
                                      std::to_string (net.width) + " x " + std::to_string (net.height));
  const ClipModel model = ClipModel::load (weights, config);
  const int D = model.config ().embed_dim;
  MatrixRM Q;
  std::vector<std::int64_t> yx;
  if (!a.queries.empty ()) {
    const io::NpyArray q = io::readNpy (a.queries);
    if (q.shape.size () != 2 || q.shape[1] != D || q.shape[0] < 1)
      throw InputError ("--queries", a.queries + " must be (K, " + std::to_string (D) + ")");
    const std::vector<float> v = q.toFloat ();
    Q.resize (q.shape[0], D);
    std::copy (v.begin (), v.end (), Q.data ());
  }
  else {
    const io::NpyArray s = io::readNpy (a.samples);
    if (s.shape.size () != 2 || s.shape[1] != 2 || s.shape[0] < 1 || s.dtype == io::NpyDtype::Float32 ||
        s.dtype == io::NpyDtype::Float64)
      throw InputError ("--samples", a.samples + " must be (N, 2) integer (row, col)");
    yx = s.toInt64 ();
    for (std::size_t i = 0; i < yx.size (); i += 2)
      if (yx[i] < 0 || yx[i] >= img.height || yx[i + 1] < 0 || yx[i + 1] >= img.width)
        throw InputError ("--samples", "pixel (" + std::to_string (yx[i]) + ", " + std::to_string (yx[i + 1]) +
                                           ") is outside the " + std::to_string (img.width) + " x " +
                                           std::to_string (img.height) + " image");
  }
  const auto t0 = std::chrono::steady_clock::now ();
  const DenseWindows dw = runDenseClip (model, net, img.width, img.height, p);
  const std::size_t HW = img.pixels ();
  if (Q.size ()) {
    const int K = static_cast<int> (Q.rows ());
    const std::vector<float> hwk = dw.map (dw.cells * Q.transpose ());
    std::vector<float> khw (hwk.size ());
    for (std::size_t px = 0; px < HW; ++px)
      for (int k = 0; k < K; ++k)
        khw[k * HW + px] = hwk[px * K + k];
    io::writeNpy (out, {K, img.height, img.width}, khw.data ());
  }
  else {
    const std::int64_t N = static_cast<std::int64_t> (yx.size () / 2);
    MatrixRM f (N, D);
    if (!p.pamr)
      for (std::int64_t i = 0; i < N; ++i)
        dw.pixel (dw.cells, static_cast<int> (yx[2 * i]), static_cast<int> (yx[2 * i + 1]), f.row (i).data ());
    else
      for (int c0 = 0; c0 < D; c0 += 64) // PAMR is per channel: refine 64 channels at a time
      {
        const int nc = std::min (64, D - c0);
        const std::vector<float> m = dw.map (dw.cells.middleCols (c0, nc));
        for (std::int64_t i = 0; i < N; ++i)
          std::copy_n (m.data () + (yx[2 * i] * img.width + yx[2 * i + 1]) * nc, nc, f.row (i).data () + c0);
      }
    io::writeNpy (out, {N, D}, f.data ());
  }
  if (verbose)
    std::cerr << p.describe () << ": " << dw.windows.size () << " windows of " << net.width << " x " << net.height
              << " in " << std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ()
              << " s; peak memory " << app::peakMemoryMiB () << " MiB\n";
}
} // namespace

int
main (int argc, char** argv)
{
  return app::run ("pcl_spnerf_clip", argc, argv, [] (CLI::App& cli, int argc, char** argv) {
    std::string weights, config, out, texts_file, vocab;
    std::vector<std::string> images, texts;
    bool normalize = false, tokens = false, verbose = false;
    int threads = 0, batch = 8;
    cli.description ("Encodes images or texts with CLIP (open_clip ViT weights in .safetensors) and writes "
                     "an N x D float32 .npy in input order (not normalised unless --normalize).");
    cli.add_option ("--weights", weights, "model .safetensors (open_clip or Hugging Face tensor names)");
    cli.add_option ("--config", config,
                    "model config JSON (open_clip, hub {\"model_cfg\"} or HF CLIPConfig); default: "
                    "open_clip_config.json / config.json beside the weights");
    auto* img_opt = cli.add_option ("--image", images, "image files (PNG, JPEG, ...)");
    auto* txt_opt = cli.add_option ("--text", texts, "a text (repeatable)");
    auto* file_opt = cli.add_option ("--texts-file", texts_file, "UTF-8 file with one text per line");
    img_opt->excludes (txt_opt)->excludes (file_opt);
    txt_opt->excludes (file_opt);
    cli.add_option ("--out", out, "output .npy (N x embed_dim float32)");
    cli.add_flag ("--normalize", normalize, "L2-normalise each feature row");
    cli.add_flag ("--tokens", tokens, "print the token ids of each text (SOT ... EOT, no padding)");
    cli.add_option ("--vocab", vocab, "BPE merges file (default: the copy shipped with pcl_spnerf)");
    cli.add_option ("--threads", threads, "OpenMP threads (0 = default)")->check (CLI::Range (0, 1024));
    cli.add_option ("--batch", batch, "images per forward pass")->capture_default_str ()->check (CLI::Range (1, 1024));
    cli.add_flag ("-v,--verbose", verbose, "print timings to stderr");
    DenseArgs dense;
    auto* dense_opt = cli.add_option ("--dense", dense.method,
                                      "maskclip | clearclip | naclip | sclip | default: the whole-image dense map of "
                                      "a training-free dense CLIP method (one --image; with --queries or --samples)");
    dense_opt->excludes (txt_opt)->excludes (file_opt);
    cli.add_option ("--short-side", dense.short_side, "--dense: resize the short side to this (default: the method's)");
    cli.add_option ("--window", dense.window, "--dense: sliding window side, 0 = one pass over the whole image");
    cli.add_option ("--stride", dense.stride, "--dense: window stride");
    cli.add_option ("--pamr", dense.pamr, "--dense: on | off (default: on for naclip)");
    cli.add_option ("--network-input", dense.network_input,
                    "--dense: the already-resized network input (PNG); the output keeps --image's size");
    cli.add_option ("--queries", dense.queries,
                    "--dense: (K, D) float32 .npy: write the (K, H, W) map projected on them");
    cli.add_option ("--samples", dense.samples,
                    "--dense: (N, 2) int32 .npy of (row, col): write the (N, D) features there");
    cli.parse (argc, argv);
    app::setThreads (threads);
    if (!dense.method.empty ()) {
      if (images.size () != 1)
        throw InputError ("--image", "--dense needs exactly one --image");
      dense.image = images[0];
      if (out.empty ())
        throw CLI::ValidationError ("--out", "is required");
      if (weights.empty ())
        throw CLI::ValidationError ("--weights", "is required");
      runDense (weights, config, out, dense, verbose);
      return app::kExitOk;
    }
    for (const char* o :
         {"--short-side", "--window", "--stride", "--pamr", "--network-input", "--queries", "--samples"})
      if (cli.count (o))
        throw CLI::ValidationError (o, "needs --dense");

    if (images.empty () && texts.empty () && texts_file.empty ())
      throw CLI::ValidationError ("input", "give --image, --text or --texts-file");
    if (!texts_file.empty ()) {
      std::istringstream is (readFile (texts_file, std::size_t (1) << 28));
      std::string line;
      while (std::getline (is, line)) {
        if (!line.empty () && line.back () == '\r')
          line.pop_back ();
        if (line.find_first_not_of (" \t") != std::string::npos)
          texts.push_back (line);
      }
      if (texts.empty ())
        throw InputError (texts_file, "no texts in the file");
    }
    const bool text_mode = !texts.empty ();
    if (!text_mode && tokens)
      throw CLI::ValidationError ("--tokens", "needs --text or --texts-file");
    if (out.empty () && !tokens)
      throw CLI::ValidationError ("--out", "is required");
    if (!out.empty () && weights.empty ())
      throw CLI::ValidationError ("--weights", "is required to compute features");
    for (const auto& f : images)
      require (isRegularFile (f), f, "image file not found");

    const auto t0 = std::chrono::steady_clock::now ();
    std::vector<std::int64_t> ids;
    int context = 77;
    clip::ClipModel model;
    if (!weights.empty () && !out.empty ()) {
      model = clip::ClipModel::load (weights, config);
      context = model.config ().text.context_length;
    }
    const auto t1 = std::chrono::steady_clock::now ();
    if (text_mode) {
      const clip::ClipTokenizer tok (vocab.empty () ? clip::ClipTokenizer::defaultVocabPath () : vocab);
      for (const auto& t : texts) {
        const auto row = tok.tokenizeUnpadded (t, context);
        if (tokens) {
          for (std::size_t i = 0; i < row.size (); ++i)
            std::cout << (i ? " " : "") << row[i];
          std::cout << "\n";
        }
        std::vector<std::int64_t> padded (context, 0);
        std::copy (row.begin (), row.end (), padded.begin ());
        ids.insert (ids.end (), padded.begin (), padded.end ());
      }
    }
    if (out.empty ())
      return app::kExitOk;

    const int n = static_cast<int> (text_mode ? texts.size () : images.size ());
    const int D = model.config ().embed_dim;
    clip::MatrixRM feats (n, D);
    if (text_mode) {
      for (int b = 0; b < n; b += 64) {
        const int m = std::min (64, n - b);
        feats.middleRows (b, m) = model.encodeText (ids.data () + static_cast<std::size_t> (b) * context, m);
      }
    }
    else {
      const int S = model.config ().vision.image_size;
      const std::size_t per = static_cast<std::size_t> (3) * S * S;
      std::vector<float> in;
      for (int b = 0; b < n; b += batch) {
        const int m = std::min (batch, n - b);
        in.assign (per * m, 0.f);
        for (int i = 0; i < m; ++i) {
          const auto x = clip::preprocessImageFile (images[b + i], S);
          std::copy (x.begin (), x.end (), in.begin () + per * i);
        }
        feats.middleRows (b, m) = model.encodeImage (in.data (), m);
      }
    }
    if (normalize)
      feats = clip::normalizeRows (feats);
    io::writeNpy (out, {n, D}, feats.data ());
    const auto t2 = std::chrono::steady_clock::now ();
    if (verbose)
      std::cerr << "loaded " << model.config ().describe () << " in "
                << std::chrono::duration<double> (t1 - t0).count () << " s; encoded " << n
                << (text_mode ? " texts" : " images") << " in " << std::chrono::duration<double> (t2 - t1).count ()
                << " s; peak memory " << app::peakMemoryMiB () << " MiB\n";
    return app::kExitOk;
  });
}
