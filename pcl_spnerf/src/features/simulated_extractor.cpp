#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/features/simulated_extractor.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace
{
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr int kNoiseBasis = 8; ///< rank of the per-cell noise (per-view random basis)

/** splitmix64: a portable deterministic stream. */
std::uint64_t
mix (std::uint64_t x)
{
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/** Standard normal from two hashed uniforms (Box-Muller), deterministic on every platform. */
float
gauss (std::uint64_t key)
{
  const double u1 = (double (mix (key) >> 11) + 0.5) / 9007199254740992.0;
  const double u2 = (double (mix (key ^ 0xA5A5A5A5DEADBEEFull) >> 11) + 0.5) / 9007199254740992.0;
  return float (std::sqrt (-2.0 * std::log (u1)) * std::cos (6.283185307179586 * u2));
}

Eigen::VectorXf
gaussVector (int d, std::uint64_t stream)
{
  Eigen::VectorXf v (d);
  for (int i = 0; i < d; ++i)
    v[i] = gauss (mix (stream) + std::uint64_t (i) * 0x632BE59BD9B4E019ull);
  return v;
}

/** Per-image features kept as mixture weights over a per-view embedding basis:
  * basis rows = C class embeddings (this view), the generic direction, kNoiseBasis noise
  * directions. A cell's feature is normalize(weights · basis). */
class SimulatedImageFeatures : public ImageFeatures
{
public:
  SimulatedImageFeatures (RowMatrix basis, std::vector<float> scales, std::vector<GridImageFeatures::Grid> weights)
    : basis_ (std::move (basis)), scales_ (std::move (scales)),
      weights_ (int (basis_.rows ()), scales_, std::move (weights))
  {}
  bool
  serialize (BinaryWriter& out) const override
  {
    out.putString ("simulated");
    out.put<std::int64_t> (basis_.rows ());
    out.put<std::int64_t> (basis_.cols ());
    out.putArray (basis_.data (), std::size_t (basis_.size ()));
    return weights_.serialize (out);
  }
  static ImageFeatures::ConstPtr
  deserialize (BinaryReader& in)
  {
    if (in.getString (64) != "simulated")
      in.fail ("not simulated features");
    const std::int64_t rows = in.get<std::int64_t> (), cols = in.get<std::int64_t> ();
    if (rows < 1 || cols < 1 || rows > (1 << 20) || cols > (1 << 20))
      in.fail ("bad basis size");
    // Check rows x cols against the bytes left before allocating the basis (up to 2^40 floats).
    if (std::uint64_t (rows) * std::uint64_t (cols) > in.remaining () / sizeof (float))
      in.fail ("basis of " + std::to_string (rows) + " x " + std::to_string (cols) + " does not fit the file");
    RowMatrix basis (rows, cols);
    in.getArrayInto (basis.data (), std::size_t (basis.size ()));
    const auto w = GridImageFeatures::deserialize (in);
    if (w->dim () != rows)
      in.fail ("weight grids do not match the basis");
    return std::make_shared<const SimulatedImageFeatures> (std::move (basis), w->scales (), w->grids ());
  }
  int dim () const override { return int (basis_.cols ()); }
  const std::vector<float>& scales () const override { return scales_; }
  void
  lookup (float u, float v, float scale_index, float* out) const override
  {
    Eigen::VectorXf w (basis_.rows ());
    weights_.lookup (u, v, scale_index, w.data ()); // normalised weights; the final normalise fixes the scale
    Eigen::Map<Eigen::VectorXf> o (out, basis_.cols ());
    o.noalias () = basis_.transpose () * w;
    const float n = o.norm ();
    if (n > 1e-12f)
      o /= n;
  }

private:
  RowMatrix basis_;
  std::vector<float> scales_;
  GridImageFeatures weights_;
};
} // namespace

SimulatedFeatureExtractor::SimulatedFeatureExtractor (int num_classes, const SimulatedFeatureParams& params)
  : num_classes_ (num_classes), params_ (params)
{
  if (num_classes < 1)
    throw InputError ("simulated features", "need at least one class");
  if (params.dim < 8 || params.scales.empty () || !(params.grid_stride >= 1.f) || !(params.generic_share >= 0.f) ||
      !(params.generic_share < 1.f))
    throw InputError ("simulated features", "invalid parameters (dim >= 8, scales, grid_stride >= 1, 0 <= generic_share < 1)");
  generic_ = randomUnit (1);
  text_modality_ = randomUnit (2);
  class_dirs_.resize (num_classes, params.dim);
  const float gs = params.generic_share, cs = std::sqrt (1.f - gs * gs);
  for (int c = 0; c < num_classes; ++c) {
    Eigen::VectorXf u = randomUnit (100 + std::uint64_t (c));
    u -= u.dot (generic_) * generic_;
    u.normalize ();
    class_dirs_.row (c) = (gs * generic_ + cs * u).transpose ();
  }
}

Eigen::VectorXf
SimulatedFeatureExtractor::randomUnit (std::uint64_t stream) const
{
  Eigen::VectorXf v = gaussVector (params_.dim, mix (params_.seed * 0x100000001B3ull + stream));
  return v / v.norm ();
}

std::string
SimulatedFeatureExtractor::identity () const
{
  std::ostringstream s;
  s << "simulated-v1 classes=" << num_classes_ << " dim=" << params_.dim << " seed=" << params_.seed
    << " generic=" << params_.generic_share << " center=" << params_.center_weight << " view_noise=" << params_.view_noise
    << " pixel_noise=" << params_.pixel_noise << " text=" << params_.text_alignment << "/" << params_.text_modality << "/"
    << params_.text_noise << " stride=" << params_.grid_stride << " scales=";
  for (float x : params_.scales)
    s << x << ",";
  return s.str ();
}

Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
SimulatedFeatureExtractor::textEmbeddings () const
{
  RowMatrix t (num_classes_, params_.dim);
  for (int c = 0; c < num_classes_; ++c) {
    Eigen::VectorXf v = params_.text_alignment * class_dirs_.row (c).transpose () + params_.text_modality * text_modality_ +
                        params_.text_noise * randomUnit (5000 + std::uint64_t (c));
    t.row (c) = v.normalized ().transpose ();
  }
  return t;
}

Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
SimulatedFeatureExtractor::negativeEmbeddings (int k) const
{
  RowMatrix t (k, params_.dim);
  for (int j = 0; j < k; ++j) {
    Eigen::VectorXf v = params_.text_alignment * generic_ + params_.text_modality * text_modality_ +
                        params_.text_noise * randomUnit (9000 + std::uint64_t (j));
    t.row (j) = v.normalized ().transpose ();
  }
  return t;
}

std::string
SimulatedFeatureExtractor::frameIdentity (const PosedImageSet& images, std::size_t i) const
{
  const Frame& f = images.frame (i);
  const std::string labels = f.labels ? imageIdentity ("", f.labels->data.data (), f.labels->data.size () * sizeof (std::int32_t),
                                                        f.labels->width, f.labels->height, 1)
                                      : imageIdentity (f.label_path);
  return "view=" + std::to_string (i) + " labels=" + labels;
}

ImageFeatures::ConstPtr
SimulatedFeatureExtractor::deserialize (BinaryReader& in) const
{
  return SimulatedImageFeatures::deserialize (in);
}

ImageFeatures::ConstPtr
SimulatedFeatureExtractor::extract (const PosedImageSet& images, std::size_t i) const
{
  const LabelImage labels = images.loadLabels (i);
  const int W = labels.width, H = labels.height, C = num_classes_;
  const int K = C + 1; // classes + generic ("no label")
  // Per-class integral images (counts), (H+1) x (W+1) x K.
  std::vector<int> integral (std::size_t (H + 1) * (W + 1) * K, 0);
  auto I = [&] (int y, int x, int k) -> int& { return integral[(std::size_t (y) * (W + 1) + x) * K + k]; };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      int l = labels.at (x, y);
      l = (l >= 0 && l < C) ? l : C;
      for (int k = 0; k < K; ++k)
        I (y + 1, x + 1, k) = I (y, x + 1, k) + I (y + 1, x, k) - I (y, x, k) + (k == l);
    }
  auto boxCounts = [&] (float cx, float cy, float half, float* out) {
    const int x0 = std::clamp (int (std::floor (cx - half + 0.5f)), 0, W), x1 = std::clamp (int (std::floor (cx + half + 0.5f)), 0, W);
    const int y0 = std::clamp (int (std::floor (cy - half + 0.5f)), 0, H), y1 = std::clamp (int (std::floor (cy + half + 0.5f)), 0, H);
    for (int k = 0; k < K; ++k)
      out[k] = float (I (y1, x1, k) - I (y0, x1, k) - I (y1, x0, k) + I (y0, x0, k));
  };

  // Per-view basis: class embeddings perturbed for this view, generic, noise directions.
  const std::uint64_t view_key = mix (params_.seed ^ (0x5851F42D4C957F2Dull * (std::uint64_t (i) + 1)));
  RowMatrix basis (K + kNoiseBasis, params_.dim);
  for (int c = 0; c < C; ++c) {
    Eigen::VectorXf e = class_dirs_.row (c).transpose ();
    Eigen::VectorXf n = gaussVector (params_.dim, mix (view_key + 31 * std::uint64_t (c)));
    e += params_.view_noise * n.normalized ();
    basis.row (c) = e.normalized ().transpose ();
  }
  basis.row (C) = generic_.transpose ();
  for (int b = 0; b < kNoiseBasis; ++b)
    basis.row (K + b) = gaussVector (params_.dim, mix (view_key + 7777 + std::uint64_t (b))).normalized ().transpose ();

  std::vector<GridImageFeatures::Grid> grids;
  const float st = params_.grid_stride;
  const int gw = std::max (1, int (std::ceil (W / st))), gh = std::max (1, int (std::ceil (H / st)));
  const int R = K + kNoiseBasis;
  for (std::size_t s = 0; s < params_.scales.size (); ++s) {
    GridImageFeatures::Grid g;
    g.width = gw;
    g.height = gh;
    g.stride = st;
    g.origin_x = g.origin_y = 0.5f * st - 0.5f;
    g.data.assign (std::size_t (gw) * gh * R, 0.f);
    const float half = 0.5f * params_.scales[s] * float (H);
    std::vector<float> outer (K), inner (K);
    for (int y = 0; y < gh; ++y)
      for (int x = 0; x < gw; ++x) {
        const float cx = g.origin_x + x * st, cy = g.origin_y + y * st;
        boxCounts (cx, cy, std::max (half, 0.5f), outer.data ());
        boxCounts (cx, cy, std::max (0.5f * half, 0.5f), inner.data ());
        float* w = &g.data[(std::size_t (y) * gw + x) * R];
        float tot = 0.f;
        for (int k = 0; k < K; ++k) {
          w[k] = outer[k] + params_.center_weight * inner[k];
          tot += w[k];
        }
        if (tot > 0.f)
          for (int k = 0; k < K; ++k)
            w[k] /= tot;
        const std::uint64_t cell = mix (view_key ^ (std::uint64_t (s) << 48) ^ (std::uint64_t (y) << 24) ^ std::uint64_t (x));
        for (int b = 0; b < kNoiseBasis; ++b)
          w[K + b] = params_.pixel_noise * gauss (cell + std::uint64_t (b)) / std::sqrt (float (kNoiseBasis));
      }
    grids.push_back (std::move (g));
  }
  return std::make_shared<SimulatedImageFeatures> (std::move (basis), params_.scales, std::move (grids));
}

} // namespace spnerf
} // namespace pcl
