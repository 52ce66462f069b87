/// @file rtps_datagram_test.cpp
/// @brief qos::parse_writer_datagram on datagrams built byte by byte (rtps_bytes.hpp), shaped like what Fast
/// DDS 2.9 sends (INFO_DST, INFO_TS, DATA_FRAG, its 56-byte statistics submessage 0x80): the fragments and
/// heartbeats it finds are the ones written, with the INFO_DST they follow, in either endianness.

#include <gtest/gtest.h>

#include "rtps_bytes.hpp"
#include "speleo/qos/rtps_datagram.hpp"

namespace speleo::qos {
namespace {

using namespace test;  // NOLINT: the byte builders

constexpr std::uint8_t kInfoDst = 0x0e, kStatistics = 0x80;
const EntityId kReader2 = {0x00, 0x00, 0x03, 0x07};

[[nodiscard]] GuidPrefixBytes prefix(std::uint8_t first) {
  GuidPrefixBytes p{};
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = static_cast<std::uint8_t>(first + i);
  return p;
}

void info_dst(Bytes& b, const GuidPrefixBytes& p, bool little = true) {
  submessage(b, kInfoDst, Bytes(p.begin(), p.end()), little);
}

/// HEARTBEAT body: reader id, writer id, first and last sequence numbers, count.
[[nodiscard]] Bytes heartbeat_body(const EntityId& reader, const EntityId& writer) {
  Bytes b;
  put(b, reader);
  put(b, writer);
  zeros(b, 20);
  return b;
}

[[nodiscard]] WriterDatagram parse(const Bytes& b) {
  return parse_writer_datagram(b.data(), static_cast<std::uint32_t>(b.size()), kWriter);
}

TEST(RtpsDatagram, ReadsFastDdsFragmentsWithTheirDestinationSequenceAndFragment) {
  for (const bool little : {true, false}) {
    Bytes b = header();
    info_dst(b, prefix(0x10), little);
    submessage(b, kInfoTs, Bytes(8, 0), little);
    submessage(b, kDataFrag, data_frag_body(kWriter, 600, 4100000000u, 7, little), little);
    submessage(b, kStatistics, Bytes(56, 0), little);
    const WriterDatagram d = parse(b);
    EXPECT_FALSE(d.malformed);
    EXPECT_TRUE(d.carries_writer);
    EXPECT_FALSE(d.other) << "INFO_DST, INFO_TS and a vendor-specific submessage are not 'other'";
    ASSERT_EQ(d.samples.size(), 1u);
    EXPECT_EQ(d.samples[0].destination, prefix(0x10));
    EXPECT_EQ(d.samples[0].reader, kReader);
    EXPECT_EQ(d.samples[0].sequence, 4100000000ll) << "the low word is unsigned";
    EXPECT_EQ(d.samples[0].first_fragment, 7u);
    EXPECT_TRUE(d.heartbeats.empty());
  }
}

TEST(RtpsDatagram, EachSubmessageTakesTheInfoDstBeforeIt) {
  Bytes b = header();
  submessage(b, kData, data_body(kWriter, 40, 3));  // no INFO_DST yet: every participant (zero prefix)
  info_dst(b, prefix(0x20));
  submessage(b, kData, data_body(kWriter, 40, 4));
  submessage(b, kHeartbeat, heartbeat_body(kReader2, kWriter));
  const WriterDatagram d = parse(b);
  ASSERT_EQ(d.samples.size(), 2u);
  EXPECT_EQ(d.samples[0].destination, GuidPrefixBytes{});
  EXPECT_EQ(d.samples[0].sequence, 3);
  EXPECT_EQ(d.samples[0].first_fragment, 0u) << "a whole DATA";
  EXPECT_EQ(d.samples[1].destination, prefix(0x20));
  EXPECT_EQ(d.samples[1].sequence, 4);
  ASSERT_EQ(d.heartbeats.size(), 1u);
  EXPECT_EQ(d.heartbeats[0].destination, prefix(0x20));
  EXPECT_EQ(d.heartbeats[0].reader, kReader2);
  EXPECT_EQ(d.heartbeats[0].submessage_id, kHeartbeat);
  EXPECT_FALSE(d.other);
}

TEST(RtpsDatagram, HighSequenceWordsHeartbeatFlagsAndFragmentHeartbeatsAreRead) {
  Bytes b = header();
  submessage(b, kData, data_body(kWriter, 8, 5, true, kReader, 2));
  Bytes hb = header();
  info_dst(hb, prefix(0x30));
  Bytes body = heartbeat_body(kReader2, kWriter);
  submessage(hb, kHeartbeat, body);
  hb[hb.size() - body.size() - 3] |= 0x06;  // final and liveliness flags beside the endianness bit
  submessage(hb, 0x13, body);               // a HEARTBEAT_FRAG
  const WriterDatagram d = parse(b), h = parse(hb);
  ASSERT_EQ(d.samples.size(), 1u);
  EXPECT_EQ(d.samples[0].sequence, (std::int64_t{2} << 32) + 5);
  ASSERT_EQ(h.heartbeats.size(), 2u);
  EXPECT_EQ(h.heartbeats[0].flags, 0x06) << "the endianness bit is not a flag";
  EXPECT_EQ(h.heartbeats[0].destination, prefix(0x30));
  EXPECT_EQ(h.heartbeats[1].submessage_id, 0x13);
  EXPECT_EQ(h.heartbeats[1].flags, 0);
  EXPECT_FALSE(h.other);
}

TEST(RtpsDatagram, ADataFragOfSeveralFragmentsIsOther) {
  Bytes b = header();
  submessage(b, kDataFrag, data_frag_body(kWriter, 1200, 3, 4, true, 2));
  EXPECT_TRUE(parse(b).other);
  EXPECT_EQ(parse(b).samples.size(), 1u);
  Bytes one = header();
  submessage(one, kDataFrag, data_frag_body(kWriter, 600, 3, 4, false, 1), false);
  EXPECT_FALSE(parse(one).other);
}

TEST(RtpsDatagram, GapsOtherWritersAndReadersTrafficAreOther) {
  Bytes gap = header();
  submessage(gap, kGap, endpoint_body(kWriter, 16));
  EXPECT_TRUE(parse(gap).carries_writer);
  EXPECT_TRUE(parse(gap).other);

  Bytes mixed = header();
  submessage(mixed, kData, data_body(kWriter, 10, 1));
  submessage(mixed, kData, data_body(kOther, 10, 1));
  EXPECT_TRUE(parse(mixed).other);
  EXPECT_EQ(parse(mixed).samples.size(), 1u) << "only the writer's own fragments";

  Bytes acknack = header();
  submessage(acknack, kAckNack, endpoint_body(kWriter, 16));
  EXPECT_FALSE(parse(acknack).carries_writer);
  EXPECT_TRUE(parse(acknack).other);
}

TEST(RtpsDatagram, TruncatedSubmessagesAreMalformed) {
  Bytes dst = header();
  submessage(dst, kInfoDst, Bytes(8, 0));  // a prefix is 12 bytes
  EXPECT_TRUE(parse(dst).malformed);
  Bytes frag = header();  // a DATA_FRAG too short for its fragment count
  submessage(frag, kDataFrag, Bytes(24, 0));
  EXPECT_TRUE(parse(frag).malformed);
  Bytes past = header();
  submessage(past, kHeartbeat, heartbeat_body(kReader, kWriter), true, 200);
  EXPECT_TRUE(parse(past).malformed);
  EXPECT_TRUE(parse(Bytes{'R', 'T', 'P', 'S'}).malformed);
}

}  // namespace
}  // namespace speleo::qos
