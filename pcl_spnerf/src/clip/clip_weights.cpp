/*
 * pcl_spnerf — CLIP weights: expected tensors, open_clip / Hugging Face key mapping, loading.
 */
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/clip/safetensors.h>

#include <pcl/spnerf/common/error.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
using Shape = std::vector<std::int64_t>;

std::string
shapeStr (const Shape& s)
{
  std::string r = "[";
  for (std::size_t i = 0; i < s.size (); ++i)
    r += (i ? ", " : "") + std::to_string (s[i]);
  return r + "]";
}

void
addBlock (std::vector<std::pair<std::string, Shape>>& out, const std::string& prefix, int d, int mlp)
{
  out.push_back ({prefix + "ln_1.weight", {d}});
  out.push_back ({prefix + "ln_1.bias", {d}});
  out.push_back ({prefix + "attn.in_proj_weight", {3 * d, d}});
  out.push_back ({prefix + "attn.in_proj_bias", {3 * d}});
  out.push_back ({prefix + "attn.out_proj.weight", {d, d}});
  out.push_back ({prefix + "attn.out_proj.bias", {d}});
  out.push_back ({prefix + "ln_2.weight", {d}});
  out.push_back ({prefix + "ln_2.bias", {d}});
  out.push_back ({prefix + "mlp.c_fc.weight", {mlp, d}});
  out.push_back ({prefix + "mlp.c_fc.bias", {mlp}});
  out.push_back ({prefix + "mlp.c_proj.weight", {d, mlp}});
  out.push_back ({prefix + "mlp.c_proj.bias", {d}});
}

/// How one open_clip tensor is assembled from the checkpoint.
struct Source
{
  enum Kind
  {
    Direct,     ///< one tensor, same shape
    ConcatRows, ///< q, k, v stacked along the first axis
    Transpose   ///< a (out, in) Linear weight stored for an (in, out) projection
  } kind = Direct;
  std::vector<std::string> names;
};

bool
startsWith (const std::string& s, const std::string& p)
{
  return s.compare (0, p.size (), p) == 0;
}

/// Maps an open_clip block-relative name (ln_1.weight, attn.in_proj_weight, ...) to HF.
Source
hfBlock (const std::string& hp, const std::string& rest)
{
  static const std::map<std::string, std::string> simple = {{"ln_1.weight", "layer_norm1.weight"},
                                                            {"ln_1.bias", "layer_norm1.bias"},
                                                            {"ln_2.weight", "layer_norm2.weight"},
                                                            {"ln_2.bias", "layer_norm2.bias"},
                                                            {"attn.out_proj.weight", "self_attn.out_proj.weight"},
                                                            {"attn.out_proj.bias", "self_attn.out_proj.bias"},
                                                            {"mlp.c_fc.weight", "mlp.fc1.weight"},
                                                            {"mlp.c_fc.bias", "mlp.fc1.bias"},
                                                            {"mlp.c_proj.weight", "mlp.fc2.weight"},
                                                            {"mlp.c_proj.bias", "mlp.fc2.bias"}};
  Source s;
  if (rest == "attn.in_proj_weight" || rest == "attn.in_proj_bias") {
    const std::string suffix = rest == "attn.in_proj_weight" ? ".weight" : ".bias";
    s.kind = Source::ConcatRows;
    for (const char* p : {"q_proj", "k_proj", "v_proj"})
      s.names.push_back (hp + "self_attn." + p + suffix);
    return s;
  }
  const auto it = simple.find (rest);
  s.names.push_back (it == simple.end () ? hp + rest : hp + it->second);
  return s;
}

Source
hfSource (const std::string& name)
{
  static const std::map<std::string, std::string> simple = {
      {"visual.conv1.weight", "vision_model.embeddings.patch_embedding.weight"},
      {"visual.class_embedding", "vision_model.embeddings.class_embedding"},
      {"visual.positional_embedding", "vision_model.embeddings.position_embedding.weight"},
      {"visual.ln_pre.weight", "vision_model.pre_layrnorm.weight"},
      {"visual.ln_pre.bias", "vision_model.pre_layrnorm.bias"},
      {"visual.ln_post.weight", "vision_model.post_layernorm.weight"},
      {"visual.ln_post.bias", "vision_model.post_layernorm.bias"},
      {"token_embedding.weight", "text_model.embeddings.token_embedding.weight"},
      {"positional_embedding", "text_model.embeddings.position_embedding.weight"},
      {"ln_final.weight", "text_model.final_layer_norm.weight"},
      {"ln_final.bias", "text_model.final_layer_norm.bias"},
      {"logit_scale", "logit_scale"}};
  const auto it = simple.find (name);
  if (it != simple.end ())
    return Source{Source::Direct, {it->second}};
  if (name == "visual.proj")
    return Source{Source::Transpose, {"visual_projection.weight"}};
  if (name == "text_projection")
    return Source{Source::Transpose, {"text_projection.weight"}};
  for (const auto& tower :
       {std::make_pair (std::string ("visual.transformer.resblocks."), std::string ("vision_model.encoder.layers.")),
        std::make_pair (std::string ("transformer.resblocks."), std::string ("text_model.encoder.layers."))}) {
    if (startsWith (name, tower.first)) {
      const std::string r = name.substr (tower.first.size ());
      const std::size_t dot = r.find ('.');
      const std::string idx = r.substr (0, dot);
      return hfBlock (tower.second + idx + ".", r.substr (dot + 1));
    }
  }
  return Source{Source::Direct, {name}};
}

bool
ignorable (const std::string& name)
{
  return name == "text_model.embeddings.position_ids" || name == "vision_model.embeddings.position_ids" ||
         name == "attn_mask" || name == "visual.attn_mask";
}

Shape
toShape (const std::vector<std::int64_t>& s)
{
  return Shape (s.begin (), s.end ());
}

std::string
joinLimited (const std::vector<std::string>& items, std::size_t limit = 40)
{
  std::string r;
  for (std::size_t i = 0; i < items.size () && i < limit; ++i)
    r += (i ? ", " : "") + items[i];
  if (items.size () > limit)
    r += ", ... (" + std::to_string (items.size () - limit) + " more)";
  return r;
}

struct Loader
{
  const SafeTensorsFile& f;
  CheckpointLayout layout;
  std::map<std::string, Source> sources;

  void fill (const std::string& name, float* out) const
  {
    const Source& s = sources.at (name);
    if (s.kind == Source::Direct)
      f.toFloat (s.names[0], out);
    else if (s.kind == Source::ConcatRows) {
      std::size_t off = 0;
      for (const auto& n : s.names) {
        f.toFloat (n, out + off);
        off += f.info (n).numel ();
      }
    }
    else {
      const TensorInfo& ti = f.info (s.names[0]);
      const std::vector<float> src = f.toFloat (s.names[0]);
      const std::size_t r = ti.shape[0], c = ti.shape[1];
      for (std::size_t i = 0; i < r; ++i)
        for (std::size_t j = 0; j < c; ++j)
          out[j * r + i] = src[i * c + j];
    }
  }
  void mat (const std::string& name, MatrixRM& m, Eigen::Index rows, Eigen::Index cols) const
  {
    m.resize (rows, cols);
    fill (name, m.data ());
  }
  void vec (const std::string& name, Eigen::VectorXf& v, Eigen::Index n) const
  {
    v.resize (n);
    fill (name, v.data ());
  }
  void block (const std::string& p, BlockWeights& b, int d, int mlp) const
  {
    vec (p + "ln_1.weight", b.ln1_w, d);
    vec (p + "ln_1.bias", b.ln1_b, d);
    mat (p + "attn.in_proj_weight", b.in_proj_w, 3 * d, d);
    vec (p + "attn.in_proj_bias", b.in_proj_b, 3 * d);
    mat (p + "attn.out_proj.weight", b.out_proj_w, d, d);
    vec (p + "attn.out_proj.bias", b.out_proj_b, d);
    vec (p + "ln_2.weight", b.ln2_w, d);
    vec (p + "ln_2.bias", b.ln2_b, d);
    mat (p + "mlp.c_fc.weight", b.fc_w, mlp, d);
    vec (p + "mlp.c_fc.bias", b.fc_b, mlp);
    mat (p + "mlp.c_proj.weight", b.proj_w, d, mlp);
    vec (p + "mlp.c_proj.bias", b.proj_b, d);
  }
};
} // namespace

std::vector<std::pair<std::string, std::vector<std::int64_t>>>
expectedTensors (const ClipConfig& c)
{
  std::vector<std::pair<std::string, Shape>> out;
  const int vw = c.vision.width, p = c.vision.patch_size;
  out.push_back ({"visual.conv1.weight", {vw, 3, p, p}});
  out.push_back ({"visual.class_embedding", {vw}});
  out.push_back ({"visual.positional_embedding", {c.vision.tokens (), vw}});
  out.push_back ({"visual.ln_pre.weight", {vw}});
  out.push_back ({"visual.ln_pre.bias", {vw}});
  for (int i = 0; i < c.vision.layers; ++i)
    addBlock (out, "visual.transformer.resblocks." + std::to_string (i) + ".", vw, c.vision.mlp_dim);
  out.push_back ({"visual.ln_post.weight", {vw}});
  out.push_back ({"visual.ln_post.bias", {vw}});
  out.push_back ({"visual.proj", {vw, c.embed_dim}});
  const int tw = c.text.width;
  out.push_back ({"token_embedding.weight", {c.text.vocab_size, tw}});
  out.push_back ({"positional_embedding", {c.text.context_length, tw}});
  for (int i = 0; i < c.text.layers; ++i)
    addBlock (out, "transformer.resblocks." + std::to_string (i) + ".", tw, c.text.mlp_dim);
  out.push_back ({"ln_final.weight", {tw}});
  out.push_back ({"ln_final.bias", {tw}});
  out.push_back ({"text_projection", {tw, c.embed_dim}});
  out.push_back ({"logit_scale", {}});
  return out;
}

CheckpointLayout
detectLayout (const SafeTensorsFile& file)
{
  for (const auto& t : file.tensors ())
    if (startsWith (t.name, "vision_model.") || startsWith (t.name, "text_model."))
      return CheckpointLayout::HuggingFace;
  return CheckpointLayout::OpenClip;
}

ClipWeights
loadClipWeights (const SafeTensorsFile& file, const ClipConfig& c)
{
  Loader L{file, detectLayout (file), {}};
  std::vector<std::string> missing, mismatched, badtype;
  std::set<std::string> used;
  for (const auto& e : expectedTensors (c)) {
    const std::string& name = e.first;
    const Shape& want = e.second;
    Source s = L.layout == CheckpointLayout::HuggingFace ? hfSource (name) : Source{Source::Direct, {name}};
    bool ok = true;
    for (const auto& n : s.names) {
      used.insert (n);
      if (!file.has (n)) {
        missing.push_back (n);
        ok = false;
        continue;
      }
      const TensorInfo& ti = file.info (n);
      if (ti.dtype != TensorDtype::F32 && ti.dtype != TensorDtype::F16 && ti.dtype != TensorDtype::BF16 &&
          ti.dtype != TensorDtype::F64) {
        badtype.push_back (n + " (" + tensorDtypeName (ti.dtype) + ")");
        ok = false;
      }
      Shape expect = want;
      if (s.kind == Source::ConcatRows)
        expect[0] /= 3;
      else if (s.kind == Source::Transpose)
        expect = {want[1], want[0]};
      Shape have = toShape (ti.shape);
      const bool scalar_ok = expect.empty () && have == Shape{1};
      if (have != expect && !scalar_ok) {
        mismatched.push_back (n + " expected " + shapeStr (expect) + ", found " + shapeStr (have));
        ok = false;
      }
    }
    if (ok)
      L.sources[name] = s;
  }
  std::vector<std::string> unexpected;
  for (const auto& t : file.tensors ())
    if (!used.count (t.name) && !ignorable (t.name))
      unexpected.push_back (t.name);
  if (!missing.empty () || !mismatched.empty () || !badtype.empty () || !unexpected.empty ()) {
    std::ostringstream os;
    os << "checkpoint does not match the config ("
       << (L.layout == CheckpointLayout::HuggingFace ? "Hugging Face" : "open_clip") << " tensor names; "
       << c.describe () << ")";
    if (!missing.empty ())
      os << "; missing " << missing.size () << ": " << joinLimited (missing);
    if (!mismatched.empty ())
      os << "; shape mismatch " << mismatched.size () << ": " << joinLimited (mismatched);
    if (!badtype.empty ())
      os << "; non-floating dtype: " << joinLimited (badtype);
    if (!unexpected.empty ())
      os << "; unexpected " << unexpected.size () << ": " << joinLimited (unexpected);
    throw InputError (file.path (), os.str ());
  }

  ClipWeights w;
  const int vw = c.vision.width, p = c.vision.patch_size;
  L.mat ("visual.conv1.weight", w.vision.patch_w, vw, 3 * p * p);
  L.vec ("visual.class_embedding", w.vision.class_emb, vw);
  L.mat ("visual.positional_embedding", w.vision.pos_emb, c.vision.tokens (), vw);
  L.vec ("visual.ln_pre.weight", w.vision.ln_pre_w, vw);
  L.vec ("visual.ln_pre.bias", w.vision.ln_pre_b, vw);
  w.vision.blocks.resize (c.vision.layers);
  for (int i = 0; i < c.vision.layers; ++i)
    L.block ("visual.transformer.resblocks." + std::to_string (i) + ".", w.vision.blocks[i], vw, c.vision.mlp_dim);
  L.vec ("visual.ln_post.weight", w.vision.ln_post_w, vw);
  L.vec ("visual.ln_post.bias", w.vision.ln_post_b, vw);
  L.mat ("visual.proj", w.vision.proj, vw, c.embed_dim);
  const int tw = c.text.width;
  L.mat ("token_embedding.weight", w.text.token_emb, c.text.vocab_size, tw);
  L.mat ("positional_embedding", w.text.pos_emb, c.text.context_length, tw);
  w.text.blocks.resize (c.text.layers);
  for (int i = 0; i < c.text.layers; ++i)
    L.block ("transformer.resblocks." + std::to_string (i) + ".", w.text.blocks[i], tw, c.text.mlp_dim);
  L.vec ("ln_final.weight", w.text.ln_final_w, tw);
  L.vec ("ln_final.bias", w.text.ln_final_b, tw);
  L.mat ("text_projection", w.text.proj, tw, c.embed_dim);
  float ls = 0;
  L.fill ("logit_scale", &ls);
  w.logit_scale = ls;
  return w;
}

ClipWeights
randomClipWeights (const ClipConfig& c, std::uint64_t seed)
{
  // Counter-based (splitmix64) uniform numbers in [-1, 1): fast, parallel, deterministic.
  std::uint64_t stream = seed * 0x9E3779B97F4A7C15ull;
  auto fillRandom = [&] (float* p, Eigen::Index n, float base, float scale) {
    const std::uint64_t s0 = stream;
    stream += static_cast<std::uint64_t> (n) + 0x632BE59BD9B4E019ull;
#pragma omp parallel for schedule(static) if (n > 65536)
    for (Eigen::Index i = 0; i < n; ++i) {
      std::uint64_t z = s0 + static_cast<std::uint64_t> (i) * 0x9E3779B97F4A7C15ull;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      z ^= z >> 31;
      const float u = static_cast<float> (z >> 40) * (1.f / 8388608.f) - 1.f;
      p[i] = base + scale * u;
    }
  };
  auto fillm = [&] (MatrixRM& m, Eigen::Index r, Eigen::Index cols, float scale) {
    m.resize (r, cols);
    fillRandom (m.data (), m.size (), 0.f, scale);
  };
  auto fillv = [&] (Eigen::VectorXf& v, Eigen::Index n, float base, float scale) {
    v.resize (n);
    fillRandom (v.data (), n, base, scale);
  };
  auto block = [&] (BlockWeights& b, int d, int mlp) {
    const float sd = 1.f / std::sqrt (static_cast<float> (d));
    const float sm = 1.f / std::sqrt (static_cast<float> (mlp));
    fillv (b.ln1_w, d, 1.f, 0.1f);
    fillv (b.ln1_b, d, 0.f, 0.1f);
    fillm (b.in_proj_w, 3 * d, d, sd);
    fillv (b.in_proj_b, 3 * d, 0.f, 0.05f);
    fillm (b.out_proj_w, d, d, sd);
    fillv (b.out_proj_b, d, 0.f, 0.05f);
    fillv (b.ln2_w, d, 1.f, 0.1f);
    fillv (b.ln2_b, d, 0.f, 0.1f);
    fillm (b.fc_w, mlp, d, sd);
    fillv (b.fc_b, mlp, 0.f, 0.05f);
    fillm (b.proj_w, d, mlp, sm);
    fillv (b.proj_b, d, 0.f, 0.05f);
  };
  ClipWeights w;
  const int vw = c.vision.width, p = c.vision.patch_size;
  fillm (w.vision.patch_w, vw, 3 * p * p, 1.f / std::sqrt (3.f * p * p));
  fillv (w.vision.class_emb, vw, 0.f, 0.1f);
  fillm (w.vision.pos_emb, c.vision.tokens (), vw, 0.1f);
  fillv (w.vision.ln_pre_w, vw, 1.f, 0.1f);
  fillv (w.vision.ln_pre_b, vw, 0.f, 0.1f);
  w.vision.blocks.resize (c.vision.layers);
  for (auto& b : w.vision.blocks)
    block (b, vw, c.vision.mlp_dim);
  fillv (w.vision.ln_post_w, vw, 1.f, 0.1f);
  fillv (w.vision.ln_post_b, vw, 0.f, 0.1f);
  fillm (w.vision.proj, vw, c.embed_dim, 1.f / std::sqrt (static_cast<float> (vw)));
  const int tw = c.text.width;
  fillm (w.text.token_emb, c.text.vocab_size, tw, 0.02f);
  fillm (w.text.pos_emb, c.text.context_length, tw, 0.01f);
  w.text.blocks.resize (c.text.layers);
  for (auto& b : w.text.blocks)
    block (b, tw, c.text.mlp_dim);
  fillv (w.text.ln_final_w, tw, 1.f, 0.1f);
  fillv (w.text.ln_final_b, tw, 0.f, 0.1f);
  fillm (w.text.proj, tw, c.embed_dim, 1.f / std::sqrt (static_cast<float> (tw)));
  w.logit_scale = 4.6052f;
  return w;
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
