#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/merging/farthest_point_sampling.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>

#include <algorithm>
#include <stdexcept>

namespace pcl
{
namespace spnerf
{
namespace merging
{
namespace
{
constexpr char kMagic[8] = {'S', 'P', 'N', 'S', 'P', 'E', 'M', 'B'};
constexpr std::uint32_t kVersion = 1;
} // namespace

SuperpointEmbeddings
computeSuperpointEmbeddings (const std::vector<Eigen::Vector3f>& points,
                             const std::vector<std::vector<int>>& superpoints, int samples_per_superpoint,
                             const std::vector<float>& scales, const EmbedFunction& embed)
{
  if (scales.empty ())
    throw InputError ("computeSuperpointEmbeddings", "no scales");
  if (samples_per_superpoint < 1)
    throw InputError ("samples_per_superpoint", "must be >= 1");
  SuperpointEmbeddings c;
  c.scales = scales;
  c.offsets.push_back (0);
  for (const auto& sp : superpoints) {
    const auto s = farthestPointSampling (points, sp, samples_per_superpoint);
    c.sample_points.insert (c.sample_points.end (), s.begin (), s.end ());
    c.offsets.push_back (int (c.sample_points.size ()));
  }
  std::vector<Eigen::Vector3f> pos (c.sample_points.size ());
  for (std::size_t i = 0; i < pos.size (); ++i)
    pos[i] = points[c.sample_points[i]];
  for (float s : scales) {
    EmbeddingMatrix e = embed (pos, s);
    if (e.rows () != Eigen::Index (pos.size ()))
      throw InputError ("embedding function", "returned a wrong number of embeddings");
    normalizeRows (e);
    c.per_scale.push_back (std::move (e));
  }
  return c;
}

void
SuperpointEmbeddings::save (const std::string& path) const
{
  BinaryWriter w;
  w.putVector (scales);
  w.putVector (offsets);
  w.putVector (sample_points);
  w.put<std::uint64_t> (std::uint64_t (dim ()));
  for (const auto& m : per_scale)
    w.putArray (m.data (), std::size_t (m.size ()));
  writeChecksummedFile (path, kMagic, kVersion, w.bytes ());
}

SuperpointEmbeddings
SuperpointEmbeddings::load (const std::string& path)
{
  return parsePayload (readChecksummedFile (path, kMagic, kVersion, "superpoint embedding cache"), path);
}

SuperpointEmbeddings
SuperpointEmbeddings::fromBytes (const std::string& bytes, const std::string& name)
{
  return parsePayload (checksummedPayload (bytes, name, kMagic, kVersion, "superpoint embedding cache"), name);
}

SuperpointEmbeddings
SuperpointEmbeddings::parsePayload (const std::string& payload, const std::string& path)
{
  BinaryReader r (payload, path);
  SuperpointEmbeddings c;
  c.scales = r.getVector<float> ();
  c.offsets = r.getVector<int> ();
  c.sample_points = r.getVector<int> ();
  const auto d = r.get<std::uint64_t> ();
  if (c.offsets.empty () || c.offsets.front () != 0 || c.offsets.back () != int (c.sample_points.size ()) ||
      !std::is_sorted (c.offsets.begin (), c.offsets.end ()) || d == 0 || d > 65536)
    r.fail ("inconsistent superpoint embedding cache");
  // Every scale stores a count and samples x d floats: check that against the payload size
  // before allocating (a corrupt d or scale count would otherwise ask for terabytes).
  const std::uint64_t per_scale = 8 + std::uint64_t (c.sample_points.size ()) * d * sizeof (float);
  if (!c.scales.empty () && per_scale > payload.size () / c.scales.size ())
    r.fail ("embedding matrices of " + std::to_string (c.scales.size ()) + " scales x " +
            std::to_string (c.sample_points.size ()) + " samples x " + std::to_string (d) +
            " dimensions do not fit the file (corrupt or truncated)");
  for (std::size_t s = 0; s < c.scales.size (); ++s) {
    EmbeddingMatrix m (c.sample_points.size (), Eigen::Index (d));
    r.getArrayInto (m.data (), std::size_t (m.size ()));
    c.per_scale.push_back (std::move (m));
  }
  if (!r.atEnd ())
    r.fail ("trailing data in superpoint embedding cache");
  return c;
}

MergeResult
mergeSuperpoints (const SuperpointEmbeddings& cache, const EmbeddingMatrix& queries, const EmbeddingMatrix& negatives,
                  const MergeParams& params)
{
  const int nsp = cache.superpoints ();
  const int C = int (queries.rows ());
  const int S = int (cache.per_scale.size ());
  if (S == 0 || C == 0)
    throw InputError ("mergeSuperpoints", "no scales or no queries");
  if (queries.cols () != cache.dim () || negatives.cols () != cache.dim ())
    throw InputError ("mergeSuperpoints",
                      "query / negative dimension differs from the field's (" + std::to_string (cache.dim ()) + ")");
  EmbeddingMatrix q = queries, neg = negatives;
  normalizeRows (q);
  normalizeRows (neg);
  if (params.calibrated) {
    SuperpointEmbeddings centered = cache;
    for (EmbeddingMatrix& m : centered.per_scale)
      removeSharedComponent (m);
    MergeParams p = params;
    p.calibrated = false;
    return mergeSuperpoints (centered, q, neg, p);
  }

  // Per scale: relevancy of every sample to every query (a matrix product per scale).
  std::vector<Eigen::MatrixXf> R (S);
  for (int s = 0; s < S; ++s)
    R[s] = relevancyFromSimilarities (cache.per_scale[s] * q.transpose (), cache.per_scale[s] * neg.transpose (),
                                      params.temperature);
  EmbeddingMatrix mean_emb;
  if (params.scale_selection == ScaleSelection::Mean) {
    mean_emb = cache.per_scale[0];
    for (int s = 1; s < S; ++s)
      mean_emb += cache.per_scale[s];
    normalizeRows (mean_emb);
  }

  MergeResult out;
  out.relevancy = Eigen::MatrixXf::Zero (nsp, C);
  out.scaled = Eigen::MatrixXf::Zero (nsp, C);
  out.chosen_scale.assign (C, -1);
  const int D = cache.dim ();
  for (int c = 0; c < C; ++c) {
    // Sample relevancies for this query and the embeddings they come with.
    Eigen::VectorXf rs;
    const EmbeddingMatrix* emb = &mean_emb;
    if (params.scale_selection == ScaleSelection::Mean) {
      rs = R[0].col (c);
      for (int s = 1; s < S; ++s)
        rs += R[s].col (c);
      rs /= float (S);
    }
    else {
      // LERF: the scale whose best superpoint (median relevancy) is most relevant.
      int best = 0;
      float best_val = -1.f;
      for (int s = 0; s < S; ++s) {
        const Eigen::VectorXf col = R[s].col (c);
        float mx = -1.f;
        for (int sp = 0; sp < nsp; ++sp) {
          const int n = cache.offsets[sp + 1] - cache.offsets[sp];
          if (n == 0)
            continue;
          const int m = medianIndex (col.data () + cache.offsets[sp], n);
          mx = std::max (mx, col[cache.offsets[sp] + m]);
        }
        if (mx > best_val) {
          best_val = mx;
          best = s;
        }
      }
      out.chosen_scale[c] = best;
      rs = R[best].col (c);
      emb = &cache.per_scale[best];
    }
    // Median relevancy per superpoint, and the median sample's embedding.
    EmbeddingMatrix f (nsp, D);
    f.setZero ();
    Eigen::VectorXf rsp = Eigen::VectorXf::Zero (nsp);
    for (int sp = 0; sp < nsp; ++sp) {
      const int n = cache.offsets[sp + 1] - cache.offsets[sp];
      if (n == 0)
        continue;
      const int m = cache.offsets[sp] + medianIndex (rs.data () + cache.offsets[sp], n);
      rsp[sp] = rs[m];
      f.row (sp) = emb->row (m);
    }
    out.relevancy.col (c) = rsp;
    if (params.use_affinity)
      out.scaled.col (c) =
          affinity (rsp, f, params.affinity_count, params.affinity_weight, params.temperature, params.scaling).scaled;
    else
      out.scaled.col (c) = rsp;
  }
  out.labels.assign (nsp, -1);
  for (int sp = 0; sp < nsp; ++sp)
    if (cache.offsets[sp + 1] > cache.offsets[sp]) {
      Eigen::Index arg;
      out.scaled.row (sp).maxCoeff (&arg);
      out.labels[sp] = int (arg);
    }
  return out;
}

} // namespace merging
} // namespace spnerf
} // namespace pcl
