// Writes binary seed inputs for the fuzz targets with the library's own writers (so the seeds
// are valid files of the current format versions): make_fuzz_seeds <out-folder> creates
// <out-folder>/<target>/seed_*.  Text seeds live in fuzz/corpus/<target>/ (see README.md).
#include <pcl/spnerf/clip/safetensors.h>
#include <pcl/spnerf/io/image.h>
#include <pcl/spnerf/io/npy.h>
#include <pcl/spnerf/io/ply.h>
#include <pcl/spnerf/language_field.h>
#include <pcl/spnerf/merging/superpoint_relevancy.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace pcl::spnerf;
using merging::SuperpointEmbeddings;
namespace fs = std::filesystem;

namespace
{
fs::path out;

void
put (const std::string& target, const std::string& name, const std::string& bytes)
{
  fs::create_directories (out / target);
  std::ofstream os (out / target / name, std::ios::binary);
  os.write (bytes.data (), std::streamsize (bytes.size ()));
}

std::string
slurp (const fs::path& p)
{
  std::ifstream is (p, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf ();
  return ss.str ();
}

field::HashGridConfig
tinyGrid (int levels, int log2)
{
  field::HashGridConfig g;
  g.n_levels = levels;
  g.n_features_per_level = 2;
  g.log2_hashmap_size = log2;
  g.base_resolution = 2;
  g.max_resolution = 4;
  return g;
}

field::RadianceFieldConfig
tinyRadiance ()
{
  field::RadianceFieldConfig c;
  c.encoding = tinyGrid (2, 6);
  c.n_geo_features = 2;
  c.sh_degree = 1;
  c.density_neurons = c.color_neurons = 4;
  c.density_hidden_layers = c.color_hidden_layers = 1;
  return c;
}

field::LanguageNetworkConfig
tinyLanguage ()
{
  field::LanguageNetworkConfig c;
  c.grids = {tinyGrid (1, 5), tinyGrid (2, 4)};
  c.n_neurons = 4;
  c.n_hidden_layers = 1;
  c.out_dim = 3;
  return c;
}
} // namespace

int
main (int argc, char** argv)
{
  if (argc != 2) {
    std::fprintf (stderr, "usage: %s <out-folder>\n", argv[0]);
    return 2;
  }
  out = argv[1];
  fs::create_directories (out);

  // safetensors
  {
    const float f32[6] = {1, 2, 3, 4, 5, 6};
    const std::uint16_t f16[2] = {0x3c00, 0x0001};
    const std::int64_t i64[3] = {-1, 0, 49407};
    const std::uint8_t b[2] = {0, 1};
    put ("fuzz_safetensors", "seed_mixed.safetensors",
         clip::encodeSafeTensors ({{"w", clip::TensorDtype::F32, {2, 3}, f32},
                                   {"h", clip::TensorDtype::F16, {2}, f16},
                                   {"bf", clip::TensorDtype::BF16, {2}, f16},
                                   {"ids", clip::TensorDtype::I64, {3}, i64},
                                   {"mask", clip::TensorDtype::BOOL, {2}, b},
                                   {"scalar", clip::TensorDtype::F32, {}, f32}},
                                  {{"format", "pt"}}));
    put ("fuzz_safetensors", "seed_empty.safetensors", clip::encodeSafeTensors ({}));
  }
  // npy
  {
    const float f[6] = {1, 2, 3, 4, 5, 6};
    const std::int64_t i[2] = {7, 8};
    put ("fuzz_npy", "seed_f4.npy", io::encodeNpy (io::NpyDtype::Float32, {2, 3}, f));
    put ("fuzz_npy", "seed_i8.npy", io::encodeNpy (io::NpyDtype::Int64, {2}, i));
    put ("fuzz_npy", "seed_scalar.npy", io::encodeNpy (io::NpyDtype::Float32, {}, f));
    const std::uint8_t u[3] = {1, 0, 1};
    put ("fuzz_npy", "seed_b1.npy", io::encodeNpy (io::NpyDtype::Bool, {3}, u));
  }
  // images
  {
    std::uint8_t rgb[4 * 3 * 3];
    for (std::size_t k = 0; k < sizeof rgb; ++k)
      rgb[k] = std::uint8_t (k * 11);
    std::uint16_t g16[4 * 3];
    for (std::size_t k = 0; k < 12; ++k)
      g16[k] = std::uint16_t (k * 4000);
    const auto png = [] (const void* px, int w, int h, int c, int bits) {
      const auto v = io::encodePNG (px, w, h, c, bits);
      return std::string (v.begin (), v.end ());
    };
    put ("fuzz_image", "seed_rgb8.png", png (rgb, 4, 3, 3, 8));
    put ("fuzz_image", "seed_gray16.png", png (g16, 4, 3, 1, 16));
    put ("fuzz_image", "seed_gray8.png", png (rgb, 4, 3, 1, 8));
    put ("fuzz_image", "seed_rgba8.png", png (rgb, 3, 3, 4, 8));
    io::ImageRGB8 img (8, 8);
    for (std::size_t k = 0; k < img.data.size (); ++k)
      img.data[k] = std::uint8_t (k);
    const fs::path jpg = out / "tmp_seed.jpg";
    io::writeJPEG (jpg.string (), img, 50);
    put ("fuzz_image", "seed_rgb.jpg", slurp (jpg));
    fs::remove (jpg);
  }
  // PLY
  {
    io::PlyMesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {1, 0, 0}};
    m.colors = {{{255, 0, 0}}, {{0, 255, 0}}, {{0, 0, 255}}, {{9, 9, 9}}};
    m.labels = {1, 2, 3, -1};
    m.triangles = {{{0, 1, 2}}, {{0, 2, 3}}};
    for (bool binary : {true, false}) {
      io::PlyWriteOptions o;
      o.binary = binary;
      const fs::path p = out / "tmp_seed.ply";
      io::writePly (p.string (), m, o);
      put ("fuzz_ply", binary ? "seed_mesh_binary.ply" : "seed_mesh_ascii.ply", slurp (p));
      fs::remove (p);
    }
  }
  // radiance field, occupancy grid, language network (stream formats)
  {
    std::ostringstream r (std::ios::binary);
    field::RadianceField<float> (tinyRadiance ()).save (r);
    put ("fuzz_radiance_field", "seed_radiance.bin", r.str ());
    std::ostringstream g (std::ios::binary);
    field::OccupancyGrid (2).save (g);
    put ("fuzz_radiance_field", "seed_occupancy.bin", g.str ());
    std::ostringstream l (std::ios::binary);
    field::LanguageNetwork<float> (tinyLanguage ()).save (l);
    put ("fuzz_radiance_field", "seed_language.bin", l.str ());
  }
  // field.bin
  {
    LanguageFieldInfo info;
    info.feature_identity = "simulated:seed";
    info.clip_model = "simulated";
    info.crop_scales = {0.1f, 0.5f};
    info.steps = 3;
    const LanguageField f (field::UnitCubeTransform (), field::RadianceField<float> (tinyRadiance ()),
                           field::OccupancyGrid (2), field::LanguageNetwork<float> (tinyLanguage ()), info);
    const fs::path p = out / "tmp_field.bin";
    f.save (p.string ());
    const std::string b = slurp (p);
    fs::remove (p);
    put ("fuzz_language_field", "seed_field.bin", b);
    put ("fuzz_language_field", "seed_payload.bin", b.substr (20, b.size () - 24));
  }
  // superpoint embedding cache
  {
    SuperpointEmbeddings e;
    e.scales = {0.5f, 1.f};
    e.offsets = {0, 2, 3};
    e.sample_points = {4, 5, 6};
    for (int s = 0; s < 2; ++s) {
      merging::EmbeddingMatrix m (3, 2);
      m << 1, 0, 0, 1, 0.6f, 0.8f;
      e.per_scale.push_back (m);
    }
    const fs::path p = out / "tmp_emb.bin";
    e.save (p.string ());
    const std::string b = slurp (p);
    fs::remove (p);
    put ("fuzz_superpoint_embeddings", "seed_cache.bin", b);
    put ("fuzz_superpoint_embeddings", "seed_payload.bin", b.substr (20, b.size () - 24));
  }
  std::printf ("seeds written to %s\n", out.string ().c_str ());
  return 0;
}
