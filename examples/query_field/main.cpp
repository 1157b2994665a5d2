// Querying a saved LanguageField: open a run folder (pcl_spnerf_segment's OUT_DIR, or
// examples/full_pipeline's), load its field.bin, embed its cloud's points at a scale, and score a
// text against LERF's canonical negatives (eq. 6-7) — no training, no images.
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/relevancy.h>
#include <pcl/spnerf/merging/text_embeddings.h>
#include <pcl/spnerf/pipeline/run_folder.h>

#include <algorithm>
#include <cstdio>
#include <string>

using namespace pcl::spnerf;

int
main (int argc, char** argv)
{
  if (argc != 3) {
    std::fprintf (stderr, "usage: %s RUN_DIR CLASS\n", argv[0]);
    return 2;
  }
  using Run = pipeline::RunFolder;
  const Run run (argv[1]);
  const LanguageField field = LanguageField::load (run.existing (Run::kField, "the trained field"));
  const merging::TextEmbeddings text = merging::TextEmbeddings::load (run.existing (Run::kText, "the text embeddings"));
  const io::PlyMesh cloud = io::readPly (run.existing (Run::kLabeledPly, "the labelled cloud"));
  const char* query = argv[2];
  const int q = text.find (query);
  if (q < 0) {
    std::fprintf (stderr, "%s is not a class of %s\n", query, argv[1]);
    return 2;
  }
  // World scale of a query: a crop fraction times H/f_y times a typical viewing distance (2 m).
  const auto& info = field.info ();
  const float crop = info.crop_scales.empty () ? 0.2f : info.crop_scales[info.crop_scales.size () / 2];
  const float scale = crop * info.typical_height_over_fy * 2.f;
  const merging::EmbeddingMatrix e = field.embed (cloud.positions, scale);
  const Eigen::MatrixXf r = merging::relevancy (e, text.classes.row (q), text.negatives);

  std::vector<int> order (cloud.size ());
  for (std::size_t i = 0; i < order.size (); ++i)
    order[i] = int (i);
  std::partial_sort (order.begin (), order.begin () + 5, order.end (),
                     [&] (int a, int b) { return r (a, 0) > r (b, 0); });
  std::printf ("\"%s\" at scale %.2f m over %zu points; most relevant:\n", query, double (scale), cloud.size ());
  for (int k = 0; k < 5; ++k) {
    const auto& p = cloud.positions[std::size_t (order[k])];
    const int label = cloud.labels.empty () ? -1 : cloud.labels[std::size_t (order[k])];
    const std::string name =
        label >= 0 && std::size_t (label) < text.names.size () ? text.names[std::size_t (label)] : std::string ("none");
    std::printf ("  (%.2f, %.2f, %.2f)  relevancy %.3f, labelled %s\n", double (p.x ()), double (p.y ()),
                 double (p.z ()), double (r (order[k], 0)), name.c_str ());
  }
  return 0;
}
