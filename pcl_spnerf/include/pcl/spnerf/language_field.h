/*
 * pcl_spnerf — LanguageField: the trained SPNeRF scene (radiance + language field), a value
 * that can be saved, loaded and queried at world points and scales without the estimator.
 */
#pragma once

#include <pcl/spnerf/field/language_network.h>
#include <pcl/spnerf/field/occupancy_grid.h>
#include <pcl/spnerf/field/radiance_field.h>
#include <pcl/spnerf/field/rays.h>
#include <pcl/spnerf/io/camera.h>
#include <pcl/spnerf/features/embedding.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief Where the language features came from (so a field is never queried with text
  * embeddings of another model, and results say whether they are simulation results). */
struct LanguageFieldInfo
{
  std::string feature_identity;       ///< FeatureExtractor::identity() of the supervision
  std::string clip_model;             ///< the CLIP model of the text embeddings to use ("simulated" for the simulator)
  int dim = 0;                        ///< embedding dimension D
  std::vector<float> crop_scales;     ///< crop sizes (fraction of the image height) seen in training
  float typical_height_over_fy = 1.f; ///< H / f_y of the training cameras: world scale = crop * H/f_y * distance
  std::int64_t steps = 0;             ///< training steps
  /// What the network's scale input meant in training (LanguageTrainerConfig::scale_convention):
  /// "spnerf" the world size of the crop in unit-cube units; "lerf" LERF's: the crop's position
  /// in the pyramid, in [0, 1], times W / f_x times the distance in LERF's scene units
  std::string scale_convention = "spnerf";
  float lerf_unit = 1.f;                 ///< metres per LERF scene unit (lerfSceneUnit)
  float typical_distance = 1.f;          ///< metres: median distance of the cameras to the cloud's centroid
  float typical_width_over_fx = 1.f;     ///< W / f_x of the training cameras
  bool per_sample_normalization = false; ///< render as trained: each sample's feature normalised first (LERF)
  int samples_per_ray = 0;               ///< render as trained: the k samples of largest weight (0 = all)
};

/** \brief The network's scale input that stands for world scale s (metres), for a field of this
  * info and transform: "spnerf" s · tf.scale; "lerf" the crop c = s / (H/f_y · d) at the typical
  * distance d, its pyramid position u (features::cropIndex / (n − 1), clamped to [0, 1]) ·
  * W/f_x · d / lerf_unit. LanguageField::scaleInput and the trainer's consistency loss use it. */
float
scaleInputFor (const LanguageFieldInfo& info, const field::UnitCubeTransform& tf, float world_scale);

/** \brief The trained scene. embed() answers F_lang(x, s) for world points x (metres) and a
  * world scale s (the side, in metres, of the image crop the embedding stands for, as in LERF);
  * density() the radiance field's σ; render() RGB, depth and optionally the language feature
  * image of any camera. save()/load() use a versioned, checksummed binary file. */
class LanguageField
{
public:
  using Ptr = std::shared_ptr<LanguageField>;
  using ConstPtr = std::shared_ptr<const LanguageField>;

  LanguageField () = default;
  LanguageField (const field::UnitCubeTransform& tf, field::RadianceField<float> radiance, field::OccupancyGrid grid,
                 field::LanguageNetwork<float> language, LanguageFieldInfo info);

  /** \brief Unit-length embeddings (one row per point) at world scale s (metres):
    * embedInput (points, scaleInput (s)). */
  features::EmbeddingMatrix embed (const std::vector<Eigen::Vector3f>& world_points, float scale) const;
  /** \brief Unit-length embeddings at the network's own scale input (LERF's readout sweeps it
    * over [0, 1.5] for a field trained with the "lerf" scale convention). */
  features::EmbeddingMatrix embedInput (const std::vector<Eigen::Vector3f>& world_points, float input) const;
  /** \brief scaleInputFor (info (), transform (), s). */
  float scaleInput (float world_scale) const { return scaleInputFor (info_, tf_, world_scale); }
  /** \brief embed() as a function for AffinityMerger::setEmbeddingFunction (merging::EmbedFunction). */
  features::EmbedFunction embedFunction () const;
  /** \brief Radiance-field density σ at world points (per metre... in unit-cube units, as trained). */
  std::vector<float> density (const std::vector<Eigen::Vector3f>& world_points) const;

  /** \brief A rendered view. */
  struct View
  {
    int width = 0, height = 0;
    std::vector<float> rgb;      ///< H W 3 in [0, 1]
    std::vector<float> depth;    ///< H W, metres along the optical axis (0 where empty)
    std::vector<float> opacity;  ///< H W
    std::vector<float> features; ///< H W D unit features (only when requested)
  };
  /** \brief Renders a camera. \param[in] crop crop fraction for the language features (LERF scale)
    * \param[in] with_features also render the language features */
  View render (const io::PinholeCamera& camera, const io::Pose& c2w, bool with_features = false,
               float crop = 0.2f) const;
  /** \brief render() with the features at one constant network scale input for every sample
    * (LERF's relevancy maps: get_max_across renders each of its scales so). */
  View renderAtInput (const io::PinholeCamera& camera, const io::Pose& c2w, float input) const;

  const field::UnitCubeTransform& transform () const { return tf_; }
  const LanguageFieldInfo& info () const { return info_; }
  const field::RadianceField<float>& radiance () const { return radiance_; }
  const field::LanguageNetwork<float>& language () const { return language_; }
  const field::OccupancyGrid& occupancy () const { return grid_; }

  /** \brief Versioned, checksummed binary file, written atomically. */
  void save (const std::string& path) const;
  /** \brief Throws InputError naming the file for another format version, a corrupt or truncated file. */
  static LanguageField load (const std::string& path);
  /** \brief load() on the bytes of a field file already in memory (`name` in errors). */
  static LanguageField fromBytes (const std::string& bytes, const std::string& name);
  /** \brief Parses the payload of a field file (what follows the checked header). */
  static LanguageField parsePayload (const std::string& payload, const std::string& name);

private:
  /** The view; the features (when input_of is set) at the network input input_of(t) of a sample
    * at unit-cube distance t, composited as trained (info_). */
  View renderImpl (const io::PinholeCamera& camera, const io::Pose& c2w,
                   const std::function<float (float)>& input_of) const;

  field::UnitCubeTransform tf_;
  field::RadianceField<float> radiance_;
  field::OccupancyGrid grid_;
  field::LanguageNetwork<float> language_;
  LanguageFieldInfo info_;
  field::MarchConfig march_;
};

} // namespace spnerf
} // namespace pcl
