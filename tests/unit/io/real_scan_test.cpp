#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_files.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

/// The x y z of every point of a binary_compressed PCD, decoded without PCL or the code under test.
struct OracleCloud {
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::vector<float> x, y, z;
  [[nodiscard]] std::size_t valid() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      n += std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i]);
    return n;
  }
};

OracleCloud decode_compressed_pcd(const std::string& bytes) {
  OracleCloud out;
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::uint64_t points = 0;
  std::size_t pos = 0;
  while (true) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) throw std::runtime_error("oracle: no DATA line");
    std::istringstream line(bytes.substr(pos, eol - pos));
    pos = eol + 1;
    std::string key;
    line >> key;
    if (key == "FIELDS") {
      for (std::string f; line >> f;) fields.push_back(f);
    } else if (key == "SIZE") {
      for (std::size_t s; line >> s;) sizes.push_back(s);
    } else if (key == "COUNT") {
      for (std::size_t c; line >> c;) counts.push_back(c);
    } else if (key == "WIDTH") {
      line >> out.width;
    } else if (key == "HEIGHT") {
      line >> out.height;
    } else if (key == "POINTS") {
      line >> points;
    } else if (key == "DATA") {
      std::string kind;
      line >> kind;
      if (kind != "binary_compressed") throw std::runtime_error("oracle: expects binary_compressed");
      break;
    }
  }
  if (out.width * out.height != points) throw std::runtime_error("oracle: inconsistent header");
  std::uint32_t compressed = 0;
  std::uint32_t uncompressed = 0;
  std::memcpy(&compressed, bytes.data() + pos, 4);
  std::memcpy(&uncompressed, bytes.data() + pos + 4, 4);
  const auto raw = test::lzf_decode(reinterpret_cast<const std::uint8_t*>(bytes.data()) + pos + 8, compressed,
                                    uncompressed);
  // Fields are stored one block after another: all of field 0, then all of field 1, ...
  std::size_t block = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    std::vector<float>* target = fields[f] == "x"   ? &out.x
                                 : fields[f] == "y" ? &out.y
                                 : fields[f] == "z" ? &out.z
                                                    : nullptr;
    if (target != nullptr) {
      if (sizes[f] != 4 || counts[f] != 1) throw std::runtime_error("oracle: x y z must be single floats");
      target->resize(points);
      std::memcpy(target->data(), raw.data() + block, points * 4);
    }
    block += sizes[f] * counts[f] * points;
  }
  if (block != raw.size()) throw std::runtime_error("oracle: field blocks do not fill the data");
  return out;
}

void expect_matches_oracle(const std::filesystem::path& file, const sensors::OrganisedCloud& cloud) {
  const OracleCloud oracle = decode_compressed_pcd(test::read_file(file));
  ASSERT_EQ(static_cast<std::uint64_t>(cloud.width), oracle.width);
  ASSERT_EQ(static_cast<std::uint64_t>(cloud.height), oracle.height);
  ASSERT_EQ(cloud.points.size(), oracle.x.size());
  EXPECT_EQ(cloud.valid_points().size(), oracle.valid());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!(std::isfinite(oracle.x[i]) && std::isfinite(oracle.y[i]) && std::isfinite(oracle.z[i]))) {
      ASSERT_FALSE(p.allFinite()) << "point " << i;
      continue;
    }
    ASSERT_EQ(p, Eigen::Vector3f(oracle.x[i], oracle.y[i], oracle.z[i])) << "point " << i;
  }
}

TEST(RealScan, TheKinectOfficeScanLoadsAs640By480OrganisedMatchingAnIndependentDecoder) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_office1.pcd");
  const auto cloud = read_cloud(file);
  EXPECT_EQ(cloud.width, 640);
  EXPECT_EQ(cloud.height, 480);
  EXPECT_TRUE(cloud.organised());
  expect_matches_oracle(file, cloud);

  // A Kinect sees most of an office: well over half the pixels, never all of them.
  const auto valid = cloud.valid_points();
  EXPECT_GT(valid.size(), 307200u / 2);
  EXPECT_LT(valid.size(), 307200u);
  // Every return lies in the Kinect's working range, inside its field of view.
  for (const auto& p : valid) {
    ASSERT_GT(p.z(), 0.3f);
    ASSERT_LT(p.z(), 10.0f);
    ASSERT_LT(std::abs(p.x()), p.z()) << "beyond a 90 degree horizontal field of view";
    ASSERT_LT(std::abs(p.y()), p.z());
  }
}

TEST(RealScan, TheTabletopScanWithAnRgbaFieldMatchesAnIndependentDecoder) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_milk_cartoon_all_small_clorox.pcd");
  const auto cloud = read_cloud(file);
  EXPECT_EQ(cloud.width, 640);
  EXPECT_EQ(cloud.height, 480);
  expect_matches_oracle(file, cloud);
  EXPECT_GT(cloud.valid_points().size(), 0u);
}

TEST(RealScan, MaxRangeRemovesExactlyThePointsFartherThanIt) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_office1.pcd");
  const auto all = read_cloud(file);
  CloudReadOptions options;
  options.max_range = 4.0;
  const auto near = read_cloud(file, options);
  ASSERT_EQ(near.points.size(), all.points.size());
  std::size_t expected = 0;
  for (const auto& p : all.points) expected += p.allFinite() && p.norm() <= 4.0f;
  EXPECT_EQ(near.valid_points().size(), expected);
  EXPECT_GT(expected, 0u);
  EXPECT_LT(expected, all.valid_points().size());
}

TEST(RealScan, ABinaryCompressedScanCutShortIsAnErrorNotAShortCloud) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_office1.pcd");
  const std::string bytes = test::read_file(file);
  // PCL pads its compressed files: the LZF stream ends before the file does. Cut inside the stream.
  const std::string data_line = "DATA binary_compressed\n";
  const std::size_t body = bytes.find(data_line) + data_line.size();
  std::uint32_t compressed = 0;
  std::memcpy(&compressed, bytes.data() + body, 4);
  const std::size_t stream_end = body + 8 + compressed;
  ASSERT_LE(stream_end, bytes.size());
  test::ScratchDir dir;  // a scratch copy only; the outside data is never copied into the repository
  for (const std::size_t keep : {stream_end - 1, stream_end / 2, body + 4, body}) {
    test::write_file(dir / "cut.pcd", bytes.substr(0, keep));
    try {
      (void)read_cloud(dir / "cut.pcd");
      FAIL() << "a cut file read without error (kept " << keep << " of " << bytes.size() << " bytes)";
    } catch (const ReadError& e) {
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
  // Cutting only the padding after the stream loses nothing: the cloud is whole.
  test::write_file(dir / "padding_cut.pcd", bytes.substr(0, stream_end));
  EXPECT_EQ(read_cloud(dir / "padding_cut.pcd").valid_points().size(),
            read_cloud(file).valid_points().size());
}

TEST(RealScan, TheValidPointsWrittenAsPlyReadBackIdentically) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_office1.pcd");
  const auto valid = read_cloud(file).valid_points();
  test::ScratchDir dir;
  write_ply(dir / "office.ply", valid);
  const auto back = read_cloud(dir / "office.ply");
  EXPECT_EQ(back.height, 1);
  ASSERT_EQ(back.points.size(), valid.size());
  EXPECT_EQ(back.points, valid);
}

}  // namespace
}  // namespace speleo::io
