#pragma once
/// @file topic_endpoints.hpp
/// @brief A typed writer and a typed reader on one Speleo topic (profiles from idl::TopicInfo), owning
/// their Publisher / Subscriber and counting what DDS reports. Used for odometry and robot status.

#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include "speleo/idl/topics.hpp"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::qos {

/// @brief Publisher -> DataWriter for messages of type @p Msg (TypeSupport @p PubSubType) on @p info's
/// topic with its writer profile, in the partition Participant::publisher_qos gives the topic. Throws when an
/// entity is refused; deletes them in the destructor.
template <typename Msg, typename PubSubType>
class TopicWriter {
 public:
  TopicWriter(Participant& participant, const idl::TopicInfo& info) : participant_(participant) {
    auto& dp = participant_.get();
    eprosima::fastdds::dds::Topic& topic =
        participant_.topic(std::string(info.topic), eprosima::fastdds::dds::TypeSupport(new PubSubType()));
    publisher_ = dp.create_publisher(participant_.publisher_qos(info.topic));
    if (publisher_ == nullptr)
      throw std::runtime_error(std::string(info.topic) + ": could not create the publisher");
    writer_ = publisher_->create_datawriter(&topic, writer_qos(*publisher_, info.writer_profile), &listener_);
    if (writer_ == nullptr) {
      dp.delete_publisher(publisher_);
      throw std::runtime_error(std::string(info.topic) + ": could not create the data writer");
    }
  }
  ~TopicWriter() {
    publisher_->delete_contained_entities();
    participant_.get().delete_publisher(publisher_);
  }
  TopicWriter(const TopicWriter&) = delete;
  TopicWriter& operator=(const TopicWriter&) = delete;

  /// Writes @p msg; false when DDS refuses.
  [[nodiscard]] bool write(const Msg& msg) { return writer_->write(const_cast<Msg*>(&msg)); }
  [[nodiscard]] const CountingWriterListener& listener() const { return listener_; }

 private:
  Participant& participant_;
  CountingWriterListener listener_;  // must outlive the writer
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// @brief Subscriber -> listener-driven DataReader for @p Msg on @p info's topic with its reader profile.
/// The handler runs on a DDS thread once per valid sample; on a robot topic with bound partitions only for
/// samples whose writer speaks for their robot_id (Participant::accepts).
template <typename Msg, typename PubSubType>
class TopicReader {
 public:
  using Handler = std::function<void(const Msg&)>;

  TopicReader(Participant& participant, const idl::TopicInfo& info, Handler handler)
      : participant_(participant), listener_(participant, info.topic, std::move(handler)) {
    auto& dp = participant_.get();
    eprosima::fastdds::dds::Topic& topic =
        participant_.topic(std::string(info.topic), eprosima::fastdds::dds::TypeSupport(new PubSubType()));
    subscriber_ = dp.create_subscriber(participant_.subscriber_qos(info.topic));
    if (subscriber_ == nullptr)
      throw std::runtime_error(std::string(info.topic) + ": could not create the subscriber");
    reader_ =
        subscriber_->create_datareader(&topic, reader_qos(*subscriber_, info.reader_profile), &listener_);
    if (reader_ == nullptr) {
      dp.delete_subscriber(subscriber_);
      throw std::runtime_error(std::string(info.topic) + ": could not create the data reader");
    }
  }
  ~TopicReader() {
    subscriber_->delete_contained_entities();
    participant_.get().delete_subscriber(subscriber_);
  }
  TopicReader(const TopicReader&) = delete;
  TopicReader& operator=(const TopicReader&) = delete;

  [[nodiscard]] ReaderEvents events() const { return listener_.events(); }

 private:
  class Listener : public CountingReaderListener {
   public:
    Listener(const Participant& participant, std::string_view topic, Handler handler)
        : participant_(participant), topic_(topic), handler_(std::move(handler)) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      Msg msg;
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&msg, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || !handler_) continue;
        if constexpr (requires { msg.robot_id(); }) {
          if (!participant_.accepts(topic_, info, msg.robot_id())) continue;  // not its writer's robot
        }
        handler_(msg);
      }
    }

   private:
    const Participant& participant_;
    std::string topic_;
    Handler handler_;
  };

  Participant& participant_;
  Listener listener_;  // must outlive the reader
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace speleo::qos
