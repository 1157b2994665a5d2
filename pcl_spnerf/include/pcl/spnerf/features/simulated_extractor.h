/*
 * pcl_spnerf — SIMULATED CLIP-like features from ground-truth label images.
 *
 * Real CLIP weights cannot be obtained on the development machines, so benchmarks of the
 * pipeline use this extractor. It is never used unless asked for by name ("simulated"), and
 * results obtained with it are simulation results, not CLIP results.
 */
#pragma once

#include <pcl/spnerf/features/feature_extractor.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
/** \brief Parameters of the simulated extractor (defaults and their reasons in
  * doc/simulated_features.md). */
struct SimulatedFeatureParams
{
  int dim = 512;                  ///< D (ViT-B/16's joint space)
  std::uint64_t seed = 1;         ///< class directions, text noise, view noise
  float generic_share = 0.8f;     ///< cosine of every class image embedding with the shared generic direction
                                  ///< (→ inter-class image similarity generic_share², 0.64: CLIP image
                                  ///< embeddings of different indoor objects are similar)
  float center_weight = 2.f;      ///< crop mixture: the central half of the crop counts 1 + center_weight times
  float view_noise = 0.15f;       ///< per (view, class) perturbation of the class embedding (norm ratio)
  float pixel_noise = 0.05f;      ///< per grid-cell noise (norm ratio)
  float text_alignment = 0.30f;   ///< weight of the class image embedding in its text embedding
  float text_modality = 0.90f;    ///< weight of the shared text-modality direction (CLIP's modality gap)
  float text_noise = 0.12f;       ///< per class text noise (norm ratio) — "a chair" ≠ the mean chair crop
  std::vector<float> scales = lerfScales (); ///< crop sizes (fraction of the image height)
  float grid_stride = 8.f;        ///< pixels between stored cells
};

/** \brief Turns per-pixel labels into CLIP-like features: one embedding direction per class
  * sharing a generic component (unlabelled pixels are pure generic "stuff"), crop features
  * as a centre-weighted mixture of the classes inside the crop (so large crops bleed across
  * object boundaries), per-view and per-cell noise, and text embeddings that are noisy copies
  * of the class directions pushed into a shared text subspace; the canonical negatives
  * ("object", "things", "stuff", "texture") are text embeddings of the generic direction. */
class SimulatedFeatureExtractor : public FeatureExtractor
{
public:
  /** \param[in] num_classes classes of the label images (ids 0..num_classes-1) */
  SimulatedFeatureExtractor (int num_classes, const SimulatedFeatureParams& params = SimulatedFeatureParams ());

  std::string name () const override { return "simulated"; }
  std::string identity () const override;
  int dim () const override { return params_.dim; }
  std::vector<float> scales () const override { return params_.scales; }
  /** \brief Needs the frame's label image (PosedImageSet::loadLabels); the per-view noise
    * depends on the frame index i. Thread-safe. */
  ImageFeatures::ConstPtr extract (const PosedImageSet& images, std::size_t i) const override;
  /** \brief The frame's label image (not its colour) and the frame index. */
  std::string frameIdentity (const PosedImageSet& images, std::size_t i) const override;
  ImageFeatures::ConstPtr deserialize (BinaryReader& in) const override;

  /** \brief Text embeddings of the classes (num_classes × D, unit rows). */
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> textEmbeddings () const;
  /** \brief The K canonical negatives (K × D, unit rows). */
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> negativeEmbeddings (int k = 4) const;
  /** \brief The clean image-side class directions (num_classes × D), for tests. */
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& classDirections () const { return class_dirs_; }

  const SimulatedFeatureParams& params () const { return params_; }

private:
  Eigen::VectorXf randomUnit (std::uint64_t stream) const;
  int num_classes_;
  SimulatedFeatureParams params_;
  Eigen::VectorXf generic_, text_modality_;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> class_dirs_;
};

} // namespace spnerf
} // namespace pcl
