// Querying a saved LanguageField: load field.bin, embed cloud points at a scale, and score a
// text against LERF's canonical negatives (eq. 6-7) — no training, no images.
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/relevancy.h>
#include <pcl/spnerf/pipeline/text_embeddings.h>

#include <algorithm>
#include <cstdio>
#include <string>

using namespace pcl::spnerf;

int
main (int argc, char** argv)
{
  if (argc != 5) {
    std::fprintf (stderr, "usage: %s field.bin text_embeddings.bin points.ply CLASS\n", argv[0]);
    return 2;
  }
  const LanguageField field = LanguageField::load (argv[1]);
  const pipeline::TextEmbeddings text = pipeline::TextEmbeddings::load (argv[2]);
  const io::PlyMesh cloud = io::readPly (argv[3]);
  const int q = text.find (argv[4]);
  if (q < 0) {
    std::fprintf (stderr, "%s is not a class of %s\n", argv[4], argv[2]);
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
  std::printf ("\"%s\" at scale %.2f m over %zu points; most relevant:\n", argv[4], double (scale), cloud.size ());
  for (int k = 0; k < 5; ++k) {
    const auto& p = cloud.positions[std::size_t (order[k])];
    std::printf ("  (%.2f, %.2f, %.2f)  relevancy %.3f%s\n", double (p.x ()), double (p.y ()), double (p.z ()),
                 double (r (order[k], 0)),
                 cloud.labels.empty ()
                     ? ""
                     : (" class " + text.names[std::size_t (cloud.labels[std::size_t (order[k])])]).c_str ());
  }
  return 0;
}
