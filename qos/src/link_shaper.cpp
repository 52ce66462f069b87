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

constexpr std::uint32_t kRtpsHeader = 20;
constexpr std::uint8_t kHeartbeat = 0x07, kGap = 0x08, kInfoTs = 0x09, kPad = 0x01;
constexpr std::uint8_t kHeartbeatFrag = 0x13, kData = 0x15, kDataFrag = 0x16;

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

[[nodiscard]] std::uint16_t u16(const std::uint8_t* p, bool little) {
  return little ? static_cast<std::uint16_t>(p[0] | (p[1] << 8))
                : static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

}  // namespace

bool carries_writer(const std::uint8_t* data, std::uint32_t size, const std::array<std::uint8_t, 4>& writer) {
  if (size < kRtpsHeader || data[0] != 'R' || data[1] != 'T' || data[2] != 'P' || data[3] != 'S')
    return false;
  const std::uint8_t* p = data + kRtpsHeader;
  const std::uint8_t* end = data + size;
  while (p + 4 <= end) {
    const std::uint8_t id = p[0];
    const bool little = (p[1] & 0x01) != 0;
    std::uint32_t len = u16(p + 2, little);
    const std::uint8_t* body = p + 4;
    if (len == 0 && id != kPad && id != kInfoTs) len = static_cast<std::uint32_t>(end - body);
    if (body + len > end) return false;
    const std::uint8_t* writer_id = nullptr;
    if ((id == kData || id == kDataFrag) && len >= 12) writer_id = body + 8;
    if ((id == kHeartbeat || id == kGap || id == kHeartbeatFrag) && len >= 8) writer_id = body + 4;
    if (writer_id != nullptr && std::equal(writer.begin(), writer.end(), writer_id)) return true;
    p = body + len;
  }
  return false;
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
    for (const Datagram& d : queue_) backlog_ -= d.cost;
    queue_.clear();
  }
  cv_.notify_all();
}

bool LinkShaper::offer(eprosima::fastrtps::rtps::SenderResource* low, const std::uint8_t* data,
                       std::uint32_t size, LocatorsIterator* begin, LocatorsIterator* end) {
  {
    const std::lock_guard lock(mutex_);
    if (stop_ || !writer_ || !carries_writer(data, size, *writer_)) return false;
  }
  Datagram d;
  d.low = low;
  d.bytes.assign(data, data + size);
  for (LocatorsIterator& it = *begin; it != *end; ++it) d.destinations.push_back(*it);
  if (d.destinations.empty()) return true;  // nowhere to go: nothing on the link
  d.cost = static_cast<std::uint64_t>(size + kUdpIpv4HeaderBytes) * d.destinations.size();
  {
    const std::lock_guard lock(mutex_);
    if (stop_) return false;  // stopped meanwhile: the caller sends it
    backlog_ += d.cost;
    stats_.offered_bytes += d.cost;
    stats_.max_backlog_bytes = std::max(stats_.max_backlog_bytes, backlog_);
    queue_.push_back(std::move(d));
  }
  cv_.notify_all();
  return true;
}

void LinkShaper::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    Datagram d = std::move(queue_.front());
    queue_.pop_front();
    const auto at = pacer_.reserve(d.cost, std::chrono::steady_clock::now());
    if (cv_.wait_until(lock, at, [this] { return stop_; })) return;
    lock.unlock();
    ArrayLocatorsIterator first(d.destinations.data());
    ArrayLocatorsIterator last(d.destinations.data() + d.destinations.size());
    const bool sent = d.low->send(d.bytes.data(), static_cast<std::uint32_t>(d.bytes.size()), &first, &last,
                                  std::chrono::steady_clock::now() + std::chrono::seconds(1));
    lock.lock();
    backlog_ -= d.cost;
    ++stats_.datagrams;
    stats_.ip_bytes += d.cost;
    if (!sent) ++stats_.send_failures;
    cv_.notify_all();
  }
}

std::uint64_t LinkShaper::backlog_bytes() const {
  const std::lock_guard lock(mutex_);
  return backlog_;
}

bool LinkShaper::wait_backlog_at_most(std::uint64_t bytes,
                                      std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  cv_.wait_until(lock, deadline, [&] { return stop_ || backlog_ <= bytes; });
  return backlog_ <= bytes;
}

bool LinkShaper::wait_caught_up(std::uint64_t offered, std::uint64_t backlog,
                                std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  const auto done = [&] { return stats_.offered_bytes >= offered && backlog_ <= backlog; };
  cv_.wait_until(lock, deadline, [&] { return stop_ || done(); });
  return done();
}

LinkShaperStats LinkShaper::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace speleo::qos
