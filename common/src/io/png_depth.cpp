#include "speleo/io/png_depth.hpp"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io {
namespace {

// Depth images larger than this are refused on both sides (the camera model accepts the same range).
constexpr png_uint_32 kMaxSide = 16384;

// libpng reports errors through a callback that must not return; it longjmps back to the setjmp in the
// small decode/encode functions below. Those functions hold only trivially destructible locals, and
// everything that owns memory lives in their callers, so no C++ destructor is ever skipped.
struct ErrorSink {
  char message[256] = {0};
};

void on_png_error(png_structp png, png_const_charp msg) {
  auto* sink = static_cast<ErrorSink*>(png_get_error_ptr(png));
  if (sink != nullptr) std::snprintf(sink->message, sizeof sink->message, "%s", msg);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp /*png*/, png_const_charp /*msg*/) {}

struct MemoryReader {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
};

void read_from_memory(png_structp png, png_bytep out, png_size_t n) {
  auto* r = static_cast<MemoryReader*>(png_get_io_ptr(png));
  if (n > r->size - r->pos) png_error(png, "file is truncated (the data ends early)");
  std::memcpy(out, r->data + r->pos, n);
  r->pos += n;
}

struct Header {
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  std::size_t row_bytes = 0;
};

// Returns false (message in the sink) when libpng failed.
bool decode_header(png_structp png, png_infop info, Header* header) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  png_uint_32 w = 0;
  png_uint_32 h = 0;
  int depth = 0;
  int colour = 0;
  int interlace = 0;
  png_get_IHDR(png, info, &w, &h, &depth, &colour, &interlace, nullptr, nullptr);
  header->width = w;
  header->height = h;
  header->bit_depth = depth;
  header->color_type = colour;
  if (interlace != PNG_INTERLACE_NONE) png_set_interlace_handling(png);
  png_read_update_info(png, info);
  header->row_bytes = png_get_rowbytes(png, info);
  return true;
}

bool decode_rows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

struct ReadGuard {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~ReadGuard() { png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr); }
};

std::string colour_name(int colour_type) {
  switch (colour_type) {
    case PNG_COLOR_TYPE_GRAY:
      return "grayscale (1 channel)";
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return "grayscale+alpha (2 channels)";
    case PNG_COLOR_TYPE_RGB:
      return "RGB (3 channels)";
    case PNG_COLOR_TYPE_RGB_ALPHA:
      return "RGBA (4 channels)";
    case PNG_COLOR_TYPE_PALETTE:
      return "palette (indexed colour)";
    default:
      return "colour type " + std::to_string(colour_type);
  }
}

void append_to_string(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  try {
    out->append(reinterpret_cast<const char*>(data), n);
  } catch (...) {
    png_error(png, "out of memory while encoding");
  }
}

void flush_nothing(png_structp /*png*/) {}

bool encode(png_structp png, png_infop info, png_uint_32 width, png_uint_32 height, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, width, height, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

struct WriteGuard {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~WriteGuard() { png_destroy_write_struct(&png, info != nullptr ? &info : nullptr); }
};

}  // namespace

sensors::DepthImage read_depth_png(const std::filesystem::path& path, double depth_scale) {
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) {
    throw ReadError(path, "depth_scale: must be a positive number (got " + std::to_string(depth_scale) + ")");
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ReadError(path, "file not found");
  if (std::filesystem::is_directory(path, ec)) throw ReadError(path, "is a folder, not a file");
  std::string bytes;
  try {
    bytes = read_file(path);
  } catch (const std::runtime_error& e) {
    throw ReadError(path, std::string("cannot read: ") + e.what());
  }
  constexpr std::size_t kSignature = 8;
  if (bytes.size() < kSignature ||
      png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, kSignature) != 0) {
    throw ReadError(path, "not a PNG file (bad signature)");
  }

  ErrorSink sink;
  ReadGuard guard;
  guard.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &sink, on_png_error, on_png_warning);
  if (guard.png == nullptr) throw ReadError(path, "libpng: cannot create a read structure");
  guard.info = png_create_info_struct(guard.png);
  if (guard.info == nullptr) throw ReadError(path, "libpng: cannot create an info structure");
  MemoryReader reader{reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), 0};
  png_set_read_fn(guard.png, &reader, read_from_memory);

  Header header;
  if (!decode_header(guard.png, guard.info, &header)) {
    throw ReadError(path, std::string("corrupt PNG header: ") + sink.message);
  }
  if (header.color_type == PNG_COLOR_TYPE_GRAY && header.bit_depth != 16) {
    throw ReadError(path, "bit depth: " + std::to_string(header.bit_depth) +
                              "-bit PNG given as depth; depth PNGs must be 16-bit single-channel");
  }
  if (header.color_type != PNG_COLOR_TYPE_GRAY) {
    throw ReadError(path, "colour type: " + colour_name(header.color_type) + ", " +
                              std::to_string(header.bit_depth) +
                              "-bit PNG given as depth; depth PNGs must be 16-bit single-channel");
  }
  if (header.width == 0 || header.height == 0 || header.width > kMaxSide || header.height > kMaxSide) {
    throw ReadError(path, "size: " + std::to_string(header.width) + "x" + std::to_string(header.height) +
                              " is outside 1.." + std::to_string(kMaxSide) + " per side");
  }
  const std::size_t width = header.width;
  const std::size_t height = header.height;
  if (header.row_bytes != width * 2) {
    throw ReadError(path, "row size: " + std::to_string(header.row_bytes) + " bytes, expected " +
                              std::to_string(width * 2));
  }

  std::vector<unsigned char> pixels(width * height * 2);
  std::vector<png_bytep> rows(height);
  for (std::size_t v = 0; v < height; ++v) rows[v] = pixels.data() + v * width * 2;
  if (!decode_rows(guard.png, guard.info, rows.data())) {
    throw ReadError(path, std::string("corrupt or truncated image data: ") + sink.message);
  }

  sensors::DepthImage image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.depth_m.resize(width * height);
  for (std::size_t i = 0; i < width * height; ++i) {
    // PNG stores 16-bit samples big-endian.
    const unsigned value = (static_cast<unsigned>(pixels[2 * i]) << 8) | pixels[2 * i + 1];
    image.depth_m[i] = static_cast<float>(value / depth_scale);
  }
  return image;
}

void write_depth_png(const std::filesystem::path& path, const sensors::DepthImage& image,
                     double depth_scale) {
  auto fail = [&](const std::string& problem) { throw std::runtime_error(path.string() + ": " + problem); };
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) fail("depth_scale must be a positive number");
  if (image.width <= 0 || image.height <= 0 || static_cast<png_uint_32>(image.width) > kMaxSide ||
      static_cast<png_uint_32>(image.height) > kMaxSide) {
    fail("image size " + std::to_string(image.width) + "x" + std::to_string(image.height) +
         " is outside 1.." + std::to_string(kMaxSide) + " per side");
  }
  const std::size_t width = static_cast<std::size_t>(image.width);
  const std::size_t height = static_cast<std::size_t>(image.height);
  if (image.depth_m.size() != width * height) {
    fail("image has " + std::to_string(image.depth_m.size()) + " depth values for " + std::to_string(width) +
         "x" + std::to_string(height));
  }

  std::vector<unsigned char> pixels(width * height * 2);
  for (std::size_t i = 0; i < width * height; ++i) {
    const double units = std::round(static_cast<double>(image.depth_m[i]) * depth_scale);
    const unsigned value =
        (std::isfinite(units) && units > 0.0 && units <= 65535.0) ? static_cast<unsigned>(units) : 0U;
    pixels[2 * i] = static_cast<unsigned char>(value >> 8);
    pixels[2 * i + 1] = static_cast<unsigned char>(value & 0xFFU);
  }
  std::vector<png_bytep> rows(height);
  for (std::size_t v = 0; v < height; ++v) rows[v] = pixels.data() + v * width * 2;

  std::string encoded;
  encoded.reserve(pixels.size() / 2 + 1024);
  ErrorSink sink;
  WriteGuard guard;
  guard.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, on_png_error, on_png_warning);
  if (guard.png == nullptr) fail("libpng: cannot create a write structure");
  guard.info = png_create_info_struct(guard.png);
  if (guard.info == nullptr) fail("libpng: cannot create an info structure");
  png_set_write_fn(guard.png, &encoded, append_to_string, flush_nothing);
  if (!encode(guard.png, guard.info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
              rows.data())) {
    fail(std::string("encoding the PNG failed: ") + sink.message);
  }
  write_file_atomic(path, encoded);
}

}  // namespace speleo::io
