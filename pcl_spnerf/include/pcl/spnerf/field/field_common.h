/*
 * pcl_spnerf — neural field core: shared types (matrices, parallel helpers); binary I/O is
 * common/binary_io.h.
 */
#pragma once

#include <pcl/spnerf/common/binary_io.h>
#include <pcl/spnerf/common/config_table.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace pcl
{
namespace spnerf
{
namespace config
{
/** \brief A 3-vector as [x, y, z] (finite numbers). */
template <>
struct Value<Eigen::Vector3f>
{
  static Eigen::Vector3f read (const nlohmann::json& v, const Where& w)
  {
    if (!v.is_array () || v.size () != 3)
      w.fail ("must be an array of 3 numbers, got " + v.dump ());
    return Eigen::Vector3f (Value<float>::read (v[0], w.index (0)), Value<float>::read (v[1], w.index (1)),
                            Value<float>::read (v[2], w.index (2)));
  }
  static nlohmann::json write (const Eigen::Vector3f& x) { return {x.x (), x.y (), x.z ()}; }
};
} // namespace config

namespace field
{
/** \brief Column-major matrix: one column per sample of a batch (tiny-cuda-nn layout). */
template <typename Scalar>
using MatX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
/** \brief Column vector. */
template <typename Scalar>
using VecX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
/** \brief 3 x N batch of positions or directions. */
template <typename Scalar>
using Mat3X = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;

/** \brief Number of OpenMP threads used by the field kernels (omp_get_max_threads). */
int
numThreads ();

/** \brief A contiguous trainable parameter array with its gradient, for the optimizer. */
template <typename Scalar>
struct ParamView
{
  std::string name;              ///< e.g. "encoding", "density_net.weights"
  Scalar* params = nullptr;      ///< parameter values
  Scalar* grads = nullptr;       ///< dL/dparams (same length)
  std::size_t size = 0;          ///< number of scalars
  bool is_weight_matrix = false; ///< true for MLP weights (weight decay applies by default)
};

/** \brief Reads a value from a JSON object, falling back to a default, with a type check that
  * throws InputError(context, "...") naming the key. */
template <typename T>
T
jsonGet (const nlohmann::json& j, const std::string& key, const T& def, const std::string& context);

} // namespace field
} // namespace spnerf
} // namespace pcl
