#include "speleo/io/gmm_json.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr double kWeightTolerance = 1e-3;

/// A float32 as JSON: its exact double value, which nlohmann prints as the shortest round-tripping decimal.
ordered_json number(float v) {
  return ordered_json(static_cast<double>(v));
}

/// Throws ReadError for @p file with "<field>: <problem>".
class Checker {
 public:
  explicit Checker(const std::filesystem::path& file) : file_(file) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw ReadError(file_, field + ": " + problem);
  }

  /// A JSON number that is a finite float32.
  [[nodiscard]] float finite_float(const json& v, const std::string& field) const {
    if (!v.is_number()) fail(field, "expected a number, got " + std::string(v.type_name()));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(field, "not a finite number");
    if (std::abs(d) > static_cast<double>(std::numeric_limits<float>::max()))
      fail(field, "outside float32 range");
    return static_cast<float>(d);
  }

  /// An array of exactly @p n finite float32 numbers.
  template <std::size_t N>
  [[nodiscard]] std::array<float, N> floats(const json& v, const std::string& field) const {
    if (!v.is_array() || v.size() != N) {
      fail(field,
           "expected " + std::to_string(N) + " numbers" +
               (v.is_array() ? ", got " + std::to_string(v.size()) : ", got " + std::string(v.type_name())));
    }
    std::array<float, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = finite_float(v[i], field + "[" + std::to_string(i) + "]");
    return out;
  }

  /// @p object has exactly the fields in @p allowed (all required).
  void fields(const json& object, const std::string& where,
              std::initializer_list<const char*> allowed) const {
    for (const char* name : allowed) {
      if (!object.contains(name)) fail(where.empty() ? std::string(name) : where + "." + name, "missing");
    }
    for (const auto& item : object.items()) {
      bool known = false;
      for (const char* name : allowed) known = known || item.key() == name;
      if (!known) fail(where.empty() ? item.key() : where + "." + item.key(), "unknown field");
    }
  }

 private:
  const std::filesystem::path& file_;
};

}  // namespace

std::string to_map_json(const gmm::KeyframeGmm& kf) {
  if (std::string problem = kf.mixture.validate(kWeightTolerance); !problem.empty()) {
    throw std::invalid_argument("to_map_json: " + problem);
  }
  ordered_json pose = ordered_json::array();
  for (float v : kf.sensor_pose.to_wire()) pose.push_back(number(v));
  std::ostringstream out;
  out << "{\n  \"support\": " << kf.mixture.support_size() << ",\n  \"pose\": " << pose.dump()
      << ",\n  \"components\": [";
  const auto& components = kf.mixture.components();
  for (std::size_t c = 0; c < components.size(); ++c) {
    const gmm::Gaussian& g = components[c];
    ordered_json comp;
    comp["weight"] = number(g.weight);
    comp["mean"] = {number(g.mean.x()), number(g.mean.y()), number(g.mean.z())};
    comp["cov"] = {number(g.cov(0, 0)), number(g.cov(0, 1)), number(g.cov(0, 2)),
                   number(g.cov(1, 1)), number(g.cov(1, 2)), number(g.cov(2, 2))};
    out << (c == 0 ? "\n    " : ",\n    ") << comp.dump();
  }
  out << (components.empty() ? "]\n}\n" : "\n  ]\n}\n");
  return out.str();
}

void write_map_json(const std::filesystem::path& path, const gmm::KeyframeGmm& kf) {
  write_file_atomic(path, to_map_json(kf));
}

gmm::KeyframeGmm parse_map_json(std::string_view text, const std::filesystem::path& file) {
  const Checker check(file);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    throw ReadError(file, std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) throw ReadError(file, "expected a JSON object at the top level");
  check.fields(root, "", {"support", "pose", "components"});

  const json& support = root["support"];
  // nlohmann parses every non-negative integer literal as unsigned; negatives and 1.0 or 1e3 are not.
  if (!support.is_number_unsigned()) check.fail("support", "must be a non-negative integer");
  const std::uint64_t n = support.get<std::uint64_t>();
  if (n > std::numeric_limits<std::uint32_t>::max()) check.fail("support", "does not fit uint32");

  const std::array<float, 6> wire = check.floats<6>(root["pose"], "pose");
  geometry::Pose pose;
  try {
    pose = geometry::Pose::from_wire(wire);
  } catch (const std::exception& e) {
    check.fail("pose", e.what());
  }

  const json& list = root["components"];
  if (!list.is_array()) check.fail("components", "expected an array, got " + std::string(list.type_name()));
  std::vector<gmm::Gaussian> components;
  components.reserve(list.size());
  double weight_sum = 0.0;
  for (std::size_t c = 0; c < list.size(); ++c) {
    const std::string at = "components[" + std::to_string(c) + "]";
    const json& item = list[c];
    if (!item.is_object()) check.fail(at, "expected an object, got " + std::string(item.type_name()));
    check.fields(item, at, {"weight", "mean", "cov"});
    gmm::Gaussian g;
    g.weight = check.finite_float(item["weight"], at + ".weight");
    if (g.weight < 0.0f) check.fail(at + ".weight", "must not be negative");
    const std::array<float, 3> mean = check.floats<3>(item["mean"], at + ".mean");
    g.mean = Eigen::Vector3f(mean[0], mean[1], mean[2]);
    const std::array<float, 6> u = check.floats<6>(item["cov"], at + ".cov");
    g.cov << u[0], u[1], u[2],  //
        u[1], u[3], u[4],       //
        u[2], u[4], u[5];
    const Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
    if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 0.0)) {
      check.fail(at + ".cov", "not positive definite");
    }
    weight_sum += g.weight;
    components.push_back(g);
  }
  if (!components.empty() && std::abs(weight_sum - 1.0) > kWeightTolerance) {
    check.fail("components", "weights sum to " + std::to_string(weight_sum) + ", not 1 (tolerance 1e-3)");
  }
  gmm::GaussianMixture mixture(std::move(components), static_cast<std::uint32_t>(n));
  if (std::string problem = mixture.validate(kWeightTolerance); !problem.empty())
    check.fail("components", problem);
  return gmm::KeyframeGmm{std::move(mixture), pose};
}

gmm::KeyframeGmm read_map_json(const std::filesystem::path& path) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::runtime_error& e) {
    // read_file's message already starts with the path; keep only the reason after it.
    std::string what = e.what();
    const std::string prefix = path.string() + ": ";
    if (what.rfind(prefix, 0) == 0) what.erase(0, prefix.size());
    throw ReadError(path, "cannot read: " + what);
  }
  return parse_map_json(text, path);
}

}  // namespace speleo::io
