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
field::HashGridConfig
tinyGrid ()
{
  field::HashGridConfig g;
  g.n_levels = 1;
  g.n_features_per_level = 1;
  g.log2_hashmap_size = 4;
  g.base_resolution = 1;
  g.max_resolution = 1;
  return g;
}
std::unique_ptr<field::RadianceField<float>> radiance;
std::unique_ptr<field::OccupancyGrid> grid;
std::unique_ptr<field::LanguageNetwork<float>> language;
} // namespace

extern "C" int
LLVMFuzzerInitialize (int*, char***)
{
  field::RadianceFieldConfig rc;
  rc.encoding = tinyGrid ();
  rc.n_geo_features = 0;
  rc.sh_degree = 1;
  rc.density_neurons = rc.color_neurons = 1;
  rc.density_hidden_layers = rc.color_hidden_layers = 0;
  radiance = std::make_unique<field::RadianceField<float>> (rc);
  grid = std::make_unique<field::OccupancyGrid> (1);
  field::LanguageNetworkConfig lc;
  lc.grids = {tinyGrid ()};
  lc.n_neurons = 1;
  lc.n_hidden_layers = 0;
  lc.out_dim = 1;
  language = std::make_unique<field::LanguageNetwork<float>> (lc);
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
