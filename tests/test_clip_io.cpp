/*
 * Tests of the .npy and .safetensors readers / writers.
 */
#include <pcl/spnerf/clip/safetensors.h>
#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/npy.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <fstream>

using namespace pcl::spnerf;

namespace
{
void
writeRaw (const std::string& path, const std::string& bytes)
{
  std::ofstream f (path, std::ios::binary);
  f.write (bytes.data (), static_cast<std::streamsize> (bytes.size ()));
}

std::string
expectInputError (const std::function<void ()>& fn)
{
  try {
    fn ();
  }
  catch (const InputError& e) {
    return e.what ();
  }
  catch (const std::exception& e) {
    ADD_FAILURE () << "wrong exception type: " << e.what ();
    return "";
  }
  ADD_FAILURE () << "no exception";
  return "";
}

std::string
le64 (std::uint64_t v)
{
  std::string s;
  for (int i = 0; i < 8; ++i)
    s += static_cast<char> ((v >> (8 * i)) & 0xff);
  return s;
}
} // namespace

TEST (ClipNpy, RoundTripTypes)
{
  const std::string dir = test::makeTempDir ("clip_npy");
  const std::vector<float> f = {1.5f, -2.f, 3.25f, 0.f, 7.f, 8.f};
  io::writeNpy (dir + "/f.npy", {2, 3}, f.data ());
  io::NpyArray a = io::readNpy (dir + "/f.npy");
  EXPECT_EQ (a.dtype, io::NpyDtype::Float32);
  EXPECT_EQ (a.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ (a.toFloat (), f);
  const std::vector<std::int64_t> i = {49406, 1, -5, 49407};
  io::writeNpy (dir + "/i.npy", {4}, i.data ());
  a = io::readNpy (dir + "/i.npy");
  EXPECT_EQ (a.dtype, io::NpyDtype::Int64);
  EXPECT_EQ (a.toInt64 (), i);
  const std::vector<std::uint8_t> u = {0, 255, 7};
  io::writeNpy (dir + "/u.npy", {1, 1, 3}, u.data ());
  a = io::readNpy (dir + "/u.npy");
  EXPECT_EQ (a.dtype, io::NpyDtype::UInt8);
  EXPECT_EQ (std::vector<std::uint8_t> (a.data<std::uint8_t> (), a.data<std::uint8_t> () + 3), u);
  // 0-d array
  const float s = 3.f;
  io::writeNpy (dir + "/s.npy", {}, &s);
  a = io::readNpy (dir + "/s.npy");
  EXPECT_TRUE (a.shape.empty ());
  EXPECT_EQ (a.size (), 1u);
  EXPECT_EQ (a.toFloat ()[0], 3.f);
  // header is 64-byte aligned
  const std::string bytes = readFile (dir + "/f.npy");
  EXPECT_EQ ((bytes.size () - 24) % 64, 0u);
}

TEST (ClipNpy, ReadsFixturesAndV2Headers)
{
  const io::NpyArray t = io::readNpy (test::sharedPath ("fixtures/clip/tiny_vit_b16/text_tokens.npy"));
  EXPECT_EQ (t.dtype, io::NpyDtype::Int64);
  EXPECT_EQ (t.shape, (std::vector<std::int64_t>{40, 77}));
  EXPECT_EQ (t.toInt64 ()[0], 49406);
  // Build a v2 file by hand.
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
  while ((12 + dict.size () + 1) % 64)
    dict += ' ';
  dict += '\n';
  std::string v2 = std::string ("\x93NUMPY\x02\x00", 8);
  const std::uint32_t hl = static_cast<std::uint32_t> (dict.size ());
  v2.append (reinterpret_cast<const char*> (&hl), 4);
  v2 += dict;
  const float d[2] = {1.f, 2.f};
  v2.append (reinterpret_cast<const char*> (d), 8);
  const io::NpyArray a = io::parseNpy (v2, "v2.npy");
  EXPECT_EQ (a.toFloat (), (std::vector<float>{1.f, 2.f}));
}

TEST (ClipNpy, RejectsBadFiles)
{
  const float d[4] = {1, 2, 3, 4};
  const std::string good = io::encodeNpy (io::NpyDtype::Float32, {4}, d);
  std::string msg = expectInputError ([&] { io::parseNpy (good.substr (0, good.size () - 3), "t.npy"); });
  EXPECT_NE (msg.find ("t.npy"), std::string::npos);
  EXPECT_NE (msg.find ("truncated"), std::string::npos);
  msg = expectInputError ([&] { io::parseNpy ("hello world, not npy", "x.npy"); });
  EXPECT_NE (msg.find ("magic"), std::string::npos);
  msg = expectInputError ([&] { io::parseNpy (good.substr (0, 30), "h.npy"); });
  EXPECT_NE (msg.find ("header"), std::string::npos);
  std::string fortran = good;
  fortran.replace (fortran.find ("False"), 5, "True ");
  msg = expectInputError ([&] { io::parseNpy (fortran, "f.npy"); });
  EXPECT_NE (msg.find ("Fortran"), std::string::npos);
  std::string be = good;
  be.replace (be.find ("<f4"), 3, ">f4");
  msg = expectInputError ([&] { io::parseNpy (be, "b.npy"); });
  EXPECT_NE (msg.find ("dtype"), std::string::npos);
  msg = expectInputError ([&] { io::parseNpy (good + "xx", "tr.npy"); });
  EXPECT_NE (msg.find ("trailing"), std::string::npos);
  msg = expectInputError ([&] { io::readNpy ("/nonexistent/file.npy"); });
  EXPECT_NE (msg.find ("/nonexistent/file.npy"), std::string::npos);
}

TEST (ClipNpy, WriteIsAtomic)
{
  const std::string dir = test::makeTempDir ("clip_npy");
  const float d = 1.f;
  EXPECT_ANY_THROW (io::writeNpy (dir + "/missing_dir/x.npy", {1}, &d));
  EXPECT_FALSE (isRegularFile (dir + "/missing_dir/x.npy"));
}

TEST (ClipSafetensors, RoundTripAndConversion)
{
  const std::string dir = test::makeTempDir ("clip_st");
  const float f[3] = {1.f, -2.5f, 65504.f};
  const std::uint16_t h[4] = {0x3C00, 0xC000, 0x0001, 0x7BFF}; // 1, -2, 2^-24, 65504
  const std::uint16_t b[2] = {0x3F80, 0xC040};                 // 1, -3
  const std::int64_t i[3] = {0, 1, 76};
  clip::writeSafeTensors (dir + "/t.safetensors",
                          {{"a.f32", clip::TensorDtype::F32, {3}, f},
                           {"b.f16", clip::TensorDtype::F16, {2, 2}, h},
                           {"c.bf16", clip::TensorDtype::BF16, {2}, b},
                           {"position_ids", clip::TensorDtype::I64, {1, 3}, i}},
                          {{"format", "pt"}});
  clip::SafeTensorsFile st (dir + "/t.safetensors");
  ASSERT_EQ (st.tensors ().size (), 4u);
  EXPECT_EQ (st.metadata ().at ("format"), "pt");
  EXPECT_EQ (st.toFloat ("a.f32"), (std::vector<float>{1.f, -2.5f, 65504.f}));
  const auto hf = st.toFloat ("b.f16");
  EXPECT_EQ (hf[0], 1.f);
  EXPECT_EQ (hf[1], -2.f);
  EXPECT_EQ (hf[2], std::ldexp (1.f, -24));
  EXPECT_EQ (hf[3], 65504.f);
  EXPECT_EQ (st.toFloat ("c.bf16"), (std::vector<float>{1.f, -3.f}));
  EXPECT_EQ (st.toInt64 ("position_ids"), (std::vector<std::int64_t>{0, 1, 76}));
  EXPECT_EQ (st.info ("b.f16").shapeString (), "[2, 2]");
  EXPECT_THROW (st.toFloat ("position_ids"), InputError);
  EXPECT_THROW (st.info ("nope"), InputError);
  EXPECT_EQ (clip::halfToFloat (0x7C00), std::numeric_limits<float>::infinity ());
}

TEST (ClipSafetensors, ReadsFixture)
{
  clip::SafeTensorsFile st (test::sharedPath ("fixtures/clip/tiny_vit_b16/model.safetensors"));
  EXPECT_EQ (st.tensors ().size (), 62u);
  EXPECT_TRUE (st.has ("visual.conv1.weight"));
  EXPECT_EQ (st.info ("logit_scale").shape.size (), 0u);
  EXPECT_NEAR (st.toFloat ("logit_scale")[0], 3.801828f, 1e-6f);
}

TEST (ClipSafetensors, RejectsBadFiles)
{
  const std::string dir = test::makeTempDir ("clip_st");
  const float f[4] = {1, 2, 3, 4};
  const std::string good = clip::encodeSafeTensors ({{"w", clip::TensorDtype::F32, {4}, f}});
  auto check = [&] (const std::string& name, const std::string& bytes, const std::string& what) {
    const std::string p = dir + "/" + name;
    writeRaw (p, bytes);
    const std::string msg = expectInputError ([&] { clip::SafeTensorsFile st (p); });
    EXPECT_NE (msg.find (p), std::string::npos) << msg;
    EXPECT_NE (msg.find (what), std::string::npos) << msg;
  };
  check ("truncated.safetensors", good.substr (0, good.size () - 4), "truncated");
  check ("tiny.safetensors", good.substr (0, 5), "truncated");
  check ("hugeheader.safetensors", le64 (1ull << 60) + good.substr (8), "larger than the file");
  check ("hugeheader2.safetensors", le64 (good.size ()) + good.substr (8), "larger than the file");
  const std::string badjson = "{\"w\": {\"dtype\": \"F32\", ";
  check ("badjson.safetensors", le64 (badjson.size ()) + badjson, "bad safetensors JSON");
  std::string unk = good;
  unk.replace (unk.find ("F32"), 3, "Q32");
  check ("dtype.safetensors", unk, "unknown dtype");
  const std::string wrongspan = "{\"w\":{\"dtype\":\"F32\",\"shape\":[5],\"data_offsets\":[0,16]}}";
  check ("span.safetensors", le64 (wrongspan.size ()) + wrongspan + std::string (16, '\0'), "dtype x shape");
  const std::string overlap = "{\"a\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[0,8]},"
                              "\"b\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[4,12]}}";
  check ("overlap.safetensors", le64 (overlap.size ()) + overlap + std::string (12, '\0'), "overlapping");
  const std::string negative = "{\"w\":{\"dtype\":\"F32\",\"shape\":[-1],\"data_offsets\":[0,4]}}";
  check ("neg.safetensors", le64 (negative.size ()) + negative + std::string (4, '\0'), "non-negative");
  const std::string notobj = "[1,2]";
  check ("array.safetensors", le64 (notobj.size ()) + notobj, "not an object");
  const std::string missing = dir + "/does_not_exist.safetensors";
  EXPECT_NE (expectInputError ([&] { clip::SafeTensorsFile st (missing); }).find (missing), std::string::npos);
}
