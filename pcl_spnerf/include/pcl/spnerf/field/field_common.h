/*
 * pcl_spnerf — neural field core: shared types (matrices, parallel helpers, binary I/O).
 */
#pragma once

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
  std::string name;          ///< e.g. "encoding", "density_net.weights"
  Scalar* params = nullptr;  ///< parameter values
  Scalar* grads = nullptr;   ///< dL/dparams (same length)
  std::size_t size = 0;      ///< number of scalars
  bool is_weight_matrix = false; ///< true for MLP weights (weight decay applies by default)
};

/** \brief Reads a value from a JSON object, falling back to a default, with a type check that
  * throws InputError(context, "...") naming the key. */
template <typename T>
T
jsonGet (const nlohmann::json& j, const std::string& key, const T& def, const std::string& context);

/** \brief Little helpers for versioned binary files (host byte order, which is little-endian on
  * every supported platform; the magic detects a mismatch). */
namespace bin
{
void writeU32 (std::ostream& os, std::uint32_t v);
void writeU64 (std::ostream& os, std::uint64_t v);
void writeString (std::ostream& os, const std::string& s);
void writeFloats (std::ostream& os, const float* data, std::size_t n);
void writeDoubles (std::ostream& os, const double* data, std::size_t n);
/** \brief Readers throw InputError(source, "truncated ...") on a short read. */
std::uint32_t readU32 (std::istream& is, const std::string& source);
std::uint64_t readU64 (std::istream& is, const std::string& source);
std::string readString (std::istream& is, const std::string& source, std::size_t max_len = 1u << 24);
void readFloats (std::istream& is, float* data, std::size_t n, const std::string& source);
void readDoubles (std::istream& is, double* data, std::size_t n, const std::string& source);
/** \brief Bytes left in a seekable stream (max of uint64 when it cannot tell). Readers check
  * the sizes a header announces against it before allocating. */
std::uint64_t remaining (std::istream& is);
} // namespace bin

} // namespace field
} // namespace spnerf
} // namespace pcl
