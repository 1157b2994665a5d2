// The radiance-field checkpoint parts read from streams: RadianceField<float>::load (the
// .field files of pcl_spnerf_train and the field inside checkpoints), OccupancyGrid::load and
// LanguageNetwork<float>::load. The same bytes go to each reader. The objects loaded into are
// built once with tiny configs (default ones allocate ~100 MB each).
#include "fuzz_common.h"

#include <pcl/spnerf/field/language_network.h>
#include <pcl/spnerf/field/occupancy_grid.h>
#include <pcl/spnerf/field/radiance_field.h>

#include <memory>
#include <sstream>

using namespace pcl::spnerf;

namespace
{
std::unique_ptr<field::RadianceField<float>> radiance;
std::unique_ptr<field::OccupancyGrid> grid;
std::unique_ptr<field::LanguageNetwork<float>> language;
} // namespace

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  radiance = std::make_unique<field::RadianceField<float>> (field::RadianceFieldConfig::placeholder ());
  grid = std::make_unique<field::OccupancyGrid> (1);
  language = std::make_unique<field::LanguageNetwork<float>> (field::LanguageNetworkConfig::placeholder ());
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string b = fuzz::bytes (data, size);
  fuzz::expectInputErrorOnly ([&] {
    std::istringstream is (b, std::ios::binary);
    radiance->load (is, "radiance.field");
  });
  fuzz::expectInputErrorOnly ([&] {
    std::istringstream is (b, std::ios::binary);
    grid->load (is, "occupancy");
  });
  fuzz::expectInputErrorOnly ([&] {
    std::istringstream is (b, std::ios::binary);
    language->load (is, "language.net");
  });
  return 0;
}
