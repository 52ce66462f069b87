#pragma once
/// @file topics.hpp
/// @brief The one table of Speleo's DDS topics: topic name, IDL type, registered type name, QoS profiles.
///
/// Keep in step with idl/README.md and qos/profiles/speleo_qos.xml. Every service names topics through
/// these constants, never through string literals of its own.

#include <array>
#include <cstdint>
#include <string_view>

namespace speleo::idl {

/// The IDL contract's version (speleo.idl's IDL_VERSION, repeated so code that does not include the
/// generated header can log it; a static_assert in topics.cpp keeps the two equal).
inline constexpr std::uint32_t kIdlVersion = 3;

/// @brief One topic: its name on the wire, the type name its TypeSupport registers, and the names of the
/// writer and reader QoS profiles in speleo_qos.xml.
struct TopicInfo {
  std::string_view topic;
  std::string_view type;
  std::string_view writer_profile;
  std::string_view reader_profile;
};

inline constexpr TopicInfo kKeyframes{"speleo/keyframes", "speleo::Keyframe", "speleo_keyframe_writer",
                                      "speleo_keyframe_reader"};
inline constexpr TopicInfo kOdometry{"speleo/odometry", "speleo::Odometry", "speleo_odometry_writer",
                                     "speleo_odometry_reader"};
inline constexpr TopicInfo kTrajectories{"speleo/trajectories", "speleo::PlannedTrajectory",
                                         "speleo_trajectory_writer", "speleo_trajectory_reader"};
inline constexpr TopicInfo kRobotStatus{"speleo/robot_status", "speleo::RobotStatus", "speleo_status_writer",
                                        "speleo_status_reader"};
inline constexpr TopicInfo kOgChangeSets{"speleo/og_changes", "speleo::OgChangeSet",
                                         "speleo_map_change_writer", "speleo_map_change_reader"};
inline constexpr TopicInfo kOctomapChangeSets{"speleo/octomap_changes", "speleo::OctomapChangeSet",
                                              "speleo_map_change_writer", "speleo_map_change_reader"};

inline constexpr TopicInfo kMapProducts{"speleo/map_products", "speleo::MapProduct",
                                        "speleo_map_change_writer", "speleo_map_change_reader"};

/// Relay hops: one topic per hop, named kRelayHops.topic + "/" + the hop's name (relay_hop_topic()). The
/// relay starts from the map-change profiles and sets in C++ what XML cannot: the hop's flow controller
/// and a deadline period from the mission file.
inline constexpr TopicInfo kRelayHops{"speleo/relay_hop", "speleo::RelayPacket", "speleo_map_change_writer",
                                      "speleo_map_change_reader"};

/// Every topic, for tools that list or check them.
inline constexpr std::array<TopicInfo, 8> kAllTopics{kKeyframes,   kOdometry,     kTrajectories,
                                                     kRobotStatus, kOgChangeSets, kOctomapChangeSets,
                                                     kMapProducts, kRelayHops};

}  // namespace speleo::idl
