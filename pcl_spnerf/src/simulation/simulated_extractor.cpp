#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/config_table.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

namespace pcl
{
namespace spnerf
{

namespace simulation
{
using namespace features; // the types this module builds on

namespace
{
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr int kNoiseBasis = SimulatedMixture::kNoiseBasis; ///< rank of the per-cell noise (per-view random basis)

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

/** Uniform in [0, 1) from a hashed key. */
double
uniform01 (std::uint64_t key)
{
  return double (mix (key) >> 11) / 9007199254740992.0;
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
  bool serialize (BinaryWriter& out) const override
  {
    out.putString ("simulated");
    out.put<std::int64_t> (basis_.rows ());
    out.put<std::int64_t> (basis_.cols ());
    out.putArray (basis_.data (), std::size_t (basis_.size ()));
    return weights_.serialize (out);
  }
  static ImageFeatures::ConstPtr deserialize (BinaryReader& in)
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
  void lookup (float u, float v, float scale_index, float* out) const override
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

// ---------------------------------------------------------------------------------------
// Parameters and presets
// ---------------------------------------------------------------------------------------
SimulatedFeatureParams
SimulatedFeatureParams::fromPreset (const std::string& name, const std::string& context)
{
  SimulatedFeatureParams p; // the member defaults are "v1"
  if (name == "v1")
    return p;
  if (name == "realistic") {
    p.preset = "realistic";
    p.instance_noise = 0.15f;
    p.part_noise = 0.2f;
    p.confusion_rate = 0.1f;
    p.small_crop_generic = 1.f;
    return p;
  }
  if (name == "hard") {
    p = fromPreset ("realistic");
    p.preset = "hard";
    p.view_noise = 0.25f;
    p.pixel_noise = 0.1f;
    p.instance_noise = 0.25f;
    p.part_noise = 0.3f;
    p.confusion_rate = 0.2f;
    p.confusion_strength = 0.7f;
    p.small_crop_generic = 1.f;
    p.small_crop_scale = 0.3f;
    return p;
  }
  throw InputError (context, "unknown preset \"" + name + "\" (v1, realistic, hard)");
}

const config::Table<SimulatedFeatureParams>&
SimulatedFeatureParams::table ()
{
  using P = SimulatedFeatureParams;
  using config::field;
  static const config::Table<P> t ({
      field ("preset", &P::preset, "v1, realistic (default) or hard; applied first, every other key overrides it",
             config::oneOf ({"v1", "realistic", "hard"})),
      field ("dim", &P::dim, "feature dimension D"),
      field ("seed", &P::seed, "every random draw of the simulator (default --seed + 1)"),
      field ("generic_share", &P::generic_share, "cosine of each class image embedding with the generic direction"),
      field ("center_weight", &P::center_weight, "the central half of a crop counts 1 + this"),
      field ("view_noise", &P::view_noise, "per (view, class) random perturbation (norm ratio)"),
      field ("pixel_noise", &P::pixel_noise, "per grid cell noise (norm ratio)"),
      field ("text_alignment", &P::text_alignment, "text embeddings: alignment with the class direction"),
      field ("text_modality", &P::text_modality, "text embeddings: modality gap"),
      field ("text_noise", &P::text_noise, "text embeddings: noise"),
      field ("grid_stride", &P::grid_stride, "pixels between stored cells"),
      field ("scales", &P::scales, "crop sizes, fractions of the image height",
             config::Check<std::vector<float>> ([] (const std::vector<float>& v) {
               return v.empty () ? std::string ("must be a non-empty array of crop sizes") : std::string ();
             })),
      field ("instance_noise", &P::instance_noise, "per-class world field: std of its weight on each class direction"),
      field ("instance_length", &P::instance_length, "per-class world field: correlation length (m)"),
      field ("part_noise", &P::part_noise, "part field: std"),
      field ("part_length", &P::part_length, "part field: correlation length (m)"),
      field ("confusion_rate", &P::confusion_rate, "probability that a (class, view) is pulled towards a near class"),
      field ("confusion_strength", &P::confusion_strength, "how far a confused (class, view) is pulled"),
      field ("small_crop_generic", &P::small_crop_generic, "extra generic weight at the smallest crops"),
      field ("small_crop_scale", &P::small_crop_scale, "crop size at which the extra generic weight vanishes"),
  });
  return t;
}

SimulatedFeatureParams
SimulatedFeatureParams::fromJson (const nlohmann::json& j, std::uint64_t default_seed, const std::string& context)
{
  return fromJson (j, default_seed, config::Where{"", context});
}

SimulatedFeatureParams
SimulatedFeatureParams::fromJson (const nlohmann::json& j, std::uint64_t default_seed, const config::Where& where)
{
  if (!j.is_object ())
    where.fail ("must be a JSON object, got " + j.dump ());
  const std::string context = where.source.empty () ? where.path : where.source + ": " + where.path;
  std::string preset = "realistic";
  if (j.contains ("preset"))
    preset = config::Value<std::string>::read (j.at ("preset"), where.key ("preset"));
  SimulatedFeatureParams p = fromPreset (preset, context + ".preset");
  p.seed = default_seed;
  table ().read (p, j, where);
  p.validate (context);
  return p;
}

nlohmann::json
SimulatedFeatureParams::toJson () const
{
  return table ().write (*this);
}

bool
SimulatedFeatureParams::isV1Model () const
{
  return instance_noise == 0.f && part_noise == 0.f && confusion_rate == 0.f && small_crop_generic == 0.f;
}

void
SimulatedFeatureParams::validate (const std::string& context) const
{
  auto need = [&] (bool ok, const std::string& key, const std::string& what) {
    if (!ok)
      throw InputError (context + "." + key, what);
  };
  need (dim >= 8 && dim <= 4096, "dim", "must be in 8..4096");
  need (generic_share >= 0.f && generic_share < 1.f, "generic_share", "must be in [0, 1)");
  need (center_weight >= 0.f, "center_weight", "must be >= 0");
  need (view_noise >= 0.f, "view_noise", "must be >= 0");
  need (pixel_noise >= 0.f, "pixel_noise", "must be >= 0");
  need (text_noise >= 0.f, "text_noise", "must be >= 0");
  need (grid_stride >= 1.f && grid_stride <= 1024.f, "grid_stride", "must be in [1, 1024]");
  need (!scales.empty (), "scales", "must not be empty");
  for (float s : scales)
    need (s > 0.f && s <= 4.f, "scales", "every crop size must be in (0, 4]");
  need (instance_noise >= 0.f, "instance_noise", "must be >= 0");
  need (part_noise >= 0.f, "part_noise", "must be >= 0");
  need (instance_length > 0.f, "instance_length", "must be > 0 (metres)");
  need (part_length > 0.f, "part_length", "must be > 0 (metres)");
  need (confusion_rate >= 0.f && confusion_rate <= 1.f, "confusion_rate", "must be in [0, 1]");
  need (confusion_strength >= 0.f && confusion_strength <= 1.f, "confusion_strength", "must be in [0, 1]");
  need (small_crop_generic >= 0.f, "small_crop_generic", "must be >= 0");
  need (small_crop_scale > 0.f, "small_crop_scale", "must be > 0");
}

// ---------------------------------------------------------------------------------------
// Similarity structure
// ---------------------------------------------------------------------------------------
std::vector<std::string>
simulatedClassGroups (const std::string& class_name)
{
  static const std::map<std::string, std::vector<std::string>> groups = {
      {"furniture", {"table",   "chair",    "cabinet",   "sofa",  "desk",     "bed",     "shelf",
                     "shelves", "bookcase", "bookshelf", "bench", "stool",    "dresser", "nightstand",
                     "counter", "wardrobe", "sideboard", "couch", "armchair", "ottoman"}},
      {"soft furnishings",
       {"sofa", "couch", "rug", "carpet", "mat", "curtain", "blinds", "pillow", "cushion", "blanket", "comforter",
        "bed", "towel", "cloth", "armchair", "ottoman"}},
      {"structure",
       {"wall", "floor", "ceiling", "door", "window", "rug", "carpet", "column", "pillar", "beam", "stairs", "panel",
        "vent", "wall-plug", "switch"}},
      {"small objects", {"lamp",    "plant",     "picture", "box",          "ball",
                         "vase",    "book",      "books",   "bottle",       "cup",
                         "clock",   "pot",       "bag",     "basket",       "bowl",
                         "candle",  "tv",        "monitor", "screen",       "tablet",
                         "phone",   "camera",    "bin",     "tissue-paper", "kitchen-utensil",
                         "utensil", "sculpture", "shoe",    "toy",          "pillar-candle"}}};
  std::string n = class_name;
  for (char& ch : n)
    ch = char (std::tolower (static_cast<unsigned char> (ch)));
  std::vector<std::string> out;
  for (const auto& g : groups)
    if (std::find (g.second.begin (), g.second.end (), n) != g.second.end ())
      out.push_back (g.first);
  return out;
}

std::vector<std::vector<int>>
simulatedNearClasses (const std::vector<std::string>& class_names)
{
  const int C = int (class_names.size ());
  std::vector<std::vector<std::string>> g (static_cast<std::size_t> (C));
  for (int c = 0; c < C; ++c)
    g[std::size_t (c)] = simulatedClassGroups (class_names[std::size_t (c)]);
  std::vector<std::vector<int>> near (static_cast<std::size_t> (C));
  for (int c = 0; c < C; ++c) {
    for (int d = 0; d < C; ++d) {
      if (d == c)
        continue;
      bool shared = false;
      for (const auto& a : g[std::size_t (c)])
        shared = shared ||
                 std::find (g[std::size_t (d)].begin (), g[std::size_t (d)].end (), a) != g[std::size_t (d)].end ();
      if (shared)
        near[std::size_t (c)].push_back (d);
    }
    if (near[std::size_t (c)].empty ())
      for (int d = 0; d < C; ++d)
        if (d != c)
          near[std::size_t (c)].push_back (d);
  }
  return near;
}

// ---------------------------------------------------------------------------------------
// Smooth world fields
// ---------------------------------------------------------------------------------------
SmoothWorldField::SmoothWorldField (std::uint64_t key, float length)
{
  for (int j = 0; j < kFeatures; ++j) {
    for (int a = 0; a < 3; ++a)
      omega_ (a, j) = gauss (mix (key + std::uint64_t (3 * j + a) * 0x9E3779B97F4A7C15ull)) / length;
    phase_ (0, j) = float (6.283185307179586 * uniform01 (mix (key ^ 0xC2B2AE3D27D4EB4Full) + std::uint64_t (j)));
  }
}

float
SmoothWorldField::operator() (const Eigen::Vector3f& x) const
{
  const Eigen::Matrix<float, 1, kFeatures> arg = x.transpose () * omega_ + phase_;
  float s = 0.f;
  for (int j = 0; j < kFeatures; ++j)
    s += std::cos (arg (0, j));
  return s * std::sqrt (2.f / float (kFeatures));
}

// ---------------------------------------------------------------------------------------
// The extractor
// ---------------------------------------------------------------------------------------
SimulatedFeatureExtractor::SimulatedFeatureExtractor (int num_classes, const SimulatedFeatureParams& params)
  : num_classes_ (num_classes), params_ (params)
{
  init ();
}

SimulatedFeatureExtractor::SimulatedFeatureExtractor (const std::vector<std::string>& class_names,
                                                      const SimulatedFeatureParams& params)
  : num_classes_ (int (class_names.size ())), class_names_ (class_names), params_ (params)
{
  init ();
}

void
SimulatedFeatureExtractor::init ()
{
  const int num_classes = num_classes_;
  const SimulatedFeatureParams& params = params_;
  if (num_classes < 1)
    throw InputError ("simulated features", "need at least one class");
  params.validate ("simulated features");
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
  if (class_names_.empty ()) {
    near_.assign (std::size_t (num_classes), {});
    for (int c = 0; c < num_classes; ++c)
      for (int d = 0; d < num_classes; ++d)
        if (d != c)
          near_[std::size_t (c)].push_back (d);
  }
  else
    near_ = simulatedNearClasses (class_names_);
  if (hasFields ()) {
    const std::size_t CC = std::size_t (num_classes) * std::size_t (num_classes);
    inst_fields_.resize (CC);
    part_fields_.resize (CC);
    const std::uint64_t base = mix (params.seed * 0x100000001B3ull + 0xF1E1Dull);
    for (std::size_t k = 0; k < CC; ++k) {
      inst_fields_[k] = SmoothWorldField (mix (base + 2 * k), params.instance_length);
      part_fields_[k] = SmoothWorldField (mix (base + 2 * k + 1), params.part_length);
    }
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
  const bool v1 = params_.isV1Model ();
  s << (v1 ? "simulated-v1" : "simulated-v2 preset=" + params_.preset) << " classes=" << num_classes_
    << " dim=" << params_.dim << " seed=" << params_.seed << " generic=" << params_.generic_share
    << " center=" << params_.center_weight << " view_noise=" << params_.view_noise
    << " pixel_noise=" << params_.pixel_noise << " text=" << params_.text_alignment << "/" << params_.text_modality
    << "/" << params_.text_noise << " stride=" << params_.grid_stride << " scales=";
  for (float x : params_.scales)
    s << x << ",";
  if (!v1) {
    s << " instance=" << params_.instance_noise << "/" << params_.instance_length << " part=" << params_.part_noise
      << "/" << params_.part_length << " confusion=" << params_.confusion_rate << "/" << params_.confusion_strength
      << " small_crop_generic=" << params_.small_crop_generic << "/" << params_.small_crop_scale << " names=";
    std::string names;
    for (const auto& n : class_names_)
      names += n + ",";
    s << std::hex << fnv1a64 (names.data (), names.size ()) << std::dec;
  }
  return s.str ();
}

Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
SimulatedFeatureExtractor::textEmbeddings () const
{
  RowMatrix t (num_classes_, params_.dim);
  for (int c = 0; c < num_classes_; ++c) {
    Eigen::VectorXf v = params_.text_alignment * class_dirs_.row (c).transpose () +
                        params_.text_modality * text_modality_ +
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
SimulatedFeatureExtractor::frameIdentity (const io::PosedImageSet& images, std::size_t i) const
{
  const io::Frame& f = images.frame (i);
  const std::string labels =
      f.labels ? imageIdentity ("", f.labels->data.data (), f.labels->data.size () * sizeof (std::int32_t),
                                f.labels->width, f.labels->height, 1)
               : imageIdentity (f.label_path);
  std::string id = "view=" + std::to_string (i) + " labels=" + labels;
  if (hasFields ()) {
    // the fields are evaluated at each cell's world point: depth and pose are inputs too
    id += " depth=" + (f.depth ? imageIdentity ("", f.depth->data.data (), f.depth->data.size () * sizeof (float),
                                                f.depth->width, f.depth->height, 1)
                               : imageIdentity (f.depth_path));
    std::ostringstream pose;
    pose.precision (9);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        pose << f.c2w (r, c) << ",";
    id += " pose=" + pose.str ();
  }
  return id;
}

ImageFeatures::ConstPtr
SimulatedFeatureExtractor::deserialize (BinaryReader& in) const
{
  return SimulatedImageFeatures::deserialize (in);
}

int
SimulatedFeatureExtractor::confusion (std::size_t view, int c) const
{
  if (params_.confusion_rate <= 0.f || c < 0 || c >= num_classes_ || near_[std::size_t (c)].empty ())
    return -1;
  const std::uint64_t key =
      mix (mix (params_.seed ^ 0xC0FFEE1234567ull) + 0x9E3779B97F4A7C15ull * (std::uint64_t (view) + 1) +
           0xD1B54A32D192ED03ull * (std::uint64_t (c) + 1));
  if (!(uniform01 (key) < double (params_.confusion_rate)))
    return -1;
  const auto& near = near_[std::size_t (c)];
  const std::size_t k = std::min (near.size () - 1, std::size_t (uniform01 (key + 1) * double (near.size ())));
  return near[k];
}

float
SimulatedFeatureExtractor::field (int kind, int c, int c2, const Eigen::Vector3f& x) const
{
  if (!hasFields () || c < 0 || c >= num_classes_ || c2 < 0 || c2 >= num_classes_)
    return 0.f;
  const std::size_t k = std::size_t (c) * std::size_t (num_classes_) + std::size_t (c2);
  return kind == 0 ? inst_fields_[k](x) : part_fields_[k](x);
}

Eigen::VectorXf
SimulatedFeatureExtractor::offsets (int c, const Eigen::Vector3f& x) const
{
  Eigen::VectorXf o = Eigen::VectorXf::Zero (num_classes_);
  if (!hasFields () || c < 0 || c >= num_classes_)
    return o;
  for (int d = 0; d < num_classes_; ++d) {
    const std::size_t k = std::size_t (c) * std::size_t (num_classes_) + std::size_t (d);
    float v = 0.f;
    if (params_.instance_noise != 0.f)
      v += params_.instance_noise * inst_fields_[k](x);
    if (params_.part_noise != 0.f)
      v += params_.part_noise * part_fields_[k](x);
    o[d] = v;
  }
  return o;
}

ImageFeatures::ConstPtr
SimulatedFeatureExtractor::extract (const io::PosedImageSet& images, std::size_t i) const
{
  SimulatedMixture m = mixture (images, i);
  return std::make_shared<SimulatedImageFeatures> (std::move (m.basis), params_.scales, std::move (m.grids));
}

SimulatedMixture
SimulatedFeatureExtractor::mixture (const io::PosedImageSet& images, std::size_t i) const
{
  const io::LabelImage labels = images.loadLabels (i);
  const int W = labels.width, H = labels.height, C = num_classes_;
  const int K = C + 1; // classes + generic ("no label")
  const bool fields = hasFields ();
  io::DepthImage depth;
  if (fields) {
    if (!images.hasDepth ())
      throw InputError ("simulated features",
                        "instance_noise / part_noise need depth images (the world point of each cell); "
                        "the scene has none: set both to 0 or use preset v1");
    depth = images.loadDepth (i);
    if (depth.width != W || depth.height != H)
      throw InputError ("simulated features", "frame " + std::to_string (i) + ": depth " +
                                                  std::to_string (depth.width) + "x" + std::to_string (depth.height) +
                                                  " differs from the labels " + std::to_string (W) + "x" +
                                                  std::to_string (H));
  }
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
    const int x0 = std::clamp (int (std::floor (cx - half + 0.5f)), 0, W),
              x1 = std::clamp (int (std::floor (cx + half + 0.5f)), 0, W);
    const int y0 = std::clamp (int (std::floor (cy - half + 0.5f)), 0, H),
              y1 = std::clamp (int (std::floor (cy + half + 0.5f)), 0, H);
    for (int k = 0; k < K; ++k)
      out[k] = float (I (y1, x1, k) - I (y0, x1, k) - I (y1, x0, k) + I (y0, x0, k));
  };

  SimulatedMixture m;
  m.num_classes = C;
  m.has_offsets = fields;
  m.confused_to.assign (std::size_t (C), -1);
  // Per-view basis: class embeddings perturbed for this view (and pulled towards a near class
  // for the confused ones), generic, noise directions, then the clean class directions of
  // the offsets.
  const std::uint64_t view_key = mix (params_.seed ^ (0x5851F42D4C957F2Dull * (std::uint64_t (i) + 1)));
  const int R = K + kNoiseBasis + (fields ? C : 0);
  RowMatrix& basis = m.basis;
  basis.resize (R, params_.dim);
  for (int c = 0; c < C; ++c) {
    Eigen::VectorXf e = class_dirs_.row (c).transpose ();
    Eigen::VectorXf n = gaussVector (params_.dim, mix (view_key + 31 * std::uint64_t (c)));
    e += params_.view_noise * n.normalized ();
    e.normalize ();
    const int to = confusion (i, c);
    if (to >= 0) {
      const float s = params_.confusion_strength;
      e = ((1.f - s) * e + s * class_dirs_.row (to).transpose ()).normalized ();
      m.confused_to[std::size_t (c)] = to;
    }
    basis.row (c) = e.transpose ();
  }
  basis.row (C) = generic_.transpose ();
  for (int b = 0; b < kNoiseBasis; ++b)
    basis.row (K + b) = gaussVector (params_.dim, mix (view_key + 7777 + std::uint64_t (b))).normalized ().transpose ();
  if (fields)
    basis.bottomRows (C) = class_dirs_;

  const float st = params_.grid_stride;
  const int gw = std::max (1, int (std::ceil (W / st))), gh = std::max (1, int (std::ceil (H / st)));
  const float origin = 0.5f * st - 0.5f;

  // Per cell: the centre pixel's class and world point (from the frame's depth and pose; a
  // hole or an unlabelled centre takes the nearest pixel of the centre's class with depth
  // within half a stride), and the instance + part offsets there.
  std::vector<Eigen::VectorXf> cell_offsets;
  if (fields) {
    const io::Frame& f = images.frame (i);
    const Eigen::Matrix3f Rw = f.c2w.block<3, 3> (0, 0);
    const Eigen::Vector3f tw = f.c2w.block<3, 1> (0, 3);
    m.cell_points.assign (std::size_t (gw) * gh, Eigen::Vector3f::Zero ());
    m.cell_class.assign (std::size_t (gw) * gh, -1);
    cell_offsets.assign (std::size_t (gw) * gh, Eigen::VectorXf ());
    const int rad = std::max (0, int (std::floor (0.5f * st)));
    for (int y = 0; y < gh; ++y)
      for (int x = 0; x < gw; ++x) {
        const int px = std::clamp (int (std::lround (origin + x * st)), 0, W - 1);
        const int py = std::clamp (int (std::lround (origin + y * st)), 0, H - 1);
        const int c = labels.at (px, py);
        if (c < 0 || c >= C)
          continue;
        int bx = -1, by = -1, bd = std::numeric_limits<int>::max ();
        for (int dy = -rad; dy <= rad; ++dy)
          for (int dx = -rad; dx <= rad; ++dx) {
            const int qx = px + dx, qy = py + dy, d2 = dx * dx + dy * dy;
            if (qx < 0 || qy < 0 || qx >= W || qy >= H || d2 >= bd || labels.at (qx, qy) != c ||
                !(depth.at (qx, qy) > 0.f))
              continue;
            bx = qx;
            by = qy;
            bd = d2;
          }
        if (bx < 0)
          continue;
        const std::size_t ci = std::size_t (y) * gw + x;
        const Eigen::Vector3f xw = Rw * (f.camera.direction (float (bx), float (by)) * depth.at (bx, by)) + tw;
        m.cell_points[ci] = xw;
        m.cell_class[ci] = c;
        cell_offsets[ci] = offsets (c, xw);
      }
  }

  std::vector<GridImageFeatures::Grid>& grids = m.grids;
  for (std::size_t s = 0; s < params_.scales.size (); ++s) {
    GridImageFeatures::Grid g;
    g.width = gw;
    g.height = gh;
    g.stride = st;
    g.origin_x = g.origin_y = origin;
    g.data.assign (std::size_t (gw) * gh * R, 0.f);
    const float half = 0.5f * params_.scales[s] * float (H);
    // small crops say little: extra generic weight, linear from small_crop_generic at size 0
    // to 0 at small_crop_scale, times the crop's labelled mass
    const float extra_generic =
        params_.small_crop_generic * std::max (0.f, 1.f - params_.scales[s] / params_.small_crop_scale);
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
        if (extra_generic > 0.f) {
          const float labelled = tot - w[C];
          w[C] += extra_generic * labelled;
          tot += extra_generic * labelled;
        }
        if (tot > 0.f)
          for (int k = 0; k < K; ++k)
            w[k] /= tot;
        const std::uint64_t cell =
            mix (view_key ^ (std::uint64_t (s) << 48) ^ (std::uint64_t (y) << 24) ^ std::uint64_t (x));
        for (int b = 0; b < kNoiseBasis; ++b)
          w[K + b] = params_.pixel_noise * gauss (cell + std::uint64_t (b)) / std::sqrt (float (kNoiseBasis));
        if (fields) {
          // the offsets of the object at the crop centre, in proportion to its share of the crop
          const std::size_t ci = std::size_t (y) * gw + x;
          const int c = m.cell_class[ci];
          if (c >= 0)
            for (int d = 0; d < C; ++d)
              w[K + kNoiseBasis + d] = w[c] * cell_offsets[ci][d];
        }
      }
    grids.push_back (std::move (g));
  }
  return m;
}

} // namespace simulation
} // namespace spnerf
} // namespace pcl
