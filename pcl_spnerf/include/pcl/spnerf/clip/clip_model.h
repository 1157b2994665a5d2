/*
 * pcl_spnerf — OpenCLIP image (ViT) and text encoders in float32 (Eigen GEMMs, OpenMP).
 */
#pragma once

#include <pcl/spnerf/clip/clip_config.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{
namespace spnerf
{
class SafeTensorsFile;

namespace clip
{
/** \brief Row-major float matrix (rows = tokens / samples). */
using MatrixRM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/** \brief One pre-norm residual block (Linear weights stored (out, in), applied as x·Wᵀ + b). */
struct BlockWeights
{
  Eigen::VectorXf ln1_w, ln1_b;
  MatrixRM in_proj_w; ///< (3d, d): rows [0,d) q, [d,2d) k, [2d,3d) v
  Eigen::VectorXf in_proj_b;
  MatrixRM out_proj_w; ///< (d, d)
  Eigen::VectorXf out_proj_b;
  Eigen::VectorXf ln2_w, ln2_b;
  MatrixRM fc_w; ///< (mlp, d)
  Eigen::VectorXf fc_b;
  MatrixRM proj_w; ///< (d, mlp)
  Eigen::VectorXf proj_b;
};

/** \brief Image tower weights. */
struct VisionWeights
{
  MatrixRM patch_w; ///< (width, 3·p·p), conv1 weight flattened in (channel, row, col) order
  Eigen::VectorXf class_emb;
  MatrixRM pos_emb; ///< (tokens, width)
  Eigen::VectorXf ln_pre_w, ln_pre_b;
  std::vector<BlockWeights> blocks;
  Eigen::VectorXf ln_post_w, ln_post_b;
  MatrixRM proj; ///< (width, embed), applied as x·P
};

/** \brief Text tower weights. */
struct TextWeights
{
  MatrixRM token_emb; ///< (vocab, width)
  MatrixRM pos_emb;   ///< (context, width)
  std::vector<BlockWeights> blocks;
  Eigen::VectorXf ln_final_w, ln_final_b;
  MatrixRM proj; ///< (width, embed), applied as x·P
};

/** \brief All CLIP weights. */
struct ClipWeights
{
  VisionWeights vision;
  TextWeights text;
  float logit_scale = 4.6052f; ///< log of the logit multiplier
};

/** \brief Tensor layout of a checkpoint. */
enum class CheckpointLayout
{
  OpenClip,   ///< open_clip state_dict names (visual.*, transformer.*, ...)
  HuggingFace ///< transformers CLIPModel names (vision_model.*, text_model.*, ...)
};

/** \brief The open_clip tensor names and shapes a config needs (in a fixed order). */
std::vector<std::pair<std::string, std::vector<std::int64_t>>>
expectedTensors (const ClipConfig& config);

/** \brief Detects the layout of a checkpoint from its tensor names. */
CheckpointLayout
detectLayout (const SafeTensorsFile& file);

/** \brief Loads and checks the weights of a checkpoint (open_clip or Hugging Face names,
  * F32/F16/BF16/F64). Every expected tensor name and shape is checked; the InputError lists
  * every missing, mismatched and unexpected tensor. */
ClipWeights
loadClipWeights (const SafeTensorsFile& file, const ClipConfig& config);

/** \brief Random weights of the right shapes (benchmarks, tests); deterministic in seed. */
ClipWeights
randomClipWeights (const ClipConfig& config, std::uint64_t seed = 1);

/** \brief Intermediates of the image tower (for tests / debugging). */
struct VisionTrace
{
  MatrixRM after_ln_pre; ///< (n·tokens, width)
  MatrixRM after_block0; ///< (n·tokens, width)
  MatrixRM pooled;       ///< (n, width): ln_post(x)[:, 0]
};

/** \brief Intermediates of the text tower. */
struct TextTrace
{
  MatrixRM after_block0; ///< (n·context, width), all positions
  MatrixRM pooled;       ///< (n, width): ln_final(x) at the EOT position
};

/** \brief A CLIP model: config + weights + forward passes. Thread-safe for concurrent const
  * calls; each call parallelises itself with OpenMP. */
class ClipModel
{
public:
  ClipModel () = default;
  ClipModel (ClipConfig config, ClipWeights weights);

  /** \brief Loads a .safetensors checkpoint.
    * \param[in] weights_path the checkpoint
    * \param[in] config_path open_clip / HF config JSON; "" = the config beside the weights
    *            (open_clip_config.json, then config.json)
    */
  static ClipModel
  load (const std::string& weights_path, const std::string& config_path = "");

  const ClipConfig& config () const { return config_; }
  const ClipWeights& weights () const { return weights_; }
  /** \brief exp() of this gives the logit multiplier. */
  float logitScale () const { return weights_.logit_scale; }

  /** \brief Image features (n, embed_dim), not normalised.
    * \param[in] nchw n preprocessed images, (n, 3, S, S) float32, S = config().vision.image_size
    * \param[in] n number of images
    * \param[out] trace optional intermediates
    */
  MatrixRM
  encodeImage (const float* nchw, int n, VisionTrace* trace = nullptr) const;

  /** \brief Text features (n, embed_dim), not normalised.
    * \param[in] tokens n rows of context_length token ids (SOT ... EOT, zero padding)
    * \param[in] n number of sequences
    * \param[out] trace optional intermediates (forces all positions to be computed)
    */
  MatrixRM
  encodeText (const std::int64_t* tokens, int n, TextTrace* trace = nullptr) const;

  /** \brief MaskCLIP-style dense features: the value path of the last block
    * (ln_1 → v projection → out_proj, no residual, no MLP) of every patch token, then ln_post
    * and the projection. Returns (n·grid·grid, embed_dim), patches row-major per image. */
  MatrixRM
  densePatchFeatures (const float* nchw, int n) const;

  /** \brief Parallelisation strategy. true (default): a batch of several inputs is split
    * across the OpenMP threads, each running single-threaded GEMMs (no synchronisation inside
    * the network); false, or a single input: every GEMM and loop is parallelised. Results are
    * the same up to float rounding. */
  void setBatchParallel (bool on) { batch_parallel_ = on; }
  bool batchParallel () const { return batch_parallel_; }

private:
  MatrixRM embedPatches (const float* nchw, int n) const;
  ClipConfig config_;
  ClipWeights weights_;
  bool batch_parallel_ = true;
};

/** \brief Rows divided by max(‖row‖₂, 1e-12). */
MatrixRM
normalizeRows (const MatrixRM& x);

/** \brief exp(logit_scale) · normalize(img) · normalize(txt)ᵀ. */
MatrixRM
clipLogits (const MatrixRM& image_features, const MatrixRM& text_features, float logit_scale);

} // namespace clip
} // namespace spnerf
} // namespace pcl
