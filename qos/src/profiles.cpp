/// @file profiles.cpp
/// @brief Loading the XML QoS profiles once per process and reading QoS from them.

#include "speleo/qos/profiles.hpp"

#include <cstdlib>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>

namespace speleo::qos {

std::filesystem::path default_profiles_file() {
  if (const char* env = std::getenv("SPELEO_QOS_PROFILES"); env != nullptr && *env != '\0') return env;
  return SPELEO_QOS_PROFILES_FILE;
}

void apply_dds_log_verbosity() {
  using eprosima::fastdds::dds::Log;
  const char* env = std::getenv("SPELEO_DDS_LOG");
  if (env == nullptr || *env == '\0') return;
  const std::string v = env;
  if (v == "error") {
    Log::SetVerbosity(Log::Kind::Error);
  } else if (v == "warning") {
    Log::SetVerbosity(Log::Kind::Warning);
  } else if (v == "info") {
    Log::SetVerbosity(Log::Kind::Info);  // Info lines only where the library was built with them
  } else {
    throw std::runtime_error("SPELEO_DDS_LOG: expected error, warning or info, got '" + v + "'");
  }
}

void load_profiles(const std::filesystem::path& file) {
  static std::mutex mutex;
  static std::set<std::filesystem::path> loaded;
  const std::lock_guard lock(mutex);
  if (loaded.empty()) apply_dds_log_verbosity();
  if (loaded.contains(file)) return;
  if (!std::filesystem::is_regular_file(file)) {
    throw std::runtime_error("qos profiles: no file " + file.string());
  }
  const auto rc =
      eprosima::fastdds::dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file.string());
  if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("qos profiles: Fast DDS refused " + file.string());
  }
  loaded.insert(file);
}

eprosima::fastdds::dds::DataWriterQos writer_qos(const eprosima::fastdds::dds::Publisher& publisher,
                                                 std::string_view name) {
  eprosima::fastdds::dds::DataWriterQos qos;
  if (publisher.get_datawriter_qos_from_profile(std::string(name), qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("qos profiles: no data_writer profile '" + std::string(name) + "' loaded");
  }
  return qos;
}

eprosima::fastdds::dds::DataReaderQos reader_qos(const eprosima::fastdds::dds::Subscriber& subscriber,
                                                 std::string_view name) {
  eprosima::fastdds::dds::DataReaderQos qos;
  if (subscriber.get_datareader_qos_from_profile(std::string(name), qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("qos profiles: no data_reader profile '" + std::string(name) + "' loaded");
  }
  return qos;
}

}  // namespace speleo::qos
