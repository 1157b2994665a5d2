/*
 * pcl_spnerf — fidelity of a language field to its 2D features (merging/fidelity.h).
 */
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/fidelity.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace pcl
{
namespace spnerf
{
namespace merging
{
namespace
{
int
argmaxRow (const float* v, int n)
{
  int a = 0;
  for (int c = 1; c < n; ++c)
    if (v[c] > v[a])
      a = c;
  return a;
}

nlohmann::json
finiteOrNull (double v)
{
  return std::isfinite (v) ? nlohmann::json (v) : nlohmann::json ();
}
} // namespace

nlohmann::json
Fidelity::toJson () const
{
  nlohmann::json a = nlohmann::json::array ();
  for (const ScaleFidelity& s : scales) {
    nlohmann::json e = {{"scale", s.scale},
                        {"points", s.points},
                        {"mean_cos", s.mean_cos},
                        {"field_cone", s.field_cone},
                        {"target_cone", s.target_cone},
                        {"agreement", s.agreement},
                        {"loo_agreement", s.loo_agreement},
                        {"loo_observations", s.loo_observations}};
    if (std::isfinite (s.field_accuracy) || std::isfinite (s.target_accuracy)) {
      e["field_accuracy"] = finiteOrNull (s.field_accuracy);
      e["target_accuracy"] = finiteOrNull (s.target_accuracy);
    }
    if (!s.class_points.empty ()) {
      nlohmann::json fa = nlohmann::json::array (), ta = fa, fm = fa, tm = fa;
      for (std::size_t c = 0; c < s.class_points.size (); ++c) {
        fa.push_back (finiteOrNull (s.class_field_accuracy[c]));
        ta.push_back (finiteOrNull (s.class_target_accuracy[c]));
        fm.push_back (finiteOrNull (s.class_field_margin[c]));
        tm.push_back (finiteOrNull (s.class_target_margin[c]));
      }
      e["per_class"] = {{"points", s.class_points},
                        {"field_accuracy", fa},
                        {"target_accuracy", ta},
                        {"field_margin", fm},
                        {"target_margin", tm}};
    }
    a.push_back (e);
  }
  return {{"sampled", sampled}, {"scales", a}};
}

Fidelity
measureFidelity (const std::vector<Eigen::Vector3f>& points, const io::PosedImageSet& images,
                 const features::FeatureExtractor& extractor, const EmbedFunction& embed,
                 const std::vector<float>& world_scales, const EmbeddingMatrix& texts, const std::vector<int>* gt,
                 const FidelityParams& params)
{
  const char* who = "fidelity";
  const int D = extractor.dim (), C = int (texts.rows ());
  require (bool (embed), who, "no field to measure");
  require (!world_scales.empty (), who, "no scales");
  require (C >= 1 && texts.cols () == D, who,
           "the class texts must be C x " + std::to_string (D) + " (got " + std::to_string (texts.rows ()) + " x " +
               std::to_string (texts.cols ()) + ")");
  require (!gt || gt->size () == points.size (), who, "one ground-truth label per point is needed");
  for (float s : world_scales)
    require (s > 0.f && std::isfinite (s), who, "scales must be positive");

  // The subsample: a seeded Fisher-Yates prefix, in ascending order.
  std::vector<std::size_t> pick (points.size ());
  std::iota (pick.begin (), pick.end (), std::size_t (0));
  const std::size_t M = params.max_points > 0 ? std::min (params.max_points, points.size ()) : points.size ();
  if (M < points.size ()) {
    std::mt19937_64 rng (params.seed);
    for (std::size_t i = 0; i < M; ++i) {
      std::uniform_int_distribution<std::size_t> u (i, points.size () - 1);
      std::swap (pick[i], pick[u (rng)]);
    }
    pick.resize (M);
    std::sort (pick.begin (), pick.end ());
  }
  std::vector<Eigen::Vector3f> sub (M);
  for (std::size_t i = 0; i < M; ++i)
    sub[i] = points[pick[i]];

  // Unit texts: the arg-max of a feature's scores does not depend on its own norm.
  EmbeddingMatrix T = texts;
  normalizeRows (T);
  const std::size_t S = world_scales.size ();
  std::vector<EmbeddingMatrix> sum (S, EmbeddingMatrix::Zero (Eigen::Index (M), D));
  std::vector<int> views (M, 0);
  struct Observed
  {
    std::vector<std::size_t> point;
    std::vector<float> scores; ///< per observation and scale, C scores
  };
  Observed obs_all;
  const std::vector<float> crops = extractor.scales ();
  baselines::forEachVisibleView (sub, images, extractor, params.visibility, [&] (const baselines::ViewObservations& o) {
    const io::PinholeCamera& cam = images.frame (o.view).camera;
    const float fy_over_h = cam.fy / float (cam.height);
    const std::size_t n = o.points.size (), base = obs_all.point.size ();
    obs_all.point.insert (obs_all.point.end (), o.points.begin (), o.points.end ());
    obs_all.scores.resize ((base + n) * S * std::size_t (C));
#pragma omp parallel
    {
      std::vector<float> f (static_cast<std::size_t> (D), 0.f);
#pragma omp for schedule(static)
      for (std::ptrdiff_t j = 0; j < std::ptrdiff_t (n); ++j) {
        const std::size_t k = o.points[std::size_t (j)];
        const float d = std::max (o.distance[std::size_t (j)], 1e-6f);
        for (std::size_t si = 0; si < S; ++si) {
          const float idx = features::cropIndex (crops, world_scales[si] * fy_over_h / d);
          o.features->lookup (o.u[std::size_t (j)], o.v[std::size_t (j)], idx, f.data ());
          const Eigen::Map<const Eigen::RowVectorXf> fv (f.data (), D);
          sum[si].row (Eigen::Index (k)) += fv;
          Eigen::Map<Eigen::VectorXf> sc (obs_all.scores.data () + ((base + std::size_t (j)) * S + si) * C, C);
          sc = T * fv.transpose ();
        }
        ++views[k];
      }
    }
  });

  std::vector<std::size_t> seen;
  for (std::size_t i = 0; i < M; ++i)
    if (views[i] > 0)
      seen.push_back (i);
  std::vector<Eigen::Vector3f> seen_pts;
  for (std::size_t i : seen)
    seen_pts.push_back (sub[i]);

  Fidelity out;
  out.sampled = M;
  for (std::size_t si = 0; si < S; ++si) {
    ScaleFidelity r;
    r.scale = world_scales[si];
    r.points = seen.size ();
    if (seen.empty ()) {
      out.scales.push_back (r);
      continue;
    }
    EmbeddingMatrix f = embed (seen_pts, world_scales[si]);
    require (f.rows () == Eigen::Index (seen.size ()) && f.cols () == D, who,
             "the field returned " + std::to_string (f.rows ()) + " x " + std::to_string (f.cols ()) +
                 " embeddings for " + std::to_string (seen.size ()) + " points of dimension " + std::to_string (D));
    normalizeRows (f);
    EmbeddingMatrix t (Eigen::Index (seen.size ()), D);
    for (std::size_t q = 0; q < seen.size (); ++q)
      t.row (Eigen::Index (q)) = sum[si].row (Eigen::Index (seen[q]));
    normalizeRows (t);
    const Eigen::MatrixXf fs = f * T.transpose (), ts = t * T.transpose ();
    double cos_sum = 0;
    std::size_t agree = 0, gt_n = 0, f_ok = 0, t_ok = 0;
    std::vector<std::size_t> c_n (gt ? std::size_t (C) : 0, 0), c_f (c_n), c_t (c_n);
    std::vector<double> c_fm (c_n.size (), 0.0), c_tm (c_n.size (), 0.0);
    const auto margin = [C] (const Eigen::MatrixXf& scores, Eigen::Index row, int c) {
      float other = -std::numeric_limits<float>::infinity ();
      for (int k = 0; k < C; ++k)
        if (k != c)
          other = std::max (other, scores (row, k));
      return double (scores (row, c)) - double (other);
    };
    for (std::size_t q = 0; q < seen.size (); ++q) {
      cos_sum += double (f.row (Eigen::Index (q)).dot (t.row (Eigen::Index (q))));
      Eigen::Index af = 0, at = 0;
      fs.row (Eigen::Index (q)).maxCoeff (&af);
      ts.row (Eigen::Index (q)).maxCoeff (&at);
      agree += af == at;
      if (gt) {
        const int g = (*gt)[pick[seen[q]]];
        if (g >= 0 && g < C) {
          ++gt_n;
          f_ok += af == g;
          t_ok += at == g;
          ++c_n[std::size_t (g)];
          c_f[std::size_t (g)] += af == g;
          c_t[std::size_t (g)] += at == g;
          if (C > 1) {
            c_fm[std::size_t (g)] += margin (fs, Eigen::Index (q), g);
            c_tm[std::size_t (g)] += margin (ts, Eigen::Index (q), g);
          }
        }
      }
    }
    const double n = double (seen.size ());
    r.mean_cos = cos_sum / n;
    r.field_cone = double (f.colwise ().mean ().norm ());
    r.target_cone = double (t.colwise ().mean ().norm ());
    r.agreement = double (agree) / n;
    if (gt) {
      r.field_accuracy = gt_n ? double (f_ok) / double (gt_n) : std::numeric_limits<double>::quiet_NaN ();
      r.target_accuracy = gt_n ? double (t_ok) / double (gt_n) : std::numeric_limits<double>::quiet_NaN ();
      r.class_points = c_n;
      for (int c = 0; c < C; ++c) {
        const double nc = double (c_n[std::size_t (c)]);
        r.class_field_accuracy.push_back (nc > 0 ? double (c_f[std::size_t (c)]) / nc
                                                 : std::numeric_limits<double>::quiet_NaN ());
        r.class_target_accuracy.push_back (nc > 0 ? double (c_t[std::size_t (c)]) / nc
                                                  : std::numeric_limits<double>::quiet_NaN ());
        r.class_field_margin.push_back (nc > 0 && C > 1 ? c_fm[std::size_t (c)] / nc
                                                        : std::numeric_limits<double>::quiet_NaN ());
        r.class_target_margin.push_back (nc > 0 && C > 1 ? c_tm[std::size_t (c)] / nc
                                                         : std::numeric_limits<double>::quiet_NaN ());
      }
    }
    // Leave one view out: the sum's scores minus the observation's own (scores are linear).
    std::vector<Eigen::VectorXf> total (M);
    std::size_t loo_n = 0, loo_ok = 0;
    std::vector<float> rest (std::size_t (C), 0.f);
    for (std::size_t j = 0; j < obs_all.point.size (); ++j) {
      const std::size_t k = obs_all.point[j];
      if (views[k] < 2)
        continue;
      if (total[k].size () == 0)
        total[k] = T * sum[si].row (Eigen::Index (k)).transpose ();
      const float* own = obs_all.scores.data () + (j * S + si) * C;
      for (int c = 0; c < C; ++c)
        rest[std::size_t (c)] = total[k][c] - own[c];
      ++loo_n;
      loo_ok += argmaxRow (own, C) == argmaxRow (rest.data (), C);
    }
    r.loo_observations = loo_n;
    r.loo_agreement = loo_n ? double (loo_ok) / double (loo_n) : 0.0;
    out.scales.push_back (r);
  }
  return out;
}

} // namespace merging
} // namespace spnerf
} // namespace pcl
