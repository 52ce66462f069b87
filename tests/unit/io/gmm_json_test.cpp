#include "speleo/io/gmm_json.hpp"

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

gmm::KeyframeGmm random_keyframe(std::size_t k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<gmm::Gaussian> components(k);
  for (gmm::Gaussian& g : components) {
    g.weight = static_cast<float>(1.0 + u(rng) * 0.9);
    g.mean = Eigen::Vector3f(static_cast<float>(7.0 * u(rng)), static_cast<float>(0.3 * u(rng)),
                             static_cast<float>(1e3 * u(rng)));
    const Eigen::Matrix3d a = Eigen::Matrix3d::NullaryExpr([&] { return 0.1 * u(rng); });
    const Eigen::Matrix3d cov = a * a.transpose() + 1e-5 * Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = r; c < 3; ++c) g.cov(r, c) = g.cov(c, r) = static_cast<float>(cov(r, c));
    }
  }
  gmm::GaussianMixture mixture(std::move(components), 4000000000u);
  mixture.normalise_weights();
  return gmm::KeyframeGmm{std::move(mixture), geometry::Pose::from_xyz_rpy(-3.25, 0.1, 12.0, 0.2, 0.7, -2.9)};
}

bool same_bits(float a, float b) {
  return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
}

void expect_bit_identical(const gmm::KeyframeGmm& a, const gmm::KeyframeGmm& b) {
  EXPECT_EQ(a.mixture.support_size(), b.mixture.support_size());
  ASSERT_EQ(a.mixture.size(), b.mixture.size());
  for (std::size_t c = 0; c < a.mixture.size(); ++c) {
    const gmm::Gaussian& x = a.mixture.components()[c];
    const gmm::Gaussian& y = b.mixture.components()[c];
    EXPECT_TRUE(same_bits(x.weight, y.weight)) << c;
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(x.mean[i], y.mean[i])) << c;
    for (int i = 0; i < 9; ++i) EXPECT_TRUE(same_bits(x.cov(i), y.cov(i))) << c;
  }
  const geometry::PoseWire wa = a.sensor_pose.to_wire();
  const geometry::PoseWire wb = b.sensor_pose.to_wire();
  for (std::size_t i = 0; i < 6; ++i) EXPECT_TRUE(same_bits(wa[i], wb[i])) << "pose[" << i << "]";
}

/// The parse error message for @p text, or "" when it parses.
std::string error_of(const std::string& text) {
  try {
    (void)parse_map_json(text, "MAP.json");
  } catch (const ReadError& e) {
    EXPECT_EQ(e.file(), std::filesystem::path("MAP.json"));
    return e.what();
  }
  return "";
}

const char* kOne = R"({"support": 10, "pose": [0, 0, 0, 0, 0, 0],
  "components": [{"weight": 1, "mean": [1, 2, 3], "cov": [1, 0, 0, 1, 0, 1]}]})";

TEST(GmmJson, SchemaIsExactlySupportPoseComponents) {
  const std::string text = to_map_json(random_keyframe(2, 1));
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
  ASSERT_EQ(j.size(), 3u);
  auto it = j.begin();
  EXPECT_EQ(it.key(), "support");
  EXPECT_EQ((++it).key(), "pose");
  EXPECT_EQ((++it).key(), "components");
  EXPECT_EQ(j["support"].get<std::uint64_t>(), 4000000000u);
  EXPECT_EQ(j["pose"].size(), 6u);
  ASSERT_EQ(j["components"].size(), 2u);
  const auto& c = j["components"][0];
  EXPECT_EQ(c.size(), 3u);
  EXPECT_TRUE(c["weight"].is_number());
  EXPECT_EQ(c["mean"].size(), 3u);
  EXPECT_EQ(c["cov"].size(), 6u);
}

TEST(GmmJson, RoundTripIsBitExact) {
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const gmm::KeyframeGmm kf = random_keyframe(100, seed);
    const std::string text = to_map_json(kf);
    const gmm::KeyframeGmm back = parse_map_json(text, "MAP.json");
    expect_bit_identical(kf, back);
    EXPECT_EQ(to_map_json(back), text);
  }
}

TEST(GmmJson, HardFloatsRoundTripExactly) {
  gmm::KeyframeGmm kf = random_keyframe(1, 3);
  gmm::Gaussian& g = kf.mixture.components()[0];
  g.mean =
      Eigen::Vector3f(0.1f, std::numeric_limits<float>::denorm_min(), -std::numeric_limits<float>::max());
  g.cov = Eigen::Matrix3f::Identity() * 1.17549435e-38f * 1e6f;
  g.cov(2, 2) = std::numeric_limits<float>::max() / 4.0f;
  const gmm::KeyframeGmm back = parse_map_json(to_map_json(kf), "MAP.json");
  expect_bit_identical(kf, back);
}

TEST(GmmJson, WriteAndReadAFile) {
  test::ScratchDir dir;
  const gmm::KeyframeGmm kf = random_keyframe(100, 4);
  write_map_json(dir / "MAP.json", kf);
  expect_bit_identical(kf, read_map_json(dir / "MAP.json"));
  write_map_json(dir / "MAP.json", random_keyframe(0, 5));  // replaced atomically
  EXPECT_TRUE(read_map_json(dir / "MAP.json").mixture.empty());
}

TEST(GmmJson, MissingFileIsAReadErrorNamingIt) {
  test::ScratchDir dir;
  try {
    (void)read_map_json(dir / "nope.json");
    FAIL() << "no error";
  } catch (const ReadError& e) {
    EXPECT_EQ(e.file(), dir / "nope.json");
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
}

TEST(GmmJson, WriterRefusesInvalidMixtures) {
  gmm::KeyframeGmm kf = random_keyframe(3, 6);
  kf.mixture.components()[1].mean.x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)to_map_json(kf), std::invalid_argument);
  kf = random_keyframe(3, 6);
  kf.mixture.components()[0].weight = 3.0f;
  EXPECT_THROW((void)to_map_json(kf), std::invalid_argument);
}

TEST(GmmJson, MinimalDocumentParses) {
  EXPECT_EQ(error_of(kOne), "");
  EXPECT_EQ(error_of(R"({"support": 0, "pose": [1, 2, 3, 0.1, 0.2, 0.3], "components": []})"), "");
}

TEST(GmmJson, EveryMalformedCaseIsNamed) {
  const std::string c0 = R"({"weight": 0.5, "mean": [0, 0, 0], "cov": [1, 0, 0, 1, 0, 1]})";
  auto doc = [&](const std::string& support, const std::string& pose, const std::string& comp3) {
    return R"({"support": )" + support + R"(, "pose": )" + pose + R"(, "components": [)" + c0 + "," + c0 +
           "," + R"({"weight": 0, "mean": [0, 0, 0], "cov": [1, 0, 0, 1, 0, 1]},)" + comp3 + "]}";
  };
  const std::string pose = "[0, 0, 0, 0, 0, 0]";
  const std::string good3 = R"({"weight": 0, "mean": [1, 2, 3], "cov": [1, 0.5, 0, 1, 0, 1]})";
  ASSERT_EQ(error_of(doc("10", pose, good3)), "");
  auto comp = [](const std::string& w, const std::string& m, const std::string& c) {
    return R"({"weight": )" + w + R"(, "mean": )" + m + R"(, "cov": )" + c + "}";
  };
  const std::string m = "[1, 2, 3]";
  const std::string c = "[1, 0, 0, 1, 0, 1]";
  struct Case {
    std::string text;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"", "not valid JSON"},
      {"{\"support\": 1,", "not valid JSON"},
      {R"({"support": NaN, "pose": [0,0,0,0,0,0], "components": []})", "not valid JSON"},
      {"[1, 2]", "expected a JSON object"},
      {R"({"pose": [0,0,0,0,0,0], "components": []})", "support: missing"},
      {R"({"support": 1, "components": []})", "pose: missing"},
      {R"({"support": 1, "pose": [0,0,0,0,0,0]})", "components: missing"},
      {R"({"support": 1, "pose": [0,0,0,0,0,0], "components": [], "extra": 1})", "extra: unknown field"},
      {doc("-1", pose, good3), "support: must be a non-negative integer"},
      {doc("1.5", pose, good3), "support: must be a non-negative integer"},
      {doc("\"10\"", pose, good3), "support: must be a non-negative integer"},
      {doc("4294967296", pose, good3), "support: does not fit uint32"},
      {doc("10", "[0, 0, 0, 0, 0]", good3), "pose: expected 6 numbers"},
      {doc("10", "{}", good3), "pose: expected 6 numbers"},
      {doc("10", "[0, 0, 0, 0, \"x\", 0]", good3), "pose[4]: expected a number"},
      {doc("10", "[0, 0, 1e39, 0, 0, 0]", good3), "pose[2]: outside float32 range"},
      {doc("10", "[0, 0, 1e999, 0, 0, 0]", good3), "number overflow"},
      {R"({"support": 1, "pose": [0,0,0,0,0,0], "components": {}})", "components: expected an array"},
      {doc("10", pose, "7"), "components[3]: expected an object"},
      {doc("10", pose, R"({"mean": [1, 2, 3], "cov": [1, 0, 0, 1, 0, 1]})"), "components[3].weight: missing"},
      {doc("10", pose, R"({"weight": 0, "cov": [1, 0, 0, 1, 0, 1]})"), "components[3].mean: missing"},
      {doc("10", pose, R"({"weight": 0, "mean": [1, 2, 3]})"), "components[3].cov: missing"},
      {doc("10", pose, R"({"weight": 0, "mean": [1, 2, 3], "cov": [1, 0, 0, 1, 0, 1], "id": 3})"),
       "components[3].id: unknown field"},
      {doc("10", pose, comp("\"0\"", m, c)), "components[3].weight: expected a number"},
      {doc("10", pose, comp("null", m, c)), "components[3].weight: expected a number"},
      {doc("10", pose, comp("-0.1", m, c)), "components[3].weight: must not be negative"},
      {doc("10", pose, comp("0", "[1, 2]", c)), "components[3].mean: expected 3 numbers"},
      {doc("10", pose, comp("0", "[1, 2, 3, 4]", c)), "components[3].mean: expected 3 numbers"},
      {doc("10", pose, comp("0", "[1, null, 3]", c)), "components[3].mean[1]: expected a number"},
      {doc("10", pose, comp("0", m, "[1, 0, 0, 1, 0]")), "components[3].cov: expected 6 numbers"},
      {doc("10", pose, comp("0", m, "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]")),
       "components[3].cov: expected 6 numbers"},
      {doc("10", pose, comp("0", m, "[1, 0, 0, 1, 0, 1e40]")), "components[3].cov[5]: outside float32 range"},
      {doc("10", pose, comp("0", m, "[1, 0, 0, 1, 0, -1]")), "components[3].cov: not positive definite"},
      {doc("10", pose, comp("0", m, "[1, 2, 0, 1, 0, 1]")), "components[3].cov: not positive definite"},
      {doc("10", pose, comp("0", m, "[0, 0, 0, 0, 0, 0]")), "components[3].cov: not positive definite"},
      {doc("10", pose, comp("0.5", m, c)), "components: weights sum to 1.5"},
      {R"({"support": 1, "pose": [0,0,0,0,0,0], "components": [)" + comp("0.998", m, c) + "]}",
       "components: weights sum to 0.998"},
  };
  for (const Case& k : cases) {
    const std::string error = error_of(k.text);
    EXPECT_NE(error.find("MAP.json: "), std::string::npos) << k.expect << " -> " << error;
    EXPECT_NE(error.find(k.expect), std::string::npos)
        << "want \"" << k.expect << "\", got \"" << error << "\"";
  }
  // Within the 1e-3 tolerance is fine.
  EXPECT_EQ(
      error_of(R"({"support": 1, "pose": [0,0,0,0,0,0], "components": [)" + comp("0.9995", m, c) + "]}"), "");
}

}  // namespace
}  // namespace speleo::io
