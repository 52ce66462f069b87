/// @file pcd_corrupt_test.cpp
/// @brief PCD files that Speleo's decoders must refuse, each with a ReadError that names the file and the
/// line, point and field (ascii) or the size word or LZF byte (binary_compressed): bad ascii values, wrong
/// value and point counts, cut and flipped LZF streams, size words that lie.

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io_test_files.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

using test::PcdField;

std::string error_of(const std::filesystem::path& file) {
  try {
    (void)read_cloud(file);
  } catch (const ReadError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a ReadError: ") + e.what();
  }
  return "no exception";
}

::testing::AssertionResult refused_with(const std::filesystem::path& file, const std::string& fragment) {
  const std::string msg = error_of(file);
  if (msg.rfind(file.string() + ": ", 0) != 0) {
    return ::testing::AssertionFailure() << "message does not start with the file name: " << msg;
  }
  if (msg.find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure() << "message lacks '" << fragment << "': " << msg;
  }
  return ::testing::AssertionSuccess();
}

// x y z, a uint8 label, a two-element int16 and a double: every kind of value. The body starts at line 12.
const std::vector<PcdField> kFields = {{"x"}, {"y"}, {"z"}, {"label", 1, 'U'}, {"t", 2, 'I', 2}, {"w", 8}};

/// An ascii file of two good points with @p bad as the second line of its body.
::testing::AssertionResult second_line_refused(const std::string& bad, const std::string& fragment) {
  test::ScratchDir dir;
  test::write_file(dir / "bad.pcd",
                   test::pcd_header(kFields, 3, 1, "ascii") + "1 2 3 4 5 6 7\n" + bad + "\n7 8 9 1 2 3 4\n");
  return refused_with(dir / "bad.pcd", fragment);
}

TEST(PcdAsciiRefusal, TheGoodFileOfTheseTestsReads) {
  test::ScratchDir dir;
  test::write_file(dir / "good.pcd",
                   test::pcd_header(kFields, 3, 1, "ascii") +
                       "1 2 3 4 5 6 7\n-1.5e2 .5 5. 255 -32768 32767 1e308\n7 8 9 0 0 0 0\n");
  const auto cloud = read_cloud(dir / "good.pcd");
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[1], Eigen::Vector3f(-150.0f, 0.5f, 5.0f));
}

TEST(PcdAsciiRefusal, ALineWithTooFewValuesNamesTheFirstMissingField) {
  EXPECT_TRUE(second_line_refused("1 2 3 4 5",
                                  "data: line 13: point 1 has 5 values, the header declares 7: "
                                  "none for field 't'[1]"));
  EXPECT_TRUE(second_line_refused("1", "point 1 has 1 values, the header declares 7: none for field 'y'"));
}

TEST(PcdAsciiRefusal, ALineWithTooManyValuesNamesTheLastField) {
  EXPECT_TRUE(second_line_refused("1 2 3 4 5 6 7 8 9",
                                  "data: line 13: point 1 has 9 values, the header declares 7: 2 after the "
                                  "last, field 'w'"));
}

TEST(PcdAsciiRefusal, TextThatIsNotAFloatIsRefusedNamingTheField) {
  for (const char* bad : {"abc", "1,5", "0x10", "1e", "1e+", "--1", "+-1", "1.5.2", ".", "-", "1f", "nan1",
                          "infinit", "0x1p3"}) {
    EXPECT_TRUE(second_line_refused(
        std::string("1 ") + bad + " 3 4 5 6 7",
        std::string("data: line 13: point 1: field 'y': '") + bad + "' is not a number (float32)"));
  }
  EXPECT_TRUE(second_line_refused("1 2 3 4 5 6 x", "field 'w': 'x' is not a number (float64)"));
}

TEST(PcdAsciiRefusal, TextThatIsNotAnIntegerIsRefusedNamingTheField) {
  for (const char* bad : {"1.0", "nan", "inf", "1e2", "+1", "0x1", "4a", "--1"}) {
    EXPECT_TRUE(
        second_line_refused(std::string("1 2 3 ") + bad + " 5 6 7",
                            std::string("point 1: field 'label': '") + bad + "' is not an integer (uint8)"));
  }
  EXPECT_TRUE(second_line_refused("1 2 3 4 5 6.5 7", "field 't'[1]: '6.5' is not an integer (int16)"));
}

TEST(PcdAsciiRefusal, ALongBadValueIsQuotedShortInTheMessage) {
  test::ScratchDir dir;
  const std::string junk = "1" + std::string(5000, 'q');
  test::write_file(dir / "long.pcd", test::pcd_header(kFields, 1, 1, "ascii") + junk + " 2 3 4 5 6 7\n");
  EXPECT_TRUE(
      refused_with(dir / "long.pcd", "field 'x': '1" + std::string(39, 'q') + "...' is not a number"));
  EXPECT_LT(error_of(dir / "long.pcd").size(), 200u + (dir / "long.pcd").string().size());
}

TEST(PcdAsciiRefusal, ValuesOutsideTheirTypesRangeAreRefused) {
  EXPECT_TRUE(second_line_refused("1 2 1e39 4 5 6 7", "field 'z': '1e39' is out of the float32 range"));
  EXPECT_TRUE(second_line_refused("-3.5e38 2 3 4 5 6 7", "field 'x': '-3.5e38' is out of the float32 range"));
  EXPECT_TRUE(second_line_refused("1 2 3 4 5 6 1e309", "field 'w': '1e309' is out of the float64 range"));
  EXPECT_TRUE(
      second_line_refused("1 2 3 256 5 6 7", "field 'label': '256' is out of the uint8 range 0..255"));
  EXPECT_TRUE(second_line_refused("1 2 3 -1 5 6 7", "field 'label': '-1' is out of the uint8 range 0..255"));
  EXPECT_TRUE(second_line_refused("1 2 3 4 -32769 6 7",
                                  "field 't'[0]: '-32769' is out of the int16 range "
                                  "-32768..32767"));
  EXPECT_TRUE(second_line_refused("1 2 3 4 5 99999999999999999999 7",
                                  "field 't'[1]: '99999999999999999999' is out of the int16 range"));
}

TEST(PcdAsciiRefusal, SixtyFourBitIntegersAreReadToTheirLimitsAndNoFurther) {
  test::ScratchDir dir;
  const std::vector<PcdField> fields = {{"x"}, {"y"}, {"z"}, {"i", 8, 'I'}, {"u", 8, 'U'}};
  const std::string header = test::pcd_header(fields, 1, 1, "ascii");
  test::write_file(dir / "ok.pcd", header + "1 2 3 -9223372036854775808 18446744073709551615\n");
  EXPECT_EQ(read_cloud(dir / "ok.pcd").points.size(), 1u);
  test::write_file(dir / "i.pcd", header + "1 2 3 9223372036854775808 0\n");
  EXPECT_TRUE(refused_with(dir / "i.pcd", "field 'i': '9223372036854775808' is out of the int64 range"));
  test::write_file(dir / "u.pcd", header + "1 2 3 0 18446744073709551616\n");
  EXPECT_TRUE(refused_with(dir / "u.pcd", "field 'u': '18446744073709551616' is out of the uint64 range"));
}

TEST(PcdAsciiRefusal, FewerOrMorePointsThanPointsSaysAreRefused) {
  test::ScratchDir dir;
  const std::string header = test::pcd_header(kFields, 3, 1, "ascii");
  test::write_file(dir / "few.pcd", header + "1 2 3 4 5 6 7\n\n1 2 3 4 5 6 7\n\n");
  EXPECT_TRUE(
      refused_with(dir / "few.pcd", "data: truncated: 2 of 3 points present (the file ends at line 15)"));
  test::write_file(dir / "none.pcd", header);
  EXPECT_TRUE(refused_with(dir / "none.pcd", "data: truncated: 0 of 3 points present"));
  test::write_file(dir / "more.pcd", header + "1 2 3 4 5 6 7\n1 2 3 4 5 6 7\n1 2 3 4 5 6 7\n1 2 3 4 5 6 7\n");
  EXPECT_TRUE(refused_with(dir / "more.pcd", "data: line 15: more points than the header's POINTS 3"));
}

TEST(PcdAsciiRefusal, AHugePointsClaimInASmallFileIsTruncatedNotAllocated) {
  test::ScratchDir dir;
  const std::vector<PcdField> xyz = {{"x"}, {"y"}, {"z"}};
  test::write_file(dir / "huge.pcd", test::pcd_header(xyz, 1 << 28, 1, "ascii") + "1 2 3\n");
  EXPECT_TRUE(refused_with(dir / "huge.pcd", "data: truncated: 1 of 268435456 points present"));
}

TEST(PcdAsciiRefusal, EveryCutOfAPclWrittenAsciiFileIsRefusedOrWhole) {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  std::mt19937 rng(11);
  for (int i = 0; i < 12; ++i) {
    pcl::PointXYZRGB p;
    p.x = std::uniform_real_distribution<float>(-5, 5)(rng);
    p.y = std::uniform_real_distribution<float>(-5, 5)(rng);
    p.z = std::uniform_real_distribution<float>(0.5, 5)(rng);
    p.rgba = static_cast<std::uint32_t>(rng());
    cloud.push_back(p);
  }
  test::ScratchDir dir;
  ASSERT_EQ(pcl::io::savePCDFileASCII((dir / "full.pcd").string(), cloud), 0);
  const std::string bytes = test::read_file(dir / "full.pcd");
  const std::size_t body = bytes.find("DATA ascii\n") + 11;
  for (std::size_t keep = body; keep + 1 < bytes.size(); ++keep) {
    test::write_file(dir / "cut.pcd", bytes.substr(0, keep));
    // A cut inside a number leaves a shorter number: only a cut at a line end is missing whole points.
    const std::string msg = error_of(dir / "cut.pcd");
    if (msg == "no exception") continue;
    ASSERT_EQ(msg.rfind((dir / "cut.pcd").string() + ": data: ", 0), 0u) << msg;
  }
  test::write_file(dir / "cut.pcd", bytes.substr(0, bytes.rfind('\n', bytes.size() - 2) + 1));
  EXPECT_TRUE(refused_with(dir / "cut.pcd", "data: truncated: 11 of 12 points present"));
}

/// A small PCL-written binary_compressed file: its bytes, and where the size words start.
struct CompressedFile {
  std::string bytes;
  std::size_t body = 0;  ///< the compressed-size word
  [[nodiscard]] std::uint32_t word(std::size_t k) const {
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + body + 4 * k, 4);
    return v;
  }
  void set_word(std::size_t k, std::uint32_t v) { std::memcpy(bytes.data() + body + 4 * k, &v, 4); }
};

CompressedFile pcl_compressed_file(const test::ScratchDir& dir) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::mt19937 rng(5);
  for (int i = 0; i < 60; ++i) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const bool hole = i % 5 == 2;
    cloud.push_back(hole ? pcl::PointXYZ(nan, nan, nan)
                         : pcl::PointXYZ(static_cast<float>(i % 7),
                                         std::uniform_real_distribution<float>(0, 1)(rng), 2.0f));
  }
  const auto file = dir / "pcl.pcd";
  if (pcl::io::savePCDFileBinaryCompressed(file.string(), cloud) != 0) throw std::runtime_error("PCL write");
  CompressedFile out;
  out.bytes = test::read_file(file);
  out.body = out.bytes.find("DATA binary_compressed\n") + 23;
  return out;
}

TEST(PcdCompressedRefusal, TheGoodFileOfTheseTestsReadsAndHasBackReferences) {
  test::ScratchDir dir;
  const CompressedFile f = pcl_compressed_file(dir);
  EXPECT_EQ(f.word(1), 60u * 12u);
  EXPECT_LT(f.word(0), f.word(1)) << "PCL should have compressed the repeats";
  EXPECT_EQ(read_cloud(dir / "pcl.pcd").valid_points().size(), 48u);
}

TEST(PcdCompressedRefusal, EveryCutInsideTheStreamIsTruncated) {
  test::ScratchDir dir;
  const CompressedFile f = pcl_compressed_file(dir);
  const std::size_t end = f.body + 8 + f.word(0);
  for (std::size_t keep = f.body; keep < end; ++keep) {
    test::write_file(dir / "cut.pcd", f.bytes.substr(0, keep));
    ASSERT_TRUE(refused_with(dir / "cut.pcd", "data: truncated")) << "kept " << keep;
  }
}

TEST(PcdCompressedRefusal, AStreamStartingWithABackReferenceIsRefusedNamingTheLzfByte) {
  test::ScratchDir dir;
  CompressedFile f = pcl_compressed_file(dir);
  f.bytes[f.body + 8] = static_cast<char>(0xE0);
  test::write_file(dir / "bad.pcd", f.bytes);
  EXPECT_TRUE(refused_with(dir / "bad.pcd", "data: binary_compressed body: LZF byte 0 of"));
  EXPECT_TRUE(refused_with(dir / "bad.pcd", "points before the start"));
}

TEST(PcdCompressedRefusal, EveryByteFlipInTheStreamIsRefusedOrDecodesToTheRightSize) {
  test::ScratchDir dir;
  const CompressedFile f = pcl_compressed_file(dir);
  std::size_t refused = 0;
  std::size_t tried = 0;
  for (std::size_t i = f.body + 8; i < f.body + 8 + f.word(0); ++i) {
    for (const unsigned mask : {0x01u, 0x10u, 0x80u, 0xFFu}) {
      std::string bad = f.bytes;
      bad[i] = static_cast<char>(static_cast<unsigned char>(bad[i]) ^ mask);
      test::write_file(dir / "flip.pcd", bad);
      ++tried;
      const std::string msg = error_of(dir / "flip.pcd");
      if (msg == "no exception") {
        EXPECT_EQ(read_cloud(dir / "flip.pcd").points.size(), 60u);
        continue;
      }
      ASSERT_EQ(msg.rfind((dir / "flip.pcd").string() + ": ", 0), 0u) << msg;
      ++refused;
    }
  }
  EXPECT_GT(refused, tried / 4) << "flips in control bytes must break the stream";
}

TEST(PcdCompressedRefusal, AnUncompressedSizeThatLiesIsRefused) {
  test::ScratchDir dir;
  for (const std::uint32_t lie : {719u, 721u, 0u, 0xFFFFFFFFu}) {
    CompressedFile f = pcl_compressed_file(dir);
    f.set_word(1, lie);
    test::write_file(dir / "bad.pcd", f.bytes);
    EXPECT_TRUE(refused_with(dir / "bad.pcd", "data: uncompressed size " + std::to_string(lie) +
                                                  " differs from POINTS x point size 720"));
  }
}

TEST(PcdCompressedRefusal, ACompressedSizeThatLiesIsRefused) {
  test::ScratchDir dir;
  CompressedFile f = pcl_compressed_file(dir);
  const std::uint32_t real = f.word(0);
  const std::size_t present = f.bytes.size() - f.body - 8;
  f.set_word(0, static_cast<std::uint32_t>(present + 1));
  test::write_file(dir / "long.pcd", f.bytes);
  EXPECT_TRUE(refused_with(dir / "long.pcd", "data: truncated: " + std::to_string(present) + " of " +
                                                 std::to_string(present + 1) + " compressed bytes present"));
  for (const std::uint32_t shorter : {real - 1, real / 2, 1u}) {
    f.set_word(0, shorter);
    test::write_file(dir / "short.pcd", f.bytes);
    EXPECT_TRUE(refused_with(dir / "short.pcd", "data: binary_compressed body: LZF")) << shorter;
  }
  f.set_word(0, 0);
  test::write_file(dir / "zero.pcd", f.bytes);
  EXPECT_TRUE(refused_with(dir / "zero.pcd", "LZF: 0 bytes cannot expand to 720"));
}

TEST(PcdCompressedRefusal, AHugeSizeClaimedByASmallFileIsRefusedBeforeAllocating) {
  test::ScratchDir dir;
  const std::vector<PcdField> xyz = {{"x"}, {"y"}, {"z"}};
  const std::uint32_t points = 1u << 28;
  std::string bytes = test::pcd_header(xyz, static_cast<int>(points), 1, "binary_compressed");
  const std::string stream = std::string("\x00\x01", 2) + std::string(64, '\xE0');
  const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(stream.size()), points * 12u};
  bytes.append(reinterpret_cast<const char*>(sizes), 8);
  test::write_file(dir / "huge.pcd", bytes + stream);
  EXPECT_TRUE(refused_with(dir / "huge.pcd",
                           "data: binary_compressed body: LZF: 66 bytes cannot expand to "
                           "3221225472"));
}

}  // namespace
}  // namespace speleo::io
