/*
 * CLIP encoders, preprocessing and weight loading against open_clip's fixtures.
 */
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/preprocess.h>
#include <pcl/spnerf/clip/safetensors.h>
#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/npy.h>

#include "util/clip_test_util.h"
#include "util/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

using namespace pcl::spnerf;
using namespace pcl::spnerf::clip;

namespace
{
std::string
fx (const std::string& f)
{
  return test::tinyClipPath (f);
}

const ClipModel&
tinyModel ()
{
  return test::tinyClipModel ();
}

MatrixRM
npyMatrix (const std::string& f, std::int64_t cols)
{
  return test::npyMatrix (fx (f), cols);
}

using test::maxAbs;

float
minCosine (const MatrixRM& a, const MatrixRM& b)
{
  const MatrixRM an = normalizeRows (a), bn = normalizeRows (b);
  return (an.cwiseProduct (bn)).rowwise ().sum ().minCoeff ();
}

std::vector<float>
imageInput ()
{
  return io::readNpy (fx ("image_input.npy")).toFloat ();
}

std::vector<std::int64_t>
textTokens ()
{
  return io::readNpy (fx ("text_tokens.npy")).toInt64 ();
}

std::vector<std::string>
imageFiles ()
{
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator (fx ("images")))
    files.push_back (e.path ().string ());
  std::sort (files.begin (), files.end ());
  return files;
}
} // namespace

TEST (ClipModel, ConfigOfFixture)
{
  const ClipConfig& c = tinyModel ().config ();
  EXPECT_EQ (c.embed_dim, 32);
  EXPECT_EQ (c.vision.heads, 2);
  EXPECT_EQ (c.vision.mlp_dim, 256);
  EXPECT_EQ (c.text.heads, 2);
  EXPECT_EQ (c.activation, Activation::Gelu);
  EXPECT_NEAR (tinyModel ().logitScale (), 3.801828f, 1e-6f);
}

TEST (ClipModel, VisionTowerMatchesOpenClip)
{
  const std::vector<float> in = imageInput ();
  VisionTrace trace;
  const MatrixRM feats = tinyModel ().encodeImage (in.data (), 5, &trace);
  EXPECT_LE (maxAbs (trace.after_ln_pre, npyMatrix ("vision_tokens_after_ln_pre.npy", 64)), 5e-5f);
  EXPECT_LE (maxAbs (trace.after_block0, npyMatrix ("vision_tokens_after_block0.npy", 64)), 5e-5f);
  EXPECT_LE (maxAbs (trace.pooled, npyMatrix ("vision_pooled_pre_proj.npy", 64)), 5e-5f);
  const MatrixRM want = npyMatrix ("image_features.npy", 32);
  const float err = maxAbs (feats, want);
  EXPECT_LE (err, 5e-5f);
  EXPECT_GE (minCosine (feats, want), 0.99999f);
  RecordProperty ("image_features_max_abs", std::to_string (err));
  std::printf ("image_features max abs diff %.3g\n", err);
  // Batch independence: one image alone gives the same row.
  const MatrixRM one = tinyModel ().encodeImage (in.data () + 3 * 3 * 224 * 224, 1);
  EXPECT_LE (maxAbs (one, feats.row (3)), 1e-5f);
}

TEST (ClipModel, TextTowerMatchesOpenClip)
{
  const std::vector<std::int64_t> tokens = textTokens ();
  TextTrace trace;
  const MatrixRM feats = tinyModel ().encodeText (tokens.data (), 40, &trace);
  EXPECT_LE (maxAbs (trace.after_block0, npyMatrix ("text_hidden_after_block0.npy", 64)), 5e-5f);
  EXPECT_LE (maxAbs (trace.pooled, npyMatrix ("text_pooled_pre_proj.npy", 64)), 5e-5f);
  const MatrixRM want = npyMatrix ("text_features.npy", 32);
  const float err = maxAbs (feats, want);
  EXPECT_LE (err, 5e-5f);
  EXPECT_GE (minCosine (feats, want), 0.99999f);
  std::printf ("text_features max abs diff %.3g\n", err);
  // Without a trace only the first max(EOT)+1 positions are computed.
  const MatrixRM fast = tinyModel ().encodeText (tokens.data (), 40);
  EXPECT_LE (maxAbs (fast, want), 5e-5f);
}

TEST (ClipModel, LogitsMatchOpenClip)
{
  const std::vector<float> in = imageInput ();
  const std::vector<std::int64_t> tokens = textTokens ();
  const MatrixRM img = tinyModel ().encodeImage (in.data (), 5);
  const MatrixRM txt = tinyModel ().encodeText (tokens.data (), 40);
  const MatrixRM logits = clipLogits (img, txt, tinyModel ().logitScale ());
  const float err = maxAbs (logits, npyMatrix ("logits.npy", 40));
  EXPECT_LE (err, 5e-4f);
  std::printf ("logits max abs diff %.3g\n", err);
}

TEST (ClipModel, TextFromStrings)
{
  const ClipTokenizer tok (test::sharedPath ("fixtures/clip/bpe_simple_vocab_16e6.txt.gz"));
  const auto texts = std::vector<std::string>{"a photo of a chair", "sofa"};
  const auto ids = tok.tokenize (texts, 77);
  const MatrixRM a = tinyModel ().encodeText (ids.data (), 2);
  const MatrixRM b0 = tinyModel ().encodeText (ids.data (), 1);
  EXPECT_LE (maxAbs (a.topRows (1), b0), 1e-5f);
  std::vector<std::int64_t> bad = ids;
  bad[3] = 49408;
  EXPECT_THROW (tinyModel ().encodeText (bad.data (), 1), InputError);
}

TEST (ClipPreprocess, ResizeAndCropBitExact)
{
  const io::NpyArray want = io::readNpy (fx ("image_resized_cropped_uint8.npy"));
  ASSERT_EQ (want.shape, (std::vector<std::int64_t>{5, 224, 224, 3}));
  const auto files = imageFiles ();
  ASSERT_EQ (files.size (), 5u);
  const io::NpyArray input = io::readNpy (fx ("image_input.npy"));
  const float* in = input.data<float> ();
  for (std::size_t i = 0; i < files.size (); ++i) {
    const io::ImageRGB8 img = io::readImageRGB8 (files[i]);
    const io::ImageRGB8 crop = resizeAndCenterCrop (img, 224);
    const std::uint8_t* w = want.data<std::uint8_t> () + i * 224 * 224 * 3;
    int diff = 0;
    for (std::size_t k = 0; k < crop.data.size (); ++k)
      diff += crop.data[k] != w[k];
    EXPECT_EQ (diff, 0) << files[i];
    const std::vector<float> x = preprocessImage (img, 224);
    float err = 0.f;
    for (std::size_t k = 0; k < x.size (); ++k)
      err = std::max (err, std::abs (x[k] - in[i * x.size () + k]));
    EXPECT_LE (err, 1e-6f) << files[i];
  }
}

TEST (ClipPreprocess, SizesAndOffsets)
{
  int w = 0, h = 0;
  shortestSideSize (512, 600, 224, w, h);
  EXPECT_EQ (w, 224);
  EXPECT_EQ (h, 262);
  shortestSideSize (321, 240, 224, w, h);
  EXPECT_EQ (w, 299);
  EXPECT_EQ (h, 224);
  io::ImageRGB8 img (261, 224);
  for (int x = 0; x < 261; ++x)
    img.at (x, 0, 0) = static_cast<std::uint8_t> (x);
  EXPECT_EQ (centerCrop (img, 224).at (0, 0, 0), 18); // 18.5 rounds to even
  EXPECT_THROW (centerCrop (img, 300), InputError);
}

TEST (ClipModel, FromRawImages)
{
  std::vector<float> batch;
  for (const auto& f : imageFiles ()) {
    const auto x = preprocessImageFile (f, 224);
    batch.insert (batch.end (), x.begin (), x.end ());
  }
  const MatrixRM feats = tinyModel ().encodeImage (batch.data (), 5);
  EXPECT_LE (maxAbs (feats, npyMatrix ("image_features_from_raw.npy", 32)), 5e-5f);
}

TEST (ClipModel, DensePatchFeatures)
{
  const std::vector<float> in = imageInput ();
  const MatrixRM dense = tinyModel ().densePatchFeatures (in.data (), 2);
  ASSERT_EQ (dense.rows (), 2 * 196);
  ASSERT_EQ (dense.cols (), 32);
  // Reference: the value path computed by hand from the block-0 output (2-layer model).
  VisionTrace trace;
  tinyModel ().encodeImage (in.data (), 2, &trace);
  const BlockWeights& last = tinyModel ().weights ().vision.blocks[1];
  const auto& vw = tinyModel ().weights ().vision;
  const int d = 64;
  for (int b = 0; b < 2; ++b)
    for (int p : {0, 97, 195}) {
      const Eigen::RowVectorXf x = trace.after_block0.row (b * 197 + 1 + p);
      const float mean = x.mean ();
      const float var = (x.array () - mean).square ().mean ();
      Eigen::RowVectorXf y = ((x.array () - mean) / std::sqrt (var + 1e-5f)).matrix ();
      y = y.cwiseProduct (last.ln1_w.transpose ()) + last.ln1_b.transpose ();
      Eigen::RowVectorXf v = y * last.in_proj_w.bottomRows (d).transpose () + last.in_proj_b.tail (d).transpose ();
      Eigen::RowVectorXf o = v * last.out_proj_w.transpose () + last.out_proj_b.transpose ();
      const float m2 = o.mean ();
      const float v2 = (o.array () - m2).square ().mean ();
      Eigen::RowVectorXf l = ((o.array () - m2) / std::sqrt (v2 + 1e-5f)).matrix ();
      l = l.cwiseProduct (vw.ln_post_w.transpose ()) + vw.ln_post_b.transpose ();
      const Eigen::RowVectorXf f = l * vw.proj;
      EXPECT_LE ((f - dense.row (b * 196 + p)).cwiseAbs ().maxCoeff (), 1e-4f);
    }
}

// ---------------------------------------------------------------------------------------------
// Weight loading: Hugging Face layout, fp16, bad checkpoints
// ---------------------------------------------------------------------------------------------
namespace
{
struct Tensors
{
  std::map<std::string, std::pair<std::vector<std::int64_t>, std::vector<float>>> t;
};

Tensors
fixtureTensors ()
{
  SafeTensorsFile st (fx ("model.safetensors"));
  Tensors out;
  for (const auto& ti : st.tensors ())
    out.t[ti.name] = {ti.shape, st.toFloat (ti.name)};
  return out;
}

void
save (const std::string& path, const Tensors& ts, TensorDtype dtype = TensorDtype::F32)
{
  std::vector<TensorToWrite> w;
  std::vector<std::vector<std::uint16_t>> halves;
  halves.reserve (ts.t.size ());
  for (const auto& kv : ts.t) {
    if (dtype == TensorDtype::F32)
      w.push_back ({kv.first, TensorDtype::F32, kv.second.first, kv.second.second.data ()});
    else { // bf16 by truncation-with-rounding
      std::vector<std::uint16_t> h (kv.second.second.size ());
      for (std::size_t i = 0; i < h.size (); ++i) {
        std::uint32_t u;
        std::memcpy (&u, &kv.second.second[i], 4);
        h[i] = static_cast<std::uint16_t> ((u + 0x7FFF + ((u >> 16) & 1)) >> 16);
      }
      halves.push_back (std::move (h));
      w.push_back ({kv.first, TensorDtype::BF16, kv.second.first, halves.back ().data ()});
    }
  }
  writeSafeTensors (path, w, {{"format", "pt"}});
}

Tensors
toHuggingFace (const Tensors& oc)
{
  Tensors hf;
  auto put = [&] (const std::string& n, std::vector<std::int64_t> s, std::vector<float> v) {
    hf.t[n] = {std::move (s), std::move (v)};
  };
  auto copy = [&] (const std::string& from, const std::string& to) { hf.t[to] = oc.t.at (from); };
  auto transposed = [&] (const std::string& from, const std::string& to) {
    const auto& e = oc.t.at (from);
    const std::int64_t r = e.first[0], c = e.first[1];
    std::vector<float> v (e.second.size ());
    for (std::int64_t i = 0; i < r; ++i)
      for (std::int64_t j = 0; j < c; ++j)
        v[j * r + i] = e.second[i * c + j];
    put (to, {c, r}, v);
  };
  auto block = [&] (const std::string& op, const std::string& hp) {
    copy (op + "ln_1.weight", hp + "layer_norm1.weight");
    copy (op + "ln_1.bias", hp + "layer_norm1.bias");
    copy (op + "ln_2.weight", hp + "layer_norm2.weight");
    copy (op + "ln_2.bias", hp + "layer_norm2.bias");
    copy (op + "attn.out_proj.weight", hp + "self_attn.out_proj.weight");
    copy (op + "attn.out_proj.bias", hp + "self_attn.out_proj.bias");
    copy (op + "mlp.c_fc.weight", hp + "mlp.fc1.weight");
    copy (op + "mlp.c_fc.bias", hp + "mlp.fc1.bias");
    copy (op + "mlp.c_proj.weight", hp + "mlp.fc2.weight");
    copy (op + "mlp.c_proj.bias", hp + "mlp.fc2.bias");
    const auto& w = oc.t.at (op + "attn.in_proj_weight");
    const auto& b = oc.t.at (op + "attn.in_proj_bias");
    const std::int64_t d = w.first[1];
    const char* names[3] = {"q_proj", "k_proj", "v_proj"};
    for (int k = 0; k < 3; ++k) {
      put (hp + "self_attn." + names[k] + ".weight", {d, d},
           std::vector<float> (w.second.begin () + k * d * d, w.second.begin () + (k + 1) * d * d));
      put (hp + "self_attn." + names[k] + ".bias", {d},
           std::vector<float> (b.second.begin () + k * d, b.second.begin () + (k + 1) * d));
    }
  };
  copy ("visual.conv1.weight", "vision_model.embeddings.patch_embedding.weight");
  copy ("visual.class_embedding", "vision_model.embeddings.class_embedding");
  copy ("visual.positional_embedding", "vision_model.embeddings.position_embedding.weight");
  copy ("visual.ln_pre.weight", "vision_model.pre_layrnorm.weight");
  copy ("visual.ln_pre.bias", "vision_model.pre_layrnorm.bias");
  copy ("visual.ln_post.weight", "vision_model.post_layernorm.weight");
  copy ("visual.ln_post.bias", "vision_model.post_layernorm.bias");
  transposed ("visual.proj", "visual_projection.weight");
  copy ("token_embedding.weight", "text_model.embeddings.token_embedding.weight");
  copy ("positional_embedding", "text_model.embeddings.position_embedding.weight");
  copy ("ln_final.weight", "text_model.final_layer_norm.weight");
  copy ("ln_final.bias", "text_model.final_layer_norm.bias");
  transposed ("text_projection", "text_projection.weight");
  copy ("logit_scale", "logit_scale");
  for (int i = 0; i < 2; ++i) {
    block ("visual.transformer.resblocks." + std::to_string (i) + ".",
           "vision_model.encoder.layers." + std::to_string (i) + ".");
    block ("transformer.resblocks." + std::to_string (i) + ".",
           "text_model.encoder.layers." + std::to_string (i) + ".");
  }
  return hf;
}

std::string
loadError (const std::string& weights, const std::string& config)
{
  try {
    ClipModel::load (weights, config);
  }
  catch (const InputError& e) {
    return e.what ();
  }
  ADD_FAILURE () << "no InputError";
  return "";
}
} // namespace

TEST (ClipWeights, HuggingFaceLayout)
{
  const std::string dir = test::makeTempDir ("clip_hf");
  const Tensors oc = fixtureTensors ();
  const Tensors hf = toHuggingFace (oc);
  // HF checkpoints may carry the int64 position_ids buffer; it must be ignored.
  std::vector<TensorToWrite> w;
  for (const auto& kv : hf.t)
    w.push_back ({kv.first, TensorDtype::F32, kv.second.first, kv.second.second.data ()});
  std::vector<std::int64_t> pos (77);
  for (int i = 0; i < 77; ++i)
    pos[i] = i;
  w.push_back ({"text_model.embeddings.position_ids", TensorDtype::I64, {1, 77}, pos.data ()});
  writeSafeTensors (dir + "/model.safetensors", w);
  const ClipModel m = ClipModel::load (dir + "/model.safetensors", fx ("config.json"));
  const std::vector<float> in = imageInput ();
  const std::vector<std::int64_t> tokens = textTokens ();
  EXPECT_LE (maxAbs (m.encodeImage (in.data (), 5), npyMatrix ("image_features.npy", 32)), 5e-5f);
  EXPECT_LE (maxAbs (m.encodeText (tokens.data (), 40), npyMatrix ("text_features.npy", 32)), 5e-5f);
  // The same model configured by an HF CLIPConfig beside the weights.
  writeTextFileAtomic (dir + "/config.json", R"({
    "model_type": "clip", "projection_dim": 32,
    "text_config": {"hidden_act": "gelu", "hidden_size": 64, "intermediate_size": 256,
                    "num_attention_heads": 2, "num_hidden_layers": 2,
                    "max_position_embeddings": 77, "vocab_size": 49408},
    "vision_config": {"hidden_act": "gelu", "hidden_size": 64, "intermediate_size": 256,
                      "num_attention_heads": 2, "num_hidden_layers": 2, "image_size": 224,
                      "patch_size": 16}})");
  const ClipModel m2 = ClipModel::load (dir + "/model.safetensors");
  EXPECT_LE (maxAbs (m2.encodeImage (in.data (), 5), npyMatrix ("image_features.npy", 32)), 5e-5f);
}

TEST (ClipWeights, Bf16IsConverted)
{
  const std::string dir = test::makeTempDir ("clip_bf16");
  save (dir + "/model.safetensors", fixtureTensors (), TensorDtype::BF16);
  const ClipModel m = ClipModel::load (dir + "/model.safetensors", fx ("config.json"));
  const std::vector<float> in = imageInput ();
  const MatrixRM f = m.encodeImage (in.data (), 5);
  // bf16 weights: close but not identical.
  EXPECT_GE (minCosine (f, npyMatrix ("image_features.npy", 32)), 0.99f);
}

TEST (ClipWeights, ConfigBesideWeights)
{
  // The fixture folder holds open_clip_config.json (hub format) and config.json.
  const ClipModel m = ClipModel::load (fx ("model.safetensors"));
  EXPECT_EQ (m.config ().embed_dim, 32);
  const std::string dir = test::makeTempDir ("clip_nocfg");
  save (dir + "/w.safetensors", fixtureTensors ());
  const std::string msg = loadError (dir + "/w.safetensors", "");
  EXPECT_NE (msg.find ("config"), std::string::npos) << msg;
}

TEST (ClipWeights, MissingAndMismatchedTensorsAreListed)
{
  const std::string dir = test::makeTempDir ("clip_bad");
  Tensors t = fixtureTensors ();
  t.t.erase ("visual.ln_post.bias");
  t.t.erase ("transformer.resblocks.1.mlp.c_fc.weight");
  t.t["text_projection"].first = {32, 64};
  t.t["extra.tensor"] = {{1}, {0.f}};
  save (dir + "/bad.safetensors", t);
  const std::string msg = loadError (dir + "/bad.safetensors", fx ("config.json"));
  EXPECT_NE (msg.find (dir + "/bad.safetensors"), std::string::npos) << msg;
  EXPECT_NE (msg.find ("visual.ln_post.bias"), std::string::npos) << msg;
  EXPECT_NE (msg.find ("transformer.resblocks.1.mlp.c_fc.weight"), std::string::npos) << msg;
  EXPECT_NE (msg.find ("text_projection expected [64, 32], found [32, 64]"), std::string::npos) << msg;
  EXPECT_NE (msg.find ("extra.tensor"), std::string::npos) << msg;
  // The full-size config against the tiny weights: every shape mismatches.
  const std::string msg2 = loadError (fx ("model.safetensors"), test::testDataPath ("clip/ViT-B-16.json"));
  EXPECT_NE (msg2.find ("shape mismatch"), std::string::npos) << msg2;
  EXPECT_NE (msg2.find ("missing"), std::string::npos) << msg2;
}

TEST (ClipWeights, CorruptFiles)
{
  const std::string dir = test::makeTempDir ("clip_corrupt");
  const std::string good = readFile (fx ("model.safetensors"));
  writeTextFileAtomic (dir + "/trunc.safetensors", good.substr (0, good.size () / 2));
  EXPECT_NE (loadError (dir + "/trunc.safetensors", fx ("config.json")).find ("truncated"), std::string::npos);
  std::string big = good;
  big[7] = 0x10;
  writeTextFileAtomic (dir + "/big.safetensors", big);
  EXPECT_NE (loadError (dir + "/big.safetensors", fx ("config.json")).find ("larger than the file"), std::string::npos);
  writeTextFileAtomic (dir + "/cfg.json", "{\"embed_dim\": 32, \"vision_cfg\": ");
  EXPECT_NE (loadError (fx ("model.safetensors"), dir + "/cfg.json").find ("bad JSON"), std::string::npos);
}

TEST (ClipWeights, RandomFullSizeRuns)
{
  // Full ViT-B-32 shapes with random weights: one image, one text (fast enough for the suite).
  const ClipConfig c = ClipConfig::vitB32 ();
  const ClipModel m (c, randomClipWeights (c, 7));
  std::vector<float> img (3 * 224 * 224, 0.1f);
  const MatrixRM f = m.encodeImage (img.data (), 1);
  EXPECT_EQ (f.cols (), 512);
  EXPECT_TRUE (f.allFinite ());
  const ClipTokenizer tok;
  const auto ids = tok.tokenize (std::vector<std::string>{"a chair"}, 77);
  const MatrixRM t = m.encodeText (ids.data (), 1);
  EXPECT_EQ (t.cols (), 512);
  EXPECT_TRUE (t.allFinite ());
}
