#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "io_test_files.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

using test::PcdField;
using test::PcdRows;
using test::ScratchDir;
using test::write_file;

const std::vector<PcdField> kXyz = {{"x"}, {"y"}, {"z"}};
// x y z plus a packed colour and a 3-element normal, as PCL writes PointXYZRGBNormal-like clouds.
const std::vector<PcdField> kRich = {{"x"}, {"y"}, {"z"}, {"rgb", 4, 'U', 1}, {"normal", 4, 'F', 3}};

// A 4x3 organised grid; point (u, v) is (u, v, 1 + u + 10 v); pixel (1, 2) has no return.
PcdRows grid_rows(bool rich) {
  PcdRows rows;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int v = 0; v < 3; ++v) {
    for (int u = 0; u < 4; ++u) {
      std::vector<double> r = {u * 0.5, v * 0.25, 1.0 + u + 10.0 * v};
      if (u == 1 && v == 2) r = {nan, nan, nan};
      if (rich) r.insert(r.end(), {static_cast<double>(0x00FF8040), 0.0, 0.0, 1.0});
      rows.push_back(r);
    }
  }
  return rows;
}

void expect_grid(const sensors::OrganisedCloud& cloud) {
  ASSERT_EQ(cloud.width, 4);
  ASSERT_EQ(cloud.height, 3);
  ASSERT_TRUE(cloud.organised());
  ASSERT_EQ(cloud.points.size(), 12u);
  for (int v = 0; v < 3; ++v) {
    for (int u = 0; u < 4; ++u) {
      const auto& p = cloud.points[static_cast<std::size_t>(v) * 4 + u];
      if (u == 1 && v == 2) {
        EXPECT_FALSE(p.allFinite());
        EXPECT_TRUE(std::isnan(p.x()) && std::isnan(p.y()) && std::isnan(p.z()));
        continue;
      }
      EXPECT_EQ(p.x(), static_cast<float>(u * 0.5)) << u << "," << v;
      EXPECT_EQ(p.y(), static_cast<float>(v * 0.25)) << u << "," << v;
      EXPECT_EQ(p.z(), static_cast<float>(1.0 + u + 10.0 * v)) << u << "," << v;
    }
  }
  EXPECT_EQ(cloud.valid_points().size(), 11u);
}

template <typename Fn>
std::string error_of(Fn&& fn) {
  try {
    fn();
  } catch (const ReadError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a ReadError: ") + e.what();
  }
  return "no exception";
}

::testing::AssertionResult fails_with(const std::filesystem::path& file, const std::string& fragment,
                                      const CloudReadOptions& options = {}) {
  const std::string msg = error_of([&] { (void)read_cloud(file, options); });
  if (msg.rfind(file.string() + ": ", 0) != 0) {
    return ::testing::AssertionFailure() << "message does not start with the file name: " << msg;
  }
  if (msg.find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure() << "message lacks '" << fragment << "': " << msg;
  }
  return ::testing::AssertionSuccess();
}

TEST(PcdReading, AnAsciiCloudReadsAsAnUnorganisedRowWithExactValues) {
  ScratchDir dir;
  write_file(dir / "a.pcd", test::pcd_ascii(kXyz, 3, 1, {{0, 0, 1}, {1.5, -2.25, 3}, {1e-3, 4, 5.125}}));
  const auto cloud = read_cloud(dir / "a.pcd");
  EXPECT_EQ(cloud.width, 3);
  EXPECT_EQ(cloud.height, 1);
  EXPECT_FALSE(cloud.organised());
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[1], Eigen::Vector3f(1.5f, -2.25f, 3.0f));
  EXPECT_EQ(cloud.points[2], Eigen::Vector3f(1e-3f, 4.0f, 5.125f));
}

TEST(PcdReading, AnOrganisedAsciiCloudKeepsItsLayoutAndNanHoles) {
  ScratchDir dir;
  write_file(dir / "g.pcd", test::pcd_ascii(kRich, 4, 3, grid_rows(true)));
  expect_grid(read_cloud(dir / "g.pcd"));
}

TEST(PcdReading, AnOrganisedBinaryCloudWithExtraFieldsKeepsItsLayout) {
  ScratchDir dir;
  write_file(dir / "g.pcd", test::pcd_binary(kRich, 4, 3, grid_rows(true)));
  expect_grid(read_cloud(dir / "g.pcd"));
}

TEST(PcdReading, ABinaryCompressedCloudDecodes) {
  ScratchDir dir;
  write_file(dir / "g.pcd", test::pcd_binary_compressed(kRich, 4, 3, grid_rows(true)));
  expect_grid(read_cloud(dir / "g.pcd"));
}

TEST(PcdReading, DoublePrecisionCoordinatesAreAccepted) {
  ScratchDir dir;
  const std::vector<PcdField> doubles = {{"x", 8}, {"y", 8}, {"z", 8}};
  write_file(dir / "d.pcd", test::pcd_binary(doubles, 4, 3, grid_rows(false)));
  expect_grid(read_cloud(dir / "d.pcd"));
}

TEST(PcdReading, InfiniteCoordinatesBecomeNanPoints) {
  ScratchDir dir;
  write_file(dir / "i.pcd",
             test::pcd_ascii(kXyz, 2, 1, {{1, 2, 3}, {1, std::numeric_limits<double>::infinity(), 3}}));
  const auto cloud = read_cloud(dir / "i.pcd");
  ASSERT_EQ(cloud.points.size(), 2u);
  EXPECT_TRUE(std::isnan(cloud.points[1].x()));
  EXPECT_EQ(cloud.valid_points().size(), 1u);
}

TEST(PcdReading, MaxRangeInvalidatesPointsFartherThanItFromTheViewpoint) {
  ScratchDir dir;
  // Distances from the origin: 1, 5, 13.
  const PcdRows rows = {{1, 0, 0}, {3, 4, 0}, {3, 4, 12}};
  write_file(dir / "r.pcd", test::pcd_ascii(kXyz, 3, 1, rows));
  CloudReadOptions options;
  options.max_range = 6.0;
  const auto cloud = read_cloud(dir / "r.pcd", options);
  ASSERT_EQ(cloud.points.size(), 3u) << "the layout is kept";
  EXPECT_TRUE(cloud.points[0].allFinite());
  EXPECT_TRUE(cloud.points[1].allFinite());
  EXPECT_FALSE(cloud.points[2].allFinite());

  // The same points seen from a viewpoint at (3, 4, 12): now only the last lies within 6 m.
  std::string moved = test::pcd_header(kXyz, 3, 1, "ascii", -1, "3 4 12 1 0 0 0");
  for (const auto& r : rows)
    moved += std::to_string(r[0]) + " " + std::to_string(r[1]) + " " + std::to_string(r[2]) + "\n";
  write_file(dir / "v.pcd", moved);
  const auto seen = read_cloud(dir / "v.pcd", options);
  EXPECT_FALSE(seen.points[0].allFinite());
  EXPECT_FALSE(seen.points[1].allFinite());
  EXPECT_TRUE(seen.points[2].allFinite());
}

TEST(PcdReading, ACloudOfNansHasNoValidPoints) {
  ScratchDir dir;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  write_file(dir / "n.pcd",
             test::pcd_binary(kXyz, 2, 2, {{nan, nan, nan}, {nan, 0, 0}, {0, nan, 0}, {nan, nan, 1}}));
  EXPECT_TRUE(fails_with(dir / "n.pcd", "no valid points"));
}

TEST(PcdReading, MaxRangeThatRemovesEveryPointLeavesNoValidPoints) {
  ScratchDir dir;
  write_file(dir / "far.pcd", test::pcd_ascii(kXyz, 1, 1, {{0, 0, 20}}));
  CloudReadOptions options;
  options.max_range = 10.0;
  EXPECT_TRUE(fails_with(dir / "far.pcd", "no valid points", options));
}

TEST(PcdReading, AnAsciiFileCutMidLineIsTruncated) {
  ScratchDir dir;
  const std::string good = test::pcd_ascii(kXyz, 3, 1, {{0, 0, 1}, {1, 2, 3}, {4, 5, 6}});
  write_file(dir / "t.pcd", good.substr(0, good.size() - 4));  // "4 5 6\n" -> "4 "
  EXPECT_TRUE(fails_with(dir / "t.pcd", "point 2 has 1 values, the header declares 3"));
}

TEST(PcdReading, AnAsciiFileMissingWholeLinesIsTruncated) {
  ScratchDir dir;
  const std::string good = test::pcd_ascii(kXyz, 3, 1, {{0, 0, 1}, {1, 2, 3}, {4, 5, 6}});
  write_file(dir / "t.pcd", good.substr(0, good.size() - 6));
  EXPECT_TRUE(fails_with(dir / "t.pcd", "truncated: 2 of 3 points"));
}

TEST(PcdReading, AnAsciiFileWithMorePointsThanDeclaredIsRefused) {
  ScratchDir dir;
  write_file(dir / "x.pcd", test::pcd_ascii(kXyz, 3, 1, {{0, 0, 1}, {1, 2, 3}, {4, 5, 6}}) + "7 8 9\n");
  EXPECT_TRUE(fails_with(dir / "x.pcd", "more points than the header's POINTS 3"));
}

TEST(PcdReading, AnAsciiValueThatIsNotANumberIsRefused) {
  ScratchDir dir;
  write_file(dir / "w.pcd", test::pcd_header(kXyz, 2, 1, "ascii") + "1 2 3\n1 abc 3\n");
  EXPECT_TRUE(
      fails_with(dir / "w.pcd", "data: line 13: point 1: field 'y': 'abc' is not a number (float32)"));
}

TEST(PcdReading, EveryTruncationOfABinaryBodyIsAnError) {
  ScratchDir dir;
  const std::string good = test::pcd_binary(kRich, 4, 3, grid_rows(true));
  const std::size_t header = test::pcd_header(kRich, 4, 3, "binary").size();
  for (std::size_t keep = header; keep < good.size(); keep += 5) {
    write_file(dir / "t.pcd", good.substr(0, keep));
    ASSERT_TRUE(fails_with(dir / "t.pcd", "truncated")) << "kept " << keep << " of " << good.size();
  }
}

TEST(PcdReading, EveryTruncationOfABinaryCompressedBodyIsAnError) {
  ScratchDir dir;
  const std::string good = test::pcd_binary_compressed(kRich, 4, 3, grid_rows(true));
  const std::size_t header = test::pcd_header(kRich, 4, 3, "binary_compressed").size();
  for (std::size_t keep = header; keep < good.size(); keep += 3) {
    write_file(dir / "t.pcd", good.substr(0, keep));
    ASSERT_TRUE(fails_with(dir / "t.pcd", "truncated")) << "kept " << keep << " of " << good.size();
  }
}

TEST(PcdReading, ACompressedSizeWordThatDisagreesWithTheHeaderIsRefused) {
  ScratchDir dir;
  std::string bad = test::pcd_binary_compressed(kXyz, 2, 1, {{1, 2, 3}, {4, 5, 6}});
  const std::size_t header = test::pcd_header(kXyz, 2, 1, "binary_compressed").size();
  bad[header + 4] = static_cast<char>(bad[header + 4] + 4);  // uncompressed size 24 -> 28
  write_file(dir / "s.pcd", bad);
  EXPECT_TRUE(fails_with(dir / "s.pcd", "uncompressed size 28 differs from POINTS x point size 24"));
}

TEST(PcdReading, AFileCutInsideItsHeaderIsRefused) {
  ScratchDir dir;
  const std::string good = test::pcd_ascii(kXyz, 1, 1, {{1, 2, 3}});
  write_file(dir / "h.pcd", good.substr(0, good.find("POINTS")));
  EXPECT_TRUE(fails_with(dir / "h.pcd", "no DATA line"));
}

TEST(PcdReading, ACloudWithoutAnXFieldIsRefusedNamingTheField) {
  ScratchDir dir;
  write_file(dir / "nx.pcd", test::pcd_ascii({{"y"}, {"z"}, {"intensity"}}, 1, 1, {{1, 2, 3}}));
  EXPECT_TRUE(fails_with(dir / "nx.pcd", "no 'x' field (the file has: y z intensity)"));
}

TEST(PcdReading, AnIntegerXFieldIsRefusedAsNotFloatingPoint) {
  ScratchDir dir;
  write_file(dir / "ix.pcd", test::pcd_ascii({{"x", 4, 'I', 1}, {"y"}, {"z"}}, 1, 1, {{1, 2, 3}}));
  EXPECT_TRUE(fails_with(dir / "ix.pcd", "field 'x': type int32, expected float"));
}

TEST(PcdReading, AHeaderWhoseWidthTimesHeightDiffersFromPointsIsRefused) {
  ScratchDir dir;
  write_file(dir / "p.pcd", test::pcd_header(kXyz, 2, 2, "ascii", 3) + "1 2 3\n4 5 6\n7 8 9\n");
  EXPECT_TRUE(fails_with(dir / "p.pcd", "WIDTH x HEIGHT (2 x 2) differs from POINTS (3)"));
}

TEST(PcdReading, AHeaderWithMismatchedSizeAndFieldListsIsRefused) {
  ScratchDir dir;
  std::string text = test::pcd_ascii(kXyz, 1, 1, {{1, 2, 3}});
  text.replace(text.find("SIZE 4 4 4"), 10, "SIZE 4 4");
  write_file(dir / "m.pcd", text);
  EXPECT_TRUE(fails_with(dir / "m.pcd", "SIZE: 2 entries for 3 fields"));
}

TEST(PcdReading, GarbageWithAPcdExtensionIsRefused) {
  ScratchDir dir;
  write_file(dir / "g.pcd", std::string("\x89PNG\r\n\x1a\n garbage", 17));
  EXPECT_TRUE(fails_with(dir / "g.pcd", "header"));
  write_file(dir / "e.pcd", "");
  EXPECT_TRUE(fails_with(dir / "e.pcd", "no DATA line"));
}

TEST(CloudReading, AMissingFileIsAReadErrorNamingIt) {
  ScratchDir dir;
  EXPECT_TRUE(fails_with(dir / "absent.pcd", "file not found"));
}

TEST(CloudReading, AFolderIsAReadError) {
  ScratchDir dir;
  std::filesystem::create_directory(dir / "cloud.pcd");
  EXPECT_TRUE(fails_with(dir / "cloud.pcd", "is a folder"));
}

TEST(CloudReading, AnUnknownExtensionIsAReadErrorListingTheKnownOnes) {
  ScratchDir dir;
  write_file(dir / "cloud.xyz", "1 2 3\n");
  EXPECT_TRUE(fails_with(dir / "cloud.xyz", "unknown '.xyz' (expected .pcd, .ply or a 16-bit depth .png)"));
  write_file(dir / "cloud", "1 2 3\n");
  EXPECT_TRUE(fails_with(dir / "cloud", "unknown ''"));
}

TEST(CloudReading, ExtensionsAreMatchedWithoutRegardToCase) {
  ScratchDir dir;
  write_file(dir / "A.PCD", test::pcd_ascii(kXyz, 1, 1, {{1, 2, 3}}));
  EXPECT_EQ(read_cloud(dir / "A.PCD").points.size(), 1u);
}

TEST(CloudReading, ANonPositiveMaxRangeIsRefused) {
  ScratchDir dir;
  write_file(dir / "a.pcd", test::pcd_ascii(kXyz, 1, 1, {{1, 2, 3}}));
  CloudReadOptions options;
  options.max_range = 0.0;
  EXPECT_TRUE(fails_with(dir / "a.pcd", "max_range", options));
  options.max_range = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(fails_with(dir / "a.pcd", "max_range", options));
}

}  // namespace
}  // namespace speleo::io

namespace speleo::io {
namespace {

/// The binary and binary_compressed twins of one cloud (both decoded by Speleo; PCL's reader is the oracle
/// in pcd_pcl_oracle_test.cpp) read alike: the same points, NaNs in the same places, and max_range counted
/// from the same VIEWPOINT origin.
TEST(PcdBinaryAndCompressed, TwinsOfOneCloudReadAlike) {
  test::ScratchDir dir;
  const std::vector<test::PcdField> fields = {{"x"}, {"y"}, {"z"}, {"intensity", 4, 'U'}, {"d", 8, 'F'}};
  test::PcdRows rows;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 15; ++i) {
    const double f = i;
    rows.push_back({0.5 * f - 2.0, 0.25 * f, 1.0 + 0.1 * f, 7.0 * f, -f});
  }
  rows[4][0] = rows[4][1] = rows[4][2] = nan;
  const auto with_viewpoint = [](std::string text) {
    const std::string from = "VIEWPOINT 0 0 0 1 0 0 0", to = "VIEWPOINT 1 -2 0.5 1 0 0 0";
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  test::write_file(dir / "b.pcd", with_viewpoint(test::pcd_binary(fields, 5, 3, rows)));
  test::write_file(dir / "c.pcd", with_viewpoint(test::pcd_binary_compressed(fields, 5, 3, rows)));
  for (const double max_range : {std::numeric_limits<double>::infinity(), 4.0}) {
    CloudReadOptions o;
    o.max_range = max_range;
    const sensors::OrganisedCloud b = read_cloud(dir / "b.pcd", o);
    const sensors::OrganisedCloud c = read_cloud(dir / "c.pcd", o);
    ASSERT_EQ(b.width, 5);
    ASSERT_EQ(b.height, 3);
    ASSERT_EQ(c.points.size(), b.points.size());
    std::size_t finite = 0;
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      ASSERT_EQ(c.points[i].allFinite(), b.points[i].allFinite()) << i << " at max_range " << max_range;
      if (!c.points[i].allFinite()) continue;
      ++finite;
      EXPECT_EQ(c.points[i], b.points[i]) << i;
    }
    EXPECT_GT(finite, 0u);
    if (std::isfinite(max_range)) {
      EXPECT_LT(finite, 14u) << "max_range cut nothing";
    }
  }
}

}  // namespace
}  // namespace speleo::io
