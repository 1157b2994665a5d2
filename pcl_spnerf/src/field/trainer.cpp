/*
 * pcl_spnerf — radiance field training loop.
 */
#include <pcl/spnerf/field/trainer.h>
#include <pcl/spnerf/field/render.h>
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace field
{
const config::Table<TrainerConfig>&
TrainerConfig::table ()
{
  using S = TrainerConfig;
  static const config::Table<S> t ({
      config::field ("rays_per_batch", &S::rays_per_batch, "RGB rays per step"),
      config::field ("lr", &S::lr, "Adam learning rate of all groups"),
      config::field ("lr_decay_to", &S::lr_decay_to, "exponential decay: lr * lr_decay_to^(step / steps_for_decay)"),
      config::field ("steps_for_decay", &S::steps_for_decay, "see lr_decay_to"),
      config::field ("weight_decay", &S::weight_decay, "L2 on MLP weights"),
      config::field ("eps_encoding", &S::eps_encoding, "Adam epsilon of the grids"),
      config::field ("eps_network", &S::eps_network, "Adam epsilon of the MLPs"),
      config::field ("background", &S::background, "background colour of renders and evaluation"),
      config::field ("random_background", &S::random_background, "composite each training ray over a random colour"),
      config::field ("huber_rgb", &S::huber_rgb, "Huber (delta 0.1) instead of MSE on colour"),
      config::field ("depth_weight", &S::depth_weight, "> 0 with depth: + w * depth L1"),
      config::field ("density_weight", &S::density_weight, "> 0 with cloud points: + w * density loss (eq. 5)"),
      config::field ("density_points_per_batch", &S::density_points_per_batch,
                     "cloud points per step of the density loss"),
      config::choice<S, DensityLossMode> (
          "density_mode", [] (S& s) -> DensityLossMode& { return s.density_mode; },
          {{"occupancy", DensityLossMode::kOccupancy}, {"raw", DensityLossMode::kRaw}},
          "density loss on the occupancy-filtered or the raw density"),
      config::field ("occupancy_resolution", &S::occupancy_resolution, "occupancy grid cells per side"),
      config::field ("occupancy_dilation", &S::occupancy_dilation,
                     "cells around cloud points marked occupied at start"),
      config::field ("occupancy_update_every", &S::occupancy_update_every, "steps between occupancy updates"),
      config::field ("occupancy_update_fraction", &S::occupancy_update_fraction, "cells re-sampled per update"),
      config::field ("occupancy_warmup", &S::occupancy_warmup, "first occupancy update at this step"),
      config::field ("occupancy_decay", &S::occupancy_decay, "EMA decay of the cell values"),
      config::field ("occupancy_threshold", &S::occupancy_threshold, "a cell is occupied above this value"),
      config::field ("depth_guided", &S::depth_guided, "with depth: depth-guided sampling"),
      config::field ("pixel_jitter", &S::pixel_jitter, "jitter rays within the pixel"),
      config::section ("march", &S::march, MarchConfig::table (), "ray marching"),
      config::field ("transmittance_threshold", &S::transmittance_threshold, "early ray termination"),
      config::field ("occupancy_within_cloud", &S::occupancy_within_cloud,
                     "with a cloud: occupancy stays in its cells"),
      config::field ("seed", &S::seed, "sampling seed"),
      config::field ("initial_opacity", &S::initial_opacity,
                     "in (0, 1): the median training ray starts with this opacity; 0: density 1 everywhere"),
  });
  return t;
}

TrainerConfig
TrainerConfig::fromJson (const nlohmann::json& j)
{
  TrainerConfig c;
  table ().read (c, j, config::Where{"trainer config", ""});
  c.validate ();
  return c;
}

void
TrainerConfig::validate () const
{
  const std::string ctx = "trainer config";
  march.validate ();
  require (rays_per_batch >= 1 && lr > 0 && lr_decay_to > 0 && lr_decay_to <= 1 && steps_for_decay >= 1, ctx,
           "need rays_per_batch >= 1, lr > 0, lr_decay_to in (0, 1], steps_for_decay >= 1");
  require (initial_opacity >= 0.f && initial_opacity < 1.f, ctx, "initial_opacity must be in [0, 1)");
  require (occupancy_update_every >= 1 && occupancy_update_fraction > 0 && occupancy_update_fraction <= 1, ctx,
           "need occupancy_update_every >= 1 and occupancy_update_fraction in (0, 1]");
}

nlohmann::json
TrainerConfig::toJson () const
{
  return table ().write (*this);
}

struct RadianceFieldTrainer::Batch
{
  PackedSamples samples;
  RadianceFieldContext<float> ctx;
  VecX<float> sigma;
  MatX<float> rgb;
  RenderResult<float> res;
};

RadianceFieldTrainer::RadianceFieldTrainer (const io::PosedImageSet& images, const UnitCubeTransform& tf,
                                            const RadianceFieldConfig& field_config, const TrainerConfig& config)
  : config_ (config), tf_ (tf), grid_ (config.occupancy_resolution), rng_ (config.seed)
{
  require (!images.empty (), "trainer", "no training images");
  for (std::size_t i = 0; i < images.size (); ++i) {
    const io::Frame& f = images.frame (i);
    cams_.push_back (f.camera);
    poses_.push_back (f.c2w);
    const io::ImageRGB8 img = images.loadRGB (i);
    std::vector<float> v (img.data.size ());
    for (std::size_t k = 0; k < v.size (); ++k)
      v[k] = img.data[k] / 255.f;
    rgb_.push_back (std::move (v));
    if ((config_.depth_weight > 0.f || config_.depth_guided) && (f.depth || !f.depth_path.empty ()))
      depth_.push_back (images.loadDepth (i).data);
    else
      depth_.emplace_back ();
  }
  field_.reset (new RadianceField<float> (field_config));
  opt_.reset (new Adam<float> ());
  LrSchedule sched;
  sched.type = LrSchedule::Type::kExponential;
  sched.rate = config_.lr_decay_to;
  sched.interval = config_.steps_for_decay;
  const auto views = field_->paramViews ();
  opt_->addGroup ("encoding", {views[0]}, config_.lr, 0.0, config_.eps_encoding, sched);
  opt_->addGroup ("network", std::vector<ParamView<float>> (views.begin () + 1, views.end ()), config_.lr,
                  config_.weight_decay, config_.eps_network, sched);
  grid_.setAll ();
}

void
RadianceFieldTrainer::setCloud (const std::vector<Eigen::Vector3f>& world_points)
{
  cloud_unit_.resize (3, static_cast<Eigen::Index> (world_points.size ()));
  for (std::size_t i = 0; i < world_points.size (); ++i)
    cloud_unit_.col (i) = tf_.toUnit (world_points[i]);
  if (!world_points.empty ()) {
    grid_.initFromPoints (cloud_unit_, config_.occupancy_dilation);
    if (config_.occupancy_within_cloud)
      grid_.restrictToOccupied ();
  }
}

void
RadianceFieldTrainer::renderRays (const RayBatch& rays, const float* jitter, const float* depth_t, Batch& b,
                                  const VecX<float>& bg) const
{
  VecX<float> tn, tf;
  intersectUnitCube (rays, config_.march.near, tn, tf);
  grid_.march (rays, tn, tf, config_.march, jitter, depth_t, b.samples);
  field_->forward (b.samples.positions, b.samples.dirs, b.sigma, b.rgb, &b.ctx);
  renderForward (b.samples.offsets, b.sigma.data (), b.samples.dt.data (), b.samples.t.data (), b.rgb, bg,
                 config_.transmittance_threshold, b.res);
}

void
RadianceFieldTrainer::initDensity ()
{
  if (!(config_.initial_opacity > 0.f && config_.initial_opacity < 1.f))
    return;
  std::mt19937_64 rng (config_.seed ^ 0xD1B54A32D192ED03ull);
  std::uniform_int_distribution<std::size_t> pick_img (0, cams_.size () - 1);
  std::uniform_real_distribution<float> u01 (0.f, 1.f);
  const int R = 4096;
  RayBatch rays;
  rays.resize (R);
  std::vector<float> jitter (R), depth_t (R, 0.f);
  bool any = false;
  for (int r = 0; r < R; ++r) {
    const std::size_t i = pick_img (rng);
    const io::PinholeCamera& cam = cams_[i];
    const int px = std::min (cam.width - 1, int (u01 (rng) * cam.width));
    const int py = std::min (cam.height - 1, int (u01 (rng) * cam.height));
    jitter[r] = u01 (rng);
    Eigen::Vector3f o, d;
    float k;
    pixelRay (cam, poses_[i], tf_, float (px), float (py), o, d, k);
    rays.origins.col (r) = o;
    rays.dirs.col (r) = d;
    rays.t_to_depth (r) = k;
    if (config_.depth_guided && !depth_[i].empty ()) {
      depth_t[r] = depth_[i][std::size_t (py) * cam.width + px] / k;
      any = any || depth_t[r] > 0.f;
    }
  }
  VecX<float> tn, tf;
  intersectUnitCube (rays, config_.march.near, tn, tf);
  PackedSamples s;
  grid_.march (rays, tn, tf, config_.march, jitter.data (), any ? depth_t.data () : nullptr, s);
  std::vector<float> len;
  for (int r = 0; r < R; ++r) {
    float l = 0;
    for (int q = s.offsets[r]; q < s.offsets[r + 1]; ++q)
      l += s.dt[q];
    if (l > 0)
      len.push_back (l);
  }
  if (len.empty ())
    return;
  std::nth_element (len.begin (), len.begin () + len.size () / 2, len.end ());
  const float L = len[len.size () / 2];
  const float sigma0 = -std::log (1.f - config_.initial_opacity) / L;
  Mlp<float>& dn = field_->densityNet ();
  dn.params ()[dn.biasOffset (dn.numLayers () - 1)] = std::log (sigma0);
}

TrainStats
RadianceFieldTrainer::step ()
{
  if (step_ == 0)
    initDensity ();
  const int R = config_.rays_per_batch;
  RayBatch rays;
  rays.resize (R);
  MatX<float> target (3, R);
  std::vector<float> jitter (R), depth_m (R, 0.f), depth_t (R, 0.f);
  std::uniform_int_distribution<std::size_t> pick_img (0, cams_.size () - 1);
  std::uniform_real_distribution<float> u01 (0.f, 1.f);
  bool any_depth = false;
  for (int r = 0; r < R; ++r) {
    const std::size_t i = pick_img (rng_);
    const io::PinholeCamera& cam = cams_[i];
    const int px = std::min (cam.width - 1, int (u01 (rng_) * cam.width));
    const int py = std::min (cam.height - 1, int (u01 (rng_) * cam.height));
    const float ju0 = u01 (rng_) - 0.5f, jv0 = u01 (rng_) - 0.5f; // always drawn: same stream either way
    const float ju = config_.pixel_jitter ? ju0 : 0.f, jv = config_.pixel_jitter ? jv0 : 0.f;
    jitter[r] = u01 (rng_);
    Eigen::Vector3f o, d;
    float k;
    pixelRay (cam, poses_[i], tf_, px + ju, py + jv, o, d, k);
    rays.origins.col (r) = o;
    rays.dirs.col (r) = d;
    rays.t_to_depth (r) = k;
    const std::size_t pix = std::size_t (py) * cam.width + px;
    for (int c = 0; c < 3; ++c)
      target (c, r) = rgb_[i][pix * 3 + c];
    if (!depth_[i].empty ()) {
      depth_m[r] = depth_[i][pix];
      depth_t[r] = depth_m[r] / k;
      any_depth = any_depth || depth_m[r] > 0.f;
    }
  }
  // Random background: rendered over black, then composited per ray (compositeBackground).
  MatX<float> bg_r;
  if (config_.random_background) {
    bg_r.resize (3, R);
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < 3; ++c)
        bg_r (c, r) = u01 (rng_);
  }
  const VecX<float> bg =
      config_.random_background ? VecX<float> (VecX<float>::Zero (3)) : VecX<float> (config_.background);
  Batch b;
  renderRays (rays, jitter.data (), (config_.depth_guided && any_depth) ? depth_t.data () : nullptr, b, bg);

  TrainStats st;
  MatX<float> dV;
  const MatX<float> pred = config_.random_background ? compositeBackground (b.res, bg_r) : b.res.values;
  st.rgb_mse = (pred - target).squaredNorm () / double (pred.size ());
  st.loss = config_.huber_rgb ? huberLoss (pred, target, 0.1f, dV) : mseLoss (pred, target, dV);
  st.psnr = psnrFromMse (st.rgb_mse);
  VecX<float> ddepth;
  if (config_.depth_weight > 0.f && any_depth) {
    VecX<float> pm = b.res.depth.cwiseProduct (rays.t_to_depth), gm;
    const VecX<float> gt = Eigen::Map<const VecX<float>> (depth_m.data (), R);
    st.loss += config_.depth_weight * depthLoss (pm, gt, DepthLossType::kL1, gm);
    ddepth = (config_.depth_weight * gm).cwiseProduct (rays.t_to_depth);
  }
  VecX<float> dsigma, dopacity;
  MatX<float> drgb;
  if (config_.random_background)
    dopacity = compositeBackgroundOpacityGrad (dV, bg_r);
  renderBackward<float> (b.samples.offsets, b.sigma.data (), b.samples.dt.data (), b.samples.t.data (), b.rgb, bg,
                         b.res, dV, dopacity.size () ? &dopacity : nullptr, ddepth.size () ? &ddepth : nullptr, dsigma,
                         &drgb);
  if (b.samples.numSamples () > 0)
    field_->backward (b.ctx, dsigma, drgb);
  st.samples = b.samples.numSamples ();
  for (int n : b.res.n_used)
    st.samples_used += n;

  if (config_.density_weight > 0.f && cloud_unit_.cols () > 0) {
    const int B = config_.density_points_per_batch;
    Mat3X<float> pts (3, B);
    std::uniform_int_distribution<Eigen::Index> pick (0, cloud_unit_.cols () - 1);
    for (int k = 0; k < B; ++k)
      pts.col (k) = cloud_unit_.col (pick (rng_));
    RadianceFieldContext<float> dctx;
    VecX<float> s, g;
    field_->density (pts, s, &dctx);
    st.loss_density = config_.density_weight * densityLoss (s, config_.density_mode, config_.march.step, g);
    st.loss += st.loss_density;
    field_->backward (dctx, VecX<float> (g * config_.density_weight), MatX<float> ());
  }

  opt_->step ();
  opt_->zeroGrad ();
  ++step_;
  if (step_ >= config_.occupancy_warmup && step_ % config_.occupancy_update_every == 0) {
    const RadianceField<float>& f = *field_;
    grid_.update ([&f] (const Mat3X<float>& p, VecX<float>& s) { f.density (p, s); }, config_.occupancy_decay,
                  config_.occupancy_threshold, config_.march.step, rng_, config_.occupancy_update_fraction);
  }
  st.step = step_;
  st.occupancy = grid_.occupancyFraction ();
  return st;
}

void
RadianceFieldTrainer::train (std::int64_t steps, double max_seconds,
                             const std::function<bool (const TrainStats&)>& callback)
{
  const auto t0 = std::chrono::steady_clock::now ();
  while (step_ < steps) {
    const TrainStats st = step ();
    if (callback && !callback (st))
      break;
    const double el = std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ();
    if (max_seconds > 0 && el >= max_seconds)
      break;
  }
}

RenderedView
RadianceFieldTrainer::render (const io::PinholeCamera& cam, const io::Pose& c2w) const
{
  RenderedView v;
  v.width = cam.width;
  v.height = cam.height;
  const std::size_t n = std::size_t (cam.width) * cam.height;
  v.rgb.assign (n * 3, 0.f);
  v.depth.assign (n, 0.f);
  v.opacity.assign (n, 0.f);
  const std::size_t chunk = 2048; // rays per batch (each with all its marched samples)
  for (std::size_t p0 = 0; p0 < n; p0 += chunk) {
    const std::size_t m = std::min (chunk, n - p0);
    Eigen::Matrix2Xf uv (2, Eigen::Index (m));
    for (std::size_t k = 0; k < m; ++k) {
      uv (0, k) = float ((p0 + k) % cam.width);
      uv (1, k) = float ((p0 + k) / cam.width);
    }
    RayBatch rays;
    generateRays (cam, c2w, tf_, uv, rays);
    RenderResult<float> res;
    renderTrainedField (*field_, grid_, rays, config_.march, config_.transmittance_threshold,
                        VecX<float> (config_.background), res);
    for (std::size_t k = 0; k < m; ++k) {
      for (int c = 0; c < 3; ++c)
        v.rgb[(p0 + k) * 3 + c] = res.values (c, k);
      v.depth[p0 + k] = res.depth (k) * rays.t_to_depth (k);
      v.opacity[p0 + k] = res.opacity (k);
    }
  }
  return v;
}

double
RadianceFieldTrainer::evaluatePsnr (
    const io::PosedImageSet& set, std::vector<double>* per_view,
    const std::function<void (std::size_t, const io::ImageRGB8&, const RenderedView&)>& on_view) const
{
  double sum = 0;
  if (per_view)
    per_view->clear ();
  for (std::size_t i = 0; i < set.size (); ++i) {
    const io::ImageRGB8 img = set.loadRGB (i);
    const RenderedView v = render (set.frame (i).camera, set.frame (i).c2w);
    double se = 0;
    for (std::size_t k = 0; k < img.data.size (); ++k) {
      const double d = double (std::min (1.f, std::max (0.f, v.rgb[k]))) - img.data[k] / 255.0;
      se += d * d;
    }
    const double p = psnrFromMse (se / double (img.data.size ()));
    sum += p;
    if (per_view)
      per_view->push_back (p);
    if (on_view)
      on_view (i, img, v);
  }
  return set.empty () ? 0.0 : sum / double (set.size ());
}

namespace
{
constexpr std::uint32_t kCkptMagic = 0x4b435053; // "SPCK"
constexpr std::uint32_t kCkptVersion = 1;
} // namespace

void
RadianceFieldTrainer::saveCheckpoint (const std::string& path) const
{
  writeFileAtomic (path, [this] (std::ostream& os) { saveState (os); });
}

void
RadianceFieldTrainer::saveState (std::ostream& os) const
{
  bin::writeU32 (os, kCkptMagic);
  bin::writeU32 (os, kCkptVersion);
  bin::writeU64 (os, static_cast<std::uint64_t> (step_));
  std::ostringstream rs;
  rs << rng_;
  bin::writeString (os, rs.str ());
  bin::writeString (os, config_.toJson ().dump ());
  field_->save (os);
  opt_->save (os);
  grid_.save (os);
}

void
RadianceFieldTrainer::loadCheckpoint (const std::string& path)
{
  std::ifstream is (path, std::ios::binary);
  require (static_cast<bool> (is), path, "cannot open checkpoint");
  loadState (is, path);
}

void
RadianceFieldTrainer::loadState (std::istream& is, const std::string& path)
{
  require (bin::readU32 (is, path) == kCkptMagic, path, "not a training checkpoint (bad magic)");
  require (bin::readU32 (is, path) == kCkptVersion, path, "unsupported checkpoint version");
  const std::int64_t step = static_cast<std::int64_t> (bin::readU64 (is, path));
  std::istringstream rs (bin::readString (is, path, 1 << 16));
  std::mt19937_64 rng;
  rs >> rng;
  require (!rs.fail (), path, "corrupt RNG state");
  bin::readString (is, path, 1 << 20); // trainer config (informational)
  RadianceField<float> tmp;
  tmp.load (is, path);
  // Copy into the existing arrays: the optimizer holds pointers to them.
  require (tmp.encoding ().numParams () == field_->encoding ().numParams () &&
               tmp.densityNet ().numParams () == field_->densityNet ().numParams () &&
               tmp.colorNet ().numParams () == field_->colorNet ().numParams (),
           path, "checkpoint architecture differs from the trainer's");
  std::copy (tmp.encoding ().params ().begin (), tmp.encoding ().params ().end (),
             field_->encoding ().params ().begin ());
  std::copy (tmp.densityNet ().params ().begin (), tmp.densityNet ().params ().end (),
             field_->densityNet ().params ().begin ());
  std::copy (tmp.colorNet ().params ().begin (), tmp.colorNet ().params ().end (),
             field_->colorNet ().params ().begin ());
  opt_->load (is, path);
  grid_.load (is, path);
  rng_ = rng;
  step_ = step;
}

} // namespace field
} // namespace spnerf
} // namespace pcl
