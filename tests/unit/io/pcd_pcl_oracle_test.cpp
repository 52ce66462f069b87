/// @file pcd_pcl_oracle_test.cpp
/// @brief Speleo's own PCD decoders against PCL's reader: files written by PCL (ascii and
/// binary_compressed, several point types, NaN and infinite points) read to the same points, bit for bit,
/// as pcl::io::loadPCDFile gives for the same file.

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "io_test_files.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

/// Mostly uniform in [-50, 50] m, sometimes an extreme magnitude PCL must print and parse back exactly.
float random_coordinate(std::mt19937& rng) {
  static constexpr float kExtremes[] = {0.0f,     -0.0f,         1e-30f,   -1e-38f,
                                        1.4e-45f, 3.4028235e38f, -3.4e38f, 1e7f};
  if (rng() % 50 == 0) return kExtremes[rng() % std::size(kExtremes)];
  return std::uniform_real_distribution<float>(-50.0f, 50.0f)(rng);
}

void set_extra(pcl::PointXYZ&, std::mt19937&) {}
void set_extra(pcl::PointXYZI& p, std::mt19937& rng) {
  p.intensity = std::uniform_real_distribution<float>(0.0f, 4096.0f)(rng);
}
void set_extra(pcl::PointXYZRGB& p, std::mt19937& rng) {
  p.r = static_cast<std::uint8_t>(rng());
  p.g = static_cast<std::uint8_t>(rng());
  p.b = static_cast<std::uint8_t>(rng());
}
void set_extra(pcl::PointNormal& p, std::mt19937& rng) {
  p.normal_x = random_coordinate(rng);
  p.normal_y = kNaN;
  p.normal_z = 1.0f;
  p.curvature = static_cast<float>(rng() % 7);
}

/// A cloud of random points: one in 8 has no return (all NaN), a few are partly NaN or infinite, and runs
/// repeat the previous point so that PCL's compressor writes back-references.
template <typename PointT>
pcl::PointCloud<PointT> random_cloud(std::uint32_t width, std::uint32_t height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  pcl::PointCloud<PointT> cloud;
  cloud.resize(std::size_t{width} * height);
  cloud.width = width;
  cloud.height = height;
  cloud.is_dense = false;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    PointT& p = cloud[i];
    const unsigned kind = rng() % 16;
    if (i > 0 && kind < 3) {
      p = cloud[i - 1];
      continue;
    }
    p.x = random_coordinate(rng);
    p.y = random_coordinate(rng);
    p.z = random_coordinate(rng);
    if (kind == 3 || kind == 4) p.x = p.y = p.z = kNaN;
    if (kind == 5) p.y = kNaN;
    if (kind == 6) p.z = rng() % 2 ? kInf : -kInf;
    set_extra(p, rng);
  }
  cloud[0].x = 1.0f;  // at least one valid point, or read_cloud refuses the file
  cloud[0].y = 2.0f;
  cloud[0].z = 3.0f;
  return cloud;
}

/// Speleo's cloud has PCL's layout and, point for point, PCL's x y z bits where PCL's point is finite
/// and no valid point where it is not.
template <typename Points>
void expect_same_points(const sensors::OrganisedCloud& ours, const Points& theirs) {
  ASSERT_EQ(ours.points.size(), theirs.size());
  if (theirs.height > 1) {
    EXPECT_EQ(ours.width, static_cast<int>(theirs.width));
    EXPECT_EQ(ours.height, static_cast<int>(theirs.height));
  } else {
    EXPECT_EQ(ours.height, 1);
  }
  std::size_t valid = 0;
  for (std::size_t i = 0; i < theirs.size(); ++i) {
    const auto& q = theirs[i];
    const Eigen::Vector3f& p = ours.points[i];
    if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z))) {
      ASSERT_FALSE(p.allFinite()) << "point " << i;
      continue;
    }
    ++valid;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(p.x()), std::bit_cast<std::uint32_t>(q.x)) << "x of point " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(p.y()), std::bit_cast<std::uint32_t>(q.y)) << "y of point " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(p.z()), std::bit_cast<std::uint32_t>(q.z)) << "z of point " << i;
  }
  EXPECT_GT(valid, 0u);
}

template <typename PointT>
void expect_reads_as_pcl(const std::filesystem::path& file, std::size_t min_invalid) {
  pcl::PointCloud<PointT> theirs;
  ASSERT_EQ(pcl::io::loadPCDFile(file.string(), theirs), 0) << file;
  const sensors::OrganisedCloud ours = read_cloud(file);
  expect_same_points(ours, theirs);
  EXPECT_GE(ours.points.size() - ours.valid_points().size(), min_invalid) << "too few NaN points to test";
}

template <typename PointT>
void check_point_type(std::uint32_t seed) {
  test::ScratchDir dir;
  for (const auto& [w, h] :
       {std::pair{17u, 9u}, std::pair{500u, 1u}, std::pair{1u, 1u}, std::pair{64u, 48u}}) {
    const auto cloud = random_cloud<PointT>(w, h, seed + w * 131 + h);
    const std::size_t min_invalid = cloud.size() > 100 ? 5 : 0;
    ASSERT_EQ(pcl::io::savePCDFileASCII((dir / "a.pcd").string(), cloud), 0);
    expect_reads_as_pcl<PointT>(dir / "a.pcd", min_invalid);
    ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed((dir / "c.pcd").string(), cloud), 0);
    expect_reads_as_pcl<PointT>(dir / "c.pcd", min_invalid);
  }
}

TEST(PcdAgainstPcl, PointXyzFilesWrittenByPclReadAsPclReadsThem) {
  check_point_type<pcl::PointXYZ>(1);
}

TEST(PcdAgainstPcl, PointXyziFilesWrittenByPclReadAsPclReadsThem) {
  check_point_type<pcl::PointXYZI>(2);
}

TEST(PcdAgainstPcl, PointXyzrgbFilesWrittenByPclReadAsPclReadsThem) {
  check_point_type<pcl::PointXYZRGB>(3);
}

TEST(PcdAgainstPcl, PointNormalFilesWrittenByPclReadAsPclReadsThem) {
  check_point_type<pcl::PointNormal>(4);
}

/// x y z of a PCL blob as from_pcl_blob takes them (float, or double rounded to float), for the checks on
/// layouts no PCL point type has.
struct BlobPoints {
  struct Point {
    float x, y, z;
  };
  std::vector<Point> points;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  [[nodiscard]] std::size_t size() const { return points.size(); }
  const Point& operator[](std::size_t i) const { return points[i]; }
};

BlobPoints xyz_of(const pcl::PCLPointCloud2& blob) {
  BlobPoints out;
  out.width = blob.width;
  out.height = blob.height;
  const auto coordinate = [&](const char* name, const std::uint8_t* point) {
    for (const auto& f : blob.fields) {
      if (f.name != name) continue;
      if (f.datatype == pcl::PCLPointField::FLOAT64) {
        double d;
        std::memcpy(&d, point + f.offset, 8);
        return static_cast<float>(d);
      }
      float v;
      std::memcpy(&v, point + f.offset, 4);
      return v;
    }
    throw std::runtime_error(std::string("oracle: no field ") + name);
  };
  for (std::size_t i = 0; i < std::size_t{blob.width} * blob.height; ++i) {
    const std::uint8_t* point = blob.data.data() + i * blob.point_step;
    out.points.push_back({coordinate("x", point), coordinate("y", point), coordinate("z", point)});
  }
  return out;
}

BlobPoints read_with_pcl(const std::filesystem::path& file) {
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  if (reader.read(file.string(), blob) != 0) throw std::runtime_error("PCL cannot read " + file.string());
  return xyz_of(blob);
}

/// A PCL blob with double x y z between integer fields of every size PCL writes (int8, uint16, a
/// two-element int32, uint8), unaligned, as PCDWriter writes them in both forms.
pcl::PCLPointCloud2 mixed_blob(std::uint32_t n, std::uint32_t seed) {
  pcl::PCLPointCloud2 blob;
  const auto field = [&](const char* name, std::uint32_t offset, std::uint8_t type, std::uint32_t count) {
    pcl::PCLPointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = type;
    f.count = count;
    blob.fields.push_back(f);
  };
  using F = pcl::PCLPointField;
  field("flags", 0, F::INT8, 1);
  field("x", 1, F::FLOAT64, 1);
  field("ring", 9, F::UINT16, 1);
  field("y", 11, F::FLOAT64, 1);
  field("t", 19, F::INT32, 2);
  field("z", 27, F::FLOAT64, 1);
  field("label", 35, F::UINT8, 1);
  blob.point_step = 36;
  blob.width = n;
  blob.height = 1;
  blob.row_step = blob.point_step * n;
  blob.is_dense = false;
  blob.data.resize(std::size_t{blob.row_step});
  std::mt19937 rng(seed);
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint8_t* p = blob.data.data() + std::size_t{i} * blob.point_step;
    for (std::size_t b = 0; b < blob.point_step; ++b) p[b] = static_cast<std::uint8_t>(rng());
    for (const std::uint32_t at : {1u, 11u, 27u}) {
      double d = std::uniform_real_distribution<double>(-100.0, 100.0)(rng);
      if (i % 9 == 4) d = std::numeric_limits<double>::quiet_NaN();
      std::memcpy(p + at, &d, 8);
    }
  }
  return blob;
}

TEST(PcdAgainstPcl, MixedIntegerAndDoubleFieldsReadAsPclReadsThem) {
  test::ScratchDir dir;
  const pcl::PCLPointCloud2 blob = mixed_blob(300, 5);
  pcl::PCDWriter writer;
  const Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  const Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  ASSERT_EQ(writer.writeASCII((dir / "a.pcd").string(), blob, origin, orientation, 17), 0);
  ASSERT_EQ(writer.writeBinaryCompressed((dir / "c.pcd").string(), blob, origin, orientation), 0);
  for (const char* name : {"a.pcd", "c.pcd"}) {
    const auto ours = read_cloud(dir / name);
    expect_same_points(ours, read_with_pcl(dir / name));
    EXPECT_EQ(ours.valid_points().size(), 300u - 33u) << name;
  }
}

TEST(PcdAgainstPcl, NanAndInfinityInAnyCaseAndSignReadAsPclReadsThem) {
  test::ScratchDir dir;
  const std::vector<test::PcdField> xyz = {{"x"}, {"y"}, {"z"}};
  const std::string body =
      "1 2 3\nnan nan nan\nNaN 1 2\n-nan 1 2\n1 inf 2\n1 -inf 2\n1 2 +inf\nNAN INF -Inf\n4 5 6\n";
  test::write_file(dir / "n.pcd", test::pcd_header(xyz, 9, 1, "ascii") + body);
  const auto ours = read_cloud(dir / "n.pcd");
  expect_same_points(ours, read_with_pcl(dir / "n.pcd"));
  EXPECT_EQ(ours.valid_points().size(), 2u);
}

/// The real Kinect scans (binary_compressed, written by PCL) and their ascii twins (written here by PCL).
void check_real_scan(const std::filesystem::path& file) {
  expect_same_points(read_cloud(file), read_with_pcl(file));
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::PCDReader().read(file.string(), blob), 0);
  test::ScratchDir dir;
  ASSERT_EQ(pcl::PCDWriter().writeASCII((dir / "ascii.pcd").string(), blob), 0);
  const auto ascii = read_cloud(dir / "ascii.pcd");
  expect_same_points(ascii, read_with_pcl(dir / "ascii.pcd"));
  EXPECT_EQ(ascii.width, 640);
  EXPECT_EQ(ascii.height, 480);
}

TEST(PcdAgainstPcl, TheKinectOfficeScanAndItsAsciiTwinReadAsPclReadsThem) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_office1.pcd");
  check_real_scan(file);
}

TEST(PcdAgainstPcl, TheTabletopScanAndItsAsciiTwinReadAsPclReadsThem) {
  SPELEO_REQUIRE_DATA(file, "scans/pcl_milk_cartoon_all_small_clorox.pcd");
  check_real_scan(file);
}

}  // namespace
}  // namespace speleo::io
