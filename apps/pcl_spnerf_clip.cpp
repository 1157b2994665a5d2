// pcl_spnerf_clip — CLIP image / text features from an open_clip (or HF) .safetensors checkpoint.
#include "common/app_main.h"

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/preprocess.h>
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/npy.h>

#include <chrono>
#include <iostream>
#include <sstream>

using namespace pcl::spnerf;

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
    cli.parse (argc, argv);
    app::setThreads (threads);

    if (images.empty () && texts.empty () && texts_file.empty ())
      throw CLI::ValidationError ("input", "give --image, --text or --texts-file");
    if (!texts_file.empty ())
    {
      std::istringstream is (readFile (texts_file, std::size_t (1) << 28));
      std::string line;
      while (std::getline (is, line))
      {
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
    if (!weights.empty () && !out.empty ())
    {
      model = clip::ClipModel::load (weights, config);
      context = model.config ().text.context_length;
    }
    const auto t1 = std::chrono::steady_clock::now ();
    if (text_mode)
    {
      const clip::ClipTokenizer tok (vocab.empty () ? clip::ClipTokenizer::defaultVocabPath () : vocab);
      for (const auto& t : texts)
      {
        const auto row = tok.tokenizeUnpadded (t, context);
        if (tokens)
        {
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
    if (text_mode)
    {
      for (int b = 0; b < n; b += 64)
      {
        const int m = std::min (64, n - b);
        feats.middleRows (b, m) = model.encodeText (ids.data () + static_cast<std::size_t> (b) * context, m);
      }
    }
    else
    {
      const int S = model.config ().vision.image_size;
      const std::size_t per = static_cast<std::size_t> (3) * S * S;
      std::vector<float> in;
      for (int b = 0; b < n; b += batch)
      {
        const int m = std::min (batch, n - b);
        in.assign (per * m, 0.f);
        for (int i = 0; i < m; ++i)
        {
          const auto x = clip::preprocessImageFile (images[b + i], S);
          std::copy (x.begin (), x.end (), in.begin () + per * i);
        }
        feats.middleRows (b, m) = model.encodeImage (in.data (), m);
      }
    }
    if (normalize)
      feats = clip::normalizeRows (feats);
    writeNpy (out, {n, D}, feats.data ());
    const auto t2 = std::chrono::steady_clock::now ();
    if (verbose)
      std::cerr << "loaded " << model.config ().describe () << " in "
                << std::chrono::duration<double> (t1 - t0).count () << " s; encoded " << n
                << (text_mode ? " texts" : " images") << " in "
                << std::chrono::duration<double> (t2 - t1).count () << " s; peak memory "
                << app::peakMemoryMiB () << " MiB\n";
    return app::kExitOk;
  });
}
