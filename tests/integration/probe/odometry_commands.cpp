/// @file odometry_commands.cpp
/// @brief publish-odometry and watch-odometry: deadline misses on the 10 Hz odometry topic.

#include <atomic>
#include <iostream>
#include <stdexcept>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include "commands.hpp"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::probe {
namespace {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

/// Publisher -> writer on speleo/odometry (profile speleo_odometry_writer), deleted in the destructor.
class OdometryWriter {
 public:
  explicit OdometryWriter(qos::Participant& participant) : participant_(participant) {
    Topic& topic =
        participant_.topic(std::string(idl::kOdometry.topic), TypeSupport(new speleo::OdometryPubSubType()));
    publisher_ = participant_.get().create_publisher(PUBLISHER_QOS_DEFAULT);
    if (publisher_ == nullptr) throw std::runtime_error("odometry: could not create the publisher");
    writer_ = publisher_->create_datawriter(
        &topic, qos::writer_qos(*publisher_, idl::kOdometry.writer_profile), &listener_);
    if (writer_ == nullptr) throw std::runtime_error("odometry: could not create the data writer");
  }
  ~OdometryWriter() {
    publisher_->delete_contained_entities();
    participant_.get().delete_publisher(publisher_);
  }
  OdometryWriter(const OdometryWriter&) = delete;
  OdometryWriter& operator=(const OdometryWriter&) = delete;

  [[nodiscard]] bool write(speleo::Odometry& msg) { return writer_->write(&msg); }
  [[nodiscard]] const qos::CountingWriterListener& listener() const { return listener_; }

 private:
  qos::Participant& participant_;
  qos::CountingWriterListener listener_;
  Publisher* publisher_ = nullptr;
  DataWriter* writer_ = nullptr;
};

/// Counts received odometry samples on top of the status counters.
class OdometryListener : public qos::CountingReaderListener {
 public:
  void on_data_available(DataReader* reader) override {
    speleo::Odometry msg;
    SampleInfo info;
    while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) received_.fetch_add(1);
    }
  }
  [[nodiscard]] std::uint64_t received() const { return received_.load(); }

 private:
  std::atomic<std::uint64_t> received_{0};
};

/// Subscriber -> reader on speleo/odometry (profile speleo_odometry_reader), deleted in the destructor.
class OdometryReader {
 public:
  explicit OdometryReader(qos::Participant& participant) : participant_(participant) {
    Topic& topic =
        participant_.topic(std::string(idl::kOdometry.topic), TypeSupport(new speleo::OdometryPubSubType()));
    subscriber_ = participant_.get().create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    if (subscriber_ == nullptr) throw std::runtime_error("odometry: could not create the subscriber");
    reader_ = subscriber_->create_datareader(
        &topic, qos::reader_qos(*subscriber_, idl::kOdometry.reader_profile), &listener_);
    if (reader_ == nullptr) throw std::runtime_error("odometry: could not create the data reader");
  }
  ~OdometryReader() {
    subscriber_->delete_contained_entities();
    participant_.get().delete_subscriber(subscriber_);
  }
  OdometryReader(const OdometryReader&) = delete;
  OdometryReader& operator=(const OdometryReader&) = delete;

  [[nodiscard]] const OdometryListener& listener() const { return listener_; }

 private:
  qos::Participant& participant_;
  OdometryListener listener_;
  Subscriber* subscriber_ = nullptr;
  DataReader* reader_ = nullptr;
};

}  // namespace

int publish_odometry(const PublishOdometryOptions& o) {
  qos::Participant participant(participant_options(o.common, "probe-odometry-pub"));
  OdometryWriter writer(participant);
  nlohmann::json report = {{"role", "publish-odometry"}, {"transport", o.common.transport}};
  if (o.wait_readers > 0 &&
      !writer.listener().wait_for(
          [&](const qos::WriterEvents& e) { return e.matched_readers >= o.wait_readers; },
          seconds(o.wait_s))) {
    report["error"] = "no reader matched in time";
    std::cout << report.dump() << std::endl;
    return 1;
  }
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / o.rate_hz));
  const auto start = std::chrono::steady_clock::now();
  const auto active_end = start + seconds(o.active_s);
  std::uint64_t written = 0;
  std::uint64_t failures = 0;
  speleo::Odometry msg;
  msg.robot_id(o.common.robot_id);
  for (auto next = start; next < active_end; next += period) {
    std::this_thread::sleep_until(next);  // the 20 Hz schedule itself
    msg.sequence_number(written);
    msg.stamp_ns(now_ns());
    msg.pose({0.1f * static_cast<float>(written), 0.f, 0.f, 0.f, 0.f, 0.f});
    if (writer.write(msg)) {
      ++written;
    } else {
      ++failures;
    }
  }
  const std::uint64_t misses_active = writer.listener().events().offered_deadline_missed;
  std::this_thread::sleep_for(seconds(o.silent_s));  // the silence under test
  const std::uint64_t misses_total = writer.listener().events().offered_deadline_missed;
  report["written"] = written;
  report["write_failures"] = failures;
  report["offered_deadline_missed_active"] = misses_active;
  report["offered_deadline_missed_silent"] = misses_total - misses_active;
  std::cout << report.dump() << std::endl;
  return failures == 0 ? 0 : 1;
}

int watch_odometry(const WatchOdometryOptions& o) {
  qos::Participant participant(participant_options(o.common, "probe-odometry-watch"));
  OdometryReader reader(participant);
  const bool reached = reader.listener().wait_for(
      [&](const qos::ReaderEvents& e) { return e.requested_deadline_missed >= o.expect_misses; },
      seconds(o.timeout_s));
  const qos::ReaderEvents e = reader.listener().events();
  const nlohmann::json report = {{"role", "watch-odometry"},
                                 {"transport", o.common.transport},
                                 {"reached", reached},
                                 {"received", reader.listener().received()},
                                 {"requested_deadline_missed", e.requested_deadline_missed},
                                 {"matched_total", e.matched_total}};
  std::cout << report.dump() << std::endl;
  return reached ? 0 : 1;
}

}  // namespace speleo::probe
