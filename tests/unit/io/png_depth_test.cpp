#include "speleo/io/png_depth.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io_test_files.hpp"
#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

using test::png_gray16;
using test::ScratchDir;
using test::write_file;

std::vector<std::uint16_t> ramp(int width, int height) {
  std::vector<std::uint16_t> v(static_cast<std::size_t>(width) * height);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>((i * 2654435761U) & 0xFFFFU);
  v[0] = 0;
  v[1] = 65535;
  return v;
}

// Reads the raw 16-bit samples back with libpng's simplified API (independent of read_depth_png).
std::vector<std::uint16_t> raw_samples(const std::string& png_bytes, int& width, int& height) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  EXPECT_TRUE(png_image_begin_read_from_memory(&image, png_bytes.data(), png_bytes.size())) << image.message;
  image.format = PNG_FORMAT_LINEAR_Y;
  width = static_cast<int>(image.width);
  height = static_cast<int>(image.height);
  std::vector<std::uint16_t> out(static_cast<std::size_t>(width) * height);
  EXPECT_TRUE(png_image_finish_read(&image, nullptr, out.data(), 0, nullptr)) << image.message;
  return out;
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

TEST(DepthPng, ReadingGivesEachRawValueDividedByTheDepthScale) {
  ScratchDir dir;
  const int w = 37;
  const int h = 11;
  const auto values = ramp(w, h);
  write_file(dir / "d.png", png_gray16(w, h, values));
  const auto image = read_depth_png(dir / "d.png", 1000.0);
  ASSERT_EQ(image.width, w);
  ASSERT_EQ(image.height, h);
  ASSERT_EQ(image.depth_m.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    ASSERT_EQ(image.depth_m[i], static_cast<float>(values[i] / 1000.0)) << "pixel " << i;
  }
}

TEST(DepthPng, TumScale5000AndKinectScale1000ReadTheSameFileAsDifferentDepths) {
  ScratchDir dir;
  write_file(dir / "d.png", png_gray16(3, 1, {5000, 1000, 0}));
  const auto tum = read_depth_png(dir / "d.png", 5000.0);
  const auto kinect = read_depth_png(dir / "d.png", 1000.0);
  EXPECT_FLOAT_EQ(tum.depth_m[0], 1.0f);
  EXPECT_FLOAT_EQ(tum.depth_m[1], 0.2f);
  EXPECT_FLOAT_EQ(kinect.depth_m[0], 5.0f);
  EXPECT_FLOAT_EQ(kinect.depth_m[1], 1.0f);
  EXPECT_EQ(tum.depth_m[2], 0.0f) << "0 means no return";
  EXPECT_EQ(tum.valid_count(), 2u);
}

TEST(DepthPng, WritingThenReadingReturnsExactlyTheQuantisedDepths) {
  for (const double scale : {1000.0, 5000.0}) {
    ScratchDir dir;
    sensors::DepthImage image;
    image.width = 64;
    image.height = 48;
    const auto values = ramp(image.width, image.height);
    for (auto v : values) image.depth_m.push_back(static_cast<float>(v / scale));
    write_depth_png(dir / "out.png", image, scale);

    // The file holds the raw units (checked with another decoder), and reading gives the depths back.
    int w = 0;
    int h = 0;
    const auto raw = raw_samples(test::read_file(dir / "out.png"), w, h);
    ASSERT_EQ(w, 64);
    ASSERT_EQ(h, 48);
    EXPECT_EQ(raw, values) << "scale " << scale;
    const auto back = read_depth_png(dir / "out.png", scale);
    EXPECT_EQ(back.depth_m, image.depth_m) << "scale " << scale;
  }
}

TEST(DepthPng, WritingRoundsAndTurnsInvalidOrOutOfRangeDepthsIntoZero) {
  ScratchDir dir;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  sensors::DepthImage image{7, 1, {1.0004f, 1.0006f, -1.0f, nan, inf, 65.535f, 65.536f}};
  write_depth_png(dir / "out.png", image, 1000.0);
  int w = 0;
  int h = 0;
  const auto raw = raw_samples(test::read_file(dir / "out.png"), w, h);
  EXPECT_EQ(raw, (std::vector<std::uint16_t>{1000, 1001, 0, 0, 0, 65535, 0}));
}

TEST(DepthPng, WritingLeavesNoTemporaryFileBehind) {
  ScratchDir dir;
  write_depth_png(dir / "out.png", sensors::DepthImage{2, 2, {1, 2, 3, 4}}, 1000.0);
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "out.png");
  }
  EXPECT_EQ(entries, 1);
}

TEST(DepthPng, WritingIntoAMissingFolderFailsNamingTheFile) {
  ScratchDir dir;
  const auto target = dir / "no/such/folder/out.png";
  try {
    write_depth_png(target, sensors::DepthImage{1, 1, {1.0f}}, 1000.0);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(target));
}

TEST(DepthPng, WritingAnImageWhoseSizeDisagreesWithItsDataIsRefused) {
  ScratchDir dir;
  EXPECT_THROW(write_depth_png(dir / "a.png", sensors::DepthImage{3, 3, {1.0f}}, 1000.0), std::runtime_error);
  EXPECT_THROW(write_depth_png(dir / "b.png", sensors::DepthImage{0, 0, {}}, 1000.0), std::runtime_error);
  EXPECT_THROW(write_depth_png(dir / "c.png", sensors::DepthImage{1, 1, {1.0f}}, 0.0), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir / "a.png"));
}

TEST(DepthPng, AnEightBitPngIsRefusedWithAnErrorNamingTheBitDepth) {
  ScratchDir dir;
  const std::vector<std::uint8_t> pixels(16 * 8, 100);
  write_file(dir / "gray8.png", test::png_simplified(16, 8, PNG_FORMAT_GRAY, pixels.data()));
  const std::string msg = error_of([&] { (void)read_depth_png(dir / "gray8.png", 1000.0); });
  EXPECT_NE(msg.find("8-bit PNG given as depth"), std::string::npos) << msg;
  EXPECT_NE(msg.find("16-bit"), std::string::npos) << msg;
  EXPECT_NE(msg.find("gray8.png"), std::string::npos) << msg;
}

TEST(DepthPng, AnRgbPngIsRefusedAsMultiChannel) {
  ScratchDir dir;
  const std::vector<std::uint8_t> pixels(4 * 4 * 3, 7);
  write_file(dir / "rgb.png", test::png_simplified(4, 4, PNG_FORMAT_RGB, pixels.data()));
  const std::string msg = error_of([&] { (void)read_depth_png(dir / "rgb.png", 1000.0); });
  EXPECT_NE(msg.find("RGB (3 channels)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("single-channel"), std::string::npos) << msg;

  const std::vector<std::uint16_t> rgba16(4 * 4 * 4, 1000);
  write_file(dir / "rgba16.png", test::png_simplified(4, 4, PNG_FORMAT_LINEAR_RGB_ALPHA, rgba16.data()));
  const std::string msg16 = error_of([&] { (void)read_depth_png(dir / "rgba16.png", 1000.0); });
  EXPECT_NE(msg16.find("RGBA (4 channels), 16-bit"), std::string::npos) << msg16;
}

TEST(DepthPng, AFileThatIsNotAPngIsRefused) {
  ScratchDir dir;
  write_file(dir / "text.png", "this is not an image at all");
  EXPECT_NE(error_of([&] { (void)read_depth_png(dir / "text.png", 1000.0); }).find("not a PNG"),
            std::string::npos);
  write_file(dir / "empty.png", "");
  EXPECT_NE(error_of([&] { (void)read_depth_png(dir / "empty.png", 1000.0); }).find("not a PNG"),
            std::string::npos);
}

TEST(DepthPng, EveryTruncationOfAValidPngIsAnError) {
  ScratchDir dir;
  const std::string good = png_gray16(40, 30, ramp(40, 30));
  for (std::size_t keep = 0; keep < good.size(); keep += 7) {
    write_file(dir / "cut.png", good.substr(0, keep));
    const std::string msg = error_of([&] { (void)read_depth_png(dir / "cut.png", 1000.0); });
    ASSERT_NE(msg.find(dir.path().string() + "/cut.png: "), std::string::npos)
        << "kept " << keep << ": " << msg;
  }
  // Cut just before the end (inside IEND).
  write_file(dir / "cut.png", good.substr(0, good.size() - 1));
  EXPECT_NE(error_of([&] { (void)read_depth_png(dir / "cut.png", 1000.0); }).find("cut.png: "),
            std::string::npos);
}

TEST(DepthPng, CorruptedImageDataIsAnError) {
  ScratchDir dir;
  std::string bad = png_gray16(40, 30, ramp(40, 30));
  const auto idat = bad.find("IDAT");
  ASSERT_NE(idat, std::string::npos);
  bad[idat + 10] = static_cast<char>(bad[idat + 10] ^ 0x5A);  // CRC no longer matches
  write_file(dir / "bad.png", bad);
  const std::string msg = error_of([&] { (void)read_depth_png(dir / "bad.png", 1000.0); });
  EXPECT_NE(msg.find("bad.png: "), std::string::npos) << msg;
  EXPECT_EQ(msg.find("not a ReadError"), std::string::npos) << msg;
}

TEST(DepthPng, ImagesWiderThanTheSanityLimitAreRefused) {
  ScratchDir dir;
  const std::vector<std::uint16_t> wide(20000, 1000);
  write_file(dir / "wide.png", png_gray16(20000, 1, wide));
  const std::string msg = error_of([&] { (void)read_depth_png(dir / "wide.png", 1000.0); });
  EXPECT_NE(msg.find("20000x1 is outside 1..16384"), std::string::npos) << msg;
}

TEST(DepthPng, AMissingFileOrANonPositiveScaleIsAReadError) {
  ScratchDir dir;
  EXPECT_NE(
      error_of([&] { (void)read_depth_png(dir / "none.png", 1000.0); }).find("none.png: file not found"),
      std::string::npos);
  write_file(dir / "d.png", png_gray16(1, 1, {1}));
  EXPECT_NE(error_of([&] { (void)read_depth_png(dir / "d.png", 0.0); }).find("depth_scale"),
            std::string::npos);
  EXPECT_NE(error_of([&] { (void)read_depth_png(dir / "d.png", -5.0); }).find("depth_scale"),
            std::string::npos);
  EXPECT_NE(error_of([&] { (void)read_depth_png(dir.path(), 1000.0); }).find("folder"), std::string::npos);
}

}  // namespace
}  // namespace speleo::io
