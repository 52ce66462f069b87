#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

using test::ScratchDir;
using test::write_file;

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

::testing::AssertionResult fails_with(const std::filesystem::path& file, const std::string& fragment) {
  const std::string msg = error_of([&] { (void)read_cloud(file); });
  if (msg.rfind(file.string() + ": ", 0) != 0) {
    return ::testing::AssertionFailure() << "message does not start with the file name: " << msg;
  }
  if (msg.find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure() << "message lacks '" << fragment << "': " << msg;
  }
  return ::testing::AssertionSuccess();
}

sensors::PointCloud sample_points() {
  sensors::PointCloud pts;
  for (int i = 0; i < 50; ++i) {
    pts.emplace_back(0.1f * static_cast<float>(i), -0.05f * static_cast<float>(i * i),
                     1.0f + std::sin(0.3f * i));
  }
  return pts;
}

const std::string kAsciiPly =
    "ply\n"
    "format ascii 1.0\n"
    "comment made by hand\n"
    "element vertex 3\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "property uchar red\n"
    "property uchar green\n"
    "property uchar blue\n"
    "element face 1\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 1 255 0 0\n"
    "1.5 -2.25 3 0 255 0\n"
    "0.125 4 5 0 0 255\n"
    "3 0 1 2\n";

TEST(PlyWriting, TheFileIsBinaryLittleEndianWithTheDocumentedHeaderAndLayout) {
  ScratchDir dir;
  const sensors::PointCloud pts = {{1.0f, -2.0f, 0.5f}, {3.25f, 0.0f, -7.0f}};
  const std::vector<Rgb> colours = {{{10, 20, 30}}, {{255, 0, 128}}};
  write_ply(dir / "c.ply", pts, &colours);
  const std::string bytes = test::read_file(dir / "c.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment written by speleo\nelement vertex 2\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 2 * 15);
  for (std::size_t i = 0; i < 2; ++i) {
    const char* rec = bytes.data() + header.size() + i * 15;
    for (int k = 0; k < 3; ++k) {
      const unsigned char* b = reinterpret_cast<const unsigned char*>(rec + 4 * k);
      const std::uint32_t bits = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
      float v;
      std::memcpy(&v, &bits, 4);
      EXPECT_EQ(v, pts[i][k]) << "point " << i << " coordinate " << k;
    }
    for (int k = 0; k < 3; ++k) EXPECT_EQ(static_cast<std::uint8_t>(rec[12 + k]), colours[i][k]);
  }
}

TEST(PlyWriting, WithoutColoursEachVertexIsTwelveBytes) {
  const std::string bytes = encode_ply(sample_points());
  const std::string end = "end_header\n";
  const auto body = bytes.find(end) + end.size();
  EXPECT_EQ(bytes.size() - body, 50u * 12u);
  EXPECT_EQ(bytes.find("red"), std::string::npos);
}

TEST(PlyWriting, AColourListOfTheWrongLengthIsRefusedAndNothingIsWritten) {
  ScratchDir dir;
  const std::vector<Rgb> one = {{{1, 2, 3}}};
  EXPECT_THROW(write_ply(dir / "c.ply", sample_points(), &one), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "c.ply"));
}

TEST(PlyWriting, WritingIntoAMissingFolderFailsAndLeavesNothing) {
  ScratchDir dir;
  EXPECT_THROW(write_ply(dir / "missing/c.ply", sample_points()), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir / "missing"));
}

TEST(PlyReading, AWrittenCloudReadsBackBitForBit) {
  ScratchDir dir;
  const auto pts = sample_points();
  std::vector<Rgb> colours;
  for (int i = 0; i < 50; ++i) colours.push_back({static_cast<std::uint8_t>(i), 0, 0});
  write_ply(dir / "plain.ply", pts);
  write_ply(dir / "colour.ply", pts, &colours);
  for (const char* name : {"plain.ply", "colour.ply"}) {
    const auto cloud = read_cloud(dir / name);
    EXPECT_EQ(cloud.width, 50) << name;
    EXPECT_EQ(cloud.height, 1) << name;
    ASSERT_EQ(cloud.points.size(), pts.size()) << name;
    for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(cloud.points[i], pts[i]) << name << " point " << i;
  }
}

TEST(PlyReading, NanPointsSurviveTheRoundTripAsInvalidPoints) {
  ScratchDir dir;
  auto pts = sample_points();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  pts[3] = {nan, nan, nan};
  write_ply(dir / "n.ply", pts);
  const auto cloud = read_cloud(dir / "n.ply");
  ASSERT_EQ(cloud.points.size(), 50u);
  EXPECT_FALSE(cloud.points[3].allFinite());
  EXPECT_EQ(cloud.valid_points().size(), 49u);
}

TEST(PlyReading, AnAsciiPlyWithColoursAndFacesReadsItsVertices) {
  ScratchDir dir;
  write_file(dir / "a.ply", kAsciiPly);
  const auto cloud = read_cloud(dir / "a.ply");
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[0], Eigen::Vector3f(0, 0, 1));
  EXPECT_EQ(cloud.points[1], Eigen::Vector3f(1.5f, -2.25f, 3.0f));
  EXPECT_EQ(cloud.points[2], Eigen::Vector3f(0.125f, 4.0f, 5.0f));
}

TEST(PlyReading, DoubleCoordinatesAreAccepted) {
  ScratchDir dir;
  write_file(
      dir / "d.ply",
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
      "end_header\n1 2 3\n0.5 0.25 0.125\n");
  const auto cloud = read_cloud(dir / "d.ply");
  ASSERT_EQ(cloud.points.size(), 2u);
  EXPECT_EQ(cloud.points[1], Eigen::Vector3f(0.5f, 0.25f, 0.125f));
}

TEST(PlyReading, EveryTruncationOfABinaryBodyIsAnError) {
  ScratchDir dir;
  const std::string good = encode_ply(sample_points());
  const std::size_t body = good.find("end_header\n") + 11;
  for (std::size_t keep = body; keep < good.size(); keep += 13) {
    write_file(dir / "t.ply", good.substr(0, keep));
    ASSERT_TRUE(fails_with(dir / "t.ply", "truncated")) << "kept " << keep << " of " << good.size();
  }
}

TEST(PlyReading, AnAsciiFileMissingAVertexLineIsAnError) {
  ScratchDir dir;
  std::string cut = kAsciiPly;
  cut.erase(cut.find("0.125 4 5"), std::string("0.125 4 5 0 0 255\n").size());
  cut.erase(cut.find("3 0 1 2\n"));
  write_file(dir / "t.ply", cut);
  EXPECT_TRUE(fails_with(dir / "t.ply", "PCL could not parse"));
}

TEST(PlyReading, AFileCutInsideItsHeaderIsRefused) {
  ScratchDir dir;
  write_file(dir / "h.ply", kAsciiPly.substr(0, kAsciiPly.find("end_header")));
  EXPECT_TRUE(fails_with(dir / "h.ply", "no end_header"));
}

TEST(PlyReading, AMeshWithoutAVertexElementIsRefused) {
  ScratchDir dir;
  write_file(dir / "f.ply",
             "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n");
  EXPECT_TRUE(fails_with(dir / "f.ply", "no 'vertex' element"));
}

TEST(PlyReading, VerticesWithoutZAreRefusedNamingTheProperty) {
  ScratchDir dir;
  write_file(
      dir / "z.ply",
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n");
  EXPECT_TRUE(fails_with(dir / "z.ply", "element vertex: no 'z' property"));
}

TEST(PlyReading, AFileThatIsNotPlyIsRefused) {
  ScratchDir dir;
  write_file(dir / "n.ply", "solid cube\nfacet normal 0 0 1\n");
  EXPECT_TRUE(fails_with(dir / "n.ply", "does not start with 'ply'"));
  write_file(dir / "e.ply", "");
  EXPECT_TRUE(fails_with(dir / "e.ply", "empty file"));
}

TEST(PlyReading, AllNanVerticesHaveNoValidPoints) {
  ScratchDir dir;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  write_ply(dir / "n.ply", sensors::PointCloud(4, Eigen::Vector3f(nan, nan, nan)));
  EXPECT_TRUE(fails_with(dir / "n.ply", "no valid points"));
}

}  // namespace
}  // namespace speleo::io
