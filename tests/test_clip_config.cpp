/*
 * CLIP config parsing: open_clip model configs, hub format, Hugging Face CLIPConfig.
 */
#include <pcl/spnerf/clip/clip_config.h>
#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/common/error.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

using namespace pcl::spnerf;
using namespace pcl::spnerf::clip;

TEST (ClipConfig, OpenClipConfigs)
{
  const ClipConfig b16 = loadClipConfig (test::testDataPath ("clip/ViT-B-16.json"));
  EXPECT_EQ (b16.embed_dim, 512);
  EXPECT_EQ (b16.vision.width, 768);
  EXPECT_EQ (b16.vision.heads, 12);
  EXPECT_EQ (b16.vision.mlp_dim, 3072);
  EXPECT_EQ (b16.vision.tokens (), 197);
  EXPECT_EQ (b16.text.heads, 8);
  EXPECT_EQ (b16.text.mlp_dim, 2048);
  EXPECT_EQ (b16.activation, Activation::Gelu);
  const ClipConfig b32 = loadClipConfig (test::testDataPath ("clip/ViT-B-32.json"));
  EXPECT_EQ (b32.vision.patch_size, 32);
  EXPECT_EQ (b32.vision.tokens (), 50);
  const ClipConfig l14 = loadClipConfig (test::testDataPath ("clip/ViT-L-14.json"));
  EXPECT_EQ (l14.embed_dim, 768);
  EXPECT_EQ (l14.vision.heads, 16);
  EXPECT_EQ (l14.vision.layers, 24);
  EXPECT_EQ (l14.vision.tokens (), 257);
  EXPECT_EQ (l14.text.width, 768);
  EXPECT_EQ (loadClipConfig (test::testDataPath ("clip/ViT-B-16-quickgelu.json")).activation, Activation::QuickGelu);
  // Built-ins agree with the files; expected tensor counts as the README says.
  EXPECT_EQ (expectedTensors (b16).size (), 302u);
  EXPECT_EQ (expectedTensors (ClipConfig::vitB16 ()), expectedTensors (b16));
  EXPECT_EQ (expectedTensors (ClipConfig::vitB32 ()), expectedTensors (b32));
  EXPECT_EQ (expectedTensors (ClipConfig::vitL14 ()), expectedTensors (l14));
  std::int64_t params = 0;
  for (const auto& e : expectedTensors (b16)) {
    std::int64_t n = 1;
    for (auto d : e.second)
      n *= d;
    params += n;
  }
  EXPECT_EQ (params, 149620737);
}

TEST (ClipConfig, FixtureAndHubFormat)
{
  const ClipConfig a = loadClipConfig (test::sharedPath ("fixtures/clip/tiny_vit_b16/config.json"));
  const ClipConfig b = loadClipConfig (test::sharedPath ("fixtures/clip/tiny_vit_b16/open_clip_config.json"));
  EXPECT_EQ (a.vision.heads, 2);
  EXPECT_EQ (expectedTensors (a), expectedTensors (b));
  EXPECT_EQ (expectedTensors (a).size (), 62u);
}

TEST (ClipConfig, HuggingFaceConfig)
{
  const ClipConfig hf = loadClipConfig (test::testDataPath ("clip/hf_clip_vit_b16_config.json"));
  EXPECT_EQ (expectedTensors (hf), expectedTensors (ClipConfig::vitB16 ()));
  EXPECT_EQ (hf.activation, Activation::Gelu);
  const ClipConfig defaults =
      parseClipConfig (R"({"model_type": "clip", "text_config": {}, "vision_config": {}})", "d.json");
  EXPECT_EQ (defaults.activation, Activation::QuickGelu); // HF default
  EXPECT_EQ (defaults.vision.patch_size, 32);
}

TEST (ClipConfig, BadConfigs)
{
  auto msg = [] (const std::string& text) {
    try {
      parseClipConfig (text, "cfg.json");
    }
    catch (const InputError& e) {
      return std::string (e.what ());
    }
    return std::string ("no error");
  };
  EXPECT_NE (msg ("{\"embed_dim\": ").find ("cfg.json: bad JSON"), std::string::npos);
  EXPECT_NE (msg ("[1]").find ("object"), std::string::npos);
  EXPECT_NE (msg ("{\"foo\": 1}").find ("not a CLIP config"), std::string::npos);
  EXPECT_NE (
      msg (R"({"embed_dim": 512, "vision_cfg": {"timm_model_name": "x"}, "text_cfg": {}})").find ("timm_model_name"),
      std::string::npos);
  EXPECT_NE (msg (R"({"embed_dim": 512, "vision_cfg": {"width": 100}, "text_cfg": {}})").find ("head_width"),
             std::string::npos);
  EXPECT_NE (
      msg (R"({"embed_dim": 512, "vision_cfg": {"patch_size": 15}, "text_cfg": {}})").find ("multiple of patch_size"),
      std::string::npos);
  EXPECT_NE (msg (R"({"embed_dim": "x", "vision_cfg": {}, "text_cfg": {}})").find ("integer"), std::string::npos);
  EXPECT_NE (msg (R"({"vision_cfg": {}, "text_cfg": {}})").find ("embed_dim"), std::string::npos);
  EXPECT_THROW (loadClipConfig ("/nonexistent/config.json"), InputError);
}
