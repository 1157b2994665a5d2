/*
 * pcl_spnerf — where the language rays go: uniformly over the pixels of the feature views (LERF,
 * the default), or balanced over what the features say, label-free.
 */
#pragma once

#include <pcl/spnerf/features/feature_extractor.h>
#include <pcl/spnerf/io/posed_image_set.h>

#include <cstdint>
#include <random>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace language
{
/** \brief Parameters of BalancedPixelSampler (LanguageTrainerConfig "ray_sampling_*"). */
struct BalancedSamplingParams
{
  int stride = 8;      ///< pixels between the grid cells whose features are clustered
  int clusters = 16;   ///< k of the spherical k-means over every cell of every feature view
  float power = 1.f;   ///< a cell's weight is (its cluster's share of the cells)^-power: 0 = uniform
  int iterations = 10; ///< k-means iterations (after a k-means++ start)
  std::uint64_t seed = 0;
};

/** \brief Spherical k-means of the rows of X (n x D, any norm; rows are normalised), k-means++
  * start from the seed, then Lloyd iterations on the cosine. Returns the cluster of every row
  * (0..k-1; k is reduced to n when there are fewer rows). Deterministic for a seed. */
std::vector<int>
sphericalKMeans (const Eigen::MatrixXf& X, int k, int iterations, std::uint64_t seed);

/** \brief Draws language-ray pixels so that rare features are not drowned by common ones:
  *
  *   p(cell) ∝ share(cluster(cell))^-power,   share(c) = |{cells in c}| / |{cells}|
  *
  * over a grid of cells (every `stride` pixels) of every feature view, clustered on their
  * smallest-crop features (scale index 0) by sphericalKMeans; a pixel is then uniform within its
  * cell. With power 1 every cluster gets the same share of the rays, with power 0 the pixels are
  * uniform (as LERF draws them). The clusters stand in for "what is in the image" without labels:
  * a wall that fills 40 % of the views and a lamp that fills 0.3 % get rays in proportion to
  * share^(1 - power). */
class BalancedPixelSampler
{
public:
  BalancedPixelSampler () = default;
  /** \param[in] images the views (their cameras) \param[in] features per view, null for a view
    * without features (it gets no rays) */
  BalancedPixelSampler (const io::PosedImageSet& images, const std::vector<features::ImageFeatures::ConstPtr>& features,
                        const BalancedSamplingParams& params);

  struct Pixel
  {
    std::size_t view = 0;
    float u = 0.f, v = 0.f; ///< pixel coordinates, centres at integers (as ImageFeatures::lookup)
  };
  /** \brief One pixel from the distribution (three uniform draws from rng). */
  Pixel sample (std::mt19937_64& rng) const;

  std::size_t cells () const { return cell_view_.size (); }
  /** \brief Per cluster, its share of the cells. */
  const std::vector<double>& clusterShares () const { return shares_; }
  /** \brief Probability of cell i (for tests). */
  double cellProbability (std::size_t i) const;
  /** \brief Cluster of cell i. */
  int cellCluster (std::size_t i) const { return cluster_[i]; }

private:
  std::vector<std::size_t> cell_view_;
  std::vector<float> cell_u0_, cell_v0_, cell_w_, cell_h_; ///< each cell's pixel rectangle
  std::vector<int> cluster_;
  std::vector<double> shares_;
  std::vector<double> cdf_; ///< cumulative weights, last = total
};

} // namespace language
} // namespace spnerf
} // namespace pcl
