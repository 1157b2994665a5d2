// Pose files: Replica traj.txt (16 numbers per line), ICL / Open3D trajectory.log (header +
// 4 rows per frame) and the ScanNet 4x4 matrix files (pose/<i>.txt, intrinsic/*.txt).
#include "fuzz_common.h"

#include <pcl/spnerf/io/dataset.h>

using namespace pcl::spnerf;

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string text = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] { (void) io::parseReplicaTrajectory (text, "traj.txt"); });
  fuzz::expectInputErrorOnly ([&] { (void) io::parseTrajectoryLog (text, "trajectory.log"); });
  fuzz::expectInputErrorOnly ([&] { (void) io::parseMatrix4 (text, "pose.txt"); });
  return 0;
}
