#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/field/render.h>
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/language/consistency_loss.h>
#include <pcl/spnerf/language/language_loss.h>
#include <pcl/spnerf/language_field.h>

#include "../common/json_number.h"

#include <nlohmann/json.hpp>

#include <sstream>

namespace pcl
{
namespace spnerf
{
namespace
{
constexpr char kMagic[8] = {'S', 'P', 'N', 'F', 'I', 'E', 'L', 'D'};
constexpr std::uint32_t kVersion = 1;
constexpr Eigen::Index kChunk = 8192;      // points per batch of embed() / density()
constexpr Eigen::Index kRenderRays = 2048; // rays per batch of render(): each holds all its marched samples

} // namespace

LanguageField::LanguageField (const field::UnitCubeTransform& tf, field::RadianceField<float> radiance,
                              field::OccupancyGrid grid, field::LanguageNetwork<float> language, LanguageFieldInfo info)
  : tf_ (tf), radiance_ (std::move (radiance)), grid_ (std::move (grid)), language_ (std::move (language)),
    info_ (std::move (info))
{
  info_.dim = language_.outputDims ();
}

features::EmbeddingMatrix
LanguageField::embed (const std::vector<Eigen::Vector3f>& world_points, float scale) const
{
  return embedInput (world_points, scaleInput (scale));
}

float
scaleInputFor (const LanguageFieldInfo& info, const field::UnitCubeTransform& tf, float world_scale)
{
  if (info.scale_convention != "lerf")
    return world_scale * tf.scale;
  const float d = info.typical_distance;
  const float c = world_scale / std::max (info.typical_height_over_fy * d, 1e-9f);
  const float n1 = float (std::max<std::size_t> (info.crop_scales.size (), 2) - 1);
  const float u = std::min (1.f, std::max (0.f, features::cropIndex (info.crop_scales, c) / n1));
  return u * info.typical_width_over_fx * d / std::max (info.lerf_unit, 1e-9f);
}

features::EmbeddingMatrix
LanguageField::embedInput (const std::vector<Eigen::Vector3f>& world_points, float input) const
{
  const Eigen::Index N = Eigen::Index (world_points.size ());
  features::EmbeddingMatrix out (N, language_.outputDims ());
  for (Eigen::Index start = 0; start < N; start += kChunk) {
    const Eigen::Index n = std::min (kChunk, N - start);
    field::Mat3X<float> x (3, n);
    for (Eigen::Index i = 0; i < n; ++i)
      x.col (i) = tf_.toUnit (world_points[std::size_t (start + i)]);
    const field::VecX<float> s = field::VecX<float>::Constant (n, input);
    field::MatX<float> f, y;
    field::VecX<float> norms;
    language_.forward (x, s, f);
    language::normalizeColumns (f, y, norms);
    out.middleRows (start, n) = y.transpose ();
  }
  return out;
}

features::EmbedFunction
LanguageField::embedFunction () const
{
  return [this] (const std::vector<Eigen::Vector3f>& p, float s) { return embed (p, s); };
}

std::vector<float>
LanguageField::density (const std::vector<Eigen::Vector3f>& world_points) const
{
  field::Mat3X<float> x (3, Eigen::Index (world_points.size ()));
  for (std::size_t i = 0; i < world_points.size (); ++i)
    x.col (Eigen::Index (i)) = tf_.toUnit (world_points[i]);
  field::VecX<float> sigma;
  radiance_.density (x, sigma);
  return std::vector<float> (sigma.data (), sigma.data () + sigma.size ());
}

LanguageField::View
LanguageField::render (const io::PinholeCamera& cam, const io::Pose& c2w, bool with_features, float crop) const
{
  if (!with_features)
    return renderImpl (cam, c2w, {});
  if (info_.scale_convention == "lerf") {
    // LERF's training input of the crop: its pyramid position u · W/f_x · distance (LERF units).
    const float n1 = float (std::max<std::size_t> (info_.crop_scales.size (), 2) - 1);
    const float u = std::min (1.f, std::max (0.f, features::cropIndex (info_.crop_scales, crop) / n1));
    const float per_t = u * float (cam.width) / cam.fx / (tf_.scale * std::max (info_.lerf_unit, 1e-9f));
    return renderImpl (cam, c2w, [per_t] (float t) { return per_t * t; });
  }
  // Scale per unit-cube distance t: crop * H / fy * (t / tf.scale metres) * tf.scale = crop * H / fy * t.
  const float scale_per_t = crop * float (cam.height) / cam.fy;
  return renderImpl (cam, c2w, [scale_per_t] (float t) { return scale_per_t * t; });
}

LanguageField::View
LanguageField::renderAtInput (const io::PinholeCamera& cam, const io::Pose& c2w, float input) const
{
  return renderImpl (cam, c2w, [input] (float) { return input; });
}

LanguageField::View
LanguageField::renderImpl (const io::PinholeCamera& cam, const io::Pose& c2w,
                           const std::function<float (float)>& input_of) const
{
  const bool with_features = bool (input_of);
  View v;
  v.width = cam.width;
  v.height = cam.height;
  const std::size_t P = std::size_t (cam.width) * cam.height;
  const int D = language_.outputDims ();
  v.rgb.assign (P * 3, 0.f);
  v.depth.assign (P, 0.f);
  v.opacity.assign (P, 0.f);
  if (with_features)
    v.features.assign (P * D, 0.f);
  for (std::size_t start = 0; start < P; start += std::size_t (kRenderRays)) {
    const Eigen::Index n = Eigen::Index (std::min<std::size_t> (std::size_t (kRenderRays), P - start));
    Eigen::Matrix2Xf uv (2, n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const std::size_t p = start + std::size_t (k);
      uv.col (k) << float (p % std::size_t (cam.width)), float (p / std::size_t (cam.width));
    }
    field::RayBatch rays;
    field::generateRays (cam, c2w, tf_, uv, rays);
    // s: the samples before early termination (res.weights belong to them).
    field::PackedSamples s;
    field::RenderResult<float> res;
    field::renderTrainedField (radiance_, grid_, rays, march_, 1e-4f, field::VecX<float> (), res, &s);
    for (Eigen::Index k = 0; k < n; ++k) {
      const std::size_t p = start + std::size_t (k);
      for (int c = 0; c < 3; ++c)
        v.rgb[3 * p + std::size_t (c)] = res.values (c, k);
      v.opacity[p] = res.opacity[k];
      v.depth[p] = res.opacity[k] > 1e-3f ? res.depth[k] / res.opacity[k] * rays.t_to_depth[k] : 0.f;
    }
    if (with_features && s.numSamples () > 0) {
      field::VecX<float> w = res.weights;
      if (info_.samples_per_ray > 0) { // LERF: the k heaviest samples of each ray
        std::vector<int> kept;
        s = field::heaviestSamples (s, res.weights, info_.samples_per_ray, kept);
        w.resize (Eigen::Index (kept.size ()));
        for (std::size_t j = 0; j < kept.size (); ++j)
          w[Eigen::Index (j)] = res.weights[kept[j]];
      }
      field::VecX<float> sc (s.numSamples ());
      for (int i = 0; i < s.numSamples (); ++i)
        sc[i] = input_of (s.t[std::size_t (i)]);
      field::MatX<float> F, Fn;
      field::VecX<float> norms;
      if (info_.per_sample_normalization) { // LERF: Σ_i w_i F̂_i
        field::MatX<float> raw, unit;
        language_.forward (s.positions, sc, raw);
        language::normalizeColumns (raw, unit, norms);
        field::renderFeatures (s.offsets, w, unit, F);
      }
      else // Σ_i w_i F_lang(x_i, s_i), composited before the linear output layer (renderRays).
        language_.renderRays (s.positions, sc, s.offsets, w, F);
      language::normalizeColumns (F, Fn, norms);
      for (Eigen::Index k = 0; k < n; ++k)
        for (int d = 0; d < D; ++d)
          v.features[(start + std::size_t (k)) * std::size_t (D) + std::size_t (d)] = Fn (d, k);
    }
  }
  return v;
}

void
LanguageField::save (const std::string& path) const
{
  nlohmann::json meta = {{"feature_identity", info_.feature_identity},
                         {"clip_model", info_.clip_model},
                         {"dim", info_.dim},
                         {"crop_scales", info_.crop_scales},
                         {"typical_height_over_fy", info_.typical_height_over_fy},
                         {"steps", info_.steps},
                         {"scale_convention", info_.scale_convention},
                         {"lerf_unit", info_.lerf_unit},
                         {"typical_distance", info_.typical_distance},
                         {"typical_width_over_fx", info_.typical_width_over_fx},
                         {"per_sample_normalization", info_.per_sample_normalization},
                         {"samples_per_ray", info_.samples_per_ray},
                         {"transform", tf_.toJson ()},
                         {"march", march_.toJson ()}};
  BinaryWriter w;
  w.putString (meta.dump ());
  w.putStream ([this] (std::ostream& os) { // straight into the payload, as the checkpoints
    radiance_.save (os);
    grid_.save (os);
    language_.save (os);
  });
  writeChecksummedFile (path, kMagic, kVersion, w.bytes ());
}

LanguageField
LanguageField::load (const std::string& path)
{
  return parsePayload (readChecksummedFile (path, kMagic, kVersion, "pcl_spnerf field"), path);
}

LanguageField
LanguageField::fromBytes (const std::string& bytes, const std::string& name)
{
  return parsePayload (checksummedPayload (bytes, name, kMagic, kVersion, "pcl_spnerf field"), name);
}

LanguageField
LanguageField::parsePayload (const std::string& payload, const std::string& path)
{
  std::istringstream is (payload, std::ios::binary);
  const std::string m = bin::readString (is, path, payload.size ()); // the metadata (putString)
  // Placeholder parts (the smallest valid ones), replaced by what the file holds.
  LanguageField f (field::UnitCubeTransform (),
                   field::RadianceField<float> (field::RadianceFieldConfig::placeholder ()), field::OccupancyGrid (1),
                   field::LanguageNetwork<float> (field::LanguageNetworkConfig::placeholder ()), LanguageFieldInfo ());
  try {
    const auto j = nlohmann::json::parse (m);
    f.info_.feature_identity = j.at ("feature_identity").get<std::string> ();
    f.info_.clip_model = j.at ("clip_model").get<std::string> ();
    if (!::pcl::spnerf::detail::jsonToInt (j.at ("dim"), f.info_.dim))
      throw InputError (path, "corrupt field metadata: dim is not an integer");
    f.info_.crop_scales = j.at ("crop_scales").get<std::vector<float>> ();
    f.info_.typical_height_over_fy = j.at ("typical_height_over_fy").get<float> ();
    if (!::pcl::spnerf::detail::jsonToInt (j.at ("steps"), f.info_.steps))
      throw InputError (path, "corrupt field metadata: steps is not an integer");
    // Fields written before these keys were all trained as "spnerf" with every sample.
    f.info_.scale_convention = j.value ("scale_convention", std::string ("spnerf"));
    if (f.info_.scale_convention != "spnerf" && f.info_.scale_convention != "lerf")
      throw InputError (path, "corrupt field metadata: unknown scale_convention \"" + f.info_.scale_convention + "\"");
    f.info_.lerf_unit = j.value ("lerf_unit", 1.f);
    f.info_.typical_distance = j.value ("typical_distance", 1.f);
    f.info_.typical_width_over_fx = j.value ("typical_width_over_fx", 1.f);
    f.info_.per_sample_normalization = j.value ("per_sample_normalization", false);
    f.info_.samples_per_ray = j.value ("samples_per_ray", 0);
    if (!(f.info_.lerf_unit > 0.f) || !(f.info_.typical_distance > 0.f) || f.info_.samples_per_ray < 0)
      throw InputError (path,
                        "corrupt field metadata: lerf_unit and typical_distance must be > 0, samples_per_ray >= 0");
    f.tf_ = field::UnitCubeTransform::fromJson (j.at ("transform"));
    f.march_ = field::MarchConfig::fromJson (j.at ("march"));
  }
  catch (const nlohmann::json::exception& e) {
    throw InputError (path, std::string ("corrupt field metadata: ") + e.what ());
  }
  f.radiance_.load (is, path);
  f.grid_.load (is, path);
  f.language_.load (is, path);
  if (f.language_.outputDims () != f.info_.dim)
    throw InputError (path, "field metadata and language network disagree on the embedding dimension");
  return f;
}

} // namespace spnerf
} // namespace pcl
