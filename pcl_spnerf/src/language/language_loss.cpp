#include <pcl/spnerf/language/consistency_loss.h>
#include <pcl/spnerf/field/volume_rendering.h>
#include <pcl/spnerf/language/language_loss.h>

#include <cmath>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace language
{
template <typename Scalar>
Scalar
languageLoss (field::LanguageNetwork<Scalar>& net, const std::vector<int>& offsets,
              const field::Mat3X<Scalar>& positions, const field::VecX<Scalar>& scales,
              const field::VecX<Scalar>& weights, const field::MatX<Scalar>& targets, const LanguageLossParams& params,
              bool backward, field::MatX<Scalar>* rendered)
{
  const Eigen::Index R = Eigen::Index (offsets.size ()) - 1;
  const Eigen::Index S = positions.cols ();
  if (R < 1 || offsets.back () != S || scales.size () != S || weights.size () != S || targets.cols () != R ||
      targets.rows () != net.outputDims ())
    throw std::invalid_argument ("languageLoss: inconsistent batch shapes");
  field::LanguageNetworkContext<Scalar> ctx;
  field::MatX<Scalar> acc, sample_unit;
  field::VecX<Scalar> sample_norms;
  if (params.per_sample_normalization) {
    // LERF: every sample's output on the unit sphere, then Σ_i w_i F̂_i.
    field::MatX<Scalar> raw;
    net.forward (positions, scales, raw, backward ? &ctx : nullptr);
    normalizeColumns (raw, sample_unit, sample_norms);
    field::renderFeatures (offsets, weights, sample_unit, acc);
  }
  else // Σ_i w_i F_lang(x_i, s_i) per ray, composited before the linear output layer (renderRays).
    net.renderRays (positions, scales, offsets, weights, acc, backward ? &ctx : nullptr);
  const Eigen::Index D = acc.rows ();
  field::MatX<Scalar> phi;
  field::VecX<Scalar> norms;
  normalizeColumns (acc, phi, norms);
  if (rendered)
    *rendered = phi;

  const Scalar w = Scalar (params.weight), inv_r = Scalar (1) / Scalar (R);
  Scalar L = 0;
  field::MatX<Scalar> g (D, R);
  if (params.type == LanguageLossType::Cosine) {
    for (Eigen::Index r = 0; r < R; ++r)
      L -= phi.col (r).dot (targets.col (r));
    L *= w * inv_r;
    g = -w * inv_r * targets;
  }
  else {
    const Scalar delta = Scalar (params.delta);
    for (Eigen::Index r = 0; r < R; ++r)
      for (Eigen::Index d = 0; d < D; ++d) {
        const Scalar e = phi (d, r) - targets (d, r);
        const Scalar a = std::abs (e);
        L += a <= delta ? Scalar (0.5) * e * e : delta * (a - Scalar (0.5) * delta);
        g (d, r) = w * inv_r * (a <= delta ? e : (e > 0 ? delta : -delta));
      }
    L *= w * inv_r;
  }
  if (backward) {
    field::MatX<Scalar> dacc;
    normalizeColumnsBackward (phi, norms, g, dacc);
    if (params.per_sample_normalization) {
      field::MatX<Scalar> dunit (D, S), draw;
      for (Eigen::Index r = 0; r < R; ++r)
        for (int i = offsets[std::size_t (r)]; i < offsets[std::size_t (r) + 1]; ++i)
          dunit.col (i) = weights[i] * dacc.col (r);
      normalizeColumnsBackward (sample_unit, sample_norms, dunit, draw);
      net.backward (ctx, draw);
    }
    else
      net.renderRaysBackward (ctx, dacc);
  }
  return L;
}

template float
languageLoss<float> (field::LanguageNetwork<float>&, const std::vector<int>&, const field::Mat3X<float>&,
                     const field::VecX<float>&, const field::VecX<float>&, const field::MatX<float>&,
                     const LanguageLossParams&, bool, field::MatX<float>*);
template double
languageLoss<double> (field::LanguageNetwork<double>&, const std::vector<int>&, const field::Mat3X<double>&,
                      const field::VecX<double>&, const field::VecX<double>&, const field::MatX<double>&,
                      const LanguageLossParams&, bool, field::MatX<double>*);

} // namespace language
} // namespace spnerf
} // namespace pcl
