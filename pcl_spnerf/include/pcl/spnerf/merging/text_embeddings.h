/*
 * pcl_spnerf — the text side of a query: class-name and canonical-negative embeddings, from the
 * CLIP text encoder (clip::encodeTexts) or the simulator, kept beside a processed scene
 * (text_embeddings.bin) so queries need no model.
 */
#pragma once

#include <pcl/spnerf/merging/relevancy.h>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace merging
{
/** \brief LERF's canonical negative phrases (the paper follows LERF). */
const std::vector<std::string>&
canonicalNegatives ();

/** \brief Embeddings of named texts in one model's joint space. */
struct TextEmbeddings
{
  std::string model;              ///< identity of the text encoder ("simulated:..." for the simulator)
  std::vector<std::string> names; ///< the texts of the rows of `classes`
  EmbeddingMatrix classes;        ///< names × D, unit rows
  std::vector<std::string> negative_names;
  EmbeddingMatrix negatives; ///< K × D, unit rows

  /** \brief Row of a text: exact match first, then case-insensitive; −1 when absent. */
  int find (const std::string& text) const;

  /** \brief Versioned, checksummed file, written atomically. */
  void save (const std::string& path) const;
  /** \brief Throws InputError naming the file when it is corrupt or of another version. */
  static TextEmbeddings load (const std::string& path);
};

} // namespace merging
} // namespace spnerf
} // namespace pcl
