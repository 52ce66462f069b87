/// @file probe_common.cpp
/// @brief Shared pieces of the DDS probe.

#include "probe_common.hpp"

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "speleo/gmm/em_fit.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace speleo::probe {
namespace {

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

void put_hex(std::ostringstream& out, std::uint64_t value, int digits) {
  out << std::hex << std::setw(digits) << std::setfill('0') << value;
}

void put_float(std::ostringstream& out, float f) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  put_hex(out, bits, 8);
}

}  // namespace

qos::ParticipantOptions participant_options(const CommonOptions& common, const std::string& name) {
  qos::ParticipantOptions options;
  options.domain_id = common.domain_id;
  options.name = name;
  options.transport.kind = qos::parse_transport_kind(common.transport);
  return options;
}

void block_stop_signals() {
  const sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

bool wait_for_stop_signal(std::chrono::milliseconds timeout) {
  const sigset_t set = stop_signals();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  ts.tv_nsec = static_cast<long>((timeout.count() % 1000) * 1000000);
  return sigtimedwait(&set, nullptr, &ts) > 0;
}

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::chrono::milliseconds seconds(double s) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::llround(s * 1000.0)));
}

std::vector<gmm::KeyframeGmm> synthetic_keyframes(std::size_t count, int components) {
  const sensors::PinholeCamera camera(sensors::CameraIntrinsics::kinect().decimated(4));
  const sensors::PointCloud points = camera.to_points(sensors::SyntheticTunnel().render(camera));
  gmm::EmOptions options;
  options.components = components;
  options.target_cells = 2000;
  const gmm::GaussianMixture fitted = gmm::fit_gmm(points, options).mixture;
  std::vector<gmm::KeyframeGmm> keyframes;
  keyframes.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    // The sensor advances along the tunnel (optical z) and turns slowly about it.
    const geometry::Pose pose = geometry::Pose::from_xyz_rpy(0.0, 0.0, 0.5 * static_cast<double>(i), 0.0, 0.0,
                                                             0.01 * static_cast<double>(i));
    keyframes.push_back({fitted.transformed(pose), pose});
  }
  return keyframes;
}

std::string fingerprint(const speleo::Keyframe& msg) {
  std::ostringstream out;
  put_hex(out, msg.robot_id(), 8);
  put_hex(out, msg.sequence_number(), 16);
  put_hex(out, msg.stamp_ns(), 16);
  for (float f : msg.sensor_pose()) put_float(out, f);
  put_hex(out, msg.support(), 8);
  put_hex(out, msg.components().size(), 8);
  for (const speleo::GmmComponent& c : msg.components()) {
    put_float(out, c.weight());
    for (float f : c.mean()) put_float(out, f);
    for (float f : c.cov()) put_float(out, f);
  }
  put_hex(out, msg.compact().size(), 8);
  for (std::uint8_t b : msg.compact()) put_hex(out, b, 2);
  return out.str();
}

void append_dump_line(std::ofstream& out, const speleo::Keyframe& msg) {
  const nlohmann::json line = {{"robot_id", msg.robot_id()},
                               {"sequence_number", msg.sequence_number()},
                               {"fingerprint", fingerprint(msg)}};
  out << line.dump() << '\n';
}

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << text;
  }
  std::filesystem::rename(tmp, path);
}

double quantile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

}  // namespace speleo::probe
