/*
 * pcl_spnerf — text queries through the CLIP text encoder: tokenized as open_clip tokenizes
 * them, encoded in one batch, unit length (the class names and canonical negatives of a run,
 * a free-text query of pcl_spnerf_query).
 */
#pragma once

#include <pcl/spnerf/clip/clip_model.h>

#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace clip
{
class ClipTokenizer;

/** \brief Unit-length text embeddings (one row per text, the model's embedding dimension).
  * InputError for an empty list. */
MatrixRM
encodeTexts (const ClipModel& model, const ClipTokenizer& tokenizer, const std::vector<std::string>& texts);

} // namespace clip
} // namespace spnerf
} // namespace pcl
