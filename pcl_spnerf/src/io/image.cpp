#include <pcl/spnerf/common/atomic_file.h>
#include <pcl/spnerf/common/error.h>
#include <pcl/spnerf/io/image.h>

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_NO_GIF
#define STBI_NO_PSD
#define STBI_NO_PIC
#define STBI_NO_PNM
#define STBI_NO_HDR
// TGA off too: stb_image 2.27's TGA loader reads uninitialised memory on crafted files
// (CVE-2023-45663) and no supported dataset stores TGA images.
#define STBI_NO_TGA
#define STBI_FAILURE_USERMSG
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#endif
#include <stb/stb_image.h>
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace pcl
{
namespace spnerf
{

namespace io
{
namespace
{
constexpr std::size_t kMaxImageFileBytes = std::size_t (1) << 31;

bool
isPNG (const std::string& b)
{
  return b.size () >= 8 && std::memcmp (b.data (), "\x89PNG\r\n\x1a\n", 8) == 0;
}

/** Offset just past the JPEG start-of-image marker, or 0 when \a b is not a JPEG. Read as
  * stb_image reads it (stbi__get_marker): one 0xFF, any number of 0xFF fill bytes, then 0xD8. */
std::size_t
jpegStart (const std::string& b)
{
  if (b.size () < 3 || static_cast<unsigned char> (b[0]) != 0xFF)
    return 0;
  std::size_t pos = 1;
  while (pos < b.size () && static_cast<unsigned char> (b[pos]) == 0xFF)
    ++pos;
  return pos < b.size () && static_cast<unsigned char> (b[pos]) == 0xD8 ? pos + 1 : 0;
}

bool
isJPEG (const std::string& b)
{
  return jpegStart (b) != 0;
}

/** stb_image silently decodes truncated JPEG/PNG streams into partly grey images; refuse
  * files whose end marker is missing instead. */
void
checkComplete (const std::string& bytes, const std::string& path)
{
  if (isPNG (bytes)) {
    // The IEND chunk: length 0, type "IEND", CRC AE 42 60 82. Allow trailing garbage.
    if (bytes.find (std::string ("IEND\xAE\x42\x60\x82", 8)) == std::string::npos)
      throw InputError (path, "truncated PNG (no IEND chunk)");
  }
  else if (isJPEG (bytes)) {
    const std::size_t tail = std::min<std::size_t> (bytes.size (), 4096);
    const std::string end = bytes.substr (bytes.size () - tail);
    if (end.find ("\xFF\xD9") == std::string::npos)
      throw InputError (path, "truncated JPEG (no end-of-image marker)");
  }
}

struct Decoded
{
  int w = 0, h = 0, c = 0;
  bool is16 = false;
  std::string bytes;
};

std::uint32_t
be32 (const std::string& b, std::size_t at)
{
  return (std::uint32_t (static_cast<unsigned char> (b[at])) << 24) |
         (std::uint32_t (static_cast<unsigned char> (b[at + 1])) << 16) |
         (std::uint32_t (static_cast<unsigned char> (b[at + 2])) << 8) |
         std::uint32_t (static_cast<unsigned char> (b[at + 3]));
}

/** Refuses headers announcing far more pixels than the file can hold, before stb_image
  * allocates the output (a 100-byte PNG may claim 16384 x 16384 x 4 x 16 bit = 2 GiB).
  * PNG: deflate expands at most ~1032:1, so the filtered rows cannot exceed 1032 x the file
  * size. JPEG: every 8x8 luma block costs at least one bit per scan. Other formats (BMP, TGA,
  * GIF, ...): no run-length or LZW scheme reaches 4096 pixels per byte. */
void
checkPlausibleSize (const std::string& bytes, int w, int h, const std::string& path)
{
  const std::uint64_t n = bytes.size ();
  const std::uint64_t px = std::uint64_t (w) * std::uint64_t (h);
  std::uint64_t bound = 0;
  if (isPNG (bytes) && n >= 33) {
    const unsigned bit_depth = static_cast<unsigned char> (bytes[24]);
    const unsigned color = static_cast<unsigned char> (bytes[25]);
    const unsigned ch = color == 2 ? 3 : color == 4 ? 2 : color == 6 ? 4 : 1;
    const std::uint64_t row = (std::uint64_t (be32 (bytes, 16)) * ch * std::max (bit_depth, 1u) + 7) / 8 + 1;
    const std::uint64_t raw = row * be32 (bytes, 20);
    if (raw > 1040 * n + 4096)
      throw InputError (path, "PNG header announces " + std::to_string (w) + "x" + std::to_string (h) +
                                  " pixels, more than a " + std::to_string (n) +
                                  "-byte file can hold (corrupt or truncated file)");
    return;
  }
  bound = isJPEG (bytes) ? 64 * 8 * n + 65536 : 4096 * n + 65536;
  if (px > bound)
    throw InputError (path, "image header announces " + std::to_string (w) + "x" + std::to_string (h) +
                                " pixels, more than a " + std::to_string (n) +
                                "-byte file can hold (corrupt or truncated file)");
}

/** stb_image 2.27 (Debian 12) trusts the code counts of a JPEG Huffman table (DHT): more than
  * 256 codes overflow stbi__huffman::size[257] and ::values[256] (heap corruption; fixed
  * upstream in 2.28). Walk the marker segments and refuse such a table before stb sees it. */
void
checkJpegHuffmanTables (const std::string& b, const std::string& path)
{
  const auto u8 = [&] (std::size_t i) { return static_cast<unsigned char> (b[i]); };
  std::size_t pos = jpegStart (b);
  while (pos + 1 < b.size ()) {
    if (u8 (pos) != 0xFF) { // entropy-coded data between markers
      ++pos;
      continue;
    }
    const unsigned m = u8 (pos + 1);
    if (m == 0xFF) { // fill byte
      ++pos;
      continue;
    }
    if (m == 0x00 || m == 0x01 || (m >= 0xD0 && m <= 0xD8)) { // stuffed byte, TEM, RSTn, SOI
      pos += 2;
      continue;
    }
    if (m == 0xD9 || pos + 3 >= b.size ()) // EOI, or a truncated segment (stb reports it)
      return;
    const std::size_t len = (std::size_t (u8 (pos + 2)) << 8) | u8 (pos + 3);
    if (m == 0xC4) {
      // Exactly as stb reads it: tables while the declared length lasts, even past the
      // segment or the file end (stb reads zeros there).
      long left = long (len) - 2;
      std::size_t q = pos + 4;
      while (left > 0) {
        unsigned n = 0;
        for (std::size_t i = 1; i <= 16; ++i)
          n += q + i < b.size () ? u8 (q + i) : 0u;
        if (n > 256)
          throw InputError (path,
                            "corrupt JPEG: a Huffman table declares " + std::to_string (n) + " codes (at most 256)");
        q += 17 + n;
        left -= long (17 + n);
      }
    }
    pos += 2 + std::max<std::size_t> (len, 2);
  }
}

/** A chunk type for a message: letters kept, other bytes as '?'. */
std::string
printable (const std::string& s)
{
  std::string o = s;
  for (char& c : o)
    if (!std::isalnum (static_cast<unsigned char> (c)))
      c = '?';
  return o;
}

/** Walks the chunks of a PNG up to IEND (found by fuzz_image, both in stb_image 2.27):
  * - a chunk longer than the rest of the file is refused: stb grows its IDAT buffer to the
  *   declared length before reading (a 116-byte file asked for 2 GiB);
  * - zero-length IDAT chunks (legal, empty) are removed: stb copies a first empty IDAT into its
  *   not yet allocated buffer (memcpy to a null pointer, undefined behaviour).
  * A chunk list that ends early is left to the IEND check (checkComplete). */
void
checkPngChunks (std::string& b, const std::string& path)
{
  std::size_t pos = 8;
  while (pos + 12 <= b.size ()) {
    const auto u8 = [&] (std::size_t i) { return std::uint32_t (static_cast<unsigned char> (b[i])); };
    const std::uint32_t len = (u8 (pos) << 24) | (u8 (pos + 1) << 16) | (u8 (pos + 2) << 8) | u8 (pos + 3);
    const std::string type = b.substr (pos + 4, 4);
    if (type == "IEND")
      return;
    if (len > b.size () - pos - 12)
      throw InputError (path, "corrupt PNG: chunk '" + printable (type) + "' at byte " + std::to_string (pos) +
                                  " declares " + std::to_string (len) + " bytes, the file has " +
                                  std::to_string (b.size () - pos - 12) + " left");
    if (type == "IDAT" && len == 0)
      b.erase (pos, 12);
    else
      pos += 12 + std::size_t (len);
  }
}

Decoded
inspect (std::string bytes, const std::string& path)
{
  Decoded d;
  d.bytes = std::move (bytes);
  if (d.bytes.empty ())
    throw InputError (path, "empty image file");
  if (isJPEG (d.bytes))
    checkJpegHuffmanTables (d.bytes, path);
  if (isPNG (d.bytes))
    checkPngChunks (d.bytes, path);
  const auto* buf = reinterpret_cast<const stbi_uc*> (d.bytes.data ());
  const int len = static_cast<int> (d.bytes.size ());
  if (!stbi_info_from_memory (buf, len, &d.w, &d.h, &d.c))
    throw InputError (path, std::string ("not a readable image (") + stbi_failure_reason () + ")");
  if (d.w <= 0 || d.h <= 0 || std::size_t (d.w) * std::size_t (d.h) > kMaxImagePixels)
    throw InputError (path, "image size " + std::to_string (d.w) + "x" + std::to_string (d.h) +
                                " is out of range (limit " + std::to_string (kMaxImagePixels) + " pixels)");
  checkPlausibleSize (d.bytes, d.w, d.h, path);
  d.is16 = stbi_is_16_bit_from_memory (buf, len) != 0;
  checkComplete (d.bytes, path);
  return d;
}

Decoded
inspect (const std::string& path)
{
  return inspect (readFile (path, kMaxImageFileBytes), path);
}

ImageRGB8
decodeRGB8 (const Decoded& d, const std::string& path);
ImageGray16
decodeGray16 (const Decoded& d, const std::string& path);
} // namespace

ImageRGB8
decodeImageRGB8 (const std::string& bytes, const std::string& name)
{
  if (bytes.size () > kMaxImageFileBytes)
    throw InputError (name, "image file too large");
  return decodeRGB8 (inspect (bytes, name), name);
}

ImageGray16
decodeImageGray16 (const std::string& bytes, const std::string& name)
{
  if (bytes.size () > kMaxImageFileBytes)
    throw InputError (name, "image file too large");
  return decodeGray16 (inspect (bytes, name), name);
}

void
imageInfoFromBytes (const std::string& bytes, const std::string& name, int& width, int& height, int& channels,
                    int& bits)
{
  if (bytes.size () > kMaxImageFileBytes)
    throw InputError (name, "image file too large");
  const Decoded d = inspect (bytes, name);
  width = d.w;
  height = d.h;
  channels = d.c;
  bits = d.is16 ? 16 : 8;
}

void
readImageInfo (const std::string& path, int& width, int& height, int& channels, int& bits)
{
  Decoded d = inspect (path);
  width = d.w;
  height = d.h;
  channels = d.c;
  bits = d.is16 ? 16 : 8;
}

ImageRGB8
readImageRGB8 (const std::string& path)
{
  return decodeRGB8 (inspect (path), path);
}

ImageGray16
readImageGray16 (const std::string& path)
{
  return decodeGray16 (inspect (path), path);
}

namespace
{
ImageRGB8
decodeRGB8 (const Decoded& d, const std::string& path)
{
  if (d.is16)
    throw InputError (path, "expected an 8-bit colour image, found a 16-bit image");
  int w, h, c;
  stbi_uc* px = stbi_load_from_memory (reinterpret_cast<const stbi_uc*> (d.bytes.data ()),
                                       static_cast<int> (d.bytes.size ()), &w, &h, &c, 3);
  if (!px)
    throw InputError (path, std::string ("cannot decode image (") + stbi_failure_reason () + ")");
  ImageRGB8 img;
  img.width = w;
  img.height = h;
  img.data.assign (px, px + std::size_t (w) * h * 3);
  stbi_image_free (px);
  return img;
}

ImageGray16
decodeGray16 (const Decoded& d, const std::string& path)
{
  if (!isPNG (d.bytes))
    throw InputError (path, "expected a 16-bit single-channel PNG, found another format");
  if (!d.is16)
    throw InputError (path, "expected a 16-bit single-channel PNG, found an 8-bit image");
  if (d.c != 1)
    throw InputError (path, "expected a 16-bit single-channel PNG, found " + std::to_string (d.c) + " channels");
  int w, h, c;
  stbi_us* px = stbi_load_16_from_memory (reinterpret_cast<const stbi_uc*> (d.bytes.data ()),
                                          static_cast<int> (d.bytes.size ()), &w, &h, &c, 1);
  if (!px)
    throw InputError (path, std::string ("cannot decode PNG (") + stbi_failure_reason () + ")");
  ImageGray16 img;
  img.width = w;
  img.height = h;
  img.data.assign (px, px + std::size_t (w) * h);
  stbi_image_free (px);
  return img;
}
} // namespace

DepthImage
readDepthPNG (const std::string& path, float scale)
{
  if (!(scale > 0.f))
    throw InputError (path, "depth scale must be positive");
  const ImageGray16 raw = readImageGray16 (path);
  DepthImage d (raw.width, raw.height, 0.f);
  const float inv = 1.f / scale;
  for (std::size_t i = 0; i < raw.data.size (); ++i)
    d.data[i] = raw.data[i] == 0 ? 0.f : float (raw.data[i]) * inv;
  return d;
}

// ---------------------------------------------------------------------------------------
// PNG encoder (zlib), 8/16 bit. Rows use the "Sub" filter, which compresses depth maps
// and renders well without a per-row filter search.
// ---------------------------------------------------------------------------------------
namespace
{
void
put32 (std::vector<std::uint8_t>& out, std::uint32_t v)
{
  out.push_back (std::uint8_t (v >> 24));
  out.push_back (std::uint8_t (v >> 16));
  out.push_back (std::uint8_t (v >> 8));
  out.push_back (std::uint8_t (v));
}

void
chunk (std::vector<std::uint8_t>& out, const char* type, const std::uint8_t* data, std::size_t n)
{
  put32 (out, std::uint32_t (n));
  const std::size_t start = out.size ();
  out.insert (out.end (), type, type + 4);
  if (n)
    out.insert (out.end (), data, data + n);
  const uLong crc = crc32 (0L, out.data () + start, uInt (n + 4));
  put32 (out, std::uint32_t (crc));
}
} // namespace

std::vector<std::uint8_t>
encodePNG (const void* pixels, int width, int height, int channels, int bit_depth)
{
  if (width <= 0 || height <= 0 || (channels != 1 && channels != 3 && channels != 4) ||
      (bit_depth != 8 && bit_depth != 16))
    throw std::invalid_argument ("encodePNG: unsupported image layout");
  const std::size_t bpp = std::size_t (channels) * (bit_depth / 8);
  const std::size_t stride = bpp * width;
  std::vector<std::uint8_t> raw ((stride + 1) * height);
  std::vector<std::uint8_t> row (stride);
  for (int y = 0; y < height; ++y) {
    if (bit_depth == 8)
      std::memcpy (row.data (), static_cast<const std::uint8_t*> (pixels) + stride * y, stride);
    else {
      const std::uint16_t* src = static_cast<const std::uint16_t*> (pixels) + std::size_t (width) * channels * y;
      for (std::size_t i = 0; i < std::size_t (width) * channels; ++i) {
        row[2 * i] = std::uint8_t (src[i] >> 8);
        row[2 * i + 1] = std::uint8_t (src[i] & 0xFF);
      }
    }
    std::uint8_t* dst = &raw[(stride + 1) * y];
    dst[0] = 1; // Sub filter
    for (std::size_t i = 0; i < stride; ++i)
      dst[1 + i] = std::uint8_t (row[i] - (i >= bpp ? row[i - bpp] : 0));
  }
  uLongf zlen = compressBound (uLong (raw.size ()));
  std::vector<std::uint8_t> z (zlen);
  if (compress2 (z.data (), &zlen, raw.data (), uLong (raw.size ()), 6) != Z_OK)
    throw std::runtime_error ("encodePNG: zlib compression failed");
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::uint8_t ihdr[13];
  const std::uint32_t w = width, h = height;
  ihdr[0] = w >> 24;
  ihdr[1] = w >> 16;
  ihdr[2] = w >> 8;
  ihdr[3] = w;
  ihdr[4] = h >> 24;
  ihdr[5] = h >> 16;
  ihdr[6] = h >> 8;
  ihdr[7] = h;
  ihdr[8] = std::uint8_t (bit_depth);
  ihdr[9] = channels == 1 ? 0 : channels == 3 ? 2 : 6;
  ihdr[10] = ihdr[11] = ihdr[12] = 0;
  chunk (out, "IHDR", ihdr, 13);
  chunk (out, "IDAT", z.data (), zlen);
  chunk (out, "IEND", nullptr, 0);
  return out;
}

namespace
{
void
writeBytes (const std::string& path, const std::vector<std::uint8_t>& bytes)
{
  writeFileAtomic (path, [&] (std::ostream& os) {
    os.write (reinterpret_cast<const char*> (bytes.data ()), std::streamsize (bytes.size ()));
  });
}
} // namespace

void
writePNG (const std::string& path, const ImageRGB8& img)
{
  writeBytes (path, encodePNG (img.data.data (), img.width, img.height, 3, 8));
}

void
writePNG (const std::string& path, const ImageGray8& img)
{
  writeBytes (path, encodePNG (img.data.data (), img.width, img.height, 1, 8));
}

void
writePNG (const std::string& path, const ImageGray16& img)
{
  writeBytes (path, encodePNG (img.data.data (), img.width, img.height, 1, 16));
}

void
writeJPEG (const std::string& path, const ImageRGB8& img, int quality)
{
  std::vector<std::uint8_t> bytes;
  auto sink = [] (void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<std::uint8_t>*> (ctx);
    v->insert (v->end (), static_cast<std::uint8_t*> (data), static_cast<std::uint8_t*> (data) + size);
  };
  if (!stbi_write_jpg_to_func (sink, &bytes, img.width, img.height, 3, img.data.data (), std::clamp (quality, 1, 100)))
    throw std::runtime_error (path + ": JPEG encoding failed");
  writeBytes (path, bytes);
}

} // namespace io
} // namespace spnerf
} // namespace pcl
