/*
 * pcl_spnerf — the readouts of SPNeRF's Table 1 baselines as library functions: per-point
 * queries of a language field, rendered relevancy maps projected onto the cloud (how OpenNeRF
 * evaluated LERF), 2D-feature fusion without a NeRF (OpenScene's 2D fusion), and that fusion
 * voted per superpoint. Over a field trained with LERF's recipe the first two are the LERF
 * rows; over the SPNeRF-trained field they are not LERF (doc/baselines.md).
 *
 * All score the same C text queries against the same K canonical negatives with
 * merging::relevancy() (eq. 6-7, τ = 10 by default), so their numbers are comparable with
 * SPNeRF's merging block. See doc/baselines.md.
 */
#pragma once

#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/io/posed_image_set.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/relevancy.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>

#include <Eigen/Core>

#include <cmath>
#include <functional>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
namespace baselines
{
using merging::EmbeddingMatrix;
using merging::EmbedFunction;
using merging::ScaleSelection;

/** \brief Per-point output of every baseline. */
struct BaselineResult
{
  /** \brief N × C relevancies (eq. 6-7). Rows of points without evidence are 0. */
  Eigen::MatrixXf relevancy;
  /** \brief Per point: arg-max_c relevancy, −1 where the point got no evidence (never
    * visible). For eval::ConfusionMatrix they are "no feature" predictions
    * (setNoFeatureLabels ({-1})); each protocol scores them its own way (eval::computeMetrics). */
  std::vector<int> labels;
  /** \brief Per point: how many views contributed (render-project, fusion2d); pointwise: 1. */
  std::vector<int> views;
  /** \brief pointwise only: per query the scale index used (−1 = mean over the scales). */
  std::vector<int> chosen_scale;
};

// ---------------------------------------------------------------------------------------
// 1. pointwise: per-point queries of a field
// ---------------------------------------------------------------------------------------

/** \brief Parameters of pointwise(). */
struct PointwiseParams
{
  /** \brief World scales (metres) to query (required, e.g. LanguageTrainer::queryScales(),
    * the scales SPNeRF's merging block uses). */
  std::vector<float> scales;
  /** \brief How the scales enter: BestPerQuery (default, LERF: per query the scale whose best
    * point relevancy is highest) or Mean (relevancy averaged over the scales) — the same rule
    * as merging::mergeSuperpoints, over points instead of superpoints. */
  ScaleSelection scale_selection = ScaleSelection::BestPerQuery;
  float temperature = kDefaultTemperature; ///< τ of eq. 6 (see merging::relevancy())
  int chunk = 65536;                       ///< points per embed() call (bounds the memory of one batch)
};

/** \brief Per-point readout (over a LERF-trained field: the `lerf pointwise` row; over the
  * SPNeRF-trained field: SPNeRF without its merging block): every cloud point x is queried on its own,
  * F_lang(x, s) at each scale s, relevancy per point per scale against the negatives, the
  * scale chosen per query as in SPNeRF (ScaleSelection), arg-max over the classes. No
  * superpoints, no median, no affinity: the per-point noise of the field is what SPNeRF's
  * merging block removes.
  * \param[in] points world points (metres)
  * \param[in] embed the field query (LanguageField::embedFunction(); rows of any norm)
  * \param[in] queries C × D text embeddings \param[in] negatives K × D canonical negatives
  * \param[in] params scales etc.; throws InputError for no scales / bad shapes */
BaselineResult
pointwise (const std::vector<Eigen::Vector3f>& points, const EmbedFunction& embed, const EmbeddingMatrix& queries,
           const EmbeddingMatrix& negatives, const PointwiseParams& params);

/** \brief pointwise() through LanguageField::embed. */
BaselineResult
pointwise (const std::vector<Eigen::Vector3f>& points, const LanguageField& field, const EmbeddingMatrix& queries,
           const EmbeddingMatrix& negatives, const PointwiseParams& params);

// ---------------------------------------------------------------------------------------
// 2. render-project: OpenNeRF's evaluation of LERF
// ---------------------------------------------------------------------------------------

/** \brief Renders one camera: the View must hold depth (metres along the optical axis, 0 =
  * empty) and features (H W D) for camera.width × camera.height pixels. */
using RenderFunction = std::function<LanguageField::View (const io::PinholeCamera& camera, const io::Pose& c2w)>;

/** \brief Parameters of renderProject(). */
struct RenderProjectParams
{
  int view_stride = 1;         ///< use views 0, k, 2k, ... (k ≥ 1)
  float resolution = 1.f;      ///< render at this fraction of each view's resolution (0, 1]
                               ///< (PinholeCamera::scaled; at least 1 pixel per side)
  float crop = 0.2f;           ///< LERF crop fraction of the rendered language features
                               ///< (LanguageField overload only; ≤ 0: middle of info().crop_scales)
  float depth_tol_abs = 0.05f; ///< depth test: |z − depth(u,v)| < abs + rel · depth(u,v)
  float depth_tol_rel = 0.05f;
  float min_opacity = 0.5f;                ///< LanguageField overload: pixels of lower opacity have no depth
  float temperature = kDefaultTemperature; ///< τ
  /** \brief LanguageField overload: non-empty = LERF's readout (lerf.py get_max_across): the
    * features are rendered at each of these network scale inputs (LanguageField::renderAtInput;
    * LERF: 30 evenly from 0 to 1.5) and, per view and query, the input whose relevancy peaks
    * highest over the view's non-empty pixels is the one projected; `crop` is then unused. */
  std::vector<float> inputs;
};

/** \brief OpenNeRF's evaluation of LERF (Table 1 "LERF" numbers of OpenNeRF / SPNeRF; over a
  * LERF-trained field the `lerf render-project` row, over the SPNeRF-trained field not LERF): for
  * every view (every k-th, optionally at a lower resolution) the field's language feature
  * image is rendered and turned into one relevancy map per class; every cloud point is
  * projected (OpenCV pinhole, x_cam = Rᵀ (X − t) for the c2w pose [R | t], u = fx x/z + cx,
  * v = fy y/z + cy, nearest pixel) and kept when it lies in the image, in front of the camera
  * and passes the depth test against the rendered depth; its relevancy is the mean over the
  * views that keep it, its label the arg-max. Points no view keeps get label −1 and a zero row.
  * \param[in] points world points \param[in] views cameras and poses (images are not read)
  * \param[in] render the renderer \param[in] queries C × D \param[in] negatives K × D */
BaselineResult
renderProject (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& views, const RenderFunction& render,
               const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, const RenderProjectParams& params);

/** \brief Renders one camera at the k-th of several scales (depth and opacity are those of the
  * radiance field, the same for every k). */
using ScaledRenderFunction =
    std::function<LanguageField::View (const io::PinholeCamera& camera, const io::Pose& c2w, std::size_t k)>;

/** \brief renderProject() with a search over `scales` renders per view (LERF's get_max_across):
  * per view and query, the render k whose relevancy is highest at some non-empty pixel (depth
  * > 0) is the one whose map is projected for that query; with scales = 1 it is renderProject().
  * Points are kept by the depth of the first render. */
BaselineResult
renderProject (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& views,
               const ScaledRenderFunction& render, std::size_t scales, const EmbeddingMatrix& queries,
               const EmbeddingMatrix& negatives, const RenderProjectParams& params);

/** \brief renderProject() through LanguageField::render (with features, at params.crop);
  * rendered depth of pixels with opacity < params.min_opacity is treated as empty. */
BaselineResult
renderProject (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& views, const LanguageField& field,
               const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, const RenderProjectParams& params);

// ---------------------------------------------------------------------------------------
// 3. fusion2d: OpenScene's 2D fusion (no NeRF)
// ---------------------------------------------------------------------------------------

/** \brief How fusion2d() decides that a point is visible in a view. */
enum class Visibility
{
  Auto,       ///< DepthImage when the frame has depth, else ZBuffer
  DepthImage, ///< depth test against the frame's depth image (InputError when it has none)
  ZBuffer     ///< depth test against a z-buffer made by splatting the cloud itself into the view
};

/** \brief Parameters of fusion2d(). */
struct Fusion2DParams
{
  float scale_index = 0.f; ///< continuous index into the extractor's scales (ImageFeatures::lookup);
                           ///< OpenScene fuses one dense (pixel-level) feature map: use the
                           ///< smallest crop (0, default) for the most local feature
  int view_stride = 1;     ///< use views 0, k, 2k, ...
  Visibility visibility = Visibility::Auto;
  float depth_tol_abs = 0.f;   ///< visible when |z − depth(u,v)| < abs + rel · depth(u,v) (passesDepthTest);
  float depth_tol_rel = 0.25f; ///< the default is OpenScene's fusion check |d − z| ≤ 0.25 · d
                               ///< (`visibility_threshold`, see doc/baselines.md)
  int splat_radius = 1;        ///< ZBuffer: each point writes its depth into (2r+1)² pixels
  float temperature = kDefaultTemperature; ///< τ
};

/** \brief OpenScene-style 2D fusion (Table 1 "OpenScene (2D fusion)"): for every view the
  * FeatureExtractor's feature at each visible cloud point's pixel (ImageFeatures::lookup at
  * params.scale_index, bilinear) is accumulated; features are averaged per point and
  * normalised, scored against the queries and negatives with relevancy(), and arg-maxed.
  * Visibility: the point projects inside the image, in front of the camera, and its depth z
  * satisfies |z − d(u,v)| < abs + rel · d(u,v) with d the frame's depth image (DepthImage) or a
  * z-buffer of the cloud splatted into the view (ZBuffer, for scenes without depth). Points
  * never visible get label −1 and a zero row. Memory: N × D floats for the accumulation.
  * \param[in] points world points \param[in] images posed frames (depth, and whatever the
  * extractor needs) \param[in] extractor per-image features \param[in] queries C × D
  * \param[in] negatives K × D */
BaselineResult
fusion2d (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
          const features::FeatureExtractor& extractor, const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives,
          const Fusion2DParams& params);

/** \brief The observations of one view that fusion2d() uses: the points visible in it
  * (projection inside the image, in front of the camera, depth test of Fusion2DParams) and the
  * view's features. */
struct ViewObservations
{
  std::size_t view = 0;                       ///< index of the frame in the image set
  features::ImageFeatures::ConstPtr features; ///< the extractor's features of the frame
  std::vector<std::size_t> points;            ///< indices of the visible points, ascending
  std::vector<float> u, v;                    ///< their sub-pixel positions (OpenCV pixels)
  std::vector<float> distance;                ///< camera centre to point, metres (the distance along the ray)
};

/** \brief Calls fn once per selected view (every params.view_stride-th, in order) with the
  * points visible in it, under fusion2d()'s visibility rule; fusion2dFeatures() and
  * merging::measureFidelity() are built on it. The features are extracted once per view. */
void
forEachVisibleView (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
                    const features::FeatureExtractor& extractor, const Fusion2DParams& params,
                    const std::function<void (const ViewObservations&)>& fn);

/** \brief The accumulation of fusion2d() alone: per point the sum of the features of the views
  * that see it (N × D, not normalised; fusion2d() scores its rows) and, in `views`, how many
  * views contributed. The same arithmetic as fusion2d(), so both give identical numbers. */
EmbeddingMatrix
fusion2dFeatures (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
                  const features::FeatureExtractor& extractor, const Fusion2DParams& params, std::vector<int>& views);

// ---------------------------------------------------------------------------------------
// 4. fusion2d-superpoints: the fused features voted per superpoint (no NeRF; no paper has it)
// ---------------------------------------------------------------------------------------

/** \brief Parameters of superpointVote() / fusion2dSuperpoints(). */
struct SuperpointVoteParams
{
  float temperature = kDefaultTemperature; ///< τ of the superpoint relevancy (eq. 6-7) and of eq. 8
  bool use_affinity = false;               ///< SPNeRF's affinity refinement (eq. 8-10) over the superpoints
  int affinity_count = 5;                  ///< N_a
  float affinity_weight = 1.f;             ///< w
  merging::AffinityScaling scaling = merging::AffinityScaling::Paper;
  /// The `fusion2d superpoints calibrated` row: removeSharedComponent() on the points' unit
  /// features (those with evidence) before the vote, as `spnerf calibrated` does to the field's
  bool calibrated = false;
};

/** \brief Superpoint vote of per-point features: every point with evidence (views[i] > 0)
  * contributes its feature normalised to unit length (each point counts once, however many
  * views saw it); a superpoint's embedding is the normalised mean of its points' unit
  * features. The superpoint relevancies R_sp (eq. 6-7 against the negatives) — with
  * use_affinity refined per class by merging::affinity() (eq. 8-10) over the superpoints that
  * have evidence, the superpoint embeddings standing in for f_n — give one label per
  * superpoint (arg-max), which every point of the superpoint takes.
  * Result per point: relevancy = its superpoint's (scaled) row, views = the (point, view)
  * observations of its superpoint, label −1 where the superpoint has no evidence or the
  * point has none (superpoint −1).
  * \param[in] point_features N × D (any norm; rows of points without evidence are ignored)
  * \param[in] views per point, > 0 = has evidence \param[in] superpoints per point (−1 none)
  * \param[in] queries C × D \param[in] negatives K × D */
BaselineResult
superpointVote (const EmbeddingMatrix& point_features, const std::vector<int>& views,
                const std::vector<int>& superpoints, const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives,
                const SuperpointVoteParams& params);

/** \brief fusion2dFeatures() then superpointVote(): the `fusion2d superpoints` row.
  * params.temperature is taken from vote (fusion.temperature is not used). */
BaselineResult
fusion2dSuperpoints (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& superpoints,
                     const io::PosedImageSet& images, const features::FeatureExtractor& extractor,
                     const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, const Fusion2DParams& fusion,
                     const SuperpointVoteParams& vote);

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/** \brief Arg-max per row (first maximum on ties); −1 where views[i] ≤ 0 (views may be empty:
  * every row labelled). */
std::vector<int>
argmaxLabels (const Eigen::MatrixXf& relevancy, const std::vector<int>& views);

/** \brief The depth test of render-project and fusion2d: true when |z − d| < abs + rel · d,
  * z the point's depth along the optical axis, d the surface depth at its pixel (rendered,
  * depth image or z-buffer); d ≤ 0 (an empty pixel) → false. Two-sided as in OpenScene's
  * fusion (a point in front of the recorded surface is not on it either). */
inline bool
passesDepthTest (float z, float d, float tol_abs, float tol_rel)
{
  if (!(d > 0.f))
    return false;
  return std::abs (z - d) < tol_abs + tol_rel * d;
}

} // namespace baselines
} // namespace merging
} // namespace spnerf
} // namespace pcl
