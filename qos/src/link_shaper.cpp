/// @file link_shaper.cpp
/// @brief LinkShaper: the shaped writer's datagrams, queued by a ChainingTransport, sent on a LinkPacer.

#include "speleo/qos/link_shaper.hpp"

#include <algorithm>

#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>

namespace speleo::qos {
namespace {

using eprosima::fastdds::rtps::ChainingTransport;
using eprosima::fastdds::rtps::ChainingTransportDescriptor;
using eprosima::fastdds::rtps::Locator;
using eprosima::fastdds::rtps::LocatorsIterator;
using eprosima::fastdds::rtps::TransportDescriptorInterface;
using eprosima::fastdds::rtps::TransportInterface;
using eprosima::fastdds::rtps::TransportReceiverInterface;

/// A LocatorsIterator over a contiguous array (the queued copy of a send's destinations).
class ArrayLocatorsIterator : public LocatorsIterator {
 public:
  explicit ArrayLocatorsIterator(const Locator* at) : at_(at) {}
  LocatorsIterator& operator++() override {
    ++at_;
    return *this;
  }
  bool operator==(const LocatorsIterator& other) const override {
    return at_ == static_cast<const ArrayLocatorsIterator&>(other).at_;
  }
  bool operator!=(const LocatorsIterator& other) const override { return !(*this == other); }
  const Locator& operator*() const override { return *at_; }

 private:
  const Locator* at_;
};

struct ShapingDescriptor : public ChainingTransportDescriptor {
  ShapingDescriptor(std::shared_ptr<TransportDescriptorInterface> low, std::shared_ptr<LinkShaper> s)
      : ChainingTransportDescriptor(std::move(low)), shaper(std::move(s)) {}
  [[nodiscard]] TransportInterface* create_transport() const override;
  std::shared_ptr<LinkShaper> shaper;
};

class ShapingTransport : public ChainingTransport {
 public:
  explicit ShapingTransport(const ShapingDescriptor& d) : ChainingTransport(d), descriptor_(d) {}
  [[nodiscard]] TransportDescriptorInterface* get_configuration() override { return &descriptor_; }
  bool send(eprosima::fastrtps::rtps::SenderResource* low, const eprosima::fastrtps::rtps::octet* buffer,
            std::uint32_t size, LocatorsIterator* begin, LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout) override {
    if (descriptor_.shaper->offer(low, buffer, size, begin, end)) return true;
    return low->send(buffer, size, begin, end, timeout);
  }
  void receive(TransportReceiverInterface* next, const eprosima::fastrtps::rtps::octet* buffer,
               std::uint32_t size, const eprosima::fastrtps::rtps::Locator_t& local,
               const eprosima::fastrtps::rtps::Locator_t& remote) override {
    next->OnDataReceived(buffer, size, local, remote);
  }

 private:
  ShapingDescriptor descriptor_;
};

TransportInterface* ShapingDescriptor::create_transport() const {
  return new ShapingTransport(*this);
}

}  // namespace

bool carries_writer(const std::uint8_t* data, std::uint32_t size, const std::array<std::uint8_t, 4>& writer) {
  const WriterDatagram d = parse_writer_datagram(data, size, writer);
  return !d.malformed && d.carries_writer;
}

LinkShaper::LinkShaper(const LinkPacerOptions& pacer) : pacer_(pacer) {
  thread_ = std::thread([this] { run(); });
}

LinkShaper::~LinkShaper() {
  stop();
  thread_.join();
}

std::shared_ptr<TransportDescriptorInterface> LinkShaper::wrap(
    std::shared_ptr<LinkShaper> shaper, std::shared_ptr<TransportDescriptorInterface> udp) {
  return std::make_shared<ShapingDescriptor>(std::move(udp), std::move(shaper));
}

void LinkShaper::shape_writer(const std::array<std::uint8_t, 4>& writer) {
  const std::lock_guard lock(mutex_);
  writer_ = writer;
}

void LinkShaper::stop() {
  {
    const std::lock_guard lock(mutex_);
    if (stop_) return;
    stop_ = true;
    stats_.dropped_at_stop += queue_.size();
    queue_.clear();
  }
  cv_.notify_all();
}

bool LinkShaper::offer(eprosima::fastrtps::rtps::SenderResource* low, const std::uint8_t* data,
                       std::uint32_t size, LocatorsIterator* begin, LocatorsIterator* end) {
  std::optional<std::array<std::uint8_t, 4>> writer;
  {
    const std::lock_guard lock(mutex_);
    if (stop_) return false;
    writer = writer_;
  }
  if (!writer) return false;
  const WriterDatagram parsed = parse_writer_datagram(data, size, *writer);
  if (parsed.malformed || !parsed.carries_writer) return false;
  ShapedDatagram d;
  d.low = low;
  d.bytes.assign(data, data + size);
  for (LocatorsIterator& it = *begin; it != *end; ++it) d.destinations.push_back(*it);
  if (d.destinations.empty()) return true;  // nowhere to go: nothing on the link
  d.cost = static_cast<std::uint64_t>(size + kUdpIpv4HeaderBytes) * d.destinations.size();
  {
    const std::lock_guard lock(mutex_);
    if (stop_) return false;  // stopped meanwhile: the caller sends it
    const std::uint64_t cost = d.cost;
    switch (queue_.push(std::move(d), parsed)) {
      case QueuedAs::kAdded:
        stats_.offered_bytes += cost;
        break;
      case QueuedAs::kDuplicate:
        ++stats_.duplicates_dropped;
        return true;
      case QueuedAs::kHeartbeatReplaced:
        ++stats_.heartbeats_replaced;
        break;
    }
    stats_.max_backlog_bytes = std::max(stats_.max_backlog_bytes, queue_.cost() + in_flight_);
  }
  cv_.notify_all();
  return true;
}

void LinkShaper::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    ShapedDatagram d = queue_.pop();
    in_flight_ = d.cost;
    const auto at = pacer_.reserve(d.cost, std::chrono::steady_clock::now());
    if (cv_.wait_until(lock, at, [this] { return stop_; })) {
      in_flight_ = 0;  // stopped before its slot: dropped like the rest of the queue
      ++stats_.dropped_at_stop;
      return;
    }
    lock.unlock();
    ArrayLocatorsIterator first(d.destinations.data());
    ArrayLocatorsIterator last(d.destinations.data() + d.destinations.size());
    const bool sent = d.low->send(d.bytes.data(), static_cast<std::uint32_t>(d.bytes.size()), &first, &last,
                                  std::chrono::steady_clock::now() + std::chrono::seconds(1));
    lock.lock();
    in_flight_ = 0;
    ++stats_.datagrams;
    stats_.ip_bytes += d.cost;
    if (!sent) ++stats_.send_failures;
    cv_.notify_all();
  }
}

std::uint64_t LinkShaper::backlog_bytes() const {
  const std::lock_guard lock(mutex_);
  return queue_.cost() + in_flight_;
}

bool LinkShaper::wait_backlog_at_most(std::uint64_t bytes,
                                      std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  const auto done = [&] { return queue_.cost() + in_flight_ <= bytes; };
  cv_.wait_until(lock, deadline, [&] { return stop_ || done(); });
  return done();
}

bool LinkShaper::wait_caught_up(std::uint64_t offered, std::uint64_t backlog,
                                std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  const auto done = [&] { return stats_.offered_bytes >= offered && queue_.cost() + in_flight_ <= backlog; };
  cv_.wait_until(lock, deadline, [&] { return stop_ || done(); });
  return done();
}

LinkShaperStats LinkShaper::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace speleo::qos
