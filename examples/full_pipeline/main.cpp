// The SPNeRF pipeline composed from its PCL-style stages over
// pcl::PointCloud<pcl::PointXYZRGBNormal>:
//   SupervoxelGraphCut → LanguageFieldEstimator → AffinityMerger
// on a small generated demo scene with the SIMULATED feature extractor (real CLIP features
// come from clip::PyramidFeatureExtractor and open_clip weights, see doc/clip.md).
// Writes OUT/field.bin, OUT/text_embeddings.bin and OUT/points.ply for examples/query_field.
#include <pcl/point_types.h>
#include <pcl/spnerf/affinity_merger.h>
#include <pcl/spnerf/eval/metrics.h>
#include <pcl/spnerf/features/simulated_extractor.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/io/synthetic_scene.h>
#include <pcl/spnerf/language_field_estimator.h>
#include <pcl/spnerf/pipeline/text_embeddings.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>

#include <cstdio>
#include <string>

using namespace pcl::spnerf;
using PointT = pcl::PointXYZRGBNormal;

int
main (int argc, char** argv)
{
  if (argc != 2) {
    std::fprintf (stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];

  // A small scene: posed RGB + label images and a labelled cloud with normals.
  io::SyntheticSceneConfig sc;
  sc.width = 64;
  sc.height = 48;
  sc.views = 12;
  sc.points = 6000;
  const io::SyntheticScene scene = io::generateSyntheticScene (sc);
  pcl::PointCloud<PointT>::Ptr cloud (new pcl::PointCloud<PointT>);
  for (std::size_t i = 0; i < scene.cloud.size (); ++i) {
    PointT p;
    p.getVector3fMap () = scene.cloud.positions[i];
    p.getNormalVector3fMap () = scene.cloud.normals[i];
    p.r = scene.cloud.colors[i][0], p.g = scene.cloud.colors[i][1], p.b = scene.cloud.colors[i][2];
    cloud->push_back (p);
  }

  // 1. Superpoints.
  SupervoxelGraphCut<PointT, PointT> cut;
  cut.setInputCloud (cloud);
  cut.setInputNormals (cloud);
  std::vector<pcl::PointIndices> superpoints;
  cut.segment (superpoints);

  // 2. The language field, supervised by (simulated) CLIP features of the views.
  SimulatedFeatureParams fp;
  fp.dim = 64;
  auto features = std::make_shared<SimulatedFeatureExtractor> (int (scene.class_names.size ()), fp);
  language::LanguageTrainerConfig tc;
  tc.language.out_dim = fp.dim;
  tc.steps = 60; // a real scene wants thousands (doc/parameters.md)
  tc.language_start = 15;
  tc.consistency_start = 35;
  tc.trainer.rays_per_batch = 512;
  tc.language_rays_per_batch = 256;
  tc.radiance.encoding.log2_hashmap_size = 15;
  for (auto& g : tc.language.grids)
    g.log2_hashmap_size = 14;
  LanguageFieldEstimator<PointT> estimator;
  estimator.setInputCloud (cloud);
  estimator.setSuperpoints (superpoints);
  estimator.setPosedImages (io::toPosedImageSet (scene));
  estimator.setFeatureExtractor (features);
  estimator.setConfig (tc);
  estimator.setProgressCallback ([] (const language::LanguageTrainStats& s) {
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
  merger.setScales (estimator.getQueryScales ());
  merger.setQueries (features->textEmbeddings ());
  merger.setNegatives (features->negativeEmbeddings ());
  std::vector<int> labels;
  merger.segment (labels);

  eval::ConfusionMatrix cm (int (scene.class_names.size ()));
  cm.setNoFeatureLabels ({-1});
  cm.add (std::vector<int> (scene.cloud.labels.begin (), scene.cloud.labels.end ()), labels);
  const eval::Metrics m = eval::computeMetrics (cm, eval::Protocol::OpenNeRF);
  std::printf ("%zu superpoints, mIoU %.1f%%, mAcc %.1f%% (simulated features)\n", superpoints.size (), 100 * m.miou,
               100 * m.macc);

  // Save what a later query needs.
  field.save (out + "/field.bin");
  pipeline::TextEmbeddings text;
  text.model = "simulated:" + features->identity ();
  text.names = scene.class_names;
  text.classes = features->textEmbeddings ();
  text.negative_names = pipeline::canonicalNegatives ();
  text.negatives = features->negativeEmbeddings ();
  text.save (out + "/text_embeddings.bin");
  io::writePly (out + "/points.ply", scene.cloud);
  return 0;
}
