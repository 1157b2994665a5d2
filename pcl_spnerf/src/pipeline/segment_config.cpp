#include <pcl/spnerf/pipeline/segment_config.h>

#include <pcl/spnerf/common/error.h>

#include <algorithm>
#include <cmath>

namespace pcl
{
namespace spnerf
{
namespace pipeline
{
using config::field;
using config::ifSet;
using json = nlohmann::json;

const config::Table<SuperpointsConfig>&
SuperpointsConfig::table ()
{
  using S = SuperpointsConfig;
  static const config::Table<S> t ({
      field ("k_threshold", &S::k_threshold, "Felzenszwalb's k (ScanNet's kThresh): larger -> larger superpoints",
             ifSet (config::Check<float> ([] (const float& k) { return k >= 0.f ? "" : "must be >= 0"; }))),
      field ("min_segment_size", &S::min_segment_size, "segments smaller than this are merged into a neighbour",
             ifSet (config::atLeast (0))),
      field ("max_segment_size", &S::max_segment_size, "no join may make a segment larger than this (0 = no cap)",
             ifSet (config::atLeast (0))),
      field ("max_segment_fraction", &S::max_segment_fraction,
             "point clouds: the cap as a fraction of the points when max_segment_size is unset (0 = no cap)",
             ifSet (config::Check<double> (
                 [] (const double& f) { return f >= 0.0 && f <= 1.0 ? "" : "must be in [0, 1] (0 = no cap)"; }))),
  });
  return t;
}

int
SuperpointsConfig::effectiveMaxSegmentSize (std::size_t points, bool mesh) const
{
  if (max_segment_size)
    return *max_segment_size;
  const double fraction = max_segment_fraction.value_or (kDefaultMaxSegmentFraction);
  if (mesh || fraction == 0.0)
    return 0;
  return std::max (1, int (std::lround (fraction * double (points))));
}

const config::Table<MergeConfig>&
MergeConfig::table ()
{
  using S = MergeConfig;
  static const config::Table<S> t ({
      field ("samples_per_superpoint", &S::samples_per_superpoint, "N_p: farthest-point samples per superpoint",
             config::atLeast (1)),
      field ("affinity_count", &S::affinity_count, "N_a: top / bottom superpoints per class (eq. 8-9)",
             config::atLeast (1)),
      field ("affinity_weight", &S::affinity_weight, "w of eq. 10"),
      field ("affinity_scaling", &S::affinity_scaling, "paper (eq. 10 as printed) or weighted",
             config::oneOf ({"paper", "weighted"})),
      field ("temperature", &S::temperature, "tau of eqs. 6 and 8", config::positive<float> ()),
      field ("scale_selection", &S::scale_selection, "best (per query the best scale) or mean",
             config::oneOf ({"best", "mean"})),
      field ("calibrated", &S::calibrated,
             "remove the scene's shared component of the embeddings first (not the paper's; doc/baselines.md)"),
  });
  return t;
}

merging::MergeParams
MergeConfig::toParams (bool use_affinity) const
{
  merging::MergeParams p;
  p.affinity_count = affinity_count;
  p.affinity_weight = affinity_weight;
  p.temperature = temperature;
  p.scaling = affinity_scaling == "weighted" ? merging::AffinityScaling::Weighted : merging::AffinityScaling::Paper;
  p.scale_selection = scale_selection == "mean" ? merging::ScaleSelection::Mean : merging::ScaleSelection::BestPerQuery;
  p.use_affinity = use_affinity;
  p.calibrated = calibrated;
  return p;
}

const config::Table<BaselineConfig>&
BaselineConfig::table ()
{
  using S = BaselineConfig;
  static const config::Table<S> t ({
      field ("temperature", &S::temperature, "tau of the relevancy"),
      field ("scale_selection", &S::scale_selection, "pointwise: best or mean", config::oneOf ({"best", "mean"})),
      field ("view_stride", &S::view_stride, "use every k-th view (render-project: frames / 20, fusion2d: 1)",
             ifSet (config::atLeast (1))),
      field ("resolution", &S::resolution, "render-project: rendering resolution (fraction)",
             config::Check<float> ([] (const float& r) { return r > 0.f && r <= 1.f ? "" : "must be in (0, 1]"; })),
      field ("crop", &S::crop, "render-project: LERF crop scale of the rendered features"),
      field ("depth_tol_abs", &S::depth_tol_abs, "visibility: |z - depth| < abs + rel * depth"),
      field ("depth_tol_rel", &S::depth_tol_rel, "visibility: |z - depth| < abs + rel * depth"),
      field ("scale_index", &S::scale_index, "fusion2d: which crop scale of the features is fused"),
      field ("superpoint_affinity", &S::superpoint_affinity, "fusion2d-superpoints: SPNeRF's affinity refinement"),
      field ("calibrated", &S::calibrated,
             "fusion2d-superpoints: remove the scene's shared component of the point features first"),
  });
  return t;
}

const config::Table<ClipConfig>&
ClipConfig::table ()
{
  using S = ClipConfig;
  static const config::Table<S> t ({
      field ("scales", &S::scales, "LERF crop scales (dense methods: 0 = the dense map itself)"),
      field ("min_ratio", &S::min_ratio, "smallest crop, fraction of the image height"),
      field ("max_ratio", &S::max_ratio, "largest crop, fraction of the image height"),
      field ("stride_ratio", &S::stride_ratio, "crop stride / crop size"),
      field ("batch", &S::batch, "pyramid: crops per CLIP forward"),
      field ("short_side", &S::short_side, "dense: keep-ratio resize of the short side"),
      field ("long_side", &S::long_side, "dense: cap of the long side"),
      field ("window", &S::window, "dense: sliding window (0 = one pass)"),
      field ("stride", &S::stride, "dense: window stride"),
      field ("pamr", &S::pamr, "dense: PAMR refinement"),
      field ("pamr_steps", &S::pamr_steps, "PAMR iterations"),
      field ("pamr_dilations", &S::pamr_dilations, "PAMR dilations"),
      field ("gaussian_std", &S::gaussian_std, "naclip: sigma of the Gaussian attention bias"),
      field ("pamr_stride", &S::pamr_stride, "with PAMR and scales 0: stored every pamr_stride pixels"),
      field ("pamr_chunk", &S::pamr_chunk, "with PAMR: channels refined at a time"),
  });
  return t;
}

const config::Table<RendersConfig>&
RendersConfig::table ()
{
  using S = RendersConfig;
  static const config::Table<S> t ({
      field ("query", &S::query, "class of renders/relevancy.png"),
      field ("clip_top", &S::clip_top, "fraction of the scene's height cut from the top of the 3D pictures"),
  });
  return t;
}

namespace
{
/** "train": LanguageTrainerConfig's table (strict, with its sections), then its range checks;
  * the seed follows --seed unless the file sets train.seed. */
config::Field<SegmentConfig>
trainField ()
{
  config::Field<SegmentConfig> f;
  f.name = "train";
  f.doc = "LanguageTrainerConfig";
  f.read = [] (SegmentConfig& s, const json& v, const config::Where& w, std::set<std::string>* given) {
    language::LanguageTrainerConfig::table ().read (s.train, v, w, given);
    try {
      s.train.validate ();
    }
    catch (const InputError& e) { // a value out of range
      w.fail (e.what ());
    }
    if (!s.isSet ("train.seed"))
      s.train.seed = s.run_seed;
  };
  f.write = [] (const SegmentConfig& s) { return s.train.toJson (); };
  f.subkeys = [] { return language::LanguageTrainerConfig::table ().keys (); };
  return f;
}

config::Field<SegmentConfig>
simulatedField ()
{
  config::Field<SegmentConfig> f;
  f.name = "simulated";
  f.doc = "SimulatedFeatureParams";
  f.read = [] (SegmentConfig& s, const json& v, const config::Where& w, std::set<std::string>* given) {
    s.simulated = features::SimulatedFeatureParams::fromJson (v, s.run_seed + 1, w);
    if (given)
      for (const auto& kv : v.items ())
        given->insert (w.key (kv.key ()).path);
  };
  f.write = [] (const SegmentConfig& s) { return s.simulated.toJson (); };
  f.subkeys = [] { return features::SimulatedFeatureParams::table ().keys (); };
  return f;
}
} // namespace

const config::Table<SegmentConfig>&
SegmentConfig::table ()
{
  using S = SegmentConfig;
  static const config::Table<S> t ({
      config::section ("superpoints", &S::superpoints, SuperpointsConfig::table (), "SupervoxelGraphCut"),
      trainField (),
      config::section ("merge", &S::merge, MergeConfig::table (), "AffinityMerger"),
      config::section ("baseline", &S::baseline, BaselineConfig::table (), "the baselines"),
      simulatedField (),
      config::section ("clip", &S::clip, ClipConfig::table (), "the CLIP extractors"),
      config::section ("renders", &S::renders, RendersConfig::table (), "renders/"),
  });
  return t;
}

SegmentConfig
SegmentConfig::fromJson (const json& j, const std::string& source, std::uint64_t run_seed)
{
  SegmentConfig c;
  c.run_seed = run_seed;
  c.raw = j.is_null () ? json::object () : j;
  const config::Where w{source, ""};
  if (!c.raw.is_object ())
    w.fail ("expected a JSON object");
  // Defaults of the sections the JSON leaves out: the same as an empty section.
  c.train = language::LanguageTrainerConfig::fromJson (json::object ());
  c.train.seed = run_seed;
  c.simulated = features::SimulatedFeatureParams::fromJson (json::object (), run_seed + 1, w.key ("simulated"));
  table ().read (c, c.raw, w, &c.given);
  return c;
}

json
SegmentConfig::toJson () const
{
  return table ().write (*this);
}

std::vector<std::string>
SegmentConfig::keys ()
{
  return table ().keys ();
}

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
