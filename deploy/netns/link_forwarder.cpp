/// @file link_forwarder.cpp
/// @brief speleo-link-forwarder: a user-space Ethernet bridge between two interfaces that drops and delays
/// frames, standing in for netem (which this kernel lacks). speleo-netns.sh's `fwd` hosts are wired for it:
///
///   ip netns exec PREFIX-br speleo-link-forwarder --a v-robot1 --b f-robot1 --loss 0.1 --delay-ms 200
///       [--seed 1] [--stats FILE.json]
///
/// Every frame read on one interface (raw AF_PACKET socket; the interfaces' own transmissions skipped) is
/// written to the other after --delay-ms, unless it is an IPv4 frame the seeded generator drops (probability
/// --loss, each direction independently; ARP and the rest always pass, so the link still resolves
/// addresses). A veth hands over UDP/TCP packets with the checksum left to the "hardware" (CHECKSUM_PARTIAL,
/// TP_STATUS_CSUMNOTREADY in the packet's auxdata): the forwarder computes it before writing the frame on, or
/// the receiving stack would drop it. SIGTERM/SIGINT: stop, write the counters to --stats (atomically), exit
/// 0.

#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace {

using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

struct Frame {
  Clock::time_point due;
  std::vector<std::uint8_t> bytes;
};

/// One direction: frames read from `in`, queued, written to `out`.
struct Direction {
  std::string name;
  int in = -1;
  int out_ifindex = 0;
  int out = -1;
  std::deque<Frame> queue;  // constant delay: FIFO order is due order
  std::uint64_t frames_in = 0, frames_out = 0, dropped = 0, send_errors = 0, bytes_out = 0;
};

/// One's-complement sum of @p n bytes (RFC 1071), folded later.
[[nodiscard]] std::uint32_t sum16(const std::uint8_t* p, std::size_t n, std::uint32_t acc) {
  for (std::size_t i = 0; i + 1 < n; i += 2) acc += static_cast<std::uint32_t>(p[i] << 8 | p[i + 1]);
  if (n % 2) acc += static_cast<std::uint32_t>(p[n - 1] << 8);
  return acc;
}

/// Fills in the UDP or TCP checksum of an unfragmented IPv4 packet in Ethernet frame @p f.
void complete_checksum(std::vector<std::uint8_t>& f) {
  if (f.size() < 14 + 20 || f[12] != 0x08 || f[13] != 0x00) return;
  std::uint8_t* ip = f.data() + 14;
  const std::size_t ihl = (ip[0] & 0x0f) * 4u;
  const std::size_t total = static_cast<std::size_t>(ip[2] << 8 | ip[3]);
  const bool fragment = (ip[6] & 0x3f) != 0 || ip[7] != 0;  // MF or an offset
  if (ihl < 20 || total < ihl || 14 + total > f.size() || fragment) return;
  const std::uint8_t proto = ip[9];
  const std::size_t field = proto == 17 ? 6 : proto == 6 ? 16 : 0;
  const std::size_t l4_len = total - ihl;
  if (field == 0 || l4_len < field + 2) return;
  std::uint8_t* l4 = ip + ihl;
  l4[field] = l4[field + 1] = 0;
  std::uint32_t acc = sum16(ip + 12, 8, 0);  // source and destination addresses
  acc += proto + static_cast<std::uint32_t>(l4_len);
  acc = sum16(l4, l4_len, acc);
  while (acc >> 16) acc = (acc & 0xffff) + (acc >> 16);
  std::uint16_t sum = static_cast<std::uint16_t>(~acc);
  if (proto == 17 && sum == 0) sum = 0xffff;  // UDP: 0 means "no checksum"
  l4[field] = static_cast<std::uint8_t>(sum >> 8);
  l4[field + 1] = static_cast<std::uint8_t>(sum & 0xff);
}

[[nodiscard]] int open_raw(const std::string& ifname, int& ifindex) {
  ifindex = static_cast<int>(if_nametoindex(ifname.c_str()));
  if (ifindex == 0) throw std::runtime_error("--a/--b: no interface '" + ifname + "' in this namespace");
  const int fd = socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, htons(ETH_P_ALL));
  if (fd < 0) throw std::runtime_error("socket(AF_PACKET): " + std::string(std::strerror(errno)));
  sockaddr_ll sll{};
  sll.sll_family = AF_PACKET;
  sll.sll_protocol = htons(ETH_P_ALL);
  sll.sll_ifindex = ifindex;
  if (bind(fd, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0)
    throw std::runtime_error("bind " + ifname + ": " + std::strerror(errno));
  const int on = 1;
  if (setsockopt(fd, SOL_PACKET, PACKET_AUXDATA, &on, sizeof on) != 0)
    throw std::runtime_error("PACKET_AUXDATA: " + std::string(std::strerror(errno)));
  const int buf = 4 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
  setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &buf, sizeof buf);
  return fd;
}

/// Reads every waiting frame of @p d, queueing those that survive the loss draw.
void read_frames(Direction& d, double loss, std::chrono::milliseconds delay, std::mt19937_64& rng) {
  std::array<std::uint8_t, 65536> buf{};
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  while (true) {
    sockaddr_ll from{};
    iovec iov{buf.data(), buf.size()};
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(tpacket_auxdata))> control{};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
    const ssize_t n = recvmsg(d.in, &msg, 0);
    if (n < 0) return;  // EAGAIN: drained
    bool csum_not_ready = false;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_PACKET && c->cmsg_type == PACKET_AUXDATA) {
        tpacket_auxdata aux{};
        std::memcpy(&aux, CMSG_DATA(c), sizeof aux);
        csum_not_ready = (aux.tp_status & TP_STATUS_CSUMNOTREADY) != 0;
      }
    }
    if (from.sll_pkttype == PACKET_OUTGOING) continue;  // what this program itself wrote there
    ++d.frames_in;
    const bool ipv4 = n >= 14 && buf[12] == 0x08 && buf[13] == 0x00;
    if (ipv4 && uniform(rng) < loss) {
      ++d.dropped;
      continue;
    }
    Frame frame{Clock::now() + delay, std::vector<std::uint8_t>(buf.begin(), buf.begin() + n)};
    if (csum_not_ready) complete_checksum(frame.bytes);
    d.queue.push_back(std::move(frame));
  }
}

void send_due(Direction& d) {
  const auto now = Clock::now();
  while (!d.queue.empty() && d.queue.front().due <= now) {
    const Frame& f = d.queue.front();
    sockaddr_ll to{};
    to.sll_family = AF_PACKET;
    to.sll_ifindex = d.out_ifindex;
    to.sll_halen = ETH_ALEN;
    std::memcpy(to.sll_addr, f.bytes.data(), ETH_ALEN);
    if (sendto(d.out, f.bytes.data(), f.bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to) < 0) {
      if (errno == EAGAIN || errno == ENOBUFS) return;  // the device queue is full: retry on the next tick
      ++d.send_errors;
    } else {
      ++d.frames_out;
      d.bytes_out += f.bytes.size();
    }
    d.queue.pop_front();
  }
}

void write_stats(const std::filesystem::path& path, const std::array<Direction, 2>& dirs, double loss,
                 int delay_ms) {
  if (path.empty()) return;
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << "{\"loss\": " << loss << ", \"delay_ms\": " << delay_ms << ", \"directions\": [";
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      const Direction& d = dirs[i];
      out << (i ? ", " : "") << "{\"name\": \"" << d.name << "\", \"frames_in\": " << d.frames_in
          << ", \"frames_out\": " << d.frames_out << ", \"dropped\": " << d.dropped
          << ", \"send_errors\": " << d.send_errors << ", \"bytes_out\": " << d.bytes_out
          << ", \"queued_at_stop\": " << d.queue.size() << "}";
    }
    out << "]}\n";
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"speleo-link-forwarder: copies Ethernet frames between two interfaces with loss and delay"};
  std::string a, b, stats;
  double loss = 0.0;
  int delay_ms = 0;
  std::uint64_t seed = 1;
  app.add_option("--a", a, "first interface")->required();
  app.add_option("--b", b, "second interface")->required();
  app.add_option("--loss", loss, "probability of dropping an IPv4 frame, each direction")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--delay-ms", delay_ms, "one-way delay, each direction")->check(CLI::Range(0, 60000));
  app.add_option("--seed", seed, "loss generator seed");
  app.add_option("--stats", stats, "write the counters here (JSON) at exit");
  CLI11_PARSE(app, argc, argv);
  try {
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    int ia = 0, ib = 0;
    const int fa = open_raw(a, ia);
    const int fb = open_raw(b, ib);
    std::array<Direction, 2> dirs;
    dirs[0] = {a + "->" + b, fa, ib, fb, {}, 0, 0, 0, 0, 0};
    dirs[1] = {b + "->" + a, fb, ia, fa, {}, 0, 0, 0, 0, 0};
    std::mt19937_64 rng(seed);
    const std::chrono::milliseconds delay(delay_ms);
    std::cout << "speleo-link-forwarder: " << a << " <-> " << b << ", loss " << loss << ", delay " << delay_ms
              << " ms" << std::endl;
    while (!g_stop) {
      std::array<pollfd, 2> fds = {pollfd{fa, POLLIN, 0}, pollfd{fb, POLLIN, 0}};
      int timeout_ms = 100;
      for (const Direction& d : dirs) {
        if (d.queue.empty()) continue;
        const auto wait = std::chrono::ceil<std::chrono::milliseconds>(d.queue.front().due - Clock::now());
        timeout_ms = std::min(timeout_ms, static_cast<int>(std::max<std::int64_t>(wait.count(), 1)));
      }
      if (poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR)
        throw std::runtime_error("poll: " + std::string(std::strerror(errno)));
      if (fds[0].revents & POLLIN) read_frames(dirs[0], loss, delay, rng);
      if (fds[1].revents & POLLIN) read_frames(dirs[1], loss, delay, rng);
      for (Direction& d : dirs) send_due(d);
    }
    write_stats(stats, dirs, loss, delay_ms);
    close(fa);
    close(fb);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "speleo-link-forwarder: " << e.what() << std::endl;
    return 2;
  }
}
