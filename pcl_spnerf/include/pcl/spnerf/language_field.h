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
};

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

  /** \brief Unit-length embeddings (one row per point) at world scale s (metres). */
  features::EmbeddingMatrix embed (const std::vector<Eigen::Vector3f>& world_points, float scale) const;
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
  field::UnitCubeTransform tf_;
  field::RadianceField<float> radiance_;
  field::OccupancyGrid grid_;
  field::LanguageNetwork<float> language_;
  LanguageFieldInfo info_;
  field::MarchConfig march_;
};

} // namespace spnerf
} // namespace pcl
