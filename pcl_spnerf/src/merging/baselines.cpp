/*
 * pcl_spnerf — Table 1 readouts: pointwise (per-point queries of a field), render-project
 * (OpenNeRF's evaluation of LERF), fusion2d (OpenScene 2D fusion) and its superpoint vote.
 * See baselines.h / doc/baselines.md.
 */
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/baselines.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace pcl
{
namespace spnerf
{
namespace merging
{
namespace baselines
{
namespace
{
void
checkQueries (const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, int dim, const char* who)
{
  require (queries.rows () >= 1, who, "no queries");
  require (negatives.rows () >= 1, who, "no canonical negatives");
  require (queries.cols () == negatives.cols (), who, "query and negative dimensions differ");
  if (dim > 0)
    require (queries.cols () == dim, who,
             "query dimension " + std::to_string (queries.cols ()) + " differs from the features' " +
                 std::to_string (dim));
}

/** World → camera for a c2w pose: x_cam = Rᵀ (X − t). */
struct WorldToCamera
{
  Eigen::Matrix3f Rt;
  Eigen::Vector3f t;
  explicit WorldToCamera (const io::Pose& c2w)
    : Rt (c2w.topLeftCorner<3, 3> ().transpose ()), t (c2w.topRightCorner<3, 1> ())
  {}
  Eigen::Vector3f operator() (const Eigen::Vector3f& X) const { return Rt * (X - t); }
};

/** Nearest pixel of a camera-frame point; false when behind the camera or outside. */
bool
pixelOf (const io::PinholeCamera& cam, const Eigen::Vector3f& pc, int& px, int& py, float& u, float& v)
{
  if (!(pc.z () > 0.f))
    return false;
  u = cam.fx * pc.x () / pc.z () + cam.cx;
  v = cam.fy * pc.y () / pc.z () + cam.cy;
  if (!(u > -0.5f && v > -0.5f && u < float (cam.width) - 0.5f && v < float (cam.height) - 0.5f))
    return false;
  px = std::min (cam.width - 1, std::max (0, int (std::lround (u))));
  py = std::min (cam.height - 1, std::max (0, int (std::lround (v))));
  return true;
}

std::vector<std::size_t>
selectViews (std::size_t n, int stride, const char* who)
{
  require (stride >= 1, who, "view_stride must be >= 1");
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < n; i += std::size_t (stride))
    v.push_back (i);
  return v;
}

/** Mean relevancy over the views that saw each point: rows with views 0 stay zero. */
void
finishAverage (BaselineResult& r)
{
  for (Eigen::Index i = 0; i < r.relevancy.rows (); ++i)
    if (r.views[std::size_t (i)] > 0)
      r.relevancy.row (i) /= float (r.views[std::size_t (i)]);
  r.labels = argmaxLabels (r.relevancy, r.views);
}
} // namespace

std::vector<int>
argmaxLabels (const Eigen::MatrixXf& relevancy, const std::vector<int>& views)
{
  std::vector<int> labels (std::size_t (relevancy.rows ()), -1);
  for (Eigen::Index i = 0; i < relevancy.rows (); ++i) {
    if (!views.empty () && views[std::size_t (i)] <= 0)
      continue;
    if (relevancy.cols () == 0)
      continue;
    Eigen::Index arg = 0;
    relevancy.row (i).maxCoeff (&arg);
    labels[std::size_t (i)] = int (arg);
  }
  return labels;
}

// ---------------------------------------------------------------------------------------
// pointwise
// ---------------------------------------------------------------------------------------

BaselineResult
pointwise (const std::vector<Eigen::Vector3f>& points, const EmbedFunction& embed, const EmbeddingMatrix& queries,
           const EmbeddingMatrix& negatives, const PointwiseParams& params)
{
  const char* who = "baselines::pointwise";
  checkQueries (queries, negatives, 0, who);
  require (!params.scales.empty (), who, "no query scales");
  require (params.chunk >= 1, who, "chunk must be >= 1");
  require (bool (embed), who, "no embedding function");
  const Eigen::Index N = Eigen::Index (points.size ());
  const Eigen::Index C = queries.rows ();
  const int S = int (params.scales.size ());

  std::vector<Eigen::MatrixXf> R (std::size_t (S), Eigen::MatrixXf (N, C));
  std::vector<Eigen::Vector3f> batch;
  for (Eigen::Index start = 0; start < N; start += params.chunk) {
    const Eigen::Index n = std::min<Eigen::Index> (params.chunk, N - start);
    batch.assign (points.begin () + start, points.begin () + start + n);
    for (int s = 0; s < S; ++s) {
      const EmbeddingMatrix f = embed (batch, params.scales[std::size_t (s)]);
      require (f.rows () == n && f.cols () == queries.cols (), who,
               "the embedding function returned " + std::to_string (f.rows ()) + " x " + std::to_string (f.cols ()) +
                   " for " + std::to_string (n) + " points of dimension " + std::to_string (queries.cols ()));
      R[std::size_t (s)].middleRows (start, n) = merging::relevancy (f, queries, negatives, params.temperature, true);
    }
  }

  BaselineResult out;
  out.views.assign (std::size_t (N), 1);
  out.chosen_scale.assign (std::size_t (C), -1);
  out.relevancy.resize (N, C);
  if (params.scale_selection == ScaleSelection::Mean) {
    out.relevancy = R[0];
    for (int s = 1; s < S; ++s)
      out.relevancy += R[std::size_t (s)];
    out.relevancy /= float (S);
  }
  else {
    for (Eigen::Index c = 0; c < C; ++c) {
      int best = 0;
      float best_val = -std::numeric_limits<float>::infinity ();
      for (int s = 0; s < S; ++s) {
        const float mx = N > 0 ? R[std::size_t (s)].col (c).maxCoeff () : 0.f;
        if (mx > best_val) {
          best_val = mx;
          best = s;
        }
      }
      out.chosen_scale[std::size_t (c)] = best;
      out.relevancy.col (c) = R[std::size_t (best)].col (c);
    }
  }
  out.labels = argmaxLabels (out.relevancy, out.views);
  return out;
}

BaselineResult
pointwise (const std::vector<Eigen::Vector3f>& points, const LanguageField& field, const EmbeddingMatrix& queries,
           const EmbeddingMatrix& negatives, const PointwiseParams& params)
{
  checkQueries (queries, negatives, field.info ().dim, "baselines::pointwise");
  return pointwise (points, field.embedFunction (), queries, negatives, params);
}

// ---------------------------------------------------------------------------------------
// render-project
// ---------------------------------------------------------------------------------------

BaselineResult
renderProject (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& views, const RenderFunction& render,
               const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, const RenderProjectParams& params)
{
  require (bool (render), "baselines::renderProject", "no render function");
  return renderProject (
      points, views,
      [&render] (const io::PinholeCamera& cam, const io::Pose& c2w, std::size_t) { return render (cam, c2w); }, 1,
      queries, negatives, params);
}

BaselineResult
renderProject (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& views,
               const ScaledRenderFunction& render, std::size_t scales, const EmbeddingMatrix& queries,
               const EmbeddingMatrix& negatives, const RenderProjectParams& params)
{
  const char* who = "baselines::renderProject";
  checkQueries (queries, negatives, 0, who);
  require (params.resolution > 0.f && params.resolution <= 1.f, who, "resolution must be in (0, 1]");
  require (bool (render), who, "no render function");
  require (scales >= 1, who, "at least one scale is needed");
  const std::size_t N = points.size ();
  const Eigen::Index C = queries.rows ();
  const Eigen::Index D = queries.cols ();

  BaselineResult out;
  out.relevancy = Eigen::MatrixXf::Zero (Eigen::Index (N), C);
  out.views.assign (N, 0);
  std::vector<int> pixel (N);
  for (std::size_t vi : selectViews (views.size (), params.view_stride, who)) {
    const io::Frame& fr = views.frame (vi);
    io::PinholeCamera cam = fr.camera;
    if (params.resolution < 1.f)
      cam = cam.scaled (std::max (1, int (std::lround (cam.width * params.resolution))),
                        std::max (1, int (std::lround (cam.height * params.resolution))));
    const std::size_t P = std::size_t (cam.width) * std::size_t (cam.height);
    std::vector<int> rows (P, -1);
    int nu = 0;
    // Per scale: the relevancy at the pixels some point uses, and each query's peak over the
    // non-empty pixels.
    std::vector<Eigen::MatrixXf> rel_used (scales);
    Eigen::MatrixXf peak = Eigen::MatrixXf::Constant (Eigen::Index (scales), C, -1.f);
    for (std::size_t k = 0; k < scales; ++k) {
      const LanguageField::View view = render (cam, fr.c2w, k);
      require (view.width == cam.width && view.height == cam.height && view.depth.size () == P &&
                   view.features.size () == P * std::size_t (D),
               who, "the render of view " + std::to_string (vi) + " has the wrong size (or no features / depth)");
      if (k == 0) {
        // Which pixel every point lands on (−1: not kept).
        const WorldToCamera w2c (fr.c2w);
        std::vector<char> used (P, 0);
#pragma omp parallel for schedule(static)
        for (std::ptrdiff_t i = 0; i < std::ptrdiff_t (N); ++i) {
          pixel[std::size_t (i)] = -1;
          const Eigen::Vector3f pc = w2c (points[std::size_t (i)]);
          int px, py;
          float u, v;
          if (!pixelOf (cam, pc, px, py, u, v))
            continue;
          const std::size_t p = std::size_t (py) * std::size_t (cam.width) + std::size_t (px);
          if (!passesDepthTest (pc.z (), view.depth[p], params.depth_tol_abs, params.depth_tol_rel))
            continue;
          pixel[std::size_t (i)] = int (p);
        }
        for (std::size_t i = 0; i < N; ++i)
          if (pixel[i] >= 0)
            used[std::size_t (pixel[i])] = 1;
        for (std::size_t p = 0; p < P; ++p)
          if (used[p])
            rows[p] = nu++;
        if (nu == 0)
          break;
      }
      // Relevancy maps, at the pixels some point uses (the same values as the full maps) and,
      // with several scales, at every non-empty pixel for the peaks.
      EmbeddingMatrix feats (nu, D);
      for (std::size_t p = 0; p < P; ++p)
        if (rows[p] >= 0)
          feats.row (rows[p]) = Eigen::Map<const Eigen::RowVectorXf> (view.features.data () + p * std::size_t (D), D);
      rel_used[k] = merging::relevancy (feats, queries, negatives, params.temperature, true);
      if (scales > 1) {
        std::vector<std::size_t> full;
        for (std::size_t p = 0; p < P; ++p)
          if (view.depth[p] > 0.f)
            full.push_back (p);
        EmbeddingMatrix all (Eigen::Index (full.size ()), D);
        for (std::size_t q = 0; q < full.size (); ++q)
          all.row (Eigen::Index (q)) =
              Eigen::Map<const Eigen::RowVectorXf> (view.features.data () + full[q] * std::size_t (D), D);
        if (!full.empty ())
          peak.row (Eigen::Index (k)) =
              merging::relevancy (all, queries, negatives, params.temperature, true).colwise ().maxCoeff ();
      }
    }
    if (nu == 0)
      continue;
    // Per query the scale of the highest peak (the first on ties), as lerf.py's get_max_across.
    std::vector<std::size_t> best (std::size_t (C), 0);
    for (Eigen::Index c = 0; c < C; ++c)
      for (std::size_t k = 1; k < scales; ++k)
        if (peak (Eigen::Index (k), c) > peak (Eigen::Index (best[std::size_t (c)]), c))
          best[std::size_t (c)] = k;
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t (N); ++i)
      if (pixel[std::size_t (i)] >= 0) {
        const int row = rows[std::size_t (pixel[std::size_t (i)])];
        for (Eigen::Index c = 0; c < C; ++c)
          out.relevancy (i, c) += rel_used[best[std::size_t (c)]](row, c);
        ++out.views[std::size_t (i)];
      }
  }
  finishAverage (out);
  return out;
}

BaselineResult
renderProject (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& views, const LanguageField& field,
               const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, const RenderProjectParams& params)
{
  checkQueries (queries, negatives, field.info ().dim, "baselines::renderProject");
  float crop = params.crop;
  if (!(crop > 0.f)) {
    const auto& cs = field.info ().crop_scales;
    crop = cs.empty () ? 0.2f : 0.5f * (cs.front () + cs.back ());
  }
  const float min_opacity = params.min_opacity;
  const std::vector<float> inputs = params.inputs;
  const ScaledRenderFunction render = [&field, crop, min_opacity, &inputs] (const io::PinholeCamera& cam,
                                                                            const io::Pose& c2w, std::size_t k) {
    LanguageField::View v =
        inputs.empty () ? field.render (cam, c2w, true, crop) : field.renderAtInput (cam, c2w, inputs[k]);
    for (std::size_t p = 0; p < v.depth.size (); ++p)
      if (v.opacity[p] < min_opacity)
        v.depth[p] = 0.f;
    return v;
  };
  return renderProject (points, views, render, std::max<std::size_t> (inputs.size (), 1), queries, negatives, params);
}

// ---------------------------------------------------------------------------------------
// fusion2d
// ---------------------------------------------------------------------------------------

void
forEachVisibleView (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
                    const features::FeatureExtractor& extractor, const Fusion2DParams& params,
                    const std::function<void (const ViewObservations&)>& fn)
{
  const char* who = "baselines::fusion2d";
  const int D = extractor.dim ();
  require (params.splat_radius >= 0, who, "splat_radius must be >= 0");
  const std::size_t N = points.size ();
  std::vector<Eigen::Vector3f> pc (N);
  std::vector<int> pix (N);
  std::vector<float> uu (N), vv (N);
  for (std::size_t vi : selectViews (images.size (), params.view_stride, who)) {
    const io::Frame& fr = images.frame (vi);
    const io::PinholeCamera& cam = fr.camera;
    const std::size_t W = std::size_t (cam.width), P = W * std::size_t (cam.height);
    const WorldToCamera w2c (fr.c2w);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t (N); ++i) {
      const std::size_t k = std::size_t (i);
      pc[k] = w2c (points[k]);
      int px, py;
      pix[k] = pixelOf (cam, pc[k], px, py, uu[k], vv[k]) ? int (std::size_t (py) * W + std::size_t (px)) : -1;
    }

    // The surface depth per pixel: the frame's depth image, or the cloud's own z-buffer.
    bool use_depth = false;
    if (params.visibility == Visibility::DepthImage) {
      require (bool (fr.depth) || !fr.depth_path.empty (), who,
               "view " + std::to_string (vi) + " (" + fr.name + ") has no depth image");
      use_depth = true;
    }
    else if (params.visibility == Visibility::Auto)
      use_depth = bool (fr.depth) || !fr.depth_path.empty ();
    std::vector<float> surface;
    if (use_depth) {
      const io::DepthImage d = images.loadDepth (vi);
      require (d.width == cam.width && d.height == cam.height, who, "depth image size differs from the camera");
      surface.assign (d.data.begin (), d.data.end ());
    }
    else {
      surface.assign (P, std::numeric_limits<float>::infinity ());
      const int r = params.splat_radius;
      for (std::size_t k = 0; k < N; ++k) {
        if (pix[k] < 0)
          continue;
        const int px = pix[k] % cam.width, py = pix[k] / cam.width;
        for (int y = std::max (0, py - r); y <= std::min (cam.height - 1, py + r); ++y)
          for (int x = std::max (0, px - r); x <= std::min (cam.width - 1, px + r); ++x) {
            float& z = surface[std::size_t (y) * W + std::size_t (x)];
            z = std::min (z, pc[k].z ());
          }
      }
      for (float& z : surface)
        if (!std::isfinite (z))
          z = 0.f;
    }

    ViewObservations obs;
    obs.view = vi;
    for (std::size_t k = 0; k < N; ++k)
      if (pix[k] >= 0 &&
          passesDepthTest (pc[k].z (), surface[std::size_t (pix[k])], params.depth_tol_abs, params.depth_tol_rel)) {
        obs.points.push_back (k);
        obs.u.push_back (uu[k]);
        obs.v.push_back (vv[k]);
        obs.distance.push_back (pc[k].norm ());
      }
    obs.features = extractor.extract (images, vi);
    require (bool (obs.features) && obs.features->dim () == D, who,
             "the extractor returned no features / another dimension");
    fn (obs);
  }
}

EmbeddingMatrix
fusion2dFeatures (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
                  const features::FeatureExtractor& extractor, const Fusion2DParams& params, std::vector<int>& views)
{
  const int D = extractor.dim ();
  const std::size_t N = points.size ();
  EmbeddingMatrix sum = EmbeddingMatrix::Zero (Eigen::Index (N), D);
  views.assign (N, 0);
  forEachVisibleView (points, images, extractor, params, [&] (const ViewObservations& obs) {
    const features::ImageFeatures& feats = *obs.features;
    const float max_index = float (std::max<std::size_t> (feats.scales ().size (), 1) - 1);
    const float si = std::min (std::max (params.scale_index, 0.f), max_index);
#pragma omp parallel
    {
      std::vector<float> f (std::size_t (D), 0.f);
#pragma omp for schedule(static)
      for (std::ptrdiff_t j = 0; j < std::ptrdiff_t (obs.points.size ()); ++j) {
        const std::size_t k = obs.points[std::size_t (j)];
        feats.lookup (obs.u[std::size_t (j)], obs.v[std::size_t (j)], si, f.data ());
        sum.row (Eigen::Index (k)) += Eigen::Map<const Eigen::RowVectorXf> (f.data (), D);
        ++views[k];
      }
    }
  });
  return sum;
}

BaselineResult
fusion2d (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
          const features::FeatureExtractor& extractor, const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives,
          const Fusion2DParams& params)
{
  checkQueries (queries, negatives, extractor.dim (), "baselines::fusion2d");
  const std::size_t N = points.size ();
  BaselineResult out;
  const EmbeddingMatrix sum = fusion2dFeatures (points, images, extractor, params, out.views);
  // Mean feature per point, normalised (relevancy() normalises; the mean's norm does not matter).
  out.relevancy = merging::relevancy (sum, queries, negatives, params.temperature, true);
  for (std::size_t k = 0; k < N; ++k)
    if (out.views[k] == 0)
      out.relevancy.row (Eigen::Index (k)).setZero ();
  out.labels = argmaxLabels (out.relevancy, out.views);
  return out;
}

// ---------------------------------------------------------------------------------------
// fusion2d-superpoints
// ---------------------------------------------------------------------------------------

BaselineResult
superpointVote (const EmbeddingMatrix& point_features, const std::vector<int>& views,
                const std::vector<int>& superpoints, const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives,
                const SuperpointVoteParams& params)
{
  const char* who = "baselines::superpointVote";
  const std::size_t N = std::size_t (point_features.rows ());
  const int D = int (point_features.cols ());
  checkQueries (queries, negatives, D, who);
  require (views.size () == N && superpoints.size () == N, who,
           "one view count and one superpoint per point are needed");
  require (!params.use_affinity || params.affinity_count >= 1, who, "affinity_count must be >= 1");
  int nsp = 0;
  for (int s : superpoints)
    nsp = std::max (nsp, s + 1);
  EmbeddingMatrix calibrated;
  if (params.calibrated) {
    calibrated = point_features;
    for (std::size_t i = 0; i < N; ++i)
      if (views[i] <= 0)
        calibrated.row (Eigen::Index (i)).setZero ();
    merging::removeSharedComponent (calibrated);
  }
  const EmbeddingMatrix& pf = params.calibrated ? calibrated : point_features;
  // Sum of the unit point features per superpoint, and its evidence.
  EmbeddingMatrix sp_sum = EmbeddingMatrix::Zero (nsp, D);
  std::vector<int> sp_points (std::size_t (nsp), 0), sp_views (std::size_t (nsp), 0);
  for (std::size_t i = 0; i < N; ++i) {
    const int s = superpoints[i];
    if (s < 0 || views[i] <= 0)
      continue;
    const float n = pf.row (Eigen::Index (i)).norm ();
    if (!(n > 1e-12f))
      continue;
    sp_sum.row (s) += pf.row (Eigen::Index (i)) / n;
    ++sp_points[std::size_t (s)];
    sp_views[std::size_t (s)] += views[i];
  }
  // The superpoints with evidence, compacted (the affinity block ranks only those).
  std::vector<int> live;
  for (int s = 0; s < nsp; ++s)
    if (sp_points[std::size_t (s)] > 0)
      live.push_back (s);
  const int L = int (live.size ());
  EmbeddingMatrix emb (L, D);
  for (int k = 0; k < L; ++k)
    emb.row (k) = sp_sum.row (live[std::size_t (k)]);
  merging::normalizeRows (emb);
  const int C = int (queries.rows ());
  Eigen::MatrixXf rel =
      L > 0 ? merging::relevancy (emb, queries, negatives, params.temperature, true) : Eigen::MatrixXf (0, C);
  if (params.use_affinity && L > 0)
    for (int c = 0; c < C; ++c)
      rel.col (c) = merging::affinity (rel.col (c), emb, params.affinity_count, params.affinity_weight,
                                       params.temperature, params.scaling)
                        .scaled;
  std::vector<int> row_of (std::size_t (nsp), -1);
  for (int k = 0; k < L; ++k)
    row_of[std::size_t (live[std::size_t (k)])] = k;

  BaselineResult out;
  out.relevancy = Eigen::MatrixXf::Zero (Eigen::Index (N), C);
  out.views.assign (N, 0);
  for (std::size_t i = 0; i < N; ++i) {
    const int s = superpoints[i];
    const int k = s >= 0 ? row_of[std::size_t (s)] : -1;
    if (k < 0)
      continue;
    out.relevancy.row (Eigen::Index (i)) = rel.row (k);
    out.views[i] = sp_views[std::size_t (s)];
  }
  out.labels = argmaxLabels (out.relevancy, out.views);
  return out;
}

BaselineResult
fusion2dSuperpoints (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& superpoints,
                     const io::PosedImageSet& images, const features::FeatureExtractor& extractor,
                     const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives, const Fusion2DParams& fusion,
                     const SuperpointVoteParams& vote)
{
  const char* who = "baselines::fusion2dSuperpoints";
  checkQueries (queries, negatives, extractor.dim (), who);
  require (superpoints.size () == points.size (), who, "one superpoint label per point is needed");
  std::vector<int> views;
  const EmbeddingMatrix sum = fusion2dFeatures (points, images, extractor, fusion, views);
  return superpointVote (sum, views, superpoints, queries, negatives, vote);
}

} // namespace baselines
} // namespace merging
} // namespace spnerf
} // namespace pcl
