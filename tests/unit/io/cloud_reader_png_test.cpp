#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "io_test_files.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/read_error.hpp"
#include "test_env.hpp"

namespace speleo::io {
namespace {

using test::ScratchDir;
using test::write_file;

sensors::CameraIntrinsics small_camera() {
  sensors::CameraIntrinsics k;
  k.fx = 100.0;
  k.fy = 80.0;
  k.cx = 3.5;
  k.cy = 2.0;
  k.width = 8;
  k.height = 5;
  k.min_range = 0.1;
  k.max_range = 20.0;
  return k;
}

std::string message_of(const std::filesystem::path& file, const CloudReadOptions& options) {
  try {
    (void)read_cloud(file, options);
  } catch (const ReadError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a ReadError: ") + e.what();
  }
  return "no exception";
}

TEST(DepthPngCloud, ADepthPngWithoutCameraIntrinsicsIsRefused) {
  ScratchDir dir;
  write_file(dir / "d.png", test::png_gray16(8, 5, std::vector<std::uint16_t>(40, 1000)));
  EXPECT_EQ(message_of(dir / "d.png", {}),
            (dir / "d.png").string() + ": a depth PNG needs camera intrinsics (--camera)");
}

TEST(DepthPngCloud, PixelsBackProjectThroughThePinholeModelKeepingTheLayout) {
  ScratchDir dir;
  std::vector<std::uint16_t> raw(40);
  for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<std::uint16_t>(1000 + 100 * i);
  raw[7] = 0;  // no return
  write_file(dir / "d.png", test::png_gray16(8, 5, raw));
  CloudReadOptions options;
  options.camera = small_camera();
  options.depth_scale = 1000.0;
  const auto cloud = read_cloud(dir / "d.png", options);
  ASSERT_EQ(cloud.width, 8);
  ASSERT_EQ(cloud.height, 5);
  ASSERT_EQ(cloud.points.size(), 40u);
  for (int v = 0; v < 5; ++v) {
    for (int u = 0; u < 8; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * 8 + u;
      const auto& p = cloud.points[i];
      if (i == 7) {
        EXPECT_FALSE(p.allFinite());
        continue;
      }
      const double z = raw[i] / 1000.0;
      EXPECT_NEAR(p.z(), z, 1e-6);
      EXPECT_NEAR(p.x(), (u - 3.5) * z / 100.0, 1e-6) << u << "," << v;
      EXPECT_NEAR(p.y(), (v - 2.0) * z / 80.0, 1e-6) << u << "," << v;
    }
  }
}

TEST(DepthPngCloud, TheDepthScaleOptionSetsTheUnits) {
  ScratchDir dir;
  write_file(dir / "d.png", test::png_gray16(8, 5, std::vector<std::uint16_t>(40, 5000)));
  CloudReadOptions options;
  options.camera = small_camera();
  options.depth_scale = 5000.0;
  EXPECT_FLOAT_EQ(read_cloud(dir / "d.png", options).points[0].z(), 1.0f);
  options.depth_scale = 1000.0;
  EXPECT_FLOAT_EQ(read_cloud(dir / "d.png", options).points[0].z(), 5.0f);
}

TEST(DepthPngCloud, MaxRangeBoundsDepthAlongTheOpticalAxis) {
  ScratchDir dir;
  std::vector<std::uint16_t> raw(40, 2000);
  raw[0] = 6000;
  raw[1] = 4000;
  write_file(dir / "d.png", test::png_gray16(8, 5, raw));
  CloudReadOptions options;
  options.camera = small_camera();
  options.max_range = 5.0;
  const auto cloud = read_cloud(dir / "d.png", options);
  EXPECT_FALSE(cloud.points[0].allFinite());
  EXPECT_TRUE(cloud.points[1].allFinite());
  EXPECT_EQ(cloud.valid_points().size(), 39u);
}

TEST(DepthPngCloud, AnImageWhoseSizeDiffersFromTheCameraIsRefused) {
  ScratchDir dir;
  write_file(dir / "d.png", test::png_gray16(4, 4, std::vector<std::uint16_t>(16, 1000)));
  CloudReadOptions options;
  options.camera = small_camera();
  const std::string msg = message_of(dir / "d.png", options);
  EXPECT_NE(msg.find("the depth image is 4x4 but the camera is 8x5"), std::string::npos) << msg;
}

TEST(DepthPngCloud, InvalidIntrinsicsAreAReadError) {
  ScratchDir dir;
  write_file(dir / "d.png", test::png_gray16(8, 5, std::vector<std::uint16_t>(40, 1000)));
  CloudReadOptions options;
  options.camera = small_camera();
  options.camera->fx = -1.0;
  const std::string msg = message_of(dir / "d.png", options);
  EXPECT_NE(msg.find("d.png: camera: fx"), std::string::npos) << msg;
}

TEST(DepthPngCloud, AnAllZeroDepthImageHasNoValidPoints) {
  ScratchDir dir;
  write_file(dir / "d.png", test::png_gray16(8, 5, std::vector<std::uint16_t>(40, 0)));
  CloudReadOptions options;
  options.camera = small_camera();
  EXPECT_NE(message_of(dir / "d.png", options).find("no valid points"), std::string::npos);
}

TEST(DepthPngCloud, AnEightBitPngIsRefusedThroughTheCloudReaderToo) {
  ScratchDir dir;
  const std::vector<std::uint8_t> px(40, 9);
  write_file(dir / "d.png", test::png_simplified(8, 5, PNG_FORMAT_GRAY, px.data()));
  CloudReadOptions options;
  options.camera = small_camera();
  EXPECT_NE(message_of(dir / "d.png", options).find("8-bit PNG given as depth"), std::string::npos);
}

}  // namespace
}  // namespace speleo::io
