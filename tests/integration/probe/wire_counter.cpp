/// @file wire_counter.cpp
/// @brief RTPS datagram classification and the counting ChainingTransport.

#include "wire_counter.hpp"

#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>

namespace speleo::probe {
namespace {

using eprosima::fastdds::rtps::ChainingTransport;
using eprosima::fastdds::rtps::ChainingTransportDescriptor;
using eprosima::fastdds::rtps::TransportDescriptorInterface;
using eprosima::fastdds::rtps::TransportInterface;
using eprosima::fastdds::rtps::TransportReceiverInterface;

constexpr std::uint32_t kRtpsHeader = 20;
constexpr std::uint8_t kAckNack = 0x06, kHeartbeat = 0x07, kGap = 0x08, kInfoTs = 0x09, kPad = 0x01;
constexpr std::uint8_t kNackFrag = 0x12, kHeartbeatFrag = 0x13, kData = 0x15, kDataFrag = 0x16;

[[nodiscard]] std::uint16_t u16(const std::uint8_t* p, bool little) {
  return little ? static_cast<std::uint16_t>(p[0] | (p[1] << 8))
                : static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

/// Builtin endpoints (discovery, liveliness) have entity kinds 0xC0..0xFF.
[[nodiscard]] bool is_user_entity(const std::uint8_t* entity_id) {
  return (entity_id[3] & 0xC0) != 0xC0;
}

/// Length of an inline-QoS parameter list starting at @p p (up to and including PID_SENTINEL), or 0 when
/// it runs past @p end.
[[nodiscard]] std::uint32_t parameter_list_length(const std::uint8_t* p, const std::uint8_t* end,
                                                  bool little) {
  const std::uint8_t* q = p;
  while (q + 4 <= end) {
    const std::uint16_t pid = u16(q, little);
    const std::uint16_t len = u16(q + 2, little);
    q += 4 + len;
    if (pid == 0x0001) return static_cast<std::uint32_t>(q - p);
  }
  return 0;
}

struct CountingDescriptor : public ChainingTransportDescriptor {
  CountingDescriptor(std::shared_ptr<TransportDescriptorInterface> low, std::shared_ptr<WireCounter> c)
      : ChainingTransportDescriptor(std::move(low)), counter(std::move(c)) {}
  [[nodiscard]] TransportInterface* create_transport() const override;
  std::shared_ptr<WireCounter> counter;
};

class CountingTransport : public ChainingTransport {
 public:
  explicit CountingTransport(const CountingDescriptor& d) : ChainingTransport(d), descriptor_(d) {}
  [[nodiscard]] TransportDescriptorInterface* get_configuration() override { return &descriptor_; }
  bool send(eprosima::fastrtps::rtps::SenderResource* low, const eprosima::fastrtps::rtps::octet* buffer,
            std::uint32_t size, eprosima::fastrtps::rtps::LocatorsIterator* begin,
            eprosima::fastrtps::rtps::LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout) override {
    return low->send(buffer, size, begin, end, timeout);
  }
  void receive(TransportReceiverInterface* next, const eprosima::fastrtps::rtps::octet* buffer,
               std::uint32_t size, const eprosima::fastrtps::rtps::Locator_t& local,
               const eprosima::fastrtps::rtps::Locator_t& remote) override {
    descriptor_.counter->record(buffer, size);
    next->OnDataReceived(buffer, size, local, remote);
  }

 private:
  CountingDescriptor descriptor_;
};

TransportInterface* CountingDescriptor::create_transport() const {
  return new CountingTransport(*this);
}

}  // namespace

void WireTally::add(const WireTally& o) {
  datagrams += o.datagrams;
  rtps_bytes += o.rtps_bytes;
  ip_bytes += o.ip_bytes;
  payload_bytes += o.payload_bytes;
  data_submessages += o.data_submessages;
  data_frag_submessages += o.data_frag_submessages;
  heartbeats += o.heartbeats;
  gaps += o.gaps;
  builtin_datagrams += o.builtin_datagrams;
  builtin_bytes += o.builtin_bytes;
}

WireTally classify_datagram(const std::uint8_t* data, std::uint32_t size) {
  WireTally t;
  bool user = false;
  if (size >= kRtpsHeader && data[0] == 'R' && data[1] == 'T' && data[2] == 'P' && data[3] == 'S') {
    const std::uint8_t* p = data + kRtpsHeader;
    const std::uint8_t* end = data + size;
    while (p + 4 <= end) {
      const std::uint8_t id = p[0];
      const bool little = (p[1] & 0x01) != 0;
      std::uint32_t len = u16(p + 2, little);
      const std::uint8_t* body = p + 4;
      if (len == 0 && id != kPad && id != kInfoTs) len = static_cast<std::uint32_t>(end - body);
      if (body + len > end) break;
      if ((id == kData || id == kDataFrag) && len >= 16 && is_user_entity(body + 8)) {
        user = true;
        const std::uint32_t to_qos = u16(body + 2, little);
        std::uint32_t header = 4 + to_qos;
        if ((p[1] & 0x02) != 0 && header < len)  // inline QoS present
          header += parameter_list_length(body + header, body + len, little);
        if (header <= len) t.payload_bytes += len - header;
        ++(id == kData ? t.data_submessages : t.data_frag_submessages);
      } else if ((id == kHeartbeat || id == kGap || id == kHeartbeatFrag) && len >= 8 &&
                 is_user_entity(body + 4)) {
        user = true;
        ++(id == kGap ? t.gaps : t.heartbeats);
      } else if ((id == kAckNack || id == kNackFrag) && len >= 8 && is_user_entity(body + 4)) {
        user = true;  // a reader's repair request about a user writer
      }
      p = body + len;
    }
  }
  if (user) {
    t.datagrams = 1;
    t.rtps_bytes = size;
    t.ip_bytes = size + kUdpIpHeaderBytes;
  } else {
    t.builtin_datagrams = 1;
    t.builtin_bytes = size + kUdpIpHeaderBytes;
  }
  return t;
}

void WireCounter::record(const std::uint8_t* data, std::uint32_t size) {
  const WireTally t = classify_datagram(data, size);
  const auto now = std::chrono::steady_clock::now();
  const std::lock_guard lock(mutex_);
  total_.add(t);
  if (t.datagrams == 0) return;
  if (!started_) {
    started_ = true;
    first_ = now;
  }
  last_ = now;
  const auto index = static_cast<std::size_t>((now - first_) / window_);
  if (windows_.size() <= index) windows_.resize(index + 1);
  windows_[index].add(t);
  arrivals_.push_back({std::chrono::duration<double, std::milli>(now - first_).count(), t});
}

std::vector<WireCounter::Arrival> WireCounter::arrivals() const {
  const std::lock_guard lock(mutex_);
  return arrivals_;
}

std::vector<WireTally> WireCounter::windows() const {
  const std::lock_guard lock(mutex_);
  return windows_;
}

WireTally WireCounter::total() const {
  const std::lock_guard lock(mutex_);
  return total_;
}

double WireCounter::active_s() const {
  const std::lock_guard lock(mutex_);
  return started_ ? std::chrono::duration<double>(last_ - first_).count() : 0.0;
}

std::shared_ptr<TransportDescriptorInterface> counting_transport(
    std::shared_ptr<TransportDescriptorInterface> udp, std::shared_ptr<WireCounter> counter) {
  return std::make_shared<CountingDescriptor>(std::move(udp), std::move(counter));
}

}  // namespace speleo::probe
