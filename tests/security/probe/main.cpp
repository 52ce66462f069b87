/// @file main.cpp
/// @brief speleo-security-probe: a keyframe writer or reader for the DDS Security tests, each run as its own
/// process, secured (a mission PKI folder and an identity) or not. Prints one JSON object on stdout.
///
///   publish --domain D --robot-id N [--partition P] [--security-folder F --identity I] [--count C]
///           [--hold-s S]
///       writes C keyframes carrying robot_id N on speleo/keyframes in partition P, then stays up for S
///       seconds (transient-local: late readers still get them). Exit 3: participant refused; 4: writer
///       refused (access control); 0 otherwise.
///   receive --domain D --robots 1,2 [--security-folder F --identity I] [--expect N] [--timeout-s S]
///       one reader per robot j in partition robot_j only, accepting a sample only when its robot_id is j
///       (the binding of robot ids to identities, see speleo/qos/security_options.hpp). Stops once N
///       samples were accepted or after S seconds; reports what each reader accepted and refused.

#include <atomic>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <nlohmann/json.hpp>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/qos/profiles.hpp"

namespace {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

struct Common {
  std::uint32_t domain = 130;
  std::string folder;
  std::string identity;
};

std::unique_ptr<speleo::qos::Participant> make_participant(const Common& c, const std::string& name) {
  speleo::qos::ParticipantOptions o;
  o.domain_id = c.domain;
  o.name = name;
  o.security.enabled = !c.folder.empty();
  o.security.folder = c.folder;
  o.security.identity = c.identity;
  return std::make_unique<speleo::qos::Participant>(o);
}

speleo::Keyframe make_message(std::uint32_t robot_id, std::uint64_t seq) {
  std::vector<speleo::gmm::Gaussian> comps(3);
  for (std::size_t i = 0; i < comps.size(); ++i) {
    comps[i].weight = 1.0f / 3.0f;
    comps[i].mean = Eigen::Vector3f(static_cast<float>(seq), static_cast<float>(i), 1.0f);
    comps[i].cov = Eigen::Matrix3f::Identity() * 0.01f;
  }
  speleo::gmm::KeyframeGmm kf{speleo::gmm::GaussianMixture(comps, 300), {}};
  return speleo::idl::to_message(kf, {robot_id, seq, 0});
}

int publish(const Common& c, std::uint32_t robot_id, const std::string& partition, int count, double hold_s) {
  nlohmann::json report = {{"role", "publish"}, {"robot_id", robot_id}, {"partition", partition}};
  std::unique_ptr<speleo::qos::Participant> p;
  try {
    p = make_participant(c, "security-probe-pub");
  } catch (const std::exception& e) {
    report["error"] = std::string("participant refused: ") + e.what();
    std::cout << report.dump() << std::endl;
    return 3;
  }
  const auto& info = speleo::idl::kKeyframes;
  Topic& topic = p->topic(std::string(info.topic), TypeSupport(new speleo::KeyframePubSubType()));
  PublisherQos pq = PUBLISHER_QOS_DEFAULT;
  if (!partition.empty()) pq.partition().push_back(partition.c_str());
  Publisher* pub = p->get().create_publisher(pq);
  DataWriter* writer =
      pub == nullptr ? nullptr
                     : pub->create_datawriter(&topic, speleo::qos::writer_qos(*pub, info.writer_profile));
  if (writer == nullptr) {
    report["error"] = "writer refused";
    std::cout << report.dump() << std::endl;
    return 4;
  }
  int written = 0;
  for (int i = 0; i < count; ++i) {
    speleo::Keyframe msg = make_message(robot_id, static_cast<std::uint64_t>(i));
    if (writer->write(&msg)) ++written;
  }
  const auto until = Clock::now() + std::chrono::duration<double>(hold_s);
  int matched = 0;
  while (Clock::now() < until) {  // stay up for late readers; report the most readers ever matched
    PublicationMatchedStatus st;
    if (writer->get_publication_matched_status(st) == ReturnCode_t::RETCODE_OK)
      matched = std::max(matched, st.total_count);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  report["written"] = written;
  report["matched_readers"] = matched;
  std::cout << report.dump() << std::endl;
  return 0;
}

/// Takes robot @p expected_id's samples from its partition; counts the ones whose robot_id is someone else's.
class BoundReader : public DataReaderListener {
 public:
  explicit BoundReader(std::uint32_t expected_id) : expected_id_(expected_id) {}
  void on_data_available(DataReader* reader) override {
    speleo::Keyframe msg;
    SampleInfo info;
    while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (msg.robot_id() != expected_id_ || !speleo::idl::from_message(msg).ok()) {
        ++refused_;
      } else {
        ++accepted_;
      }
    }
  }
  void on_subscription_matched(DataReader*, const SubscriptionMatchedStatus& s) override {
    matched_ = std::max(matched_.load(), s.total_count);
  }
  std::uint32_t expected_id_;
  std::atomic<int> accepted_{0};
  std::atomic<int> refused_{0};
  std::atomic<int> matched_{0};
};

int receive(const Common& c, const std::vector<std::uint32_t>& robots, int expect, double timeout_s) {
  nlohmann::json report = {{"role", "receive"}};
  std::unique_ptr<speleo::qos::Participant> p;
  try {
    p = make_participant(c, "security-probe-sub");
  } catch (const std::exception& e) {
    report["error"] = std::string("participant refused: ") + e.what();
    std::cout << report.dump() << std::endl;
    return 3;
  }
  const auto& info = speleo::idl::kKeyframes;
  Topic& topic = p->topic(std::string(info.topic), TypeSupport(new speleo::KeyframePubSubType()));
  std::vector<std::unique_ptr<BoundReader>> listeners;
  std::vector<std::string> partitions;
  for (std::uint32_t id : robots) {
    partitions.push_back(speleo::qos::robot_partition(id));
    SubscriberQos sq = SUBSCRIBER_QOS_DEFAULT;
    sq.partition().push_back(partitions.back().c_str());
    Subscriber* sub = p->get().create_subscriber(sq);
    listeners.push_back(std::make_unique<BoundReader>(id));
    if (sub == nullptr ||
        sub->create_datareader(
            &topic, speleo::qos::reader_qos(*sub, info.reader_profile), listeners.back().get(),
            StatusMask::data_available() << StatusMask::subscription_matched()) == nullptr) {
      report["error"] = "reader refused";
      std::cout << report.dump() << std::endl;
      return 4;
    }
  }
  const auto total = [&] {
    int n = 0;
    for (const auto& l : listeners) n += l->accepted_;
    return n;
  };
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Clock::now() < until && (expect <= 0 || total() < expect))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  int refused = 0;
  for (const auto& l : listeners) {
    report["accepted"][std::to_string(l->expected_id_)] = l->accepted_.load();
    report["matched_writers"][std::to_string(l->expected_id_)] = l->matched_.load();
    refused += l->refused_;
  }
  report["accepted_total"] = total();
  report["refused_id_mismatch"] = refused;
  std::cout << report.dump() << std::endl;
  p->get().delete_contained_entities();  // the readers go before their listeners
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"speleo-security-probe: keyframe writer/reader for the DDS Security tests (prints JSON)"};
  app.require_subcommand(1);
  Common c;
  const auto common = [&c](CLI::App* s) {
    s->add_option("--domain", c.domain)->check(CLI::Range(0, 232));
    s->add_option("--security-folder", c.folder, "mission PKI folder (empty: no security)");
    s->add_option("--identity", c.identity, "identity in the folder (robot_1, mothership, ...)");
  };
  std::uint32_t robot_id = 1;
  std::string partition;
  int count = 5;
  double hold_s = 10.0;
  CLI::App* pub = app.add_subcommand("publish", "write keyframes");
  common(pub);
  pub->add_option("--robot-id", robot_id);
  pub->add_option("--partition", partition);
  pub->add_option("--count", count);
  pub->add_option("--hold-s", hold_s);
  std::vector<std::uint32_t> robots{1};
  int expect = 0;
  double timeout_s = 10.0;
  CLI::App* rec = app.add_subcommand("receive", "read keyframes, one bound reader per robot");
  common(rec);
  rec->add_option("--robots", robots)->delimiter(',');
  rec->add_option("--expect", expect);
  rec->add_option("--timeout-s", timeout_s);
  CLI11_PARSE(app, argc, argv);
  try {
    if (pub->parsed()) return publish(c, robot_id, partition, count, hold_s);
    return receive(c, robots, expect, timeout_s);
  } catch (const std::exception& e) {
    std::cerr << "speleo-security-probe: " << e.what() << "\n";
    return 2;
  }
}
