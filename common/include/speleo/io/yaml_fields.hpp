#pragma once
/// @file yaml_fields.hpp
/// @brief Reading typed fields out of a YAML node with errors that name the file and the field path
/// (shared by every YAML loader: robot options, missions; header-only, users link yaml-cpp).

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "speleo/geometry/pose.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io::yaml {

/// @brief A YAML mapping and its dotted path ("grid", "peers[1]") in one file.
class Fields {
 public:
  Fields(const std::filesystem::path& file, YAML::Node node, std::string path)
      : file_(file), node_(std::move(node)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail("", "expected a mapping");
  }

  [[nodiscard]] std::string name(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    const std::string field = key.empty() ? path_ : name(key);
    throw io::ReadError(file_, (field.empty() ? "" : field + ": ") + problem);
  }
  [[nodiscard]] bool has(const std::string& key) const { return node_ && node_.IsMap() && node_[key]; }
  [[nodiscard]] YAML::Node raw(const std::string& key) const { return has(key) ? node_[key] : YAML::Node(); }
  /// Fails on keys not in @p known (a misspelt option must not be ignored silently).
  void only(const std::set<std::string>& known) const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      // A key that is a list or a mapping ("{[1, 2]: x}", found by fuzzing) names no field at all.
      if (!kv.first.IsScalar()) fail("", "a key that is not a name (a list or a mapping used as a key)");
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) fail(key, "unknown field");
    }
  }
  [[nodiscard]] Fields child(const std::string& key, bool required = false) const {
    if (required && !has(key)) fail(key, "missing");
    return Fields(file_, raw(key), name(key));
  }

  [[nodiscard]] double number(const std::string& key, double fallback, double lo, double hi,
                              bool required = false) const {
    if (!has(key)) {
      if (required) fail(key, "missing");
      return fallback;
    }
    return number_of(raw(key), key, lo, hi);
  }
  [[nodiscard]] double number_of(const YAML::Node& n, const std::string& key, double lo, double hi) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
      fail(key, "expected a number");
    if (v < lo || v > hi) fail(key, "must be in [" + fmt(lo) + ", " + fmt(hi) + "], got " + fmt(v));
    return v;
  }
  [[nodiscard]] std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t lo,
                                     std::int64_t hi, bool required = false) const {
    if (!has(key)) {
      if (required) fail(key, "missing");
      return fallback;
    }
    std::int64_t v = 0;
    const YAML::Node n = raw(key);
    if (!n.IsScalar() || !YAML::convert<std::int64_t>::decode(n, v)) fail(key, "expected an integer");
    if (v < lo || v > hi)
      fail(key,
           "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
    return v;
  }
  [[nodiscard]] bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    bool v = false;
    const YAML::Node n = raw(key);
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(key, "expected true or false");
    return v;
  }
  [[nodiscard]] std::string text(const std::string& key, const std::string& fallback,
                                 bool required = false) const {
    if (!has(key)) {
      if (required) fail(key, "missing");
      return fallback;
    }
    const YAML::Node n = raw(key);
    if (!n.IsScalar()) fail(key, "expected a string");
    const std::string v = n.as<std::string>();
    if (v.empty()) fail(key, "must not be empty");
    return v;
  }
  /// A list of @p min..max numbers.
  [[nodiscard]] std::vector<double> numbers(const std::string& key, std::size_t min, std::size_t max) const {
    const YAML::Node n = raw(key);
    if (!n) fail(key, "missing");
    return numbers_of(n, key, min, max);
  }
  [[nodiscard]] std::vector<double> numbers_of(const YAML::Node& n, const std::string& key, std::size_t min,
                                               std::size_t max) const {
    const std::string want =
        min == max ? std::to_string(min) : std::to_string(min) + " or " + std::to_string(max);
    if (!n.IsSequence() || n.size() < min || n.size() > max)
      fail(key, "expected a list of " + want + " numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      out.push_back(number_of(n[i], key + "[" + std::to_string(i) + "]", -1e9, 1e9));
    }
    return out;
  }
  /// [x, y, z, roll, pitch, yaw] (metres, radians).
  [[nodiscard]] geometry::Pose pose(const std::string& key) const {
    const std::vector<double> v = numbers(key, 6, 6);
    for (std::size_t i = 3; i < 6; ++i) {
      if (std::abs(v[i]) > 2.0 * M_PI) fail(key, "angles are radians within [-2 pi, 2 pi]");
    }
    return geometry::Pose::from_xyz_rpy(v[0], v[1], v[2], v[3], v[4], v[5]);
  }

  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  [[nodiscard]] static std::string fmt(double v) {
    std::string s = std::to_string(v);
    while (s.size() > 1 && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  }

  std::filesystem::path file_;
  YAML::Node node_;
  std::string path_;
};

/// Parses @p path as YAML. @throws io::ReadError naming the file and the line of a syntax error.
[[nodiscard]] inline YAML::Node load_yaml_file(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) throw io::ReadError(path, "no such file");
  try {
    return YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw io::ReadError(path, "line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

}  // namespace speleo::io::yaml
