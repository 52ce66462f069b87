/// @file mothership_service.cpp
/// @brief The DDS entities of speleo-mothership and its export / product loops (see mothership_service.hpp).

#include "speleo/mothership/mothership_service.hpp"

#include <atomic>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <iostream>
#include <set>
#include <sstream>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/idl/keyframe_message.hpp"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/mothership/baseline_receiver.hpp"
#include "speleo/mothership/map_codec.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/qos/topic_endpoints.hpp"

namespace speleo::mothership {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

[[nodiscard]] std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

[[nodiscard]] std::uint64_t seconds_ns(double s) {
  return static_cast<std::uint64_t>(s * 1e9);
}

[[nodiscard]] qos::ParticipantOptions participant_options(const MothershipOptions& o) {
  qos::ParticipantOptions p;
  p.domain_id = o.dds.domain_id;
  p.name = "speleo-mothership-" + std::to_string(o.mothership_id);
  p.transport.kind = qos::parse_transport_kind(o.dds.transport);
  const io::yaml::DdsNetworkFields& net = o.dds.network;
  if (net.interfaces) p.transport.interface_whitelist = *net.interfaces;
  if (net.initial_peers) p.transport.initial_peers = *net.initial_peers;
  if (net.initial_peers_range) p.transport.max_initial_peers_range = *net.initial_peers_range;
  if (net.lease_duration_s) p.lease_duration_s = *net.lease_duration_s;
  if (net.discovery_server)
    p.discovery_server = qos::parse_discovery_server(*net.discovery_server, net.discovery_server_id);
  p.security = {o.dds.security.enabled, o.dds.security.folder, o.dds.security.identity};
  return p;
}

/// A listener-driven reader on @p info's topic owning its Subscriber; @p Listener decides what a sample does.
template <typename PubSubType>
class OwnedReader {
 public:
  OwnedReader(qos::Participant& participant, const idl::TopicInfo& info, DataReaderListener* listener)
      : participant_(participant) {
    Topic& topic = participant_.topic(std::string(info.topic), TypeSupport(new PubSubType()));
    subscriber_ = participant_.get().create_subscriber(participant_.subscriber_qos(info.topic));
    if (subscriber_ == nullptr) throw std::runtime_error(std::string(info.topic) + ": no subscriber");
    reader_ =
        subscriber_->create_datareader(&topic, qos::reader_qos(*subscriber_, info.reader_profile), listener);
    if (reader_ == nullptr) {
      participant_.get().delete_subscriber(subscriber_);
      throw std::runtime_error(std::string(info.topic) + ": could not create the data reader");
    }
  }
  ~OwnedReader() {
    subscriber_->delete_contained_entities();
    participant_.get().delete_subscriber(subscriber_);
  }
  OwnedReader(const OwnedReader&) = delete;
  OwnedReader& operator=(const OwnedReader&) = delete;
  [[nodiscard]] DataReader& reader() { return *reader_; }

 private:
  qos::Participant& participant_;
  Subscriber* subscriber_ = nullptr;
  DataReader* reader_ = nullptr;
};

}  // namespace

struct MothershipService::Product {
  std::vector<speleo::MapProduct> chunks;
};

class MothershipService::Dds {
 public:
  Dds(MothershipService& owner, const MothershipOptions& o)
      : participant_(participant_options(o)),
        keyframe_listener_(owner),
        odometry_listener_(owner, participant_),
        status_listener_(owner, participant_) {
    limits_.max_components = o.keyframes.max_components;
    limits_.weight_tolerance = o.keyframes.weight_tolerance;
    keyframes_ = std::make_unique<OwnedReader<speleo::KeyframePubSubType>>(participant_, idl::kKeyframes,
                                                                           &keyframe_listener_);
    status_ = std::make_unique<OwnedReader<speleo::RobotStatusPubSubType>>(participant_, idl::kRobotStatus,
                                                                           &status_listener_);
    odometry_ = std::make_unique<OwnedReader<speleo::OdometryPubSubType>>(participant_, idl::kOdometry,
                                                                          &odometry_listener_);
    if (o.products.enabled) {
      products_ = std::make_unique<qos::TopicWriter<speleo::MapProduct, speleo::MapProductPubSubType>>(
          participant_, idl::kMapProducts);
    }
    if (o.method != baselines::MapMethod::kGmm) {
      baseline_ = std::make_unique<BaselineReceiver>(
          participant_, o.method, o.baseline_resolution,
          [&owner](bool om, std::uint32_t robot, std::uint64_t seq, std::vector<std::uint8_t> payload) {
            owner.queue_baseline_product(om, robot, seq, std::move(payload));
          });
    }
  }
  ~Dds() {
    baseline_.reset();
    products_.reset();
    odometry_.reset();
    status_.reset();
    keyframes_.reset();
  }

  /// A new keyframe reader (a new GUID): every robot's writer matches it afresh and serves its whole
  /// transient-local history (qos/stall_detector.hpp says why). Called by the fusion thread only, the
  /// reader's only user.
  void recreate_keyframe_reader() {
    keyframes_.reset();
    keyframes_ = std::make_unique<OwnedReader<speleo::KeyframePubSubType>>(participant_, idl::kKeyframes,
                                                                           &keyframe_listener_);
  }

  [[nodiscard]] bool write(const speleo::MapProduct& p) { return products_ && products_->write(p); }
  /// method og / om: the baseline change sets' receiver; null for gmm.
  [[nodiscard]] const BaselineReceiver* baseline() const { return baseline_.get(); }
  /// Takes up to @p max keyframe samples from the reader (all there are, usually), each checked by
  /// idl::from_message.
  [[nodiscard]] std::vector<IncomingKeyframe> take_keyframes(std::size_t max) {
    std::vector<IncomingKeyframe> out;
    speleo::Keyframe msg;
    SampleInfo info;
    while (out.size() < max &&
           keyframes_->reader().take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (!participant_.accepts(idl::kKeyframes.topic, info, msg.robot_id())) {
        ++keyframes_refused_unbound_;  // its writer does not speak for that robot id: never fused
        continue;
      }
      IncomingKeyframe kf;
      kf.robot_id = msg.robot_id();
      kf.sequence_number = msg.sequence_number();
      kf.stamp_ns = msg.stamp_ns();
      kf.bytes = speleo::Keyframe::getCdrSerializedSize(msg) + 4;
      idl::KeyframeCheck check = idl::from_message(msg, limits_);
      if (check) {
        kf.keyframe = std::move(check.value->keyframe);
      } else {
        kf.rejection = std::string(idl::to_string(check.reason));
      }
      out.push_back(std::move(kf));
    }
    return out;
  }
  [[nodiscard]] std::map<std::uint32_t, std::uint64_t> deadline_misses() const {
    return odometry_listener_.misses();
  }
  [[nodiscard]] nlohmann::json events() const {
    const qos::ReaderEvents k = keyframe_listener_.events();
    const qos::ReaderEvents od = odometry_listener_.events();
    nlohmann::json j = {{"keyframe_writers_matched", k.matched_writers},
                        {"keyframe_samples_lost", k.samples_lost},
                        {"keyframe_samples_rejected", k.samples_rejected},
                        {"keyframe_writers_matched_total", k.matched_total},
                        {"keyframe_writers_unmatched_total", k.unmatched_total},
                        {"keyframe_writers_alive", k.alive_writers},
                        {"keyframe_liveliness_lost_total", k.liveliness_lost_total},
                        {"odometry_writers_matched", od.matched_writers},
                        {"status_writers_matched", status_listener_.events().matched_writers},
                        {"odometry_deadline_misses", od.requested_deadline_missed},
                        {"keyframe_samples_refused_unbound", keyframes_refused_unbound_.load()},
                        {"samples_refused_unbound", participant_.refused_unbound()},
                        {"robot_partitions_bound", participant_.binds_robot_partitions()}};
    if (products_) j["product_readers_matched"] = products_->listener().events().matched_readers;
    return j;
  }

 private:
  /// Only wakes the fusion thread: samples are taken there (take_keyframes), so the DDS receive thread never
  /// waits for the journal's disk.
  class KeyframeListener : public qos::CountingReaderListener {
   public:
    explicit KeyframeListener(MothershipService& owner) : owner_(owner) {}
    void on_data_available(DataReader* /*reader*/) override { owner_.keyframes_available(); }

   private:
    MothershipService& owner_;
  };

  class OdometryListener : public qos::CountingReaderListener {
   public:
    OdometryListener(MothershipService& owner, const qos::Participant& participant)
        : owner_(owner), participant_(participant) {}
    void on_data_available(DataReader* reader) override {
      speleo::Odometry msg;
      SampleInfo info;
      while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || !participant_.accepts(idl::kOdometry.topic, info, msg.robot_id())) continue;
        {
          const std::lock_guard lock(mutex_);
          robot_of_[info.instance_handle] = msg.robot_id();
        }
        const auto& p = msg.pose();
        const Eigen::Vector3f t(p[0], p[1], p[2]);
        if (t.allFinite()) owner_.on_odometry(msg.robot_id(), msg.stamp_ns(), t);
      }
    }
    void on_requested_deadline_missed(DataReader* reader,
                                      const RequestedDeadlineMissedStatus& status) override {
      qos::CountingReaderListener::on_requested_deadline_missed(reader, status);
      const std::lock_guard lock(mutex_);
      const auto it = robot_of_.find(status.last_instance_handle);
      if (it != robot_of_.end()) ++misses_[it->second];
    }
    [[nodiscard]] std::map<std::uint32_t, std::uint64_t> misses() const {
      const std::lock_guard lock(mutex_);
      return misses_;
    }

   private:
    MothershipService& owner_;
    const qos::Participant& participant_;
    mutable std::mutex mutex_;
    std::map<InstanceHandle_t, std::uint32_t> robot_of_;
    std::map<std::uint32_t, std::uint64_t> misses_;
  };

  /// Robots' statuses: how many keyframes each says it published (the stall watch's other half).
  class StatusListener : public qos::CountingReaderListener {
   public:
    StatusListener(MothershipService& owner, const qos::Participant& participant)
        : owner_(owner), participant_(participant) {}
    void on_data_available(DataReader* reader) override {
      speleo::RobotStatus msg;
      SampleInfo info;
      while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data && participant_.accepts(idl::kRobotStatus.topic, info, msg.robot_id()))
          owner_.on_robot_status(msg.robot_id(), msg.keyframes_published());
      }
    }

   private:
    MothershipService& owner_;
    const qos::Participant& participant_;
  };

  qos::Participant participant_;
  idl::KeyframeLimits limits_;
  std::atomic<std::uint64_t> keyframes_refused_unbound_{0};
  KeyframeListener keyframe_listener_;  // listeners outlive their readers (declared before them)
  OdometryListener odometry_listener_;
  StatusListener status_listener_;
  std::unique_ptr<OwnedReader<speleo::KeyframePubSubType>> keyframes_;
  std::unique_ptr<OwnedReader<speleo::RobotStatusPubSubType>> status_;
  std::unique_ptr<OwnedReader<speleo::OdometryPubSubType>> odometry_;
  std::unique_ptr<qos::TopicWriter<speleo::MapProduct, speleo::MapProductPubSubType>> products_;
  std::unique_ptr<BaselineReceiver> baseline_;
};

MothershipService::MothershipService(const MothershipOptions& options)
    : options_(options),
      core_(options,
            (std::filesystem::create_directories(options.output_dir), options.output_dir / "journal.sgj")),
      exporter_(options) {
  if (options_.method == baselines::MapMethod::kGmm && options_.dds.stall_timeout_s > 0.0) {
    qos::StallOptions so;
    so.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(options_.dds.stall_timeout_s * 1000.0));
    stall_.emplace(so, "robot");
  }
  const ReplayReport r = core_.replay_report();
  std::cerr << "speleo-mothership: journal " << (options_.output_dir / "journal.sgj").string()
            << ": replayed " << r.records << " keyframes";
  if (!r.tail_problem.empty())
    std::cerr << "; dropped a bad tail of " << r.dropped_bytes << " bytes (" << r.tail_problem << ")";
  std::cerr << std::endl;
  if (!export_now()) throw std::runtime_error("the first export failed");
  dds_ = std::make_unique<Dds>(*this, options_);
  product_thread_ = std::thread([this] { product_loop(); });
  fusion_thread_ = std::thread([this] { fusion_loop(); });
}

MothershipService::~MothershipService() {
  {
    const std::lock_guard lock(fusion_mutex_);
    fusion_stop_ = true;
  }
  fusion_wake_.notify_all();
  if (fusion_thread_.joinable()) fusion_thread_.join();  // after its batch in flight is committed
  {
    const std::lock_guard lock(product_mutex_);
    product_stop_ = true;
  }
  product_wake_.notify_all();
  if (product_thread_.joinable()) product_thread_.join();  // it writes what is queued, then returns
  dds_.reset();
}

void MothershipService::keyframes_available() {
  {
    const std::lock_guard lock(fusion_mutex_);
    keyframes_pending_ = true;
  }
  fusion_wake_.notify_one();
}

void MothershipService::fusion_loop() {
  constexpr std::size_t kMaxBatch = 1024;  // bounds one commit's latency; the rest is taken right after
  for (;;) {
    {
      std::unique_lock lock(fusion_mutex_);
      fusion_wake_.wait_for(lock, std::chrono::seconds(1),
                            [&] { return fusion_stop_ || keyframes_pending_; });
      if (fusion_stop_) return;
      keyframes_pending_ = false;  // a sample arriving from now on sets it again
    }
    watch_for_stalls();
    for (;;) {
      const std::vector<IncomingKeyframe> batch = dds_->take_keyframes(kMaxBatch);
      if (batch.empty()) break;
      on_keyframes(batch);
      if (batch.size() < kMaxBatch) break;
    }
  }
}

void MothershipService::on_robot_status(std::uint32_t robot_id, std::uint64_t keyframes_published) {
  if (stall_) stall_->on_status(robot_id, keyframes_published, std::chrono::steady_clock::now());
}

void MothershipService::watch_for_stalls() {
  if (!stall_) return;
  // Backs off when recreations follow each other (qos/stall_watch.hpp): each one makes every robot serve
  // its whole history again over its link budget.
  const std::optional<std::string> why = stall_->take_stalled(std::chrono::steady_clock::now());
  if (!why) return;
  std::cerr << "speleo-mothership: no keyframe for " << options_.dds.stall_timeout_s << " s from " << *why
            << ": recreating the keyframe reader" << std::endl;
  dds_->recreate_keyframe_reader();
  const std::lock_guard lock(mutex_);
  ++counters_.keyframe_reader_recreations;
}

void MothershipService::on_keyframes(const std::vector<IncomingKeyframe>& batch) {
  std::vector<OfferResult> results = core_.offer_batch(batch);  // one journal write + fdatasync
  if (stall_) {
    std::set<std::uint32_t> robots;
    for (const IncomingKeyframe& kf : batch) robots.insert(kf.robot_id);
    const auto now = std::chrono::steady_clock::now();
    for (const std::uint32_t id : robots) stall_->on_samples(id, core_.held_keyframes(id), now);
  }
  {
    const std::lock_guard lock(mutex_);
    ++counters_.batches;
    counters_.largest_batch = std::max<std::uint64_t>(counters_.largest_batch, batch.size());
    for (const OfferResult& r : results) {
      ++counters_.samples;
      switch (r.outcome) {
        case Outcome::kFused:
          ++counters_.fused;
          break;
        case Outcome::kDuplicate:
          ++counters_.duplicates;
          break;
        case Outcome::kRejected:
          ++counters_.rejected;
          break;
        case Outcome::kJournalFailed:
          ++counters_.journal_failures;
          break;
      }
    }
  }
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const IncomingKeyframe& kf = batch[i];
    const OfferResult& r = results[i];
    if (r.outcome == Outcome::kRejected)
      std::cerr << "speleo-mothership: rejected keyframe " << kf.sequence_number << " of robot "
                << kf.robot_id << ": " << r.reason << std::endl;
    if (r.outcome == Outcome::kJournalFailed)
      std::cerr << "speleo-mothership: keyframe " << kf.sequence_number << " of robot " << kf.robot_id
                << " not fused, journal failed: " << r.reason << std::endl;
    if (r.outcome == Outcome::kFused && options_.products.enabled)
      queue_keyframe_product(kf, *r.mission_keyframe);
  }
}

void MothershipService::on_odometry(std::uint32_t robot_id, std::uint64_t stamp_ns,
                                    const Eigen::Vector3f& p) {
  const KnownRobot* robot = options_.robot(robot_id);
  if (robot == nullptr) return;
  const Eigen::Vector3f mission = robot->start_transform.apply(p.cast<double>()).cast<float>();
  const std::lock_guard lock(mutex_);
  ++counters_.odometry_samples;
  std::vector<TrajectoryPoint>& t = trajectories_[robot_id];
  if (!t.empty() && stamp_ns < t.back().stamp_ns + seconds_ns(options_.exports.trajectory_period_s)) return;
  t.push_back({stamp_ns, mission});
}

void MothershipService::queue_keyframe_product(const IncomingKeyframe& kf, const gmm::KeyframeGmm& mission) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = gmm::encode_compact(mission);
  } catch (const std::exception& e) {
    std::cerr << "speleo-mothership: keyframe product not made: " << e.what() << std::endl;
    return;
  }
  auto product = std::make_unique<Product>();
  speleo::MapProduct p;
  p.source_id(options_.mothership_id);
  p.data_class(speleo::DATA_KEYFRAME);
  p.robot_id(kf.robot_id);
  p.robot_sequence(kf.sequence_number);
  p.stamp_ns(now_ns());
  p.priority(options_.products.keyframe_priority);
  p.deadline_ns(p.stamp_ns() + seconds_ns(options_.products.keyframe_deadline_s));
  p.chunk_index(0);
  p.chunk_count(1);
  p.total_bytes(bytes.size());
  p.payload(std::move(bytes));
  product->chunks.push_back(std::move(p));
  {
    const std::lock_guard lock(product_mutex_);
    for (auto& c : product->chunks) c.product_id(next_product_id_);
    ++next_product_id_;
    products_.push_back(std::move(product));
  }
  product_wake_.notify_one();
}

void MothershipService::queue_summary_product(const CoreSnapshot& snapshot) {
  const gmm::KeyframeGmm mixture = snapshot.map.mixture();
  if (mixture.mixture.empty()) return;
  const std::vector<std::uint8_t> bytes = encode_map_sgmm(mixture.mixture);
  const std::size_t chunk = speleo::MAX_PRODUCT_CHUNK_BYTES;
  const std::size_t count = (bytes.size() + chunk - 1) / chunk;
  auto product = std::make_unique<Product>();
  const std::uint64_t stamp = now_ns();
  for (std::size_t i = 0; i < count; ++i) {
    speleo::MapProduct p;
    p.source_id(options_.mothership_id);
    p.data_class(speleo::DATA_MAP_SUMMARY);
    p.robot_id(0);
    p.robot_sequence(snapshot.map.keyframes.size());
    p.stamp_ns(stamp);
    p.priority(options_.products.summary_priority);
    p.deadline_ns(stamp + seconds_ns(options_.products.summary_deadline_s));
    p.chunk_index(static_cast<std::uint32_t>(i));
    p.chunk_count(static_cast<std::uint32_t>(count));
    p.total_bytes(bytes.size());
    const std::size_t begin = i * chunk;
    const std::size_t end = std::min(bytes.size(), begin + chunk);
    p.payload(std::vector<std::uint8_t>(bytes.begin() + static_cast<std::ptrdiff_t>(begin),
                                        bytes.begin() + static_cast<std::ptrdiff_t>(end)));
    product->chunks.push_back(std::move(p));
  }
  {
    const std::lock_guard lock(product_mutex_);
    for (auto& c : product->chunks) c.product_id(next_product_id_);
    ++next_product_id_;
    products_.push_back(std::move(product));
  }
  product_wake_.notify_one();
}

void MothershipService::queue_baseline_product(bool octomap, std::uint32_t robot_id, std::uint64_t sequence,
                                               std::vector<std::uint8_t> payload) {
  if (!options_.products.enabled || payload.empty()) return;
  const std::size_t chunk = speleo::MAX_PRODUCT_CHUNK_BYTES;
  const std::size_t count = (payload.size() + chunk - 1) / chunk;
  auto product = std::make_unique<Product>();
  const std::uint64_t stamp = now_ns();
  for (std::size_t i = 0; i < count; ++i) {
    speleo::MapProduct p;
    p.source_id(options_.mothership_id);
    p.data_class(octomap ? speleo::DATA_OCTOMAP_CHANGES : speleo::DATA_OG_CHANGES);
    p.robot_id(robot_id);
    p.robot_sequence(sequence);
    p.stamp_ns(stamp);
    p.priority(options_.products.keyframe_priority);
    p.deadline_ns(stamp + seconds_ns(options_.products.keyframe_deadline_s));
    p.chunk_index(static_cast<std::uint32_t>(i));
    p.chunk_count(static_cast<std::uint32_t>(count));
    p.total_bytes(payload.size());
    const std::size_t begin = i * chunk, end = std::min(payload.size(), begin + chunk);
    p.payload(std::vector<std::uint8_t>(payload.begin() + static_cast<std::ptrdiff_t>(begin),
                                        payload.begin() + static_cast<std::ptrdiff_t>(end)));
    product->chunks.push_back(std::move(p));
  }
  {
    const std::lock_guard lock(product_mutex_);
    for (auto& c : product->chunks) c.product_id(next_product_id_);
    ++next_product_id_;
    products_.push_back(std::move(product));
  }
  product_wake_.notify_one();
}

void MothershipService::product_loop() {
  for (;;) {
    std::unique_ptr<Product> product;
    {
      std::unique_lock lock(product_mutex_);
      product_wake_.wait(lock, [&] { return product_stop_ || !products_.empty(); });
      if (products_.empty()) return;  // stopping, nothing left
      product = std::move(products_.front());
      products_.pop_front();
    }
    bool ok = true;
    std::uint64_t written = 0;
    for (const speleo::MapProduct& c : product->chunks) {
      if (dds_ == nullptr || !dds_->write(c)) {
        ok = false;
        break;
      }
      ++written;
    }
    const std::lock_guard lock(mutex_);
    counters_.product_chunks_written += written;
    if (ok) {
      ++counters_.products_written;
    } else {
      ++counters_.product_write_failures;
    }
  }
}

ServiceState MothershipService::service_state() const {
  ServiceState s;
  const ServiceCounters c = counters();
  {
    const std::lock_guard lock(mutex_);
    s.trajectories = trajectories_;
  }
  if (dds_) s.deadline_misses = dds_->deadline_misses();
  s.extra["service"] = {
      {"samples", c.samples},
      {"fused", c.fused},
      {"duplicates", c.duplicates},
      {"rejected", c.rejected},
      {"journal_failures", c.journal_failures},
      {"batches", c.batches},
      {"largest_batch", c.largest_batch},
      {"odometry_samples", c.odometry_samples},
      {"products_written", c.products_written},
      {"product_chunks_written", c.product_chunks_written},
      {"product_write_failures", c.product_write_failures},
      {"exports", c.exports},
      {"export_failures", c.export_failures},
      {"keyframe_reader_recreations", c.keyframe_reader_recreations},
      {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count()}};
  if (dds_) s.extra["dds"] = dds_->events();
  if (dds_ && dds_->baseline()) s.extra["baseline"] = dds_->baseline()->summary_json();
  return s;
}

bool MothershipService::export_now() {
  const CoreSnapshot snap = core_.snapshot();
  const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  try {
    exporter_.write_all(snap, service_state(), t_s, now_ns());
    if (dds_ && dds_->baseline()) dds_->baseline()->export_to(options_.output_dir);
  } catch (const std::exception& e) {
    std::cerr << "speleo-mothership: export failed: " << e.what() << std::endl;
    const std::lock_guard lock(mutex_);
    ++counters_.export_failures;
    return false;
  }
  const std::lock_guard lock(mutex_);
  ++counters_.exports;
  return true;
}

int MothershipService::run() {
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.exports.period_s));
  const bool summaries = options_.products.enabled && options_.products.summary_period_s > 0.0;
  const auto summary_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(summaries ? options_.products.summary_period_s : 1.0));
  auto next_export = Clock::now() + period;
  auto next_summary = Clock::now() + summary_period;
  for (;;) {
    bool requested = false;
    {
      std::unique_lock lock(mutex_);
      const auto until = summaries ? std::min(next_export, next_summary) : next_export;
      wake_.wait_until(lock, until, [&] { return stop_ || export_requested_; });
      if (stop_) break;
      requested = export_requested_;
      export_requested_ = false;
    }
    const auto now = Clock::now();
    if (requested || now >= next_export) {
      (void)export_now();
      next_export = now + period;
    }
    if (summaries && now >= next_summary) {
      queue_summary_product(core_.snapshot());
      next_summary = now + summary_period;
    }
  }
  return export_now() ? 0 : 1;
}

void MothershipService::request_stop() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
}

void MothershipService::request_export() {
  {
    const std::lock_guard lock(mutex_);
    export_requested_ = true;
  }
  wake_.notify_all();
}

ServiceCounters MothershipService::counters() const {
  const std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace speleo::mothership
