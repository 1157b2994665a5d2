/*
 * pcl_spnerf — CLIP config parsing.
 */
#include <pcl/spnerf/clip/clip_config.h>

#include "../common/json_number.h"

#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace clip
{
namespace
{
using json = nlohmann::json;

int
getInt (const json& j, const char* key, int def, const std::string& src, const std::string& ctx)
{
  if (!j.contains (key) || j[key].is_null ())
    return def;
  const auto& v = j[key];
  int out = 0;
  // Range-checked: get<int>() of 1e300 or 2^40 is undefined / wraps around.
  if (::pcl::spnerf::detail::jsonToInt (v, out))
    return out;
  throw InputError (src, ctx + "." + key + " must be an integer in the int range, got " + v.dump ());
}

double
getNum (const json& j, const char* key, double def, const std::string& src, const std::string& ctx)
{
  if (!j.contains (key) || j[key].is_null ())
    return def;
  if (!j[key].is_number ())
    throw InputError (src, ctx + "." + key + " must be a number, got " + j[key].dump ());
  return j[key].get<double> ();
}

/** width * mlp_ratio as an int; a ratio that does not give a width in (0, 2^20] is refused
  * here (the cast of a huge or NaN product to int would be undefined). */
int
mlpWidth (int width, double ratio, const std::string& src, const std::string& ctx)
{
  const double w = double (width) * ratio;
  if (!(w >= 1.0 && w <= double (1 << 20)))
    throw InputError (src, ctx + ".mlp_ratio gives an MLP width out of range (" + std::to_string (w) + ")");
  return static_cast<int> (w);
}

bool
truthy (const json& j, const char* key)
{
  if (!j.contains (key) || j[key].is_null ())
    return false;
  const auto& v = j[key];
  if (v.is_boolean ())
    return v.get<bool> ();
  if (v.is_number ())
    return v.get<double> () != 0;
  if (v.is_string ())
    return !v.get<std::string> ().empty ();
  return true;
}

Activation
parseHfAct (const json& j, const std::string& src, const std::string& ctx)
{
  const std::string act = j.value ("hidden_act", std::string ("quick_gelu"));
  if (act == "quick_gelu")
    return Activation::QuickGelu;
  if (act == "gelu")
    return Activation::Gelu;
  if (act == "gelu_new" || act == "gelu_pytorch_tanh")
    return Activation::GeluTanh;
  throw InputError (src, ctx + ".hidden_act '" + act + "' is not supported");
}

ClipConfig
parseOpenClip (const json& j, const std::string& src)
{
  ClipConfig c;
  if (!j.contains ("vision_cfg") || !j["vision_cfg"].is_object () || !j.contains ("text_cfg") ||
      !j["text_cfg"].is_object ())
    throw InputError (src, "open_clip config needs the objects vision_cfg and text_cfg");
  c.embed_dim = getInt (j, "embed_dim", -1, src, "");
  if (c.embed_dim < 0)
    throw InputError (src, "open_clip config has no embed_dim");
  c.activation = truthy (j, "quick_gelu") ? Activation::QuickGelu : Activation::Gelu;
  const json& v = j["vision_cfg"];
  for (const char* unsupported : {"timm_model_name", "ls_init_value", "attentional_pool", "global_average_pool",
                                  "no_ln_pre", "final_ln_after_pool", "attn_pooler_queries"})
    if (truthy (v, unsupported))
      throw InputError (src, std::string ("vision_cfg.") + unsupported + " is not supported");
  if (v.contains ("pool_type") && v["pool_type"] != "tok")
    throw InputError (src, "vision_cfg.pool_type " + v["pool_type"].dump () + " is not supported (only \"tok\")");
  if (v.contains ("image_size") && v["image_size"].is_array ()) {
    const auto& s = v["image_size"];
    if (s.size () != 2 || s[0] != s[1])
      throw InputError (src, "vision_cfg.image_size must be square");
    if (!::pcl::spnerf::detail::jsonToInt (s[0], c.vision.image_size))
      throw InputError (src, "vision_cfg.image_size must be integers");
  }
  else
    c.vision.image_size = getInt (v, "image_size", 224, src, "vision_cfg");
  c.vision.layers = getInt (v, "layers", 12, src, "vision_cfg");
  c.vision.width = getInt (v, "width", 768, src, "vision_cfg");
  const int head_width = getInt (v, "head_width", 64, src, "vision_cfg");
  c.vision.patch_size = getInt (v, "patch_size", 16, src, "vision_cfg");
  const double vr = getNum (v, "mlp_ratio", 4.0, src, "vision_cfg");
  if (head_width <= 0 || c.vision.width % head_width != 0)
    throw InputError (src, "vision_cfg.width must be a multiple of head_width");
  c.vision.heads = c.vision.width / head_width;
  c.vision.mlp_dim = mlpWidth (c.vision.width, vr, src, "vision_cfg");

  const json& t = j["text_cfg"];
  for (const char* unsupported :
       {"hf_model_name", "ls_init_value", "embed_cls", "proj_bias", "no_causal_mask", "attn_pooler_heads"})
    if (truthy (t, unsupported))
      throw InputError (src, std::string ("text_cfg.") + unsupported + " is not supported");
  if (t.contains ("pool_type") && t["pool_type"] != "argmax")
    throw InputError (src, "text_cfg.pool_type " + t["pool_type"].dump () + " is not supported (only \"argmax\")");
  if (t.contains ("proj_type") && t["proj_type"] != "linear")
    throw InputError (src, "text_cfg.proj_type is not supported");
  c.text.context_length = getInt (t, "context_length", 77, src, "text_cfg");
  c.text.vocab_size = getInt (t, "vocab_size", 49408, src, "text_cfg");
  c.text.width = getInt (t, "width", 512, src, "text_cfg");
  c.text.heads = getInt (t, "heads", 8, src, "text_cfg");
  c.text.layers = getInt (t, "layers", 12, src, "text_cfg");
  const double tr = getNum (t, "mlp_ratio", 4.0, src, "text_cfg");
  c.text.mlp_dim = mlpWidth (c.text.width, tr, src, "text_cfg");
  return c;
}

ClipConfig
parseHf (const json& j, const std::string& src)
{
  ClipConfig c;
  c.embed_dim = getInt (j, "projection_dim", 512, src, "");
  const json empty = json::object ();
  const json& v = j.contains ("vision_config") && j["vision_config"].is_object () ? j["vision_config"] : empty;
  const json& t = j.contains ("text_config") && j["text_config"].is_object () ? j["text_config"] : empty;
  c.vision.image_size = getInt (v, "image_size", 224, src, "vision_config");
  c.vision.patch_size = getInt (v, "patch_size", 32, src, "vision_config");
  c.vision.width = getInt (v, "hidden_size", 768, src, "vision_config");
  c.vision.layers = getInt (v, "num_hidden_layers", 12, src, "vision_config");
  c.vision.heads = getInt (v, "num_attention_heads", 12, src, "vision_config");
  c.vision.mlp_dim = getInt (v, "intermediate_size", 3072, src, "vision_config");
  if (getInt (v, "num_channels", 3, src, "vision_config") != 3)
    throw InputError (src, "vision_config.num_channels must be 3");
  c.text.context_length = getInt (t, "max_position_embeddings", 77, src, "text_config");
  c.text.vocab_size = getInt (t, "vocab_size", 49408, src, "text_config");
  c.text.width = getInt (t, "hidden_size", 512, src, "text_config");
  c.text.layers = getInt (t, "num_hidden_layers", 12, src, "text_config");
  c.text.heads = getInt (t, "num_attention_heads", 8, src, "text_config");
  c.text.mlp_dim = getInt (t, "intermediate_size", 2048, src, "text_config");
  const Activation va = parseHfAct (v, src, "vision_config");
  const Activation ta = parseHfAct (t, src, "text_config");
  if (va != ta)
    throw InputError (src, "vision_config and text_config use different hidden_act");
  c.activation = va;
  const double ev = getNum (v, "layer_norm_eps", 1e-5, src, "vision_config");
  const double et = getNum (t, "layer_norm_eps", 1e-5, src, "text_config");
  if (ev != et)
    throw InputError (src, "vision_config and text_config use different layer_norm_eps");
  c.layer_norm_eps = static_cast<float> (ev);
  return c;
}
} // namespace

void
ClipConfig::validate (const std::string& src) const
{
  auto req = [&] (bool ok, const std::string& what) {
    if (!ok)
      throw InputError (src, "invalid CLIP config: " + what);
  };
  req (embed_dim > 0 && embed_dim <= 65536, "embed_dim out of range");
  req (vision.patch_size > 0 && vision.patch_size <= 1024, "vision patch_size out of range");
  req (vision.image_size > 0 && vision.image_size <= 8192, "vision image_size out of range");
  req (vision.image_size % vision.patch_size == 0, "image_size must be a multiple of patch_size");
  req (vision.width > 0 && vision.width <= 65536, "vision width out of range");
  req (vision.layers > 0 && vision.layers <= 512, "vision layers out of range");
  req (vision.heads > 0 && vision.width % vision.heads == 0, "vision width must be a multiple of the head count");
  req (vision.mlp_dim > 0 && vision.mlp_dim <= 1 << 20, "vision mlp width out of range");
  req (text.context_length > 1 && text.context_length <= 4096, "text context_length out of range");
  req (text.vocab_size > 2 && text.vocab_size <= 1 << 22, "text vocab_size out of range");
  req (text.width > 0 && text.width <= 65536, "text width out of range");
  req (text.layers > 0 && text.layers <= 512, "text layers out of range");
  req (text.heads > 0 && text.width % text.heads == 0, "text width must be a multiple of heads");
  req (text.mlp_dim > 0 && text.mlp_dim <= 1 << 20, "text mlp width out of range");
  req (layer_norm_eps > 0 && layer_norm_eps < 1, "layer_norm_eps out of range");
}

std::string
ClipConfig::describe () const
{
  std::ostringstream os;
  os << "CLIP embed " << embed_dim << ", vision ViT " << vision.image_size << "px/" << vision.patch_size << " width "
     << vision.width << " layers " << vision.layers << " heads " << vision.heads << ", text width " << text.width
     << " layers " << text.layers << " heads " << text.heads << ", act "
     << (activation == Activation::Gelu        ? "gelu"
         : activation == Activation::QuickGelu ? "quick_gelu"
                                               : "gelu_tanh");
  return os.str ();
}

ClipConfig
ClipConfig::vitB16 ()
{
  ClipConfig c;
  c.embed_dim = 512;
  c.vision = VisionConfig{224, 16, 768, 12, 12, 3072};
  c.text = TextConfig{77, 49408, 512, 8, 12, 2048};
  return c;
}

ClipConfig
ClipConfig::vitB32 ()
{
  ClipConfig c = vitB16 ();
  c.vision.patch_size = 32;
  return c;
}

ClipConfig
ClipConfig::vitL14 ()
{
  ClipConfig c;
  c.embed_dim = 768;
  c.vision = VisionConfig{224, 14, 1024, 24, 16, 4096};
  c.text = TextConfig{77, 49408, 768, 12, 12, 3072};
  return c;
}

ClipConfig
parseClipConfig (const std::string& text, const std::string& src)
{
  json j;
  try {
    j = json::parse (text);
  }
  catch (const json::exception& e) {
    throw InputError (src, std::string ("bad JSON: ") + e.what ());
  }
  if (!j.is_object ())
    throw InputError (src, "CLIP config must be a JSON object");
  ClipConfig c;
  try {
    if (j.contains ("model_cfg")) {
      if (!j["model_cfg"].is_object ())
        throw InputError (src, "model_cfg must be an object");
      c = parseOpenClip (j["model_cfg"], src);
    }
    else if (j.contains ("vision_cfg"))
      c = parseOpenClip (j, src);
    else if (j.contains ("vision_config") || j.contains ("projection_dim") ||
             j.value ("model_type", std::string ()) == "clip")
      c = parseHf (j, src);
    else
      throw InputError (src, "not a CLIP config (expected open_clip vision_cfg/text_cfg, "
                             "{\"model_cfg\": ...} or a Hugging Face CLIPConfig)");
  }
  catch (const json::exception& e) {
    throw InputError (src, std::string ("bad CLIP config value: ") + e.what ());
  }
  c.validate (src);
  return c;
}

ClipConfig
loadClipConfig (const std::string& path)
{
  return parseClipConfig (readFile (path, 1 << 24), path);
}

std::string
findConfigBeside (const std::string& weights_path)
{
  const std::size_t slash = weights_path.find_last_of ('/');
  const std::string dir = slash == std::string::npos ? std::string (".") : weights_path.substr (0, slash);
  for (const char* name : {"open_clip_config.json", "config.json"}) {
    const std::string p = dir + "/" + name;
    if (isRegularFile (p))
      return p;
  }
  return "";
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
