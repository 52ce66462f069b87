#pragma once
/// @file io_test_files.hpp
/// @brief Makers of small PCD / PNG files for the io tests, written independently of the code under test,
/// and an independent LZF decoder (the oracle for PCL's binary_compressed PCDs).

#include <png.h>

#include <cstdint>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace speleo::test {

/// One PCD field: name, SIZE, TYPE and COUNT as the header states them.
struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
};

/// Points as rows of doubles, one value per field element (COUNT > 1 fields take several values).
using PcdRows = std::vector<std::vector<double>>;

inline std::string pcd_header(const std::vector<PcdField>& fields, int width, int height,
                              const std::string& data, long points = -1,
                              const std::string& viewpoint = "0 0 0 1 0 0 0") {
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const auto& f : fields) h << ' ' << f.name;
  h << "\nSIZE";
  for (const auto& f : fields) h << ' ' << f.size;
  h << "\nTYPE";
  for (const auto& f : fields) h << ' ' << f.type;
  h << "\nCOUNT";
  for (const auto& f : fields) h << ' ' << f.count;
  h << "\nWIDTH " << width << "\nHEIGHT " << height << "\nVIEWPOINT " << viewpoint << "\nPOINTS "
    << (points < 0 ? static_cast<long>(width) * height : points) << "\nDATA " << data << "\n";
  return h.str();
}

/// Encodes one value as the field's binary type (host order, little-endian on every machine we run on).
inline void append_binary(std::string& out, const PcdField& f, double value) {
  char bytes[8] = {0};
  if (f.type == 'F' && f.size == 4) {
    const float v = static_cast<float>(value);
    std::memcpy(bytes, &v, 4);
  } else if (f.type == 'F' && f.size == 8) {
    std::memcpy(bytes, &value, 8);
  } else if (f.type == 'U' && f.size == 1) {
    bytes[0] = static_cast<char>(static_cast<std::uint8_t>(value));
  } else if (f.type == 'U' && f.size == 4) {
    const auto v = static_cast<std::uint32_t>(value);
    std::memcpy(bytes, &v, 4);
  } else if (f.type == 'I' && f.size == 4) {
    const auto v = static_cast<std::int32_t>(value);
    std::memcpy(bytes, &v, 4);
  } else {
    throw std::invalid_argument("append_binary: unsupported field type");
  }
  out.append(bytes, static_cast<std::size_t>(f.size));
}

inline std::string pcd_ascii(const std::vector<PcdField>& fields, int width, int height,
                             const PcdRows& rows) {
  std::ostringstream body;
  body.precision(9);
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) body << (i ? " " : "") << row[i];
    body << "\n";
  }
  return pcd_header(fields, width, height, "ascii") + body.str();
}

inline std::string pcd_binary(const std::vector<PcdField>& fields, int width, int height,
                              const PcdRows& rows) {
  std::string body;
  for (const auto& row : rows) {
    std::size_t k = 0;
    for (const auto& f : fields) {
      for (int c = 0; c < f.count; ++c) append_binary(body, f, row.at(k++));
    }
  }
  return pcd_header(fields, width, height, "binary") + body;
}

/// A valid LZF stream made of literal runs only (control byte n < 32 copies n + 1 bytes).
inline std::string lzf_literal_only(const std::string& raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); i += 32) {
    const std::size_t n = std::min<std::size_t>(32, raw.size() - i);
    out.push_back(static_cast<char>(n - 1));
    out.append(raw, i, n);
  }
  return out;
}

/// PCL's binary_compressed layout: the fields are stored one after another (all x, then all y, ...),
/// LZF-compressed, preceded by the compressed and uncompressed sizes as uint32.
inline std::string pcd_binary_compressed(const std::vector<PcdField>& fields, int width, int height,
                                         const PcdRows& rows) {
  std::string raw;
  std::size_t first = 0;
  for (const auto& f : fields) {
    for (const auto& row : rows) {
      for (int c = 0; c < f.count; ++c) append_binary(raw, f, row.at(first + static_cast<std::size_t>(c)));
    }
    first += static_cast<std::size_t>(f.count);
  }
  const std::string packed = lzf_literal_only(raw);
  const auto compressed = static_cast<std::uint32_t>(packed.size());
  const auto uncompressed = static_cast<std::uint32_t>(raw.size());
  std::string sizes(8, '\0');
  std::memcpy(sizes.data(), &compressed, 4);
  std::memcpy(sizes.data() + 4, &uncompressed, 4);
  return pcd_header(fields, width, height, "binary_compressed") + sizes + packed;
}

/// Independent LZF decoder (the format PCL's binary_compressed uses). @throws std::runtime_error on
/// corrupt input.
inline std::vector<std::uint8_t> lzf_decode(const std::uint8_t* in, std::size_t in_size,
                                            std::size_t out_size) {
  std::vector<std::uint8_t> out;
  out.reserve(out_size);
  std::size_t ip = 0;
  while (ip < in_size) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t n = ctrl + 1;
      if (ip + n > in_size) throw std::runtime_error("lzf: literal run past the end");
      out.insert(out.end(), in + ip, in + ip + n);
      ip += n;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size) throw std::runtime_error("lzf: truncated length");
        len += in[ip++];
      }
      if (ip >= in_size) throw std::runtime_error("lzf: truncated back reference");
      const std::size_t back = ((ctrl & 0x1fU) << 8) + in[ip++] + 1;
      if (back > out.size()) throw std::runtime_error("lzf: back reference before the start");
      std::size_t ref = out.size() - back;
      for (std::size_t i = 0; i < len + 2; ++i) out.push_back(out[ref++]);
    }
  }
  if (out.size() != out_size) throw std::runtime_error("lzf: decoded size differs from the declared size");
  return out;
}

/// Encodes a PNG with libpng's simplified API (a different code path from the reader under test).
/// @p format e.g. PNG_FORMAT_GRAY (8-bit), PNG_FORMAT_RGB, PNG_FORMAT_LINEAR_Y (16-bit grey).
inline std::string png_simplified(int width, int height, png_uint_32 format, const void* pixels) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = format;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&image, nullptr, &size, 0, pixels, 0, nullptr)) {
    throw std::runtime_error(std::string("png_simplified: ") + image.message);
  }
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&image, out.data(), &size, 0, pixels, 0, nullptr)) {
    throw std::runtime_error(std::string("png_simplified: ") + image.message);
  }
  out.resize(size);
  return out;
}

/// 16-bit single-channel PNG with exactly these raw values.
inline std::string png_gray16(int width, int height, const std::vector<std::uint16_t>& values) {
  return png_simplified(width, height, PNG_FORMAT_LINEAR_Y, values.data());
}

}  // namespace speleo::test
