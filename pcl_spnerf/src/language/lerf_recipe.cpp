#include <pcl/spnerf/language/lerf_recipe.h>

#include <algorithm>

namespace pcl
{
namespace spnerf
{
namespace language
{
void
applyLerfRecipe (LanguageTrainerConfig& c, const std::function<bool (const std::string&)>& is_set)
{
  using K = LerfConstants;
  // The recipe itself: forced.
  c.language_start = 0;
  c.consistency_start = c.steps;
  c.use_consistency = false;
  c.consistency_weight = 0.f;
  c.density_weight = 0.f;
  const auto unset = [&is_set] (const char* key) { return !is_set || !is_set (key); };
  if (unset ("train.language_loss"))
    c.language_loss.type = LanguageLossType::Huber;
  if (unset ("train.language_weight"))
    c.language_loss.weight = K::kLossWeight;
  if (unset ("train.language_huber_delta"))
    c.language_loss.delta = K::kHuberDelta;
  if (unset ("train.language_lr_decay_steps"))
    c.language_lr_decay_steps = std::max<std::int64_t> (1, (c.steps * 4000 + 15000) / 30000);
  if (unset ("train.language_per_sample_normalization"))
    c.language_loss.per_sample_normalization = true;
  if (unset ("train.language_samples_per_ray"))
    c.language_samples_per_ray = K::kSamplesPerRay;
  if (unset ("train.scale_convention"))
    c.scale_convention = LanguageTrainerConfig::ScaleConvention::Lerf;
  if (unset ("train.language.grids")) {
    field::HashGridConfig a = c.language.grids.empty () ? field::HashGridConfig () : c.language.grids.front ();
    a.n_levels = K::kGridLevels;
    a.n_features_per_level = K::kGridFeatures;
    a.log2_hashmap_size = K::kGridLog2Size;
    a.base_resolution = 16;
    a.max_resolution = 128;
    field::HashGridConfig b = c.language.grids.size () > 1 ? c.language.grids[1] : a;
    b.n_levels = K::kGridLevels;
    b.n_features_per_level = K::kGridFeatures;
    b.log2_hashmap_size = K::kGridLog2Size;
    b.base_resolution = 128;
    b.max_resolution = 512;
    c.language.grids = {a, b};
  }
  if (unset ("train.language.network.n_neurons"))
    c.language.n_neurons = K::kMlpNeurons;
  if (unset ("train.language.network.n_hidden_layers"))
    c.language.n_hidden_layers = K::kMlpHiddenLayers;
}

std::vector<float>
lerfReadoutInputs ()
{
  using K = LerfConstants;
  std::vector<float> v;
  for (int i = 0; i < K::kNumScales; ++i)
    v.push_back (K::kMaxScale * float (i) / float (K::kNumScales - 1));
  return v;
}

} // namespace language
} // namespace spnerf
} // namespace pcl
