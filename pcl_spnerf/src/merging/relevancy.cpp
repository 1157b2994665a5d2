#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/affinity.h>
#include <pcl/spnerf/merging/farthest_point_sampling.h>
#include <pcl/spnerf/merging/relevancy.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace merging
{
void
normalizeRows (EmbeddingMatrix& m)
{
  for (Eigen::Index i = 0; i < m.rows (); ++i) {
    const float n = m.row (i).norm ();
    if (n > 1e-12f)
      m.row (i) /= n;
    else
      m.row (i).setZero ();
  }
}

void
removeSharedComponent (EmbeddingMatrix& m)
{
  normalizeRows (m);
  Eigen::RowVectorXf mean = Eigen::RowVectorXf::Zero (m.cols ());
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < m.rows (); ++i)
    if (m.row (i).squaredNorm () > 0.f) {
      mean += m.row (i);
      ++n;
    }
  if (n == 0)
    return;
  mean /= float (n);
  for (Eigen::Index i = 0; i < m.rows (); ++i)
    if (m.row (i).squaredNorm () > 0.f)
      m.row (i) -= mean;
  normalizeRows (m);
}

Eigen::MatrixXf
relevancyFromSimilarities (const Eigen::MatrixXf& sim_pos, const Eigen::MatrixXf& sim_neg, float temperature)
{
  if (sim_neg.cols () < 1)
    throw InputError ("relevancy", "at least one negative embedding is needed");
  if (sim_pos.rows () != sim_neg.rows ())
    throw InputError ("relevancy", "similarity matrices disagree in rows");
  Eigen::MatrixXf R (sim_pos.rows (), sim_pos.cols ());
  for (Eigen::Index c = 0; c < sim_pos.cols (); ++c)
    for (Eigen::Index i = 0; i < sim_pos.rows (); ++i) {
      // min_k 1 / (1 + exp(τ (s_neg_k − s_pos))) is reached at the largest s_neg_k.
      const float worst = sim_neg.row (i).maxCoeff ();
      R (i, c) = 1.f / (1.f + std::exp (temperature * (worst - sim_pos (i, c))));
    }
  return R;
}

Eigen::MatrixXf
relevancy (const EmbeddingMatrix& feats, const EmbeddingMatrix& positives, const EmbeddingMatrix& negatives,
           float temperature, bool normalize)
{
  if (feats.cols () != positives.cols () || feats.cols () != negatives.cols ())
    throw InputError ("relevancy", "embedding dimensions differ");
  EmbeddingMatrix f = feats, p = positives, n = negatives;
  if (normalize) {
    normalizeRows (f);
    normalizeRows (p);
    normalizeRows (n);
  }
  const Eigen::MatrixXf sp = f * p.transpose ();
  const Eigen::MatrixXf sn = f * n.transpose ();
  return relevancyFromSimilarities (sp, sn, temperature);
}

int
medianIndex (const float* values, int n, int stride)
{
  if (n <= 0)
    return -1;
  std::vector<int> order (n);
  std::iota (order.begin (), order.end (), 0);
  std::stable_sort (order.begin (), order.end (),
                    [&] (int a, int b) { return values[std::size_t (a) * stride] < values[std::size_t (b) * stride]; });
  return order[(n - 1) / 2];
}

float
medianValue (const float* values, int n, std::vector<float>& scratch)
{
  scratch.assign (values, values + n);
  const auto mid = scratch.begin () + (n - 1) / 2;
  std::nth_element (scratch.begin (), mid, scratch.end ());
  return *mid;
}

// ---------------------------------------------------------------------------------------
AffinityResult
affinity (const Eigen::VectorXf& relevancy, const EmbeddingMatrix& embeddings, int count, float weight,
          float temperature, AffinityScaling scaling)
{
  const int n = int (relevancy.size ());
  if (embeddings.rows () != n)
    throw InputError ("affinity", "one embedding per superpoint is needed");
  AffinityResult r;
  r.affinity = Eigen::VectorXf::Zero (n);
  r.scaled = relevancy;
  if (n == 0 || count <= 0)
    return r;
  const int na = std::min (count, n);
  std::vector<int> order (n);
  std::iota (order.begin (), order.end (), 0);
  std::stable_sort (order.begin (), order.end (), [&] (int a, int b) { return relevancy[a] > relevancy[b]; });
  r.positives.assign (order.begin (), order.begin () + na);
  std::stable_sort (order.begin (), order.end (), [&] (int a, int b) { return relevancy[a] < relevancy[b]; });
  r.negatives.assign (order.begin (), order.begin () + na);

  EmbeddingMatrix f = embeddings;
  normalizeRows (f);
  EmbeddingMatrix fp (na, f.cols ()), fq (na, f.cols ());
  for (int j = 0; j < na; ++j) {
    fp.row (j) = f.row (r.positives[j]);
    fq.row (j) = f.row (r.negatives[j]);
  }
  const Eigen::MatrixXf sp = f * fp.transpose (); // n × N_a: cos(f_n, f_pos_j)
  const Eigen::MatrixXf sq = f * fq.transpose (); // n × N_a: cos(f_n, f_neg_k)
  for (int i = 0; i < n; ++i) {
    const float worst_neg = sq.row (i).maxCoeff ();
    double acc = 0.0;
    for (int j = 0; j < na; ++j) {
      const float a_ij = 1.f / (1.f + std::exp (temperature * (worst_neg - sp (i, j)))); // eq. 8
      acc += double (relevancy[r.positives[j]]) * a_ij;                                  // eq. 9
    }
    r.affinity[i] = float (acc / na);
  }
  const float amin = r.affinity.minCoeff ();
  for (int i = 0; i < n; ++i) {
    const float d = r.affinity[i] - amin;
    r.scaled[i] = scaling == AffinityScaling::Paper ? relevancy[i] * weight * (1.f + d) // eq. 10
                                                    : relevancy[i] * (1.f + weight * d);
  }
  return r;
}

// ---------------------------------------------------------------------------------------
std::vector<int>
farthestPointSampling (const std::vector<Eigen::Vector3f>& points, const std::vector<int>& candidates, int n)
{
  const int m = int (candidates.size ());
  if (m == 0 || n <= 0)
    return {};
  Eigen::Vector3d c = Eigen::Vector3d::Zero ();
  for (int idx : candidates)
    c += points.at (idx).cast<double> ();
  c /= double (m);
  const int k = std::min (n, m);
  std::vector<float> dist (m, std::numeric_limits<float>::infinity ());
  std::vector<int> out;
  out.reserve (k);
  int cur = 0;
  double best = std::numeric_limits<double>::infinity ();
  for (int i = 0; i < m; ++i) {
    const double d = (points[candidates[i]].cast<double> () - c).squaredNorm ();
    if (d < best) {
      best = d;
      cur = i;
    }
  }
  for (int s = 0; s < k; ++s) {
    out.push_back (candidates[cur]);
    dist[cur] = -1.f; // chosen
    const Eigen::Vector3f p = points[candidates[cur]];
    int next = -1;
    float far = -1.f;
    for (int i = 0; i < m; ++i) {
      if (dist[i] < 0.f)
        continue;
      const float d = (points[candidates[i]] - p).squaredNorm ();
      if (d < dist[i])
        dist[i] = d;
      if (dist[i] > far) {
        far = dist[i];
        next = i;
      }
    }
    if (next < 0)
      break;
    cur = next;
  }
  return out;
}

} // namespace merging
} // namespace spnerf
} // namespace pcl
