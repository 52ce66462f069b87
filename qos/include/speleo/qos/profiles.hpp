#pragma once
/// @file profiles.hpp
/// @brief Loading Speleo's XML QoS profiles (profiles/speleo_qos.xml) and reading writer/reader QoS from
/// them.

#include <filesystem>
#include <string_view>

#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace speleo::qos {

/// @brief The profiles file to load: $SPELEO_QOS_PROFILES when set, else the source tree's
/// qos/profiles/speleo_qos.xml as configured at build time.
[[nodiscard]] std::filesystem::path default_profiles_file();

/// @brief Fast DDS's log verbosity from $SPELEO_DDS_LOG (error, Fast DDS's default; warning; info, where the
/// library was built with info lines); unset or empty: left as it is.
/// @throws std::runtime_error naming the variable for any other value.
void apply_dds_log_verbosity();

/// @brief Loads @p file into the DomainParticipantFactory (once per path per process; later calls are
/// no-ops). The first call applies $SPELEO_DDS_LOG (apply_dds_log_verbosity).
/// @throws std::runtime_error when the file is missing or Fast DDS refuses it.
void load_profiles(const std::filesystem::path& file = default_profiles_file());

/// @brief The DataWriterQos of profile @p name. @throws std::runtime_error when no such profile is loaded.
[[nodiscard]] eprosima::fastdds::dds::DataWriterQos writer_qos(
    const eprosima::fastdds::dds::Publisher& publisher, std::string_view name);
/// @brief The DataReaderQos of profile @p name. @throws std::runtime_error when no such profile is loaded.
[[nodiscard]] eprosima::fastdds::dds::DataReaderQos reader_qos(
    const eprosima::fastdds::dds::Subscriber& subscriber, std::string_view name);

}  // namespace speleo::qos
