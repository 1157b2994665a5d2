/*
 * pcl_spnerf — the text side of a query: class-name and canonical-negative embeddings, from the
 * CLIP text encoder (or the simulator), kept beside a processed scene so queries need no model.
 */
#pragma once

#include <pcl/spnerf/merging/relevancy.h>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace clip
{
class ClipModel;
class ClipTokenizer;
} // namespace clip

namespace pipeline
{
/** \brief LERF's canonical negative phrases (the paper follows LERF). */
const std::vector<std::string>&
canonicalNegatives ();

/** \brief Embeddings of named texts in one model's joint space. */
struct TextEmbeddings
{
  std::string model;                ///< identity of the text encoder ("simulated:..." for the simulator)
  std::vector<std::string> names;   ///< the texts of the rows of `classes`
  merging::EmbeddingMatrix classes; ///< names × D, unit rows
  std::vector<std::string> negative_names;
  merging::EmbeddingMatrix negatives; ///< K × D, unit rows

  /** \brief Row of a text: exact match first, then case-insensitive; −1 when absent. */
  int find (const std::string& text) const;

  /** \brief Versioned, checksummed file, written atomically. */
  void save (const std::string& path) const;
  /** \brief Throws InputError naming the file when it is corrupt or of another version. */
  static TextEmbeddings load (const std::string& path);
};

/** \brief Unit-length CLIP text embeddings of texts (tokenized as open_clip does, batched). */
merging::EmbeddingMatrix
encodeTexts (const clip::ClipModel& model, const clip::ClipTokenizer& tokenizer, const std::vector<std::string>& texts);

} // namespace pipeline
} // namespace spnerf
} // namespace pcl
