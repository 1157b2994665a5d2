/*
 * pcl_spnerf — the rendered language feature (eq. 1) and the language loss L_lang (eq. 2).
 */
#pragma once

#include <pcl/spnerf/field/language_network.h>

#include <vector>

namespace pcl
{
namespace spnerf
{
namespace language
{
/** \brief Which L_lang. */
enum class LanguageLossType
{
  Cosine, ///< eq. 2: L = −λ (1/R) Σ_r φ_lang(r) · φ_gt(r)   (mean over the batch instead of a sum, so λ
          ///< does not depend on the batch size)
  Huber   ///< LERF's: L = λ (1/R) Σ_r Σ_d huber_δ(φ_lang(r)_d − φ_gt(r)_d), δ = 1.25, λ = 0.1
};

/** \brief Parameters of L_lang. */
struct LanguageLossParams
{
  LanguageLossType type = LanguageLossType::Cosine;
  float weight = 1.f;  ///< λ_lang
  float delta = 1.25f; ///< Huber threshold (LERF)
  /// LERF's compositing (lerf_field.py normalises each sample's CLIP output, lerf_renderers.py
  /// sums them with the weights): φ = normalize(Σ_i w_i F_i / ‖F_i‖). false: normalize(Σ_i w_i F_i)
  /// (the hidden layer composited before the output layer, LanguageNetwork::renderRays)
  bool per_sample_normalization = false;
};

/** \brief LERF's scale of a ray sample: the world size of the image crop the ray is supervised
  * with, at the sample's distance,  s(t) = crop · H · t / f_y  (crop = crop side / image
  * height, H the image height, f_y the focal length, t the distance along the unit-length ray;
  * t and s in the same units). */
inline float
sampleScale (float crop, int image_height, float fy, float t)
{
  return crop * float (image_height) * t / fy;
}

/** \brief Renders the language field along packed rays with weights from the radiance field
  * (detached: no gradient flows to the geometry, as in LERF) and evaluates L_lang:
  *
  *   φ_lang(r) = normalize( Σ_i w_i F_lang(x_i, s_i) )          (eq. 1, then the unit sphere)
  *
  * or, with params.per_sample_normalization (LERF), φ_lang(r) = normalize(Σ_i w_i F̂_i),
  * F̂_i = F_lang(x_i, s_i) / ‖F_lang(x_i, s_i)‖; backward: dF̂_i = w_i dΣ_r, then through both
  * normalisations (normalizeColumnsBackward) into LanguageNetwork::backward.
  *
  * \param[in] net the language network (gradients accumulate when backward)
  * \param[in] offsets packed layout: ray r owns samples [offsets[r], offsets[r+1])
  * \param[in] positions 3 x S unit-cube sample positions \param[in] scales S sample scales
  * \param[in] weights S rendering weights w_i = T_i α_i
  * \param[in] targets D x R unit target features φ_gt
  * \param[out] rendered optional D x R φ_lang
  * \return the loss (weight included) */
template <typename Scalar>
Scalar
languageLoss (field::LanguageNetwork<Scalar>& net, const std::vector<int>& offsets,
              const field::Mat3X<Scalar>& positions, const field::VecX<Scalar>& scales,
              const field::VecX<Scalar>& weights, const field::MatX<Scalar>& targets, const LanguageLossParams& params,
              bool backward, field::MatX<Scalar>* rendered = nullptr);

} // namespace language
} // namespace spnerf
} // namespace pcl
