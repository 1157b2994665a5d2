/*
 * pcl_spnerf — CLIP model architecture (open_clip model config / Hugging Face CLIPConfig).
 */
#pragma once

#include <string>

namespace pcl
{
namespace spnerf
{
namespace clip
{
/** \brief Activation of the transformer MLPs. */
enum class Activation
{
  Gelu,      ///< exact erf GELU (open_clip default, HF "gelu")
  QuickGelu, ///< x * sigmoid(1.702 x) (OpenAI weights, open_clip "quick_gelu": true)
  GeluTanh   ///< tanh approximation (HF "gelu_new" / "gelu_pytorch_tanh")
};

/** \brief Image tower (ViT) hyper-parameters. */
struct VisionConfig
{
  int image_size = 224;
  int patch_size = 16;
  int width = 768;
  int layers = 12;
  int heads = 12;     ///< width / head_width for open_clip configs
  int mlp_dim = 3072; ///< width * mlp_ratio
  int grid () const { return image_size / patch_size; }
  int tokens () const { return grid () * grid () + 1; }
};

/** \brief Text tower hyper-parameters. */
struct TextConfig
{
  int context_length = 77;
  int vocab_size = 49408;
  int width = 512;
  int heads = 8;
  int layers = 12;
  int mlp_dim = 2048;
};

/** \brief A CLIP architecture. */
struct ClipConfig
{
  int embed_dim = 512;
  VisionConfig vision;
  TextConfig text;
  Activation activation = Activation::Gelu;
  float layer_norm_eps = 1e-5f;

  /** \brief Throws InputError(source, ...) when a value is out of range or inconsistent. */
  void validate (const std::string& source) const;
  /** \brief Short human-readable description. */
  std::string describe () const;

  /** \brief open_clip's ViT-B-16 (also the SPNeRF model). */
  static ClipConfig vitB16 ();
  /** \brief open_clip's ViT-B-32. */
  static ClipConfig vitB32 ();
  /** \brief open_clip's ViT-L-14. */
  static ClipConfig vitL14 ();
};

/** \brief Parses a config from JSON text. Accepts the open_clip model-config format
  * (`embed_dim`, `vision_cfg`, `text_cfg`, optional `quick_gelu`; defaults head_width = 64,
  * mlp_ratio = 4), the hub format `{"model_cfg": ...}`, and a Hugging Face CLIPConfig
  * (`projection_dim`, `vision_config`, `text_config`, `hidden_act`, `layer_norm_eps`).
  * Unsupported architecture options (timm or HF text towers, attentional pooling, layer
  * scale, ...) throw InputError(source, ...).
  */
ClipConfig
parseClipConfig (const std::string& json_text, const std::string& source);

/** \brief Reads a config file (see parseClipConfig). */
ClipConfig
loadClipConfig (const std::string& path);

/** \brief The config file beside a weights file: `open_clip_config.json`, then `config.json`
  * in the same folder. Returns "" when there is none. */
std::string
findConfigBeside (const std::string& weights_path);

} // namespace clip
} // namespace spnerf
} // namespace pcl
