/// @file qos_options_test.cpp
/// @brief The XML profiles load and say what the issue asks; typed options build participant QoS and a flow
/// controller in C++; a flow-controlled keyframe writer delivers between two participants.

#include <gtest/gtest.h>

#include "speleo/idl/topics.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/robot_agent/keyframe_publisher.hpp"
#include "speleo/robot_agent/keyframe_subscriber.hpp"

namespace speleo::qos {
namespace {

using namespace eprosima::fastdds::dds;

ParticipantOptions loopback(std::uint32_t domain) {
  ParticipantOptions o;
  o.domain_id = domain;
  return o;
}

std::string error_of(const ParticipantOptions& o) {
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(QosProfiles, EveryTopicHasAWriterAndAReaderProfileWithTheDocumentedPolicies) {
  Participant participant(loopback(48));
  Publisher* pub = participant.get().create_publisher(PUBLISHER_QOS_DEFAULT);
  Subscriber* sub = participant.get().create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  ASSERT_NE(pub, nullptr);
  ASSERT_NE(sub, nullptr);
  for (const idl::TopicInfo& t : idl::kAllTopics) {
    EXPECT_NO_THROW((void)writer_qos(*pub, t.writer_profile)) << t.topic;
    EXPECT_NO_THROW((void)reader_qos(*sub, t.reader_profile)) << t.topic;
  }
  const DataWriterQos kf = writer_qos(*pub, idl::kKeyframes.writer_profile);
  EXPECT_EQ(kf.reliability().kind, RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(kf.durability().kind, TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(kf.history().kind, KEEP_ALL_HISTORY_QOS);
  EXPECT_GE(kf.resource_limits().max_samples,
            kf.resource_limits().max_instances * kf.resource_limits().max_samples_per_instance);
  const DataReaderQos kfr = reader_qos(*sub, idl::kKeyframes.reader_profile);
  EXPECT_EQ(kfr.durability().kind, TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(kfr.history().kind, KEEP_ALL_HISTORY_QOS);

  const DataWriterQos odo = writer_qos(*pub, idl::kOdometry.writer_profile);
  EXPECT_EQ(odo.reliability().kind, BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(odo.history().kind, KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(odo.history().depth, 1);
  // 150 ms: one 10 Hz period plus half a period of jitter (reason beside the profile in speleo_qos.xml).
  EXPECT_EQ(odo.deadline().period, eprosima::fastrtps::Duration_t(0, 150000000));

  const DataWriterQos traj = writer_qos(*pub, idl::kTrajectories.writer_profile);
  EXPECT_EQ(traj.reliability().kind, RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(traj.history().depth, 1);
  EXPECT_EQ(traj.deadline().period, eprosima::fastrtps::Duration_t(1, 0));
  // A lost plan repaired within ~0.1 s, as a keyframe (not the 3 s default heartbeat).
  EXPECT_EQ(traj.reliable_writer_qos().times.heartbeatPeriod, eprosima::fastrtps::Duration_t(0, 100000000));
  EXPECT_EQ(kf.reliable_writer_qos().times.heartbeatPeriod, eprosima::fastrtps::Duration_t(0, 100000000));
  EXPECT_THROW((void)writer_qos(*pub, "no_such_profile"), std::runtime_error);
}

TEST(QosOptions, LinkBudgetBecomesAFlowControllerBuiltInCpp) {
  ParticipantOptions o = loopback(0);
  o.link_budget = LinkBudget{3125, 100};
  const DomainParticipantQos qos = make_participant_qos(o);
  ASSERT_EQ(qos.flow_controllers().size(), 1u);
  EXPECT_EQ(qos.flow_controllers()[0]->name, kLinkBudgetFlowController);  // the same static string
  EXPECT_EQ(qos.flow_controllers()[0]->max_bytes_per_period, 3125);
  EXPECT_EQ(qos.flow_controllers()[0]->period_ms, 100u);
  EXPECT_DOUBLE_EQ(o.link_budget->bits_per_second(), 250000.0);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  EXPECT_EQ(qos.transport().user_transports.size(), 1u);
  EXPECT_EQ(qos.wire_protocol().builtin.initialPeersList.size(), 1u);

  DataWriterQos w;
  use_link_budget(w);
  EXPECT_EQ(w.publish_mode().kind, ASYNCHRONOUS_PUBLISH_MODE);
  EXPECT_STREQ(w.publish_mode().flow_controller_name, kLinkBudgetFlowController);
}

TEST(QosOptions, LinkBudgetWithAnMtuCapsDatagramsAndReservesWhatTheControllerDoesNotCount) {
  ParticipantOptions o = loopback(0);
  o.link_budget = LinkBudget{3125, 100, 1500};
  const DomainParticipantQos qos = make_participant_qos(o);
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  EXPECT_EQ(qos.transport().user_transports[0]->maxMessageSize, 1500u - 28u);
  // Three 1472-byte datagrams fit 3125 B: 3 x 28 B of UDP/IP, one message's 116 B of RTPS headers beyond
  // its payload, one 96 B heartbeat datagram.
  const std::uint32_t reserve = 3 * 28 + 116 + 96;
  EXPECT_EQ(link_budget_reserve(*o.link_budget), reserve);
  ASSERT_EQ(qos.flow_controllers().size(), 1u);
  EXPECT_EQ(qos.flow_controllers()[0]->max_bytes_per_period, static_cast<std::int32_t>(3125 - reserve));
  o.link_budget = LinkBudget{3125, 100, 100};
  EXPECT_NE(error_of(o).find("link_budget.mtu_bytes"), std::string::npos);
}

TEST(QosOptions, InvalidOptionsAreRefusedWithTheFieldNamed) {
  ParticipantOptions o = loopback(300);
  EXPECT_NE(error_of(o).find("dds.domain_id"), std::string::npos);
  o = loopback(1);
  o.transport.interface_whitelist = {"lo"};
  EXPECT_NE(error_of(o).find("transport.interface_whitelist"), std::string::npos);
  o = loopback(1);
  o.link_budget = LinkBudget{100, 100};
  EXPECT_NE(error_of(o).find("link_budget.bytes_per_period"), std::string::npos);
  o = loopback(1);
  o.lease_announcement_s = 5.0;
  EXPECT_NE(error_of(o).find("dds.lease_announcement_s"), std::string::npos);
  o = loopback(1);
  o.transport.max_initial_peers_range = 0;
  EXPECT_NE(error_of(o).find("transport.max_initial_peers_range"), std::string::npos);
  o.transport.max_initial_peers_range = 121;
  EXPECT_NE(error_of(o).find("transport.max_initial_peers_range"), std::string::npos);
  EXPECT_THROW((void)parse_transport_kind("tcp"), std::invalid_argument);
  EXPECT_EQ(parse_transport_kind("shm"), TransportKind::kShm);
}

TEST(QosOptions, FlowControlledKeyframeWriterDeliversToAnotherParticipant) {
  ParticipantOptions po = loopback(49);
  po.link_budget = LinkBudget{50000, 100};  // 4 Mbit/s: bounded, yet quick for a test
  Participant sender(po);
  Participant receiver(loopback(49));
  robot_agent::KeyframeSubscriber sub(receiver, {}, nullptr);
  robot_agent::KeyframePublisher pub(sender, {.robot_id = 3, .encoding = {}, .use_link_budget = true});
  ASSERT_TRUE(pub.wait_for_readers(1, std::chrono::seconds(10)));
  std::vector<gmm::Gaussian> g(1);
  g[0].weight = 1.0f;
  const gmm::KeyframeGmm kf{gmm::GaussianMixture(g, 10), geometry::Pose{}};
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(pub.publish(kf));
  ASSERT_TRUE(sub.wait_for([](const auto& s) { return s.accepted >= 5; }, std::chrono::seconds(10)));
  const auto stats = sub.stats();
  EXPECT_EQ(stats.sequence_gaps, 0u);
  EXPECT_EQ(stats.peers.at(3).last_sequence, 4u);
  EXPECT_EQ(pub.stats().keyframes_published, 5u);
}

TEST(QosOptions, UdpAnnouncesItselfToTheConfiguredRangeOfParticipantsPerPeer) {
  ParticipantOptions o = loopback(1);
  EXPECT_EQ(o.transport.max_initial_peers_range, 32u);
  o.transport.max_initial_peers_range = 17;
  EXPECT_EQ(make_participant_qos(o).transport().user_transports.at(0)->maxInitialPeersRange, 17u);
}

}  // namespace
}  // namespace speleo::qos
