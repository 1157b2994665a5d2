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
namespace clip
{
class SafeTensorsFile;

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

/** \brief The training-free dense CLIP methods: how each changes the last vision block
  * (doc/clip.md, ../shared/fixtures/clip_dense/METHODS.md). With y = ln_1(x), q, k, v = the
  * in-projection of y per head, s = 1/sqrt(head width) and a = out_proj(concat_heads(A·v)):
  *   MaskClip  A = I (a = out_proj(v)),             x_L = a
  *   ClearClip A = softmax(s q qᵀ),                 x_L = a
  *   Naclip    A = softmax(s k kᵀ + Ω) (Gaussian Ω), x_L = a
  *   Sclip     A = softmax(s q qᵀ) + softmax(s k kᵀ), x_L = x + a, then x_L += MLP(ln_2(x_L))
  * Dense tokens are ln_post(x_L)·proj for every token (class token included). */
enum class DenseMethod
{
  MaskClip,
  ClearClip,
  Sclip,
  Naclip
};

/** \brief "maskclip", "clearclip", "sclip", "naclip". */
const char*
denseMethodName (DenseMethod m);

/** \brief Parses a method name; InputError naming `option` for anything else. */
DenseMethod
parseDenseMethod (const std::string& name, const std::string& option);

/** \brief NACLIP's additive attention bias Ω for a rows x cols patch grid, (1+rows·cols)²:
  * Ω[i,j] = exp(-((r_i-r_j)² + (c_i-c_j)²) / (2 std²)) between patch tokens (row-major after
  * the class token), 0 in the class-token row and column. */
MatrixRM
naclipGaussianBias (int rows, int cols, float std);

/** \brief Intermediates of a dense forward (tests). */
struct DenseTrace
{
  MatrixRM last_block_in; ///< (n·tokens, width): tokens entering the last block
  MatrixRM attn_out;      ///< (n·tokens, width): the modified attention after out_proj, before any residual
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
  static ClipModel load (const std::string& weights_path, const std::string& config_path = "");

  const ClipConfig& config () const { return config_; }
  const ClipWeights& weights () const { return weights_; }
  /** \brief exp() of this gives the logit multiplier. */
  float logitScale () const { return weights_.logit_scale; }

  /** \brief Image features (n, embed_dim), not normalised.
    * \param[in] nchw n preprocessed images, (n, 3, S, S) float32, S = config().vision.image_size
    * \param[in] n number of images
    * \param[out] trace optional intermediates
    */
  MatrixRM encodeImage (const float* nchw, int n, VisionTrace* trace = nullptr) const;

  /** \brief Text features (n, embed_dim), not normalised.
    * \param[in] tokens n rows of context_length token ids (SOT ... EOT, zero padding)
    * \param[in] n number of sequences
    * \param[out] trace optional intermediates (forces all positions to be computed)
    */
  MatrixRM encodeText (const std::int64_t* tokens, int n, TextTrace* trace = nullptr) const;

  /** \brief MaskCLIP dense features of native-size images: the patch rows of
    * denseTokens(..., DenseMethod::MaskClip) (the last block's value path: ln_1 → v projection →
    * out_proj, no residual, no MLP, then ln_post and the projection). Returns
    * (n·grid·grid, embed_dim), patches row-major per image, not normalised. */
  MatrixRM densePatchFeatures (const float* nchw, int n) const;

  /** \brief The positional embedding for a grid_rows x grid_cols patch grid, (1+rows·cols, width):
    * the native grid's embedding as is; otherwise its patch part resized like PyTorch's
    * interpolate(mode='bicubic', align_corners=False, scale_factor=((rows+0.1)/g, (cols+0.1)/g))
    * as the dense CLIP originals call it: source coordinate (i + 0.5)·g/(rows+0.1) - 0.5, Keys
    * cubic A = -0.75, clamped border taps; the class-token row is kept. */
  MatrixRM positionalEmbedding (int grid_rows, int grid_cols) const;

  /** \brief Dense tokens of a training-free dense CLIP method (see DenseMethod).
    * \param[in] nchw n normalised images (n, 3, height, width); the patch grid is
    *            (height / patch, width / patch): a remainder is dropped, as the stride-16 conv does
    * \param[in] n number of images (e.g. the windows of one view: one batched pass)
    * \param[in] height,width image size (at least one patch)
    * \param[in] method the last-block variant
    * \param[in] gaussian_std NACLIP's σ (ignored by the other methods)
    * \param[out] trace optional intermediates
    * \return (n·(1 + rows·cols), embed_dim) ln_post(x_L)·proj, class token first per image, not
    *         normalised */
  MatrixRM denseTokens (const float* nchw, int n, int height, int width, DenseMethod method, float gaussian_std = 5.f,
                        DenseTrace* trace = nullptr) const;

  /** \brief The last block of a dense method alone, on the tokens entering it.
    * \param[in] x (n·(1 + rows·cols), width) tokens entering the last block
    * \param[out] attn_out optional: the attention output after out_proj
    * \return dense tokens (n·(1 + rows·cols), embed_dim), as denseTokens */
  MatrixRM denseLastBlock (const MatrixRM& x, int n, int grid_rows, int grid_cols, DenseMethod method,
                           float gaussian_std = 5.f, MatrixRM* attn_out = nullptr) const;

  /** \brief Parallelisation strategy. true (default): a batch of several inputs is split
    * across the OpenMP threads, each running single-threaded GEMMs (no synchronisation inside
    * the network); false, or a single input: every GEMM and loop is parallelised. Results are
    * the same up to float rounding. */
  void setBatchParallel (bool on) { batch_parallel_ = on; }
  bool batchParallel () const { return batch_parallel_; }

private:
  MatrixRM embedPatches (const float* nchw, int n) const;
  /// Patch embedding + class token + positional embedding of (n, 3, H, W) images.
  MatrixRM embedPatches (const float* nchw, int n, int height, int width) const;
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
