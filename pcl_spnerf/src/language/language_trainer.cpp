#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/language/language_trainer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace language
{
namespace
{
constexpr char kCkptMagic[8] = {'S', 'P', 'N', 'L', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t kCkptVersion = 2; // 2: the radiance state is inside the file

float
uniform01 (std::mt19937_64& rng)
{
  return float ((rng () >> 40) * (1.0 / 16777216.0));
}
} // namespace

const config::Table<LanguageTrainerConfig>&
LanguageTrainerConfig::table ()
{
  using S = LanguageTrainerConfig;
  const auto nonNegative = config::atLeast<std::int64_t> (0);
  static const config::Table<S> t ({
      config::section ("radiance", &S::radiance, field::RadianceFieldConfig::table (), "the radiance field"),
      config::section ("trainer", &S::trainer, field::TrainerConfig::table (), "the RGB / occupancy training"),
      config::section ("language", &S::language, field::LanguageNetworkConfig::table (), "the language field"),
      config::field ("steps", &S::steps, "total steps", nonNegative),
      config::field ("language_start", &S::language_start, "stage 2 starts (L_lang joins)", nonNegative),
      config::field ("consistency_start", &S::consistency_start, "stage 3 starts (L_c_batch and L_density join)",
                     nonNegative),
      config::field ("language_rays_per_batch", &S::language_rays_per_batch, "language rays per step"),
      config::field ("language_lr", &S::language_lr, "learning rate of the language field"),
      config::field ("language_lr_decay_steps", &S::language_lr_decay_steps,
                     "0: decays like the radiance field's; > 0: LERF's schedule", nonNegative),
      config::choice<S, LanguageLossType> (
          "language_loss", [] (S& s) -> LanguageLossType& { return s.language_loss.type; },
          {{"cosine", LanguageLossType::Cosine}, {"huber", LanguageLossType::Huber}}, "the language loss"),
      config::fieldAt<S, float> (
          "language_weight", [] (S& s) -> float& { return s.language_loss.weight; }, "lambda_lang"),
      config::fieldAt<S, float> (
          "language_huber_delta", [] (S& s) -> float& { return s.language_loss.delta; }, "Huber threshold (LERF)"),
      config::fieldAt<S, bool> (
          "language_per_sample_normalization", [] (S& s) -> bool& { return s.language_loss.per_sample_normalization; },
          "normalise each sample's feature before compositing (LERF)"),
      config::field ("language_samples_per_ray", &S::language_samples_per_ray,
                     "the k samples of largest weight per language ray (LERF 24; 0 = all)", config::atLeast<int> (0)),
      config::choice<S, LanguageTrainerConfig::ScaleConvention> (
          "scale_convention", [] (S& s) -> LanguageTrainerConfig::ScaleConvention& { return s.scale_convention; },
          {{"spnerf", LanguageTrainerConfig::ScaleConvention::Spnerf},
           {"lerf", LanguageTrainerConfig::ScaleConvention::Lerf}},
          "the network's scale input and the ray's target (LERF's or the crop's world size)"),
      config::field ("use_consistency", &S::use_consistency, "the w/o consistency ablation turns it off"),
      config::field ("consistency_weight", &S::consistency_weight, "weight of eq. 4"),
      config::field ("consistency_delta", &S::consistency_delta, "delta of eq. 3"),
      config::field ("consistency_centered", &S::consistency_centered,
                     "eq. 3 on the embeddings minus the batch mean (false: the plain form, which squeezes the field)"),
      config::field ("consistency_pairs", &S::consistency_pairs, "point pairs per step"),
      config::field ("consistency_scales", &S::consistency_scales, "S of eq. 4"),
      config::field ("density_weight", &S::density_weight, "lambda of eq. 5 (0 disables it)"),
      config::choice<S, LanguageTrainerConfig::RaySampling> (
          "ray_sampling", [] (S& s) -> LanguageTrainerConfig::RaySampling& { return s.ray_sampling; },
          {{"uniform", LanguageTrainerConfig::RaySampling::Uniform},
           {"balanced", LanguageTrainerConfig::RaySampling::Balanced}},
          "language-ray pixels: uniform (LERF) or balanced over feature clusters (not the paper's)"),
      config::fieldAt<S, int> (
          "ray_sampling_clusters", [] (S& s) -> int& { return s.balanced.clusters; },
          "balanced: k of the k-means over the views' smallest-crop features", config::atLeast<int> (1)),
      config::fieldAt<S, float> (
          "ray_sampling_power", [] (S& s) -> float& { return s.balanced.power; },
          "balanced: a cell's weight is its cluster's share^-power (0 = uniform)"),
      config::fieldAt<S, int> (
          "ray_sampling_stride", [] (S& s) -> int& { return s.balanced.stride; },
          "balanced: pixels between the clustered cells", config::atLeast<int> (1)),
      config::field ("feature_views", &S::feature_views, "language rays from this many evenly spaced views (0 = all)"),
      config::field ("seed", &S::seed, "training seed"),
  });
  return t;
}

LanguageTrainerConfig
LanguageTrainerConfig::fromJson (const nlohmann::json& j, const config::Where& where)
{
  if (!j.is_object ())
    where.fail ("expected a JSON object");
  LanguageTrainerConfig c;
  table ().read (c, j, where);
  c.validate ();
  return c;
}

LanguageTrainerConfig
LanguageTrainerConfig::fromJson (const nlohmann::json& j)
{
  return fromJson (j, config::Where{"language trainer config", ""});
}

void
LanguageTrainerConfig::validate () const
{
  const std::string ctx = "language trainer config";
  radiance.validate ();
  trainer.validate ();
  language.validate ();
  require (feature_views >= 0, ctx, "feature_views must be >= 0 (0 = every view)");
  require (balanced.power >= 0.f && std::isfinite (balanced.power), ctx, "ray_sampling_power must be >= 0");
  require (language_start <= consistency_start && consistency_start <= steps, ctx,
           "need language_start <= consistency_start <= steps");
  require (language_rays_per_batch >= 1 && consistency_pairs >= 1 && consistency_scales >= 1 && language_lr > 0 &&
               consistency_delta > 0,
           ctx, "rays, pairs, scales, learning rate and delta must be positive");
}

nlohmann::json
LanguageTrainerConfig::toJson () const
{
  return table ().write (*this);
}

std::vector<std::size_t>
featureViews (std::size_t n, int k)
{
  std::vector<std::size_t> v;
  if (k <= 0 || std::size_t (k) >= n) {
    for (std::size_t i = 0; i < n; ++i)
      v.push_back (i);
    return v;
  }
  for (int j = 0; j < k; ++j)
    v.push_back (k == 1 ? 0 : std::size_t (std::llround (double (j) * double (n - 1) / double (k - 1))));
  return v;
}

float
lerfSceneUnit (const io::PosedImageSet& images)
{
  Eigen::Vector3d mean = Eigen::Vector3d::Zero ();
  for (std::size_t i = 0; i < images.size (); ++i)
    mean += images.frame (i).c2w.topRightCorner<3, 1> ().cast<double> ();
  mean /= double (std::max<std::size_t> (images.size (), 1));
  double m = 0;
  for (std::size_t i = 0; i < images.size (); ++i)
    m = std::max (m, (images.frame (i).c2w.topRightCorner<3, 1> ().cast<double> () - mean).cwiseAbs ().maxCoeff ());
  return m > 1e-9 ? float (m) : 1.f;
}

field::UnitCubeTransform
sceneTransform (const std::vector<Eigen::Vector3f>& cloud, const io::PosedImageSet& images)
{
  Eigen::Vector3f lo = Eigen::Vector3f::Constant (std::numeric_limits<float>::infinity ());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : cloud)
    if (p.allFinite ()) {
      lo = lo.cwiseMin (p);
      hi = hi.cwiseMax (p);
    }
  for (std::size_t i = 0; i < images.size (); ++i) {
    const Eigen::Vector3f c = images.frame (i).c2w.topRightCorner<3, 1> ();
    lo = lo.cwiseMin (c);
    hi = hi.cwiseMax (c);
  }
  return field::UnitCubeTransform::fromBounds (lo, hi, 0.05f);
}

LanguageTrainer::LanguageTrainer (const io::PosedImageSet& images, const std::vector<Eigen::Vector3f>& cloud,
                                  const std::vector<int>& superpoint_labels,
                                  features::FeatureExtractor::ConstPtr extractor, const LanguageTrainerConfig& config)
  : config_ (config), images_ (images), tf_ (sceneTransform (cloud, images)), extractor_ (std::move (extractor)),
    net_ (config.language), pairs_ (superpoint_labels), rng_ (config.seed ^ 0x9E3779B97F4A7C15ull)
{
  require (!images.empty (), "language trainer", "no training images");
  require (bool (extractor_), "language trainer", "no feature extractor");
  require (superpoint_labels.size () == cloud.size (), "language trainer",
           "one superpoint label per cloud point is needed (" + std::to_string (superpoint_labels.size ()) +
               " labels, " + std::to_string (cloud.size ()) + " points)");
  require (extractor_->dim () == config.language.out_dim, "language trainer",
           "the language network outputs " + std::to_string (config.language.out_dim) +
               " dimensions but the features have " + std::to_string (extractor_->dim ()));
  field::TrainerConfig tc = config.trainer;
  tc.seed = config.seed;
  tc.density_weight = 0.f; // joins in stage 3
  rgb_.reset (new field::RadianceFieldTrainer (images, tf_, config.radiance, tc));
  rgb_->setCloud (cloud);
  cloud_unit_.resize (3, Eigen::Index (cloud.size ()));
  for (std::size_t i = 0; i < cloud.size (); ++i)
    cloud_unit_.col (Eigen::Index (i)) = tf_.toUnit (cloud[i]);

  crop_scales_ = extractor_->scales ();
  feature_frames_ = featureViews (images.size (), config.feature_views);
  features_.assign (images.size (), nullptr);
  for (std::size_t i : feature_frames_)
    features_[i] = extractor_->extract (images, i);
  if (config.ray_sampling == LanguageTrainerConfig::RaySampling::Balanced) {
    BalancedSamplingParams bp = config.balanced;
    bp.seed = config.seed;
    sampler_ = BalancedPixelSampler (images, features_, bp);
  }

  // World scales for the consistency loss and for queries: crop sizes at the typical
  // camera-to-surface distance (median over cameras of the distance to the cloud centroid).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero ();
  for (const auto& p : cloud)
    centroid += p.cast<double> ();
  if (!cloud.empty ())
    centroid /= double (cloud.size ());
  std::vector<float> dist, hf, wf;
  for (std::size_t i = 0; i < images.size (); ++i) {
    dist.push_back (float ((images.frame (i).c2w.topRightCorner<3, 1> ().cast<double> () - centroid).norm ()));
    hf.push_back (float (images.frame (i).camera.height) / images.frame (i).camera.fy);
    wf.push_back (float (images.frame (i).camera.width) / images.frame (i).camera.fx);
  }
  std::nth_element (dist.begin (), dist.begin () + dist.size () / 2, dist.end ());
  std::nth_element (hf.begin (), hf.begin () + hf.size () / 2, hf.end ());
  std::nth_element (wf.begin (), wf.begin () + wf.size () / 2, wf.end ());
  const float d_typ = std::max (dist[dist.size () / 2], 1e-3f);
  height_over_fy_ = hf[hf.size () / 2];
  width_over_fx_ = wf[wf.size () / 2];
  distance_typ_ = d_typ;
  lerf_unit_ = lerfSceneUnit (images);
  const int S = config.consistency_scales;
  for (int k = 0; k < S; ++k) {
    const float c =
        S == 1 ? 0.5f * (crop_scales_.front () + crop_scales_.back ())
               : crop_scales_.front () + (crop_scales_.back () - crop_scales_.front ()) * float (k) / float (S - 1);
    query_scales_.push_back (c * height_over_fy_ * d_typ);
  }

  opt_.reset (new field::Adam<float> ());
  auto views = net_.paramViews ();
  const std::size_t ng = config.language.grids.size ();
  field::LrSchedule sched;
  sched.type = field::LrSchedule::Type::kExponential;
  sched.rate = config.trainer.lr_decay_to;
  sched.interval = config.trainer.steps_for_decay;
  if (config.language_lr_decay_steps > 0) {
    sched.interval = config.language_lr_decay_steps;
    sched.hold_after = config.language_lr_decay_steps;
  }
  opt_->addGroup ("language.grids", std::vector<field::ParamView<float>> (views.begin (), views.begin () + ng),
                  config.language_lr, 0.0, 1e-15, sched);
  opt_->addGroup ("language.net", std::vector<field::ParamView<float>> (views.begin () + ng, views.end ()),
                  config.language_lr, config.trainer.weight_decay, 1e-15, sched);
}

int
LanguageTrainer::stage () const
{
  return step_ < config_.language_start ? 1 : step_ < config_.consistency_start ? 2 : 3;
}

LanguageTrainStats
LanguageTrainer::step ()
{
  const auto t0 = std::chrono::steady_clock::now ();
  LanguageTrainStats st;
  st.stage = stage ();
  if (st.stage == 3 && config_.density_weight > 0.f)
    rgb_->setDensityWeight (config_.density_weight);
  const field::TrainStats rs = rgb_->step ();
  st.loss_rgb = rs.loss - rs.loss_density;
  st.loss_density = rs.loss_density;
  st.psnr = rs.psnr;
  st.rays = config_.trainer.rays_per_batch;
  st.samples_rgb = rs.samples;
  st.density_points = st.stage == 3 && config_.density_weight > 0.f && cloud_unit_.cols () > 0
                          ? config_.trainer.density_points_per_batch
                          : 0;

  if (st.stage >= 2) {
    const int R = config_.language_rays_per_batch;
    const int D = net_.outputDims ();
    const float S1 = float (crop_scales_.size () - 1);
    field::RayBatch rays;
    rays.resize (R);
    field::MatX<float> targets (D, R);
    const bool lerf = config_.scale_convention == LanguageTrainerConfig::ScaleConvention::Lerf;
    std::vector<float> jitter (R), crop (R), hfy (R), lerf_per_t (R);
    std::vector<float> level (static_cast<std::size_t> (D), 0.f);
    for (int r = 0; r < R; ++r) {
      std::size_t i;
      float u, v;
      if (config_.ray_sampling == LanguageTrainerConfig::RaySampling::Balanced) {
        const BalancedPixelSampler::Pixel p = sampler_.sample (rng_);
        i = p.view;
        u = p.u;
        v = p.v;
      }
      else {
        i = feature_frames_[std::size_t (rng_ () % feature_frames_.size ())];
        u = uniform01 (rng_) * float (images_.frame (i).camera.width) - 0.5f;
        v = uniform01 (rng_) * float (images_.frame (i).camera.height) - 0.5f;
      }
      const io::PinholeCamera& cam = images_.frame (i).camera;
      const float k = uniform01 (rng_) * S1;
      jitter[r] = uniform01 (rng_);
      const int k0 = std::min (int (k), int (S1));
      const float a = k - float (k0);
      if (lerf && k0 + 1 <= int (S1)) {
        // LERF's target: the two neighbouring crops mixed linearly, not renormalised.
        features_[i]->lookup (u, v, float (k0), targets.col (r).data ());
        features_[i]->lookup (u, v, float (k0 + 1), level.data ());
        for (int d = 0; d < D; ++d)
          targets (d, r) = (1 - a) * targets (d, r) + a * level[std::size_t (d)];
      }
      else
        features_[i]->lookup (u, v, k, targets.col (r).data ());
      // LERF's input per unit-cube distance t: (k / (n-1)) W/f_x (t / tf.scale) / lerf_unit.
      lerf_per_t[r] = (S1 > 0 ? k / S1 : 0.f) * float (cam.width) / cam.fx / (tf_.scale * lerf_unit_);
      crop[r] = k0 + 1 < int (crop_scales_.size ()) ? (1 - a) * crop_scales_[k0] + a * crop_scales_[k0 + 1]
                                                    : crop_scales_[k0];
      hfy[r] = float (cam.height) / cam.fy;
      Eigen::Vector3f o, d;
      float t2d;
      field::pixelRay (cam, images_.frame (i).c2w, tf_, u, v, o, d, t2d);
      rays.origins.col (r) = o;
      rays.dirs.col (r) = d;
      rays.t_to_depth[r] = t2d;
    }
    field::VecX<float> tn, tf;
    field::intersectUnitCube (rays, config_.trainer.march.near, tn, tf);
    field::PackedSamples s;
    rgb_->occupancy ().march (rays, tn, tf, config_.trainer.march, jitter.data (), nullptr, s);
    st.samples_language_marched = s.numSamples ();
    if (s.numSamples () > 0) {
      field::VecX<float> sigma;
      rgb_->field ().density (s.positions, sigma);
      field::RenderResult<float> res;
      const field::MatX<float> zeros = field::MatX<float>::Zero (1, s.numSamples ());
      field::renderForward (s.offsets, sigma.data (), s.dt.data (), s.t.data (), zeros, field::VecX<float> (),
                            config_.trainer.transmittance_threshold, res);
      field::VecX<float> w = res.weights;
      if (config_.language_samples_per_ray > 0) { // LERF: the k heaviest samples of each ray
        std::vector<int> kept;
        s = field::heaviestSamples (s, res.weights, config_.language_samples_per_ray, kept);
        w.resize (Eigen::Index (kept.size ()));
        for (std::size_t j = 0; j < kept.size (); ++j)
          w[Eigen::Index (j)] = res.weights[kept[j]];
      }
      field::VecX<float> scales (s.numSamples ());
      for (int r = 0; r < R; ++r)
        for (int q = s.offsets[r]; q < s.offsets[r + 1]; ++q)
          scales[q] = lerf ? lerf_per_t[r] * s.t[std::size_t (q)]
                           : sampleScale (crop[r], 1, 1.f / hfy[r], s.t[std::size_t (q)]);
      st.samples_language = s.numSamples ();
      st.loss_language = languageLoss (net_, s.offsets, s.positions, scales, w, targets, config_.language_loss, true);
    }
    st.rays += R;
    if (st.stage == 3 && config_.use_consistency && pairs_.eligiblePoints () > 0) {
      std::vector<int> a, b;
      pairs_.sample (std::size_t (config_.consistency_pairs), rng_, a, b);
      field::Mat3X<float> xi (3, Eigen::Index (a.size ())), xj (3, Eigen::Index (a.size ()));
      for (std::size_t k = 0; k < a.size (); ++k) {
        xi.col (Eigen::Index (k)) = cloud_unit_.col (a[k]);
        xj.col (Eigen::Index (k)) = cloud_unit_.col (b[k]);
      }
      std::vector<float> sc;
      const LanguageFieldInfo info = fieldInfo ();
      for (float m : query_scales_)
        sc.push_back (scaleInputFor (info, tf_, m));
      st.consistency_points = std::int64_t (2 * a.size () * sc.size ());
      st.loss_consistency = consistencyLoss (net_, xi, xj, sc, config_.consistency_delta, config_.consistency_weight,
                                             true, config_.consistency_centered);
    }
    opt_->step ();
    opt_->zeroGrad ();
  }
  ++step_;
  st.step = step_;
  st.seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
  return st;
}

void
LanguageTrainer::train (const std::function<bool (const LanguageTrainStats&)>& callback, double max_seconds)
{
  const auto t0 = std::chrono::steady_clock::now ();
  while (step_ < config_.steps) {
    const LanguageTrainStats st = step ();
    if (callback && !callback (st))
      break;
    if (max_seconds > 0 &&
        std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count () > max_seconds)
      break;
  }
}

LanguageField
LanguageTrainer::result () const
{
  return LanguageField (tf_, rgb_->field (), rgb_->occupancy (), net_, fieldInfo ());
}

LanguageFieldInfo
LanguageTrainer::fieldInfo () const
{
  LanguageFieldInfo info;
  info.feature_identity = extractor_->identity ();
  info.clip_model = extractor_->identity ().rfind ("simulated", 0) == 0 ? "simulated" : extractor_->identity ();
  info.crop_scales = crop_scales_;
  info.typical_height_over_fy = height_over_fy_;
  info.steps = step_;
  info.scale_convention = config_.scale_convention == LanguageTrainerConfig::ScaleConvention::Lerf ? "lerf" : "spnerf";
  info.lerf_unit = lerf_unit_;
  info.typical_distance = distance_typ_;
  info.typical_width_over_fx = width_over_fx_;
  info.per_sample_normalization = config_.language_loss.per_sample_normalization;
  info.samples_per_ray = config_.language_samples_per_ray;
  info.dim = net_.outputDims ();
  return info;
}

void
LanguageTrainer::saveCheckpoint (const std::string& path) const
{
  std::ostringstream r;
  r << rng_;
  BinaryWriter w;
  w.put<std::int64_t> (step_);
  w.put<std::int64_t> (rgb_->stepCount ());
  w.putString (config_.toJson ().dump ());
  w.putString (r.str ());
  // The two big sections go straight into the payload (one copy of the state in memory; the
  // ostringstreams used before held it ~4 times over, +690 MiB of peak on ICL-NUIM).
  w.putSection ([this] (std::ostream& os) {
    net_.save (os);
    opt_->save (os);
  });
  w.putSection ([this] (std::ostream& os) { rgb_->saveState (os); });
  writeChecksummedFile (path, kCkptMagic, kCkptVersion, w.bytes ());
}

void
LanguageTrainer::loadCheckpoint (const std::string& path)
{
  const std::string payload = readChecksummedFile (path, kCkptMagic, kCkptVersion, "SPNeRF checkpoint");
  BinaryReader r (payload, path);
  const std::int64_t step = r.get<std::int64_t> ();
  const std::int64_t rgb_step = r.get<std::int64_t> ();
  const std::string cfg = r.getString (1 << 24);
  if (cfg != config_.toJson ().dump ())
    r.fail ("checkpoint was written with another configuration");
  const std::string rs = r.getString (1 << 16);
  const std::string blob = r.getString (std::size_t (1) << 34);
  const std::string radiance = r.getString (std::size_t (1) << 34);
  std::istringstream ris (radiance, std::ios::binary);
  rgb_->loadState (ris, path);
  if (rgb_->stepCount () != rgb_step)
    throw InputError (path, "inconsistent checkpoint: radiance trainer at step " + std::to_string (rgb_->stepCount ()) +
                                ", expected " + std::to_string (rgb_step));
  std::istringstream is (blob, std::ios::binary);
  net_.load (is, path);
  opt_->load (is, path);
  std::istringstream rr (rs);
  rr >> rng_;
  step_ = step;
}

} // namespace language
} // namespace spnerf
} // namespace pcl
