// Pieces of the segmentation pipeline that the app tests do not isolate: the output-folder
// lock, the text-embedding file, the progress bar, method / ablation names, and every row of
// Tables 1-2 end to end on a tiny demo scene (recipes, ablations, shared trainings, the
// affinity scaling).
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/directory_lock.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/eval/label_io.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/pipeline/methods.h>
#include <pcl/spnerf/pipeline/run_spec.h>
#include <pcl/spnerf/pipeline/segment_pipeline.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <set>
#include <sstream>

using namespace pcl::spnerf;

TEST (DirectoryLock, SecondHolderIsRefusedUntilTheFirstReleases)
{
  const std::string dir = test::makeTempDir ("lock") + "/out";
  {
    DirectoryLock a (dir); // creates the folder
    EXPECT_TRUE (isDirectory (dir));
    try {
      DirectoryLock b (dir);
      FAIL () << "a second lock on the same folder was granted";
    }
    catch (const InputError& e) {
      EXPECT_NE (std::string (e.what ()).find ("another run is using this output folder"), std::string::npos);
      EXPECT_NE (std::string (e.what ()).find (dir), std::string::npos);
    }
  }
  EXPECT_NO_THROW (DirectoryLock c (dir)); // released with the first holder
}

TEST (Pipeline, MethodAndAblationNames)
{
  for (const char* m : {"spnerf", "pointwise", "render-project", "fusion2d", "lerf-render-project", "lerf-pointwise",
                        "fusion2d-superpoints", "pointwise-superpoints"})
    EXPECT_EQ (pipeline::method (m).name, m);
  EXPECT_EQ (pipeline::methods ().size (), 8u);
  EXPECT_THROW (pipeline::method ("lerf"), InputError);
  for (const char* a : {"none", "no-affinity", "no-consistency", "no-both"})
    EXPECT_EQ (pipeline::ablationName (pipeline::parseAblation (a)), a);
  EXPECT_TRUE (pipeline::parseAblation ("no-both").no_affinity);
  EXPECT_TRUE (pipeline::parseAblation ("no-both").no_consistency);
  EXPECT_THROW (pipeline::parseAblation ("without"), InputError);

  // Ablations only where the method has the part they remove.
  const auto none = pipeline::parseAblation ("none"), aff = pipeline::parseAblation ("no-affinity"),
             cons = pipeline::parseAblation ("no-consistency"), both = pipeline::parseAblation ("no-both");
  using pipeline::checkAblation;
  using pipeline::method;
  for (const auto& a : {none, aff, cons, both})
    EXPECT_NO_THROW (checkAblation (method ("spnerf"), a));
  EXPECT_NO_THROW (checkAblation (method ("pointwise"), cons));
  EXPECT_NO_THROW (checkAblation (method ("render-project"), cons));
  EXPECT_THROW (checkAblation (method ("pointwise"), aff), InputError);
  EXPECT_THROW (checkAblation (method ("render-project"), both), InputError);
  for (const char* m : {"lerf-pointwise", "lerf-render-project", "fusion2d", "fusion2d-superpoints"}) {
    EXPECT_NO_THROW (checkAblation (method (m), none));
    for (const auto& a : {aff, cons, both})
      EXPECT_THROW (checkAblation (method (m), a), InputError) << m;
  }
}

TEST (Pipeline, DocBaselinesListsTheRowsOfTheRegistry)
{
  // The rows table and the commands of doc/baselines.md, read as written, against the rows the
  // registry has (a method's row, and the rows of its ablations).
  std::set<std::pair<std::string, std::string>> registry, table, commands;
  for (const auto& m : pipeline::methods ()) {
    if (!m.row.empty ())
      registry.insert ({m.row, "--method " + m.name});
    for (const auto& a : m.ablations)
      if (!a.row.empty ())
        registry.insert ({a.row, "--method " + m.name + " --ablation " + a.ablation});
  }
  ASSERT_GE (registry.size (), 8u);
  std::istringstream doc (readFile (std::string (PCL_SPNERF_SOURCE_DIR) + "/doc/baselines.md"));
  const std::regex row ("^\\| `([^`]+)` \\| `([^`]+)` \\|.*");
  const std::regex command ("^\\$SEG --demo OUT (--method [a-z0-9-]+( --ablation [a-z-]+)?) +# (.+)$");
  std::string line, section;
  while (std::getline (doc, line)) {
    if (line.rfind ("## ", 0) == 0)
      section = line;
    std::smatch m;
    if (section == "## The rows" && std::regex_match (line, m, row)) {
      std::string cmd = m[2].str ();
      // the table writes `spnerf` or `spnerf --ablation no-affinity` (the --method value first)
      table.insert ({m[1].str (), "--method " + cmd});
    }
    if (std::regex_match (line, m, command))
      commands.insert ({m[3].str (), m[1].str ()});
  }
  EXPECT_EQ (table, registry) << "doc/baselines.md's table of rows";
  EXPECT_EQ (commands, registry) << "doc/baselines.md's commands";
}

namespace
{
/** A tiny generated demo scene and the rows of doc/baselines.md run on it through
  * runSegmentation (what pcl_spnerf_segment --demo calls), on a short schedule. */
class Rows
{
public:
  struct Run
  {
    std::vector<int> labels;
    nlohmann::json report; ///< report.json as written
  };

  Rows () : root_ (test::makeTempDir ("pipeline_rows"))
  {
    simulation::SyntheticSceneConfig cfg;
    cfg.width = 80;
    cfg.height = 60;
    cfg.views = 12;
    cfg.points = 5000;
    cfg.seed = 5;
    simulation::writeSyntheticScene (simulation::generateSyntheticScene (cfg), root_ + "/scene");
  }

  Run run (const std::string& out, const std::string& method, const std::string& ablation,
           const nlohmann::json& extra = nlohmann::json::object ()) const
  {
    nlohmann::json spec = nlohmann::json::parse (R"({
      "superpoints": {"k_threshold": 0.003},
      "train": {"steps": 120, "language_start": 30, "consistency_start": 70, "consistency_weight": 1.0,
                "language_rays_per_batch": 256, "consistency_pairs": 256,
                "trainer": {"rays_per_batch": 256}, "radiance": {"encoding": {"n_levels": 8, "log2_hashmap_size": 14}},
                "language": {"grids": [{"n_levels": 4, "log2_hashmap_size": 14}, {"n_levels": 4, "log2_hashmap_size": 14}],
                             "network": {"n_neurons": 64, "n_hidden_layers": 2}}},
      "simulated": {"preset": "v1", "dim": 16}})");
    for (const auto& kv : extra.items ())
      spec[kv.key ()] = kv.value ();
    const std::string out_dir = root_ + "/" + out;
    spec["run"] = {{"scene_dir", root_ + "/scene"},
                   {"format", "synthetic"},
                   {"features", "simulated"},
                   {"out", out_dir},
                   {"method", method},
                   {"ablation", ablation},
                   {"no_renders", true},
                   {"checkpoint_every", 0},
                   {"seed", 3}};
    std::ostringstream log;
    Run r;
    r.labels = pipeline::runSegmentation (pipeline::RunSpec::fromJson (spec, "test"), log).labels;
    r.report = nlohmann::json::parse (readFile (out_dir + "/report.json"));
    EXPECT_EQ (eval::readLabelFile (out_dir + "/labels.txt"), r.labels);
    return r;
  }

  std::string dir (const std::string& out) const { return root_ + "/" + out; }

private:
  std::string root_;
};

int
differing (const std::vector<int>& a, const std::vector<int>& b)
{
  EXPECT_EQ (a.size (), b.size ());
  int n = 0;
  for (std::size_t i = 0; i < std::min (a.size (), b.size ()); ++i)
    n += a[i] != b[i];
  return n;
}

bool
trainSkipped (const nlohmann::json& report)
{
  return report["stages"]["train"].value ("skipped", false);
}
} // namespace

namespace
{
/** eq. 6-7 in double: min_k 1 / (1 + exp(τ (cos(f, neg_k) − cos(f, pos)))), f, pos, neg unit. */
double
relevancyTwin (const float* f, const float* pos, const merging::EmbeddingMatrix& neg, int D, double tau)
{
  auto dot = [D] (const float* a, const float* b) {
    double d = 0;
    for (int i = 0; i < D; ++i)
      d += double (a[i]) * double (b[i]);
    return d;
  };
  double r = 1.0;
  for (Eigen::Index k = 0; k < neg.rows (); ++k)
    r = std::min (r, 1.0 / (1.0 + std::exp (tau * (dot (f, neg.row (k).data ()) - dot (f, pos)))));
  return r;
}

merging::EmbeddingMatrix
unitRows (merging::EmbeddingMatrix m)
{
  for (Eigen::Index i = 0; i < m.rows (); ++i)
    m.row (i) /= std::max (m.row (i).norm (), 1e-12f);
  return m;
}

/** The labels a run's readout must give, each with the margin of its winner over the runner-up
  * (a point whose margin is below 1e-4 may go either way in float). */
struct TwinLabels
{
  std::vector<int> labels;
  std::vector<double> margin;

  /** Appends the arg-max of one point's class scores (first maximum) and its margin over the
    * runner-up. */
  void push (const std::vector<double>& v)
  {
    const int arg = int (std::max_element (v.begin (), v.end ()) - v.begin ());
    double second = -1e300;
    for (std::size_t c = 0; c < v.size (); ++c)
      if (int (c) != arg)
        second = std::max (second, v[c]);
    labels.push_back (arg);
    margin.push_back (v[std::size_t (arg)] - second);
  }
};

/** A brute-force twin of SPNeRF's merging (paper §3.3, doc/baselines.md), from the run folder's
  * files: per query the scale whose best superpoint relevancy (the lower median of its
  * samples') is highest; per superpoint that median sample's relevancy R and embedding f; with
  * affinity, P / Q the N_a superpoints of highest / lowest R, A_n = 1/N_a Σ_{j∈P} R_j min_{k∈Q}
  * F(f_n, f_j) / (F(f_n, f_j) + F(f_n, f_k)), F = exp(τ cos), and R* = R w (1 + A − min A)
  * ("paper") or R (1 + w (A − min A)) ("weighted"); the label is the arg-max over the classes. */
TwinLabels
mergeTwin (const std::string& dir, bool affinity, int count, double w, bool weighted, double tau)
{
  const auto emb = merging::SuperpointEmbeddings::load (dir + "/embeddings.bin");
  const auto text = merging::TextEmbeddings::load (dir + "/text_embeddings.bin");
  const auto sp = eval::readLabelFile (dir + "/cache/superpoints.txt");
  const merging::EmbeddingMatrix q = unitRows (text.classes), neg = unitRows (text.negatives);
  const int nsp = emb.superpoints (), C = int (q.rows ()), D = emb.dim (), S = int (emb.per_scale.size ());
  std::vector<std::vector<double>> score (std::size_t (nsp), std::vector<double> (std::size_t (C), 0.0));
  for (int c = 0; c < C; ++c) {
    // median sample of superpoint sp at scale s: the lower median, ties by position
    auto median = [&] (int s, int sp_i, double* value) {
      std::vector<std::pair<double, int>> v;
      for (int i = emb.offsets[sp_i]; i < emb.offsets[sp_i + 1]; ++i)
        v.push_back ({relevancyTwin (emb.per_scale[s].row (i).data (), q.row (c).data (), neg, D, tau), i});
      std::stable_sort (v.begin (), v.end (), [] (const auto& a, const auto& b) { return a.first < b.first; });
      const auto& m = v[(v.size () - 1) / 2];
      *value = m.first;
      return m.second;
    };
    int best = 0;
    double best_val = -1;
    for (int s = 0; s < S; ++s) {
      double mx = -1;
      for (int i = 0; i < nsp; ++i) {
        double r;
        median (s, i, &r);
        mx = std::max (mx, r);
      }
      if (mx > best_val) {
        best_val = mx;
        best = s;
      }
    }
    std::vector<double> R (static_cast<std::size_t> (nsp));
    merging::EmbeddingMatrix f (nsp, D);
    for (int i = 0; i < nsp; ++i)
      f.row (i) = emb.per_scale[std::size_t (best)].row (median (best, i, &R[std::size_t (i)]));
    std::vector<double> out = R;
    if (affinity) {
      std::vector<int> order (static_cast<std::size_t> (nsp));
      std::iota (order.begin (), order.end (), 0);
      std::stable_sort (order.begin (), order.end (),
                        [&] (int a, int b) { return R[std::size_t (a)] > R[std::size_t (b)]; });
      const int na = std::min (count, nsp);
      const std::vector<int> P (order.begin (), order.begin () + na);
      std::stable_sort (order.begin (), order.end (),
                        [&] (int a, int b) { return R[std::size_t (a)] < R[std::size_t (b)]; });
      const std::vector<int> Q (order.begin (), order.begin () + na);
      const merging::EmbeddingMatrix fu = unitRows (f);
      auto F = [&] (int a, int b) { return std::exp (tau * double (fu.row (a).dot (fu.row (b)))); };
      std::vector<double> A (std::size_t (nsp), 0.0);
      for (int n = 0; n < nsp; ++n) {
        for (int j : P) {
          double m = 1.0;
          for (int k : Q)
            m = std::min (m, F (n, j) / (F (n, j) + F (n, k)));
          A[std::size_t (n)] += R[std::size_t (j)] * m / double (na);
        }
      }
      const double amin = *std::min_element (A.begin (), A.end ());
      for (int n = 0; n < nsp; ++n)
        out[std::size_t (n)] = weighted ? R[std::size_t (n)] * (1.0 + w * (A[std::size_t (n)] - amin))
                                        : R[std::size_t (n)] * w * (1.0 + (A[std::size_t (n)] - amin));
    }
    for (int i = 0; i < nsp; ++i)
      score[std::size_t (i)][std::size_t (c)] = out[std::size_t (i)];
  }
  TwinLabels t;
  for (int l : sp) {
    if (l < 0) {
      t.labels.push_back (-1);
      t.margin.push_back (1.0);
      continue;
    }
    t.push (score[std::size_t (l)]);
  }
  return t;
}

/** A brute-force twin of the pointwise readout: every point's embedding at each scale queried
  * from the run's field.bin, the relevancy above, per query the scale whose best point is most
  * relevant, the arg-max over the classes. */
TwinLabels
pointwiseTwin (const std::string& dir, const std::vector<Eigen::Vector3f>& points, const std::vector<float>& scales,
               double tau, bool network_inputs = false)
{
  const LanguageField field = LanguageField::load (dir + "/field.bin");
  const auto text = merging::TextEmbeddings::load (dir + "/text_embeddings.bin");
  const merging::EmbeddingMatrix q = unitRows (text.classes), neg = unitRows (text.negatives);
  const int C = int (q.rows ()), D = int (q.cols ());
  std::vector<merging::EmbeddingMatrix> e;
  for (float s : scales)
    e.push_back (unitRows (network_inputs ? field.embedInput (points, s) : field.embed (points, s)));
  std::vector<std::vector<double>> score (points.size (), std::vector<double> (std::size_t (C)));
  for (int c = 0; c < C; ++c) {
    std::size_t best = 0;
    double best_val = -1;
    std::vector<std::vector<double>> r (scales.size (), std::vector<double> (points.size ()));
    for (std::size_t s = 0; s < scales.size (); ++s) {
      double mx = -1;
      for (std::size_t i = 0; i < points.size (); ++i) {
        r[s][i] = relevancyTwin (e[s].row (Eigen::Index (i)).data (), q.row (c).data (), neg, D, tau);
        mx = std::max (mx, r[s][i]);
      }
      if (mx > best_val) {
        best_val = mx;
        best = s;
      }
    }
    for (std::size_t i = 0; i < points.size (); ++i)
      score[i][std::size_t (c)] = r[best][i];
  }
  TwinLabels t;
  for (const auto& v : score)
    t.push (v);
  return t;
}

/** The `pointwise-superpoints` readout by hand: at each scale the field's unit features of every
  * point, averaged per superpoint and normalised, relevancy per superpoint; per class the scale
  * whose best superpoint relevancy is highest; each point takes its superpoint's arg-max (-1
  * without a superpoint). */
TwinLabels
pointwiseSuperpointsTwin (const std::string& dir, const std::vector<Eigen::Vector3f>& points,
                          const std::vector<int>& superpoints, const std::vector<float>& scales, double tau)
{
  const LanguageField field = LanguageField::load (dir + "/field.bin");
  const auto text = merging::TextEmbeddings::load (dir + "/text_embeddings.bin");
  const merging::EmbeddingMatrix q = unitRows (text.classes), neg = unitRows (text.negatives);
  const int C = int (q.rows ()), D = int (q.cols ());
  const int nsp = *std::max_element (superpoints.begin (), superpoints.end ()) + 1;
  std::vector<std::vector<std::vector<double>>> r (scales.size ()); // scale, superpoint, class
  for (std::size_t s = 0; s < scales.size (); ++s) {
    const merging::EmbeddingMatrix e = unitRows (field.embed (points, scales[s]));
    std::vector<std::vector<double>> mean (std::size_t (nsp), std::vector<double> (std::size_t (D), 0.0));
    for (std::size_t i = 0; i < points.size (); ++i)
      if (superpoints[i] >= 0)
        for (int d = 0; d < D; ++d)
          mean[std::size_t (superpoints[i])][std::size_t (d)] += e (Eigen::Index (i), d);
    r[s].assign (std::size_t (nsp), std::vector<double> (std::size_t (C), -1.0));
    for (int sp = 0; sp < nsp; ++sp) {
      double n2 = 0;
      for (double v : mean[std::size_t (sp)])
        n2 += v * v;
      if (n2 == 0)
        continue;
      std::vector<float> u (static_cast<std::size_t> (D));
      for (int d = 0; d < D; ++d)
        u[std::size_t (d)] = float (mean[std::size_t (sp)][std::size_t (d)] / std::sqrt (n2));
      for (int c = 0; c < C; ++c)
        r[s][std::size_t (sp)][std::size_t (c)] = relevancyTwin (u.data (), q.row (c).data (), neg, D, tau);
    }
  }
  std::vector<std::size_t> best (std::size_t (C), 0);
  for (int c = 0; c < C; ++c) {
    double best_val = -2;
    for (std::size_t s = 0; s < scales.size (); ++s) {
      double mx = -2;
      for (int sp = 0; sp < nsp; ++sp)
        mx = std::max (mx, r[s][std::size_t (sp)][std::size_t (c)]);
      if (mx > best_val) {
        best_val = mx;
        best[std::size_t (c)] = s;
      }
    }
  }
  TwinLabels t;
  for (std::size_t i = 0; i < points.size (); ++i) {
    if (superpoints[i] < 0) {
      t.labels.push_back (-1);
      t.margin.push_back (1.0);
      continue;
    }
    std::vector<double> v (static_cast<std::size_t> (C));
    for (int c = 0; c < C; ++c)
      v[std::size_t (c)] = r[best[std::size_t (c)]][std::size_t (superpoints[i])][std::size_t (c)];
    t.push (v);
  }
  return t;
}

/** The run's labels equal the twin's wherever the twin's winner is clear; the unclear points are
  * few. */
void
expectTwin (const std::vector<int>& labels, const TwinLabels& twin, const std::string& what)
{
  ASSERT_EQ (labels.size (), twin.labels.size ()) << what;
  std::size_t clear_mismatch = 0, unclear = 0;
  for (std::size_t i = 0; i < labels.size (); ++i) {
    if (twin.margin[i] < 1e-4) {
      ++unclear;
      continue;
    }
    clear_mismatch += labels[i] != twin.labels[i];
  }
  EXPECT_EQ (clear_mismatch, 0u) << what << ": labels differ from the brute-force twin's";
  EXPECT_LE (unclear, labels.size () / 50) << what << ": too many near-ties to compare";
}

/** The training curve of a run folder's field (stages.json). */
nlohmann::json
trainCurve (const std::string& dir)
{
  return nlohmann::json::parse (readFile (dir + "/stages.json"))["train"]["curve"];
}
} // namespace

TEST (Pipeline, EveryRowEndToEndAgainstItsRecipeAndABruteForceTwin)
{
  // Every row of doc/baselines.md on a tiny scene (120 steps: RGB to 30, + language to 70, then
  // + consistency and density): each recipe by what the training did (its stage schedule and
  // losses, hand-computed from the schedule), each readout against a brute-force twin computed
  // from the run folder's files, and the rows that share a field training it once.
  const Rows rows;
  const double tau = 10.0;
  auto stages = [] (const Rows::Run& r) { return r.report["stages"]["train"]["per_stage"]; };
  auto steps = [] (const nlohmann::json& per_stage, const char* k) {
    return per_stage.contains (k) ? per_stage[k]["steps"].get<int> () : 0;
  };

  // spnerf and w/o affinity: one field (the second run skips the training).
  const auto full = rows.run ("full", "spnerf", "none");
  const auto noaff = rows.run ("full", "spnerf", "no-affinity");
  EXPECT_FALSE (trainSkipped (full.report));
  EXPECT_TRUE (trainSkipped (noaff.report));
  EXPECT_EQ (steps (stages (full), "rgb"), 30);                 // steps 0-29
  EXPECT_EQ (steps (stages (full), "language"), 40);            // 30-69
  EXPECT_EQ (steps (stages (full), "consistency_density"), 50); // 70-119
  const nlohmann::json full_curve = trainCurve (rows.dir ("full"));
  double full_cons = 0;
  for (const auto& e : full_curve)
    full_cons += e["stage"] == 3 ? e["loss_consistency"].get<double> () : 0.0;
  EXPECT_GT (full_cons, 0.0) << "stage 3 without the consistency loss";
  expectTwin (full.labels, mergeTwin (rows.dir ("full"), true, 5, 1.0, false, tau), "spnerf");
  expectTwin (noaff.labels, mergeTwin (rows.dir ("full"), false, 5, 1.0, false, tau), "spnerf w/o affinity");

  // w/o consistency and w/o both: another field (the same schedule, no L_c_batch), shared by the two.
  const auto nocons = rows.run ("nocons", "spnerf", "no-consistency");
  const auto noboth = rows.run ("nocons", "spnerf", "no-both");
  EXPECT_FALSE (trainSkipped (nocons.report));
  EXPECT_TRUE (trainSkipped (noboth.report));
  EXPECT_EQ (steps (stages (nocons), "consistency_density"), 50);
  for (const auto& e : trainCurve (rows.dir ("nocons")))
    EXPECT_EQ (e["loss_consistency"].get<double> (), 0.0) << "step " << e["step"];
  expectTwin (nocons.labels, mergeTwin (rows.dir ("nocons"), true, 5, 1.0, false, tau), "spnerf w/o consistency");
  expectTwin (noboth.labels, mergeTwin (rows.dir ("nocons"), false, 5, 1.0, false, tau), "spnerf w/o both");

  // The LERF recipe: the language loss from step 0, nothing else; both LERF rows share a training.
  const auto lerf_pw = rows.run ("lerf", "lerf-pointwise", "none");
  const auto lerf_rp = rows.run ("lerf", "lerf-render-project", "none");
  EXPECT_FALSE (trainSkipped (lerf_pw.report));
  EXPECT_TRUE (trainSkipped (lerf_rp.report));
  EXPECT_EQ (stages (lerf_pw), (nlohmann::json{{"language", stages (lerf_pw)["language"]}}));
  EXPECT_EQ (steps (stages (lerf_pw), "language"), 120);
  const nlohmann::json lerf_curve = trainCurve (rows.dir ("lerf"));
  ASSERT_FALSE (lerf_curve.empty ());
  EXPECT_NE (lerf_curve[0]["loss_language"].get<double> (), 0.0) << "no language loss at the first steps";
  for (const auto& e : lerf_curve)
    EXPECT_EQ (e["loss_consistency"].get<double> (), 0.0) << "step " << e["step"];
  EXPECT_EQ (lerf_pw.report["train_config"]["language_lr_decay_steps"], 16); // 2/15 of the 120 steps
  const io::PlyMesh cloud = io::readPly (rows.dir ("lerf") + "/labeled.ply");
  // LERF's field (the sizes here are the test's; the recipe's own: Methods.LerfRecipeKeys) and
  // its readout: 30 network scale inputs evenly over [0, 1.5] (lerf.py get_max_across).
  const nlohmann::json& ltc = lerf_pw.report["train_config"];
  EXPECT_EQ (ltc["language_per_sample_normalization"], true);
  EXPECT_EQ (ltc["language_samples_per_ray"], 24);
  EXPECT_EQ (ltc["scale_convention"], "lerf");
  const std::vector<float> lerf_scales = lerf_pw.report["baseline_params"]["scale_inputs"].get<std::vector<float>> ();
  ASSERT_EQ (lerf_scales.size (), 30u);
  for (std::size_t k = 0; k < 30; ++k)
    EXPECT_NEAR (lerf_scales[k], 1.5 * double (k) / 29.0, 1e-6);
  expectTwin (lerf_pw.labels, pointwiseTwin (rows.dir ("lerf"), cloud.positions, lerf_scales, tau, true),
              "lerf pointwise");
  // The same readout of the SPNeRF field (the full run's, not retrained).
  const auto spnerf_pw = rows.run ("full", "pointwise", "none");
  EXPECT_TRUE (trainSkipped (spnerf_pw.report));
  expectTwin (spnerf_pw.labels,
              pointwiseTwin (rows.dir ("full"), cloud.positions,
                             spnerf_pw.report["baseline_params"]["scales"].get<std::vector<float>> (), tau),
              "pointwise (SPNeRF field)");
  // The same field voted per superpoint as fusion2d superpoints votes (the diagnostic readout).
  const auto spnerf_pws = rows.run ("full", "pointwise-superpoints", "none");
  EXPECT_TRUE (trainSkipped (spnerf_pws.report));
  expectTwin (spnerf_pws.labels,
              pointwiseSuperpointsTwin (rows.dir ("full"), cloud.positions,
                                        eval::readLabelFile (rows.dir ("full") + "/cache/superpoints.txt"),
                                        spnerf_pws.report["baseline_params"]["scales"].get<std::vector<float>> (), tau),
              "pointwise-superpoints (SPNeRF field)");

  // fusion2d superpoints: no training; the vote gives one label per superpoint.
  const auto fsp = rows.run ("fusion", "fusion2d-superpoints", "none");
  EXPECT_EQ (fsp.report["recipe"], "none");
  EXPECT_FALSE (fsp.report["stages"].contains ("train"));
  const auto sp = eval::readLabelFile (rows.dir ("fusion") + "/cache/superpoints.txt");
  const auto fsp_aff = rows.run ("fusion", "fusion2d-superpoints", "none",
                                 {{"baseline", {{"superpoint_affinity", true}}},
                                  {"merge", {{"affinity_scaling", "weighted"}, {"affinity_weight", 4.0}}}});
  for (const auto* run : {&fsp, &fsp_aff}) {
    std::map<int, int> label_of;
    for (std::size_t i = 0; i < sp.size (); ++i)
      if (sp[i] >= 0 && run->labels[i] >= 0) {
        const auto it = label_of.emplace (sp[i], run->labels[i]).first;
        EXPECT_EQ (it->second, run->labels[i]) << "superpoint " << sp[i];
      }
    EXPECT_GT (label_of.size (), 5u);
  }
  EXPECT_GT (differing (fsp.labels, fsp_aff.labels), 0) << "the vote's affinity changed no label";

  // merge.affinity_weight: in the paper's scaling eq. 10 multiplies every class by w, so w = 3
  // gives w = 1's labels; in the weighted one it re-ranks (twin), and w = 1 is the paper's.
  const auto paper_w3 = rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_weight", 3.0}}}});
  EXPECT_EQ (paper_w3.labels, full.labels);
  const auto weighted_w1 =
      rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_weight", 1.0}, {"affinity_scaling", "weighted"}}}});
  EXPECT_EQ (weighted_w1.labels, full.labels);
  const auto weighted_w3 =
      rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_weight", 3.0}, {"affinity_scaling", "weighted"}}}});
  EXPECT_TRUE (trainSkipped (weighted_w3.report));
  expectTwin (weighted_w3.labels, mergeTwin (rows.dir ("full"), true, 5, 3.0, true, tau), "spnerf, weighted w = 3");
  EXPECT_THROW (rows.run ("full", "spnerf", "none", {{"merge", {{"affinity_scaling", "odd"}}}}), InputError);
  EXPECT_THROW (rows.run ("lerf", "lerf-pointwise", "no-consistency"), InputError);
}

TEST (Methods, LerfRecipeKeys)
{
  // The "lerf" recipe of the registry against LERF's source values (kerrj/lerf lerf.py,
  // lerf_field.py; doc/baselines.md), written here by hand.
  const pipeline::TrainingRecipe& r = pipeline::trainingRecipe ("lerf");
  language::LanguageTrainerConfig c;
  c.steps = 3000;
  c.language_start = 600;
  r.apply (c, {});
  EXPECT_EQ (c.language_start, 0);
  EXPECT_EQ (c.consistency_start, 3000);
  EXPECT_FALSE (c.use_consistency);
  EXPECT_EQ (c.density_weight, 0.f);
  EXPECT_EQ (c.language_loss.type, language::LanguageLossType::Huber);
  EXPECT_FLOAT_EQ (c.language_loss.weight, 0.1f);
  EXPECT_FLOAT_EQ (c.language_loss.delta, 1.25f);
  EXPECT_EQ (c.language_lr_decay_steps, 400); // 4000 of 30000 steps
  EXPECT_TRUE (c.language_loss.per_sample_normalization);
  EXPECT_EQ (c.language_samples_per_ray, 24);
  EXPECT_EQ (c.scale_convention, language::LanguageTrainerConfig::ScaleConvention::Lerf);
  ASSERT_EQ (c.language.grids.size (), 2u);
  for (const auto& g : c.language.grids) {
    EXPECT_EQ (g.n_levels, 12);
    EXPECT_EQ (g.n_features_per_level, 8);
    EXPECT_EQ (g.log2_hashmap_size, 19);
  }
  EXPECT_EQ (c.language.grids[0].base_resolution, 16);
  EXPECT_EQ (c.language.grids[0].max_resolution, 128);
  EXPECT_EQ (c.language.grids[1].base_resolution, 128);
  EXPECT_EQ (c.language.grids[1].max_resolution, 512);
  EXPECT_EQ (c.language.n_neurons, 256);
  EXPECT_EQ (c.language.n_hidden_layers, 4);

  // Keys the configuration gives are kept, unless the recipe forces them.
  language::LanguageTrainerConfig d;
  d.steps = 300;
  d.language_start = 50;
  d.language_samples_per_ray = 8;
  d.language.n_neurons = 32;
  d.language.grids.resize (1);
  d.language.grids[0].n_levels = 3;
  r.apply (d, {"train.language_start", "train.language_samples_per_ray", "train.language.grids",
               "train.language.network.n_neurons"});
  EXPECT_EQ (d.language_start, 0) << "forced";
  EXPECT_EQ (d.language_samples_per_ray, 8);
  EXPECT_EQ (d.language.n_neurons, 32);
  EXPECT_EQ (d.language.n_hidden_layers, 4);
  ASSERT_EQ (d.language.grids.size (), 1u);
  EXPECT_EQ (d.language.grids[0].n_levels, 3);
  EXPECT_EQ (d.language_lr_decay_steps, 40);
}

namespace
{
/** Which of the cached stages a run computed (false: skipped as up to date). */
std::map<std::string, bool>
computed (const nlohmann::json& report)
{
  std::map<std::string, bool> out;
  for (const char* s : {"superpoints", "train", "embeddings"})
    out[s] = report["stages"].contains (s) && !report["stages"][s].value ("skipped", true);
  return out;
}

std::map<std::string, bool>
expectComputed (bool superpoints, bool train, bool embeddings)
{
  return {{"superpoints", superpoints}, {"train", train}, {"embeddings", embeddings}};
}
} // namespace

TEST (Pipeline, StagesRerunExactlyWhenWhatTheyReadChanges)
{
  // A tiny scene on disk; each change below is made to the scene or the config of the run
  // before it, and the next run must recompute the first stage that reads the changed thing
  // and every stage after it, and nothing else.
  const std::string root = test::makeTempDir ("pipeline_keys");
  const std::string scene = root + "/scene";
  simulation::SyntheticSceneConfig sc;
  sc.width = 48;
  sc.height = 36;
  sc.views = 6;
  sc.points = 2500;
  sc.seed = 4;
  simulation::writeSyntheticScene (simulation::generateSyntheticScene (sc), scene);
  nlohmann::json config = nlohmann::json::parse (R"({
    "train": {"steps": 12, "language_start": 4, "consistency_start": 8, "language_rays_per_batch": 64,
              "consistency_pairs": 64, "trainer": {"rays_per_batch": 64, "occupancy_resolution": 32},
              "radiance": {"encoding": {"n_levels": 4, "log2_hashmap_size": 12}},
              "language": {"grids": [{"n_levels": 2, "log2_hashmap_size": 10}, {"n_levels": 2, "log2_hashmap_size": 10}]}},
    "simulated": {"preset": "v1", "dim": 8}})");
  auto spec = [&] () {
    nlohmann::json j = config;
    j["run"] = {{"scene_dir", scene},
                {"format", "synthetic"},
                {"features", "simulated"},
                {"out", root + "/out"},
                {"no_renders", true},
                {"checkpoint_every", 0},
                {"seed", 1}};
    return pipeline::RunSpec::fromJson (j, "test");
  };
  auto run = [&] () {
    std::ostringstream log;
    pipeline::runSegmentation (spec (), log);
    return computed (nlohmann::json::parse (readFile (root + "/out/report.json")));
  };
  const std::string frame = scene + "/demo/results/frame000002.jpg";
  const std::string depth = scene + "/demo/results/depth000004.png";
  const std::string label = scene + "/demo/labels/label000001.png";
  const std::string cam = scene + "/cam_params.json";
  const std::string traj = scene + "/demo/traj.txt";
  const std::string cloud = scene + "/points.ply";
  for (const std::string& f : {frame, depth, label, cam, traj, cloud})
    ASSERT_TRUE (isRegularFile (f)) << f;

  EXPECT_EQ (run (), expectComputed (true, true, true));
  EXPECT_EQ (run (), expectComputed (false, false, false)) << "nothing changed";

  io::ImageRGB8 rgb = io::readImageRGB8 (frame); // an image file
  rgb.at (3, 3, 0) = std::uint8_t (rgb.at (3, 3, 0) ^ 0x80);
  io::writeJPEG (frame, rgb);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a colour image";

  io::ImageGray16 d = io::readImageGray16 (depth); // a depth file
  d.data[d.data.size () / 2] = std::uint16_t (d.data[d.data.size () / 2] + 100);
  io::writePNG (depth, d);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a depth image";

  io::ImageGray16 l = io::readImageGray16 (label); // a label image (the simulated features read them)
  l.data[0] = std::uint16_t (l.data[0] == 1 ? 2 : 1);
  io::writePNG (label, l);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a label image";

  for (const char* key : {"fx", "cy"}) { // the intrinsics (the stale field of issue 24)
    nlohmann::json c = nlohmann::json::parse (readFile (cam));
    c["camera"][key] = c["camera"][key].get<double> () * 1.01;
    writeTextFileAtomic (cam, c.dump (2));
    EXPECT_EQ (run (), expectComputed (false, true, true)) << "intrinsic " << key;
  }

  std::istringstream lines (readFile (traj)); // a pose: the x translation of the third frame
  std::string t, row;
  for (int k = 0; std::getline (lines, row); ++k) {
    if (k == 2) {
      std::istringstream is (row);
      std::vector<double> v ((std::istream_iterator<double> (is)), std::istream_iterator<double> ());
      ASSERT_EQ (v.size (), 16u) << row;
      v[3] += 1e-3;
      row.clear ();
      for (double x : v)
        row += (row.empty () ? "" : " ") + std::to_string (x);
    }
    t += row + "\n";
  }
  writeTextFileAtomic (traj, t);
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "a pose";

  io::PlyMesh m = io::readPly (cloud); // the cloud
  m.positions[10].x () += 1e-3f;
  io::writePly (cloud, m);
  EXPECT_EQ (run (), expectComputed (true, true, true)) << "the cloud";

  config["superpoints"]["min_segment_size"] = 15; // a key of each stage's section
  EXPECT_EQ (run (), expectComputed (true, true, true)) << "superpoints.min_segment_size";
  config["train"]["trainer"]["lr"] = 0.02;
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "train.trainer.lr";
  config["simulated"]["view_noise"] = 0.2;
  EXPECT_EQ (run (), expectComputed (false, true, true)) << "simulated.view_noise";
  config["merge"]["samples_per_superpoint"] = 16;
  EXPECT_EQ (run (), expectComputed (false, false, true)) << "merge.samples_per_superpoint";
  config["merge"]["temperature"] = 5.0; // read by the merging only, which is not cached
  EXPECT_EQ (run (), expectComputed (false, false, false)) << "merge.temperature";
}

namespace
{
/** Values to try for a key whose value is v: each a change the key's table may accept. */
std::vector<nlohmann::json>
perturbations (const nlohmann::json& v)
{
  using json = nlohmann::json;
  if (v.is_boolean ())
    return {!v.get<bool> ()};
  if (v.is_number_integer ()) {
    const long long x = v.get<long long> ();
    return {x + 1, x * 2, x - 1, 1, 2};
  }
  if (v.is_number ()) {
    const double x = v.get<double> ();
    return {x * 1.5 + 0.01, x * 0.5, x + 1.0, 0.5};
  }
  if (v.is_string ())
    return {"weighted", "mean", "huber", "raw", "hard", "v1", "office", "synthetic"};
  if (v.is_array () && !v.empty () && v[0].is_number ()) {
    json a = v;
    a[0] = a[0].get<double> () * 0.5 + (a[0].is_number_integer () ? 1 : 0.01);
    if (v[0].is_number_integer ())
      a[0] = v[0].get<long long> () + 1;
    return {a};
  }
  if (v.is_null ())
    return {1, 2, 0.5, true, json::array ({2, 4}), "sofa"};
  return {};
}
} // namespace

TEST (Pipeline, EveryConfigKeyChangesTheKeyOfTheStagesThatReadIt)
{
  // For every key of the stage sections: a change of it changes the key of the first cached
  // stage that reads it (superpoints: superpoints.*; train: train.*, simulated.* with simulated
  // features; embeddings: merge.samples_per_superpoint) and of every stage after it, and no
  // earlier stage's; a key no cached stage reads changes none.
  const std::string root = test::makeTempDir ("pipeline_every_key");
  simulation::SyntheticSceneConfig sc;
  sc.width = 32;
  sc.height = 24;
  sc.views = 4;
  sc.points = 800;
  simulation::writeSyntheticScene (simulation::generateSyntheticScene (sc), root + "/scene");
  const nlohmann::json run = {
      {"scene_dir", root + "/scene"}, {"format", "synthetic"}, {"features", "simulated"}, {"out", root + "/out"}};
  std::ostringstream log;
  const pipeline::RunSpec base = pipeline::RunSpec::fromJson ({{"run", run}}, "test");
  const auto base_keys = pipeline::stageKeys (base, log);
  ASSERT_EQ (base_keys.size (), 3u);
  const std::vector<std::string> order = {"superpoints", "train", "embeddings"};
  auto firstStage = [] (const std::string& key) -> std::string {
    if (key.rfind ("superpoints.", 0) == 0)
      return "superpoints";
    if (key.rfind ("train.", 0) == 0 || key.rfind ("simulated.", 0) == 0)
      return "train";
    if (key == "merge.samples_per_superpoint")
      return "embeddings";
    return ""; // merge.*, baseline.*, clip.* (simulated features), renders.*: no cached stage
  };
  const nlohmann::json written = base.toJson ();
  int checked = 0;
  std::vector<std::string> unchanged;
  for (const std::string& key : pipeline::RunSpec::keys ()) {
    if (key.rfind ("run.", 0) == 0 || key.rfind ("demo.", 0) == 0)
      continue; // the command line's keys: below
    std::string pointer = "/" + key;
    const std::size_t brackets = pointer.find ("[]");
    std::replace (pointer.begin (), pointer.end (), '.', '/');
    std::string set_at = pointer;        // the key set in the run's sections: the key, or its whole array
    if (brackets != std::string::npos) { // "train/language/grids[]/n_levels": the first element's
      set_at = pointer.substr (0, brackets);
      pointer.replace (brackets, 2, "/0");
    }
    const nlohmann::json::json_pointer at (pointer), set (set_at);
    bool done = false;
    for (const nlohmann::json& value : perturbations (written.at (at))) {
      // only this key set (every key set would be every key given)
      nlohmann::json changed = written;
      changed[at] = value;
      nlohmann::json sections = nlohmann::json::object ();
      sections[set] = changed.at (set);
      sections["run"] = run;
      std::map<std::string, std::string> keys;
      try {
        const pipeline::RunSpec spec = pipeline::RunSpec::fromJson (sections, "test");
        if (spec.toJson ().at (at) == written.at (at))
          continue;
        keys = pipeline::stageKeys (spec, log);
      }
      catch (const InputError&) { // a value the key's table or the run refuses
        continue;
      }
      const std::string first = firstStage (key);
      bool after = false;
      for (const std::string& stage : order) {
        after = after || stage == first;
        EXPECT_EQ (keys[stage] != base_keys.at (stage), after)
            << key << " = " << value.dump () << ": the " << stage << " stage's key "
            << (after ? "did not change" : "changed");
      }
      done = true;
      ++checked;
      break;
    }
    if (!done)
      unchanged.push_back (key);
  }
  std::string list;
  for (const auto& k : unchanged)
    list += " " + k;
  std::printf ("%d keys changed and checked; no accepted change for:%s\n", checked, list.c_str ());
  EXPECT_GE (checked, 120);

  // The command line's keys that the stages read, by hand.
  auto keysWith = [&] (const nlohmann::json& change) {
    nlohmann::json r = run;
    for (const auto& kv : change.items ())
      r[kv.key ()] = kv.value ();
    return pipeline::stageKeys (pipeline::RunSpec::fromJson ({{"run", r}}, "test"), log);
  };
  for (const auto& change : {nlohmann::json{{"seed", 9}}, nlohmann::json{{"feature_views", 2}},
                             nlohmann::json{{"stride", 2}}, nlohmann::json{{"max_frames", 3}},
                             nlohmann::json{{"holdout_every", 2}}, nlohmann::json{{"ablation", "no-consistency"}}}) {
    const auto k = keysWith (change);
    EXPECT_EQ (k.at ("superpoints"), base_keys.at ("superpoints")) << change.dump ();
    EXPECT_NE (k.at ("train"), base_keys.at ("train")) << change.dump ();
    EXPECT_NE (k.at ("embeddings"), base_keys.at ("embeddings")) << change.dump ();
  }
  const auto lerf = keysWith ({{"method", "lerf-pointwise"}}); // another recipe: another field
  EXPECT_NE (lerf.at ("train"), base_keys.at ("train"));
  const auto readout = keysWith ({{"method", "pointwise"}}); // the same field read another way
  EXPECT_EQ (readout.at ("train"), base_keys.at ("train"));
  EXPECT_EQ (keysWith ({{"no_renders", true}}), base_keys);
}

TEST (Pipeline, MissingInputsAreInputErrorsAndLeaveNoOutputs)
{
  const std::string root = test::makeTempDir ("pipeline_bad");
  nlohmann::json j = {
      {"run", {{"scene_dir", root + "/no_such_scene"}, {"out", root + "/out"}, {"features", "simulated"}}}};
  std::ostringstream log;
  EXPECT_THROW (pipeline::runSegmentation (pipeline::RunSpec::fromJson (j), log), InputError);
  EXPECT_FALSE (isRegularFile (root + "/out/labels.txt"));
  EXPECT_FALSE (isRegularFile (root + "/out/report.json"));
  j["run"].erase ("out");
  EXPECT_THROW (pipeline::runSegmentation (pipeline::RunSpec::fromJson (j), log), InputError);
}
