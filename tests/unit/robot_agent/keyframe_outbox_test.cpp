/// @file keyframe_outbox_test.cpp
/// @brief The robot's outbox file (keyframe_outbox.hpp) without DDS: what is appended is read back equal
/// (field by field against the messages written), a torn or corrupt tail is cut off and reported and
/// appending goes on after it, and files that are not this robot's outbox are refused naming the file.

#include "speleo/robot_agent/keyframe_outbox.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/io/crc32.hpp"
#include "test_env.hpp"

namespace speleo::robot_agent {
namespace {

using test::ScratchDir;

speleo::Keyframe message(std::uint32_t robot, std::uint64_t seq, int components) {
  std::mt19937 rng(static_cast<std::uint32_t>(seq * 31 + 7));
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::vector<gmm::Gaussian> g(static_cast<std::size_t>(components));
  for (auto& c : g) {
    c.weight = 1.0f / static_cast<float>(components);
    c.mean = {u(rng), u(rng), u(rng)};
    c.cov = Eigen::Matrix3f::Identity() * (0.01f + 0.001f * static_cast<float>(seq));
  }
  const gmm::KeyframeGmm kf{gmm::GaussianMixture(g, 1000 + static_cast<std::uint32_t>(seq)),
                            geometry::Pose::from_xyz_rpy(0.1 * static_cast<double>(seq), 0, 0, 0, 0, 0.2)};
  return idl::to_message(kf, {robot, seq, 1'000'000'000ull + seq}, {true, true});
}

void expect_same(const speleo::Keyframe& a, const speleo::Keyframe& b) {
  EXPECT_EQ(a.robot_id(), b.robot_id());
  EXPECT_EQ(a.sequence_number(), b.sequence_number());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_EQ(a.support(), b.support());
  EXPECT_EQ(a.sensor_pose(), b.sensor_pose());
  EXPECT_EQ(a.compact(), b.compact());
  ASSERT_EQ(a.components().size(), b.components().size());
  for (std::size_t i = 0; i < a.components().size(); ++i) {
    EXPECT_EQ(a.components()[i].weight(), b.components()[i].weight());
    EXPECT_EQ(a.components()[i].mean(), b.components()[i].mean());
    EXPECT_EQ(a.components()[i].cov(), b.components()[i].cov());
  }
}

std::vector<speleo::Keyframe> write_n(const std::filesystem::path& path, int n) {
  std::vector<speleo::Keyframe> sent;
  KeyframeOutbox box(path, 3);
  EXPECT_TRUE(box.replayed().empty());
  EXPECT_FALSE(box.last_sequence());
  for (int i = 0; i < n; ++i) {
    sent.push_back(message(3, static_cast<std::uint64_t>(i), 5 + i));
    std::string error;
    EXPECT_TRUE(box.append(sent.back(), error)) << error;
  }
  EXPECT_EQ(box.records(), static_cast<std::uint64_t>(n));
  return sent;
}

void flip_byte(const std::filesystem::path& path, std::uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.get(c);
  f.seekp(static_cast<std::streamoff>(offset));
  f.put(static_cast<char>(c ^ 0x5a));
}

TEST(KeyframeOutbox, WhatIsAppendedIsReadBackEqualAndInOrder) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  const std::vector<speleo::Keyframe> sent = write_n(path, 6);
  KeyframeOutbox box(path, 3);
  ASSERT_EQ(box.replayed().size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) expect_same(box.replayed()[i], sent[i]);
  EXPECT_EQ(box.last_sequence(), std::optional<std::uint64_t>(5));
  EXPECT_EQ(box.read_report().tail_problem, "");
  EXPECT_EQ(box.read_report().dropped_bytes, 0u);
  EXPECT_EQ(box.size_bytes(), std::filesystem::file_size(path));
}

TEST(KeyframeOutbox, ATornTailIsCutOffAndAppendingGoesOnAfterIt) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  const std::vector<speleo::Keyframe> sent = write_n(path, 4);
  const auto full = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, full - 7);  // the last record torn by a kill
  std::uint64_t kept = 0;
  {
    KeyframeOutbox box(path, 3);
    ASSERT_EQ(box.replayed().size(), 3u);
    EXPECT_EQ(box.read_report().tail_problem, "torn record");
    EXPECT_GT(box.read_report().dropped_bytes, 0u);
    kept = box.read_report().good_bytes;
    EXPECT_EQ(std::filesystem::file_size(path), kept);
    EXPECT_EQ(box.last_sequence(), std::optional<std::uint64_t>(2));
    std::string error;
    ASSERT_TRUE(box.append(sent[3], error)) << error;
  }
  EXPECT_EQ(std::filesystem::file_size(path), full);
  const std::vector<speleo::Keyframe> back = read_outbox(path, 3);
  ASSERT_EQ(back.size(), 4u);
  for (std::size_t i = 0; i < back.size(); ++i) expect_same(back[i], sent[i]);
}

TEST(KeyframeOutbox, ACorruptRecordEndsTheReadThereAndEverythingAfterIsDropped) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  write_n(path, 3);
  const std::vector<speleo::Keyframe> one = read_outbox(path, 3);
  // Header 48 bytes, then record 0 (8 + L0 bytes): a byte inside record 1's payload.
  std::ifstream in(path, std::ios::binary);
  in.seekg(48);
  unsigned char len[4];
  in.read(reinterpret_cast<char*>(len), 4);
  const std::uint64_t l0 =
      len[0] | (len[1] << 8) | (len[2] << 16) | (static_cast<std::uint64_t>(len[3]) << 24);
  flip_byte(path, 48 + 8 + l0 + 8 + 20);
  OutboxReadReport report;
  const std::vector<speleo::Keyframe> back = read_outbox(path, 3, &report);
  ASSERT_EQ(back.size(), 1u);
  expect_same(back[0], one[0]);
  EXPECT_EQ(report.tail_problem, "CRC mismatch");
  EXPECT_EQ(std::filesystem::file_size(path), 48 + 8 + l0);
}

TEST(KeyframeOutbox, AnotherRobotsOutboxOrAnotherFileIsRefusedNamingIt) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  write_n(path, 1);
  try {
    KeyframeOutbox box(path, 4);
    FAIL() << "robot 4 opened robot 3's outbox";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ": header.robot_id: 3"), std::string::npos)
        << e.what();
  }
  const auto other = dir / "notes.txt";
  test::write_file(other, "these are not keyframes\n");
  try {
    KeyframeOutbox box(other, 3);
    FAIL() << "a text file opened as an outbox";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(other.string() + ": header"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::read_file(other), "these are not keyframes\n") << "a refused file must be left as it was";
  EXPECT_THROW((void)read_outbox(dir / "missing.sgo", 3), std::runtime_error);
}

TEST(KeyframeOutbox, Crc32IsZlibs) {
  const std::string s = "123456789";
  EXPECT_EQ(io::crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
}

}  // namespace
}  // namespace speleo::robot_agent
