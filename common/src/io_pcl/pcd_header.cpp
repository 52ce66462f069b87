#include "pcd_header.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "speleo/io/read_error.hpp"

namespace speleo::io::detail {
namespace {

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;

std::vector<std::string> split(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> out;
  for (std::string t; ss >> t;) out.push_back(t);
  return out;
}

std::uint64_t parse_count(const std::filesystem::path& path, const std::string& key, const std::string& token,
                          std::uint64_t max) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(token.c_str(), &end, 10);
  if (token.empty() || token[0] == '-' || *end != '\0' || errno != 0 || v > max) {
    throw ReadError(
        path, "header: " + key + ": '" + token + "' is not a whole number in 0.." + std::to_string(max));
  }
  return v;
}

/// Takes the header one keyword line at a time, then checks that the lines agree.
class HeaderParser {
 public:
  explicit HeaderParser(const std::filesystem::path& path) : path_(path) {}

  /// Returns true on the DATA line, the last one of the header.
  bool take(const std::string& key, const std::vector<std::string>& values) {
    if (key == "VERSION") return false;
    if (key == "FIELDS" || key == "COLUMNS") {
      h_.fields = values;
    } else if (key == "SIZE") {
      take_sizes(values);
    } else if (key == "TYPE") {
      take_types(values);
    } else if (key == "COUNT") {
      take_counts(values);
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      take_dimension(key, values);
    } else if (key == "VIEWPOINT") {
      take_viewpoint(values);
    } else if (key == "DATA") {
      take_data(values);
      return true;
    } else {
      throw ReadError(path_, "header: unknown keyword '" + key + "' (not a PCD file?)");
    }
    return false;
  }

  [[nodiscard]] PcdHeader finish(std::uint64_t data_offset, std::uint64_t data_line);

 private:
  void take_sizes(const std::vector<std::string>& values) {
    has_size_ = true;
    for (const auto& v : values) {
      const auto s = parse_count(path_, "SIZE", v, 8);
      if (s != 1 && s != 2 && s != 4 && s != 8)
        throw ReadError(path_, "header: SIZE: " + v + " is not 1, 2, 4 or 8");
      h_.sizes.push_back(static_cast<unsigned>(s));
    }
  }
  void take_types(const std::vector<std::string>& values) {
    has_type_ = true;
    for (const auto& v : values) {
      if (v != "F" && v != "I" && v != "U")
        throw ReadError(path_, "header: TYPE: '" + v + "' is not F, I or U");
      h_.types.push_back(v[0]);
    }
  }
  void take_counts(const std::vector<std::string>& values) {
    has_count_ = true;
    for (const auto& v : values) {
      const auto c = parse_count(path_, "COUNT", v, 1u << 20);
      if (c == 0) throw ReadError(path_, "header: COUNT: 0 is not allowed");
      h_.counts.push_back(static_cast<unsigned>(c));
    }
  }
  void take_dimension(const std::string& key, const std::vector<std::string>& values) {
    if (values.size() != 1) throw ReadError(path_, "header: " + key + ": expected one number");
    const auto v = parse_count(path_, key, values[0], kPcdMaxPoints);
    if (key == "WIDTH") {
      h_.width = v;
      has_width_ = true;
    } else if (key == "HEIGHT") {
      h_.height = v;
    } else {
      h_.points = v;
      has_points_ = true;
    }
  }
  void take_viewpoint(const std::vector<std::string>& values) {
    if (values.size() != 7) throw ReadError(path_, "header: VIEWPOINT: expected 7 numbers");
    for (int i = 0; i < 3; ++i) {
      const std::string& t = values[static_cast<std::size_t>(i)];
      char* end = nullptr;
      const float v = std::strtof(t.c_str(), &end);
      if (*end != '\0' || !std::isfinite(v))
        throw ReadError(path_, "header: VIEWPOINT: '" + t + "' is not a finite number");
      h_.viewpoint[i] = v;
    }
  }
  void take_data(const std::vector<std::string>& values) {
    if (values.size() != 1)
      throw ReadError(path_, "header: DATA: expected ascii, binary or binary_compressed");
    if (values[0] == "ascii") {
      h_.data = PcdData::kAscii;
    } else if (values[0] == "binary") {
      h_.data = PcdData::kBinary;
    } else if (values[0] == "binary_compressed") {
      h_.data = PcdData::kBinaryCompressed;
    } else {
      throw ReadError(path_, "header: DATA: '" + values[0] + "' is not ascii, binary or binary_compressed");
    }
  }
  void check_list(const char* key, bool present, std::size_t n) const {
    if (!present || n != h_.fields.size()) {
      throw ReadError(path_, std::string("header: ") + key + ": " + std::to_string(n) + " entries for " +
                                 std::to_string(h_.fields.size()) + " fields");
    }
  }

  const std::filesystem::path& path_;
  PcdHeader h_;
  bool has_size_ = false;
  bool has_type_ = false;
  bool has_count_ = false;
  bool has_width_ = false;
  bool has_points_ = false;
};

PcdHeader HeaderParser::finish(std::uint64_t data_offset, std::uint64_t data_line) {
  h_.data_offset = data_offset;
  h_.data_line = data_line;
  if (h_.fields.empty()) throw ReadError(path_, "header: FIELDS: missing or empty");
  check_list("SIZE", has_size_, h_.sizes.size());
  check_list("TYPE", has_type_, h_.types.size());
  if (!has_count_) h_.counts.assign(h_.fields.size(), 1);
  check_list("COUNT", true, h_.counts.size());
  for (std::size_t i = 0; i < h_.fields.size(); ++i) {
    if (h_.types[i] == 'F' && h_.sizes[i] != 4 && h_.sizes[i] != 8) {
      throw ReadError(path_, "header: field '" + h_.fields[i] + "': a float of " +
                                 std::to_string(h_.sizes[i]) + " bytes");
    }
  }
  if (!has_width_) throw ReadError(path_, "header: WIDTH: missing");
  if (!has_points_) h_.points = h_.width * h_.height;
  if (h_.width * h_.height != h_.points) {
    throw ReadError(path_, "header: WIDTH x HEIGHT (" + std::to_string(h_.width) + " x " +
                               std::to_string(h_.height) + ") differs from POINTS (" +
                               std::to_string(h_.points) + ")");
  }
  if (h_.point_bytes() > kPcdMaxPointBytes) {
    throw ReadError(path_, "header: a point of " + std::to_string(h_.point_bytes()) +
                               " bytes (SIZE x COUNT) exceeds the 16 MiB limit");
  }
  if (h_.body_bytes() > kPcdMaxBodyBytes) {
    throw ReadError(path_, "header: " + std::to_string(h_.points) + " points of " +
                               std::to_string(h_.point_bytes()) + " bytes exceed the 4 GiB limit");
  }
  return h_;
}

}  // namespace

PcdHeader parse_pcd_header(const std::filesystem::path& path, std::istream& in) {
  HeaderParser parser(path);
  std::string line;
  std::uint64_t consumed = 0;
  std::uint64_t lines = 0;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    ++lines;
    if (consumed > kMaxHeaderBytes) throw ReadError(path, "header: longer than 1 MiB (not a PCD file?)");
    if (!line.empty() && line.back() == '\r') line.pop_back();  // written on Windows
    const auto tokens = split(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    if (parser.take(tokens[0], {tokens.begin() + 1, tokens.end()})) return parser.finish(consumed, lines + 1);
  }
  throw ReadError(path, "header: no DATA line (not a PCD file, or truncated in its header)");
}

}  // namespace speleo::io::detail
