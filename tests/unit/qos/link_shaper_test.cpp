/// @file link_shaper_test.cpp
/// @brief qos::carries_writer on RTPS datagrams built byte by byte (rtps_bytes.hpp): the shaper must take
/// every DATA, DATA_FRAG, HEARTBEAT and GAP of its writer and nothing else.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "rtps_bytes.hpp"
#include "speleo/qos/link_shaper.hpp"

namespace speleo::qos {
namespace {

using namespace test;  // NOLINT: the byte builders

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
