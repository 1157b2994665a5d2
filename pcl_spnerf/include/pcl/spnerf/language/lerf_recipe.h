/*
 * pcl_spnerf — LERF's recipe (Kerr et al. 2023, github.com/kerrj/lerf): the training and the
 * readout that the `lerf-*` rows of Tables 1-2 use (doc/baselines.md).
 */
#pragma once

#include <pcl/spnerf/language/language_trainer.h>

#include <functional>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace language
{
/** \brief LERF's constants, read from kerrj/lerf (lerf/lerf.py LERFModelConfig, lerf_field.py). */
struct LerfConstants
{
  static constexpr int kNumScales = 30;       ///< n_scales: the readout's scale search
  static constexpr float kMaxScale = 1.5f;    ///< max_scale: the search covers [0, max_scale]
  static constexpr int kSamplesPerRay = 24;   ///< num_lerf_samples: the heaviest samples of a ray
  static constexpr float kLossWeight = 0.1f;  ///< clip_loss_weight
  static constexpr float kHuberDelta = 1.25f; ///< huber_loss(delta=1.25)
  static constexpr int kGridLevels = 12;      ///< hashgrid_layers (12, 12)
  static constexpr int kGridFeatures = 8;     ///< n_features_per_level
  static constexpr int kGridLog2Size = 19;    ///< hashgrid_sizes (19, 19)
  static constexpr int kMlpNeurons = 256;     ///< clip_net n_neurons
  static constexpr int kMlpHiddenLayers = 4;  ///< clip_net n_hidden_layers
};

/** \brief Turns a training configuration into LERF's: the radiance and language fields from
  * step 0 with the language loss alone (no consistency, no density loss: forced), and, unless
  * `is_set` says the user gave the key (a "train..." path of doc/parameters.md), LERF's Huber
  * loss (δ 1.25, weight 0.1), its language-lr schedule (the decay x0.1 over 4000 of 30000
  * steps, then held), per-sample normalisation before compositing, the 24 heaviest samples per
  * ray, LERF's scale input and target (scale_convention "lerf") and LERF's language field: two
  * hash grids of 12 levels x 8 features x 2^19 (resolutions 16-128 and 128-512) and a 256-wide
  * MLP with 4 hidden layers. */
void
applyLerfRecipe (LanguageTrainerConfig& c, const std::function<bool (const std::string&)>& is_set);

/** \brief LERF's readout scales (lerf.py get_max_across): kNumScales network scale inputs evenly
  * from 0 to kMaxScale, both included. */
std::vector<float>
lerfReadoutInputs ();

} // namespace language
} // namespace spnerf
} // namespace pcl
