/*
 * pcl_spnerf — embeddings in CLIP's joint space, the currency between the modules: a matrix of
 * one embedding per row, and a function giving the embeddings of world points at a scale (a
 * trained LanguageField, or any other field). merging:: has them under the same names.
 */
#pragma once

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace features
{
/** \brief Row-major float matrix: one embedding per row. */
using EmbeddingMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/** \brief Embeddings (one row per point) of world points at a world scale (metres). */
using EmbedFunction = std::function<EmbeddingMatrix (const std::vector<Eigen::Vector3f>& points, float scale)>;

} // namespace features
} // namespace spnerf
} // namespace pcl
