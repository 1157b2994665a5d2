// The SPNeRF pipeline composed from its PCL-style stages over
// pcl::PointCloud<pcl::PointXYZRGBNormal>:
//   SupervoxelGraphCut → LanguageFieldEstimator → LanguageField → AffinityMerger
// with the SIMULATED feature extractor (real CLIP features come from the clip:: extractors and
// open_clip weights, see doc/clip.md). These are the calls pcl_spnerf_segment makes (without its
// stage cache, checkpoints and reports): on the same scene, config and seed both write the same
// labels.txt (tests/apps/test_segment_app.sh compares them byte for byte).
//
//   full_pipeline OUT_DIR                                    a small scene generated in memory
//   full_pipeline OUT_DIR SCENE_DIR [CONFIG.json [SEED]]     a synthetic-format scene folder
//                                                            (pcl_spnerf_segment --demo D --scene-only)
// Writes OUT/labels.txt, OUT/field.bin, OUT/text_embeddings.bin, OUT/classes.txt and
// OUT/labeled.ply: the files of a run folder examples/query_field reads (pipeline::RunFolder).
#include <pcl/Vertices.h>
#include <pcl/point_types.h>
#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/simulation/simulated_extractor.h>
#include <pcl/spnerf/io/dataset.h>
#include <pcl/spnerf/io/pcl_cloud.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/simulation/synthetic_scene.h>
#include <pcl/spnerf/language_field_estimator.h>
#include <pcl/spnerf/pipeline/run_spec.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <cstdio>
#include <exception>
#include <sstream>
#include <string>

using namespace pcl::spnerf;
using PointT = pcl::PointXYZRGBNormal;

int
main (int argc, char** argv)
try {
  if (argc < 2 || argc > 5) {
    std::fprintf (stderr, "usage: %s OUT_DIR [SCENE_DIR [CONFIG.json [SEED]]]\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  const std::uint64_t seed = argc > 4 ? std::stoull (argv[4]) : 0;

  // The scene: posed RGB + label images and a labelled cloud with normals.
  io::PlyMesh mesh;
  io::PosedImageSet images;
  std::vector<std::string> class_names;
  nlohmann::json config_json;
  if (argc > 2) {
    const io::Scene scene = io::loadScene (argv[2], io::DatasetFormat::Synthetic);
    mesh = io::readPointCloud (scene.cloud_path);
    images = scene.images;
    class_names = io::readClassNames (scene.class_names_path);
    config_json = argc > 3 ? nlohmann::json::parse (readFile (argv[3], 1 << 24)) : nlohmann::json::object ();
  }
  else {
    simulation::SyntheticSceneConfig sc;
    sc.width = 64;
    sc.height = 48;
    sc.views = 12;
    sc.points = 6000;
    const simulation::SyntheticScene scene = simulation::generateSyntheticScene (sc);
    mesh = scene.cloud;
    images = simulation::toPosedImageSet (scene);
    class_names = scene.class_names;
    // a short schedule and small features (a real scene wants thousands of steps, doc/parameters.md)
    config_json = nlohmann::json::parse (R"({"simulated": {"dim": 64},
      "train": {"steps": 60, "language_start": 15, "consistency_start": 35, "language_rays_per_batch": 256,
                "trainer": {"rays_per_batch": 512}, "radiance": {"encoding": {"log2_hashmap_size": 15}},
                "language": {"grids": [{"log2_hashmap_size": 14}, {"log2_hashmap_size": 14}]}}})");
  }
  // The settings, parsed as pcl_spnerf_segment parses them (the run specification,
  // doc/parameters.md): the stage sections and the run's seed.
  nlohmann::json spec_json = config_json;
  spec_json["run"] = {{"seed", seed}, {"features", "simulated"}};
  const pipeline::RunSpec cfg = pipeline::RunSpec::fromJson (spec_json, argc > 3 ? argv[3] : "config");
  const pcl::PointCloud<PointT>::Ptr cloud = io::toPointCloud<PointT> (mesh);

  // 1. Superpoints.
  SupervoxelGraphCut<PointT, PointT> cut;
  cut.setInputCloud (cloud);
  if (!mesh.normals.empty ())
    cut.setInputNormals (cloud);
  if (mesh.hasFaces ()) { // a mesh: its graph instead of the k-NN one
    cut.setPolygons (io::toPolygons (mesh));
  }
  cfg.superpoints.applyTo (cut);
  std::vector<pcl::PointIndices> superpoints;
  cut.segment (superpoints);

  // 2. The language field, supervised by (simulated) CLIP features of the views.
  auto features = std::make_shared<simulation::SimulatedFeatureExtractor> (class_names, cfg.simulated);
  language::LanguageTrainerConfig tc = cfg.train;
  if (!cfg.isSet ("train.language.out_dim"))
    tc.language.out_dim = features->dim ();
  LanguageFieldEstimator<PointT> estimator;
  estimator.setInputCloud (cloud);
  estimator.setSuperpoints (superpoints);
  estimator.setPosedImages (images);
  estimator.setFeatureExtractor (features);
  estimator.setConfig (tc);
  estimator.setProgressCallback ([&] (const language::LanguageTrainStats& s) {
    if (s.step % 20 == 0)
      std::printf ("step %lld  stage %d  psnr %.1f\n", static_cast<long long> (s.step), s.stage, s.psnr);
    return true;
  });
  LanguageField field;
  estimator.compute (field);

  // 3. Labels per superpoint: relevancy against the canonical negatives, affinity merging.
  AffinityMerger<PointT> merger;
  merger.setInputCloud (cloud);
  merger.setSuperpoints (superpoints);
  merger.setEmbeddingFunction (field.embedFunction ());
  merger.setSamplesPerSuperpoint (cfg.merge.samples_per_superpoint);
  merger.setScales (estimator.getQueryScales ());
  merger.setParams (cfg.merge.toParams ());
  merger.setQueries (features->textEmbeddings ());
  merger.setNegatives (features->negativeEmbeddings (int (merging::canonicalNegatives ().size ())));
  std::vector<int> labels;
  merger.segment (labels);

  if (!mesh.labels.empty ()) {
    eval::ConfusionMatrix cm (int (class_names.size ()));
    cm.setNoFeatureLabels ({-1});
    cm.add (std::vector<int> (mesh.labels.begin (), mesh.labels.end ()), labels);
    const eval::Metrics m = eval::computeMetrics (cm, eval::Protocol::OpenNeRF);
    std::printf ("%zu superpoints, mIoU %.1f%%, mAcc %.1f%% (simulated features)\n", superpoints.size (), 100 * m.miou,
                 100 * m.macc);
  }

  // Save the labels and what a later query needs.
  std::ostringstream os;
  for (int l : labels)
    os << l << "\n";
  writeTextFileAtomic (out + "/labels.txt", os.str ());
  field.save (out + "/field.bin");
  merging::TextEmbeddings text;
  text.model = "simulated:" + features->identity ();
  text.names = class_names;
  text.classes = features->textEmbeddings ();
  text.negative_names = merging::canonicalNegatives ();
  text.negatives = features->negativeEmbeddings (int (merging::canonicalNegatives ().size ()));
  text.save (out + "/text_embeddings.bin");
  std::string names;
  for (const auto& n : class_names)
    names += n + "\n";
  writeTextFileAtomic (out + "/classes.txt", names);
  io::PlyMesh labeled = mesh;
  labeled.labels.assign (labels.begin (), labels.end ());
  io::writePly (out + "/labeled.ply", labeled);
  return 0;
}
catch (const std::exception& e) {
  std::fprintf (stderr, "error: %s\n", e.what ());
  return 2;
}
