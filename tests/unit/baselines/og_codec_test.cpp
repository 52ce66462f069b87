#include "speleo/baselines/og_codec.hpp"

#include <bit>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::baselines {
namespace {

using occupancy::ChangeSet;
using occupancy::OccupancyGrid;
using occupancy::OccupancyGridOptions;

OccupancyGridOptions small_grid(double resolution = 0.1) {
  OccupancyGridOptions o;
  o.resolution = resolution;
  o.dims = {40, 32, 24};
  return o;
}

std::uint32_t u32_at(const std::vector<std::uint8_t>& b, std::size_t at) {
  return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<std::uint32_t>(b[at + 3]) << 24);
}

/// A scan of a noisy wall in front of @p origin.
std::vector<Eigen::Vector3f> wall_scan(const Eigen::Vector3f& origin, std::mt19937_64& rng, int n = 400) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i)
    pts.push_back(origin + Eigen::Vector3f(1.2f + 0.05f * u(rng), u(rng), 0.6f * u(rng)));
  return pts;
}

TEST(OgCodec, SizeIsEightNPlusTwentyFour) {
  EXPECT_EQ(og_bytes(0), 24u);
  EXPECT_EQ(og_bytes(1), 32u);
  EXPECT_EQ(og_bytes(162'497), 1'300'000u);
  for (std::size_t n : {0u, 1u, 7u, 1000u}) {
    ChangeSet cs;
    cs.resolution = 0.1;
    cs.dims = {10, 10, 100};
    for (std::uint32_t i = 0; i < n; ++i) cs.cells.push_back({i, 0.5f});
    EXPECT_EQ(encode_og_change_set(cs).size(), 8 * n + 24);
  }
}

TEST(OgCodec, LayoutIsLittleEndianDimsOriginThenCells) {
  ChangeSet cs;
  cs.resolution = 0.25;
  cs.lattice_anchor = Eigen::Vector3d(0.0, 0.0, 0.0);
  cs.dims = {3, 0x01020304u, 60};
  cs.offset = occupancy::VoxelKey(4, -8, 2);  // origin (1, -2, 0.5)
  cs.cells = {{7u, 0.847f}, {0xA0B0C0D0u, -0.405f}};
  const std::vector<std::uint8_t> b = encode_og_change_set(cs);
  ASSERT_EQ(b.size(), 40u);
  EXPECT_EQ(u32_at(b, 0), 3u);
  EXPECT_EQ(b[4], 0x04);  // little-endian
  EXPECT_EQ(u32_at(b, 4), 0x01020304u);
  EXPECT_EQ(u32_at(b, 8), 60u);
  EXPECT_EQ(u32_at(b, 12), std::bit_cast<std::uint32_t>(1.0f));
  EXPECT_EQ(u32_at(b, 16), std::bit_cast<std::uint32_t>(-2.0f));
  EXPECT_EQ(u32_at(b, 20), std::bit_cast<std::uint32_t>(0.5f));
  EXPECT_EQ(u32_at(b, 24), 7u);
  EXPECT_EQ(u32_at(b, 28), std::bit_cast<std::uint32_t>(0.847f));
  EXPECT_EQ(u32_at(b, 32), 0xA0B0C0D0u);
  EXPECT_EQ(u32_at(b, 36), std::bit_cast<std::uint32_t>(-0.405f));
}

TEST(OgCodec, FrameByFrameReplayRebuildsTheGridBitForBit) {
  const OccupancyGridOptions o = small_grid(0.1);
  OccupancyGrid sender(o), receiver(o);
  std::mt19937_64 rng(7);
  const OgWireConfig config{o.resolution, o.lattice_anchor};
  std::size_t total_bytes = 0;
  for (int frame = 0; frame < 12; ++frame) {
    const Eigen::Vector3f origin(0.15f * frame, 0.05f * frame, 0.0f);
    sender.recentre(origin.cast<double>());  // the window rolls with the robot
    sender.mark_changes();
    sender.insert_points(origin, wall_scan(origin, rng));
    const ChangeSet cs = sender.changes();
    const std::vector<std::uint8_t> wire = encode_og_change_set(cs);
    ASSERT_EQ(wire.size(), og_bytes(cs.cells.size()));
    total_bytes += wire.size();
    const OgDecodeResult back = decode_og_change_set(wire, config);
    ASSERT_TRUE(back) << back.error;
    EXPECT_EQ(back.value->offset, cs.offset);
    EXPECT_EQ(back.value->cells, cs.cells);
    receiver.apply_changes(*back.value);
    ASSERT_EQ(receiver.offset(), sender.offset()) << "frame " << frame;
    ASSERT_EQ(std::memcmp(receiver.values().data(), sender.values().data(), sender.size() * sizeof(float)), 0)
        << "frame " << frame;
  }
  EXPECT_GT(total_bytes, 12 * 24u);
}

TEST(OgCodec, NonZeroAnchorAndNegativeOffsetsRoundTrip) {
  OccupancyGridOptions o = small_grid(0.025);
  o.lattice_anchor = Eigen::Vector3d(0.01, -0.003, 0.0125);
  OccupancyGrid sender(o), receiver(o);
  sender.move_to(occupancy::VoxelKey(-123456, 77, -3));
  sender.mark_changes();
  const Eigen::Vector3f origin = sender.centre().cast<float>();
  std::mt19937_64 rng(3);
  std::vector<Eigen::Vector3f> pts;
  std::normal_distribution<float> n(0.0f, 0.1f);
  for (int i = 0; i < 200; ++i) pts.push_back(origin + Eigen::Vector3f(0.3f + n(rng), n(rng), n(rng)));
  sender.insert_points(origin, pts);
  const OgDecodeResult back =
      decode_og_change_set(encode_og_change_set(sender.changes()), {0.025, o.lattice_anchor});
  ASSERT_TRUE(back) << back.error;
  receiver.apply_changes(*back.value);
  EXPECT_EQ(receiver.offset(), sender.offset());
  EXPECT_EQ(std::memcmp(receiver.values().data(), sender.values().data(), sender.size() * sizeof(float)), 0);
}

TEST(OgCodec, DecoderRefusesBadBytes) {
  ChangeSet cs;
  cs.resolution = 0.1;
  cs.dims = {4, 4, 4};
  cs.offset = occupancy::VoxelKey(1, 2, 3);
  cs.cells = {{1u, 0.5f}, {5u, -0.4f}};
  const OgWireConfig config{0.1, Eigen::Vector3d::Zero()};
  const std::vector<std::uint8_t> good = encode_og_change_set(cs);
  ASSERT_TRUE(decode_og_change_set(good, config));
  for (std::size_t len = 0; len < good.size(); ++len) {
    if (len >= 24 && (len - 24) % 8 == 0) continue;  // a shorter valid change set
    EXPECT_FALSE(decode_og_change_set(std::span(good.data(), len), config)) << len;
  }
  auto corrupt = [&](std::size_t at, std::uint32_t v) {
    std::vector<std::uint8_t> b = good;
    for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
    return decode_og_change_set(b, config);
  };
  EXPECT_FALSE(corrupt(0, 0));                                               // zero dimension
  EXPECT_FALSE(corrupt(0, 0xFFFFFFFFu));                                     // more than 2^32 voxels
  EXPECT_FALSE(corrupt(12, std::bit_cast<std::uint32_t>(NAN)));              // origin
  EXPECT_FALSE(corrupt(12, std::bit_cast<std::uint32_t>(0.05f)));            // half a voxel off the lattice
  EXPECT_FALSE(corrupt(24, 64));                                             // index out of range
  EXPECT_FALSE(corrupt(32, 1));                                              // not strictly ascending
  EXPECT_FALSE(corrupt(28, std::bit_cast<std::uint32_t>(INFINITY)));         // log-odds
  EXPECT_FALSE(decode_og_change_set(good, {0.0, Eigen::Vector3d::Zero()}));  // bad configuration
  const OgDecodeResult r = corrupt(24, 64);
  EXPECT_NE(r.error.find("out of range"), std::string::npos) << r.error;
}

TEST(OgCodec, EncoderRefusesUnsortedOrOutOfRangeCells) {
  ChangeSet cs;
  cs.resolution = 0.1;
  cs.dims = {2, 2, 2};
  cs.cells = {{3u, 0.1f}, {3u, 0.2f}};
  EXPECT_THROW((void)encode_og_change_set(cs), std::invalid_argument);
  cs.cells = {{8u, 0.1f}};
  EXPECT_THROW((void)encode_og_change_set(cs), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::baselines
