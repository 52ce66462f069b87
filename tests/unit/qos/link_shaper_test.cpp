/// @file link_shaper_test.cpp
/// @brief qos::carries_writer on RTPS datagrams built byte by byte from the RTPS 2.3 layouts (header 20 B;
/// submessage id, flags with the endianness bit, octetsToNextHeader; DATA / DATA_FRAG carry the writer id
/// after extraFlags, octetsToInlineQos and the reader id; HEARTBEAT / GAP after the reader id): the shaper
/// must take every DATA, DATA_FRAG, HEARTBEAT and GAP of its writer and nothing else.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "speleo/qos/link_shaper.hpp"

namespace speleo::qos {
namespace {

using Bytes = std::vector<std::uint8_t>;
using EntityId = std::array<std::uint8_t, 4>;

const EntityId kWriter = {0x00, 0x00, 0x01, 0x02};  // a user writer with key
const EntityId kOther = {0x00, 0x00, 0x02, 0x02};
const EntityId kReader = {0x00, 0x00, 0x01, 0x07};

constexpr std::uint8_t kAckNack = 0x06, kHeartbeat = 0x07, kGap = 0x08, kInfoTs = 0x09;
constexpr std::uint8_t kData = 0x15, kDataFrag = 0x16;

[[nodiscard]] Bytes header() {
  Bytes b = {'R', 'T', 'P', 'S', 2, 3, 0x01, 0x0f};
  for (int i = 0; i < 12; ++i) b.push_back(static_cast<std::uint8_t>(0xa0 + i));  // GUID prefix
  return b;
}

void put(Bytes& b, const EntityId& e) {
  for (const std::uint8_t x : e) b.push_back(x);  // (insert() draws a false GCC 12 -Warray-bounds)
}
void zeros(Bytes& b, std::size_t n) {
  b.insert(b.end(), n, 0);
}

/// A submessage: id, flags (bit 0 = little endian), length in that endianness, then @p body.
void submessage(Bytes& b, std::uint8_t id, const Bytes& body, bool little = true,
                std::optional<std::uint16_t> length = std::nullopt) {
  const std::uint16_t n = length.value_or(static_cast<std::uint16_t>(body.size()));
  b.push_back(id);
  b.push_back(little ? 0x01 : 0x00);
  if (little) {
    b.push_back(static_cast<std::uint8_t>(n & 0xff));
    b.push_back(static_cast<std::uint8_t>(n >> 8));
  } else {
    b.push_back(static_cast<std::uint8_t>(n >> 8));
    b.push_back(static_cast<std::uint8_t>(n & 0xff));
  }
  b.insert(b.end(), body.begin(), body.end());
}

/// DATA body: extraFlags, octetsToInlineQos = 16, reader id, writer id, sequence number, @p payload bytes.
[[nodiscard]] Bytes data_body(const EntityId& writer, std::size_t payload) {
  Bytes b = {0, 0, 16, 0};
  put(b, kReader);
  put(b, writer);
  zeros(b, 8 + payload);
  return b;
}

/// DATA_FRAG body: ... sequence number, fragmentStartingNum, fragmentsInSubmessage, fragmentSize,
/// sampleSize, then the fragment.
[[nodiscard]] Bytes data_frag_body(const EntityId& writer, std::size_t fragment) {
  Bytes b = {0, 0, 28, 0};
  put(b, kReader);
  put(b, writer);
  zeros(b, 8 + 4 + 2 + 2 + 4 + fragment);
  return b;
}

/// HEARTBEAT / GAP / ACKNACK bodies start with the reader id, then the writer id.
[[nodiscard]] Bytes endpoint_body(const EntityId& writer, std::size_t rest) {
  Bytes b;
  put(b, kReader);
  put(b, writer);
  zeros(b, rest);
  return b;
}

[[nodiscard]] bool carries(const Bytes& b, const EntityId& w = kWriter) {
  return carries_writer(b.data(), static_cast<std::uint32_t>(b.size()), w);
}

TEST(LinkShaperClassify, TakesTheWritersDataDataFragHeartbeatAndGap) {
  Bytes data = header();
  submessage(data, kData, data_body(kWriter, 100));
  EXPECT_TRUE(carries(data));
  EXPECT_FALSE(carries(data, kOther));

  Bytes frag = header();  // INFO_TS first, as Fast DDS sends them
  submessage(frag, kInfoTs, Bytes(8, 0));
  submessage(frag, kDataFrag, data_frag_body(kWriter, 900));
  EXPECT_TRUE(carries(frag));
  EXPECT_FALSE(carries(frag, kOther));

  Bytes hb = header();
  submessage(hb, kHeartbeat, endpoint_body(kWriter, 20));
  EXPECT_TRUE(carries(hb));
  Bytes gap = header();
  submessage(gap, kGap, endpoint_body(kWriter, 16));
  EXPECT_TRUE(carries(gap));
}

TEST(LinkShaperClassify, FindsTheWriterBehindOtherWritersSubmessages) {
  Bytes b = header();
  submessage(b, kInfoTs, Bytes(8, 0));
  submessage(b, kData, data_body(kOther, 40));
  submessage(b, kHeartbeat, endpoint_body(kOther, 20));
  EXPECT_FALSE(carries(b));
  submessage(b, kHeartbeat, endpoint_body(kWriter, 20));
  EXPECT_TRUE(carries(b));
}

TEST(LinkShaperClassify, LeavesReadersRepairRequestsAlone) {
  Bytes b = header();  // an ACKNACK names the writer too, but it is a reader's traffic
  submessage(b, kAckNack, endpoint_body(kWriter, 16));
  EXPECT_FALSE(carries(b));
}

TEST(LinkShaperClassify, ReadsBigEndianLengthsAndALastSubmessageToTheEnd) {
  Bytes big = header();
  submessage(big, kInfoTs, Bytes(8, 0), false);
  submessage(big, kData, data_body(kWriter, 30), false);
  EXPECT_TRUE(carries(big));

  Bytes last = header();  // octetsToNextHeader 0 on the last submessage: it runs to the datagram's end
  submessage(last, kInfoTs, Bytes(8, 0));
  submessage(last, kDataFrag, data_frag_body(kWriter, 500), true, 0);
  EXPECT_TRUE(carries(last));
}

TEST(LinkShaperClassify, MalformedDatagramsAreNotTaken) {
  Bytes b = header();
  submessage(b, kData, data_body(kWriter, 10));
  Bytes not_rtps = b;
  not_rtps[0] = 'X';
  EXPECT_FALSE(carries(not_rtps));
  EXPECT_FALSE(carries(Bytes(b.begin(), b.begin() + 19)));  // shorter than the RTPS header
  Bytes past_end = header();                                // a length running past the datagram
  submessage(past_end, kData, data_body(kWriter, 10), true, 400);
  EXPECT_FALSE(carries(past_end));
  Bytes short_body = header();  // too short to hold the writer id
  submessage(short_body, kData, Bytes{0, 0, 16, 0, 1, 2, 3, 4});
  EXPECT_FALSE(carries(short_body));
}

}  // namespace
}  // namespace speleo::qos
