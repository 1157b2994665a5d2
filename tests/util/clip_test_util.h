/*
 * Test helpers shared by the CLIP tests: the tiny random-weight ViT-B/16 fixture model of
 * ../shared/fixtures/clip/tiny_vit_b16/ (README there), .npy matrices and their comparison.
 */
#pragma once

#include <pcl/spnerf/clip/clip_model.h>
#include <pcl/spnerf/io/npy.h>

#include "util/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace test
{
/** A file of the tiny open_clip fixture (fixtures/clip/tiny_vit_b16/). */
inline std::string
tinyClipPath (const std::string& f)
{
  return sharedPath ("fixtures/clip/tiny_vit_b16/" + f);
}

/** The tiny fixture model, loaded once. */
inline const clip::ClipModel&
tinyClipModel ()
{
  static const clip::ClipModel m =
      clip::ClipModel::load (tinyClipPath ("model.safetensors"), tinyClipPath ("config.json"));
  return m;
}

/** A float .npy file as a row-major matrix of `cols` columns (0: the last dimension). */
inline clip::MatrixRM
npyMatrix (const std::string& path, std::int64_t cols = 0)
{
  const io::NpyArray a = io::readNpy (path);
  const std::vector<float> v = a.toFloat ();
  if (cols <= 0)
    cols = a.shape.empty () ? 1 : a.shape.back ();
  clip::MatrixRM m (static_cast<Eigen::Index> (v.size () / cols), cols);
  std::copy (v.begin (), v.end (), m.data ());
  return m;
}

/** Max absolute difference (a failed expectation and 1e30 for another shape). */
inline float
maxAbs (const clip::MatrixRM& a, const clip::MatrixRM& b)
{
  EXPECT_EQ (a.rows (), b.rows ());
  EXPECT_EQ (a.cols (), b.cols ());
  if (a.rows () != b.rows () || a.cols () != b.cols ())
    return 1e30f;
  return (a - b).cwiseAbs ().maxCoeff ();
}

} // namespace test
} // namespace spnerf
} // namespace pcl
