#include <pcl/spnerf/clip/text_encoder.h>

#include <pcl/spnerf/clip/tokenizer.h>
#include <pcl/spnerf/common/error.h>

namespace pcl
{
namespace spnerf
{
namespace clip
{
MatrixRM
encodeTexts (const ClipModel& model, const ClipTokenizer& tokenizer, const std::vector<std::string>& texts)
{
  require (!texts.empty (), "text encoder", "no texts to encode");
  const int ctx = model.config ().text.context_length;
  const std::vector<std::int64_t> tokens = tokenizer.tokenize (texts, ctx);
  return normalizeRows (model.encodeText (tokens.data (), int (texts.size ())));
}

} // namespace clip
} // namespace spnerf
} // namespace pcl
