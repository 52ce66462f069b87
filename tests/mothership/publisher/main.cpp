/// @file main.cpp
/// @brief speleo-mothership-test-publisher: writes synthetic keyframes on speleo/keyframes as one robot,
/// some of them deliberately bad, then stays alive (its transient-local history with it) until SIGTERM or
/// --hold-s. The mothership process tests start it.
///
///   --plan "good:5,nan:1,non_pd:1,weights:1,over_cap:1,good:2,seq_back:1"
/// writes, in order: good keyframes (sequence numbers counting up), a NaN mean, a non positive definite
/// covariance, weights summing to 0.5, --over-cap-components components (over the mothership's cap), and a
/// keyframe reusing an older sequence number (different content). Bad ones still take a new sequence number
/// (except seq_back). `gap:N` skips N sequence numbers without writing; `seq_back` then writes the first
/// skipped number (below the last fused one, never fused: the mothership must refuse it). `--rate-hz R`
/// writes R samples a second (on an absolute schedule), so a test can kill the mothership mid-stream. Prints
/// one JSON line with what it wrote once it has written everything.

#include <signal.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/qos/topic_endpoints.hpp"

namespace {

using speleo::gmm::Gaussian;

speleo::gmm::KeyframeGmm synthetic(std::uint64_t seed, int k) {
  // A patch of wall at x = 3 + seed % 7 seen from the origin: keyframes of different seeds differ.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  std::vector<Gaussian> gs;
  for (int i = 0; i < k; ++i) {
    Gaussian g;
    g.weight = 1.0f / static_cast<float>(k);
    g.mean = Eigen::Vector3f(3.0f + static_cast<float>(seed % 7), u(rng), u(rng));
    g.cov = Eigen::Vector3f(0.0004f, 0.01f, 0.01f).asDiagonal();
    gs.push_back(g);
  }
  return {speleo::gmm::GaussianMixture(gs, 4000), speleo::geometry::Pose()};
}

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"speleo-mothership-test-publisher"};
  std::uint32_t domain = 0, robot = 1;
  std::string transport = "udp", plan = "good:5";
  int components = 20, over_cap = 80;
  double hold_s = 30.0, wait_s = 10.0;
  std::uint64_t seed = 1;
  cli.add_option("--domain", domain)->required();
  cli.add_option("--transport", transport);
  cli.add_option("--robot", robot);
  cli.add_option("--plan", plan);
  cli.add_option("--components", components);
  cli.add_option("--over-cap-components", over_cap);
  cli.add_option("--seed", seed);
  cli.add_option("--hold-s", hold_s);
  cli.add_option("--wait-s", wait_s, "wait this long for a matched reader before writing");
  double rate_hz = 0.0;
  cli.add_option("--rate-hz", rate_hz, "write at this rate (absolute schedule; 0: as fast as possible)");
  bool no_wait = false;
  cli.add_flag("--no-wait", no_wait, "start writing at once, matched reader or not");
  CLI11_PARSE(cli, argc, argv);

  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);

  speleo::qos::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "mothership-test-publisher-" + std::to_string(robot);
  po.transport.kind = speleo::qos::parse_transport_kind(transport);
  speleo::qos::Participant participant(po);
  speleo::qos::TopicWriter<speleo::Keyframe, speleo::KeyframePubSubType> writer(participant,
                                                                                speleo::idl::kKeyframes);
  if (!no_wait) {
    (void)writer.listener().wait_for([](const speleo::qos::WriterEvents& e) { return e.matched_readers > 0; },
                                     std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
  }
  const auto start = std::chrono::steady_clock::now();

  std::uint64_t seq = 0, written = 0, failures = 0;
  std::vector<std::uint64_t> skipped;
  std::stringstream items(plan);
  std::string item;
  while (std::getline(items, item, ',')) {
    const std::size_t colon = item.find(':');
    const std::string kind = item.substr(0, colon);
    const int n = colon == std::string::npos ? 1 : std::stoi(item.substr(colon + 1));
    for (int i = 0; i < n; ++i) {
      if (kind == "gap") {
        skipped.push_back(seq++);
        continue;
      }
      const int k = kind == "over_cap" ? over_cap : components;
      speleo::Keyframe msg = speleo::idl::to_message(synthetic(seed * 1000 + seq, k), {robot, seq, now_ns()});
      if (kind == "nan") {
        msg.components()[0].mean()[1] = std::nanf("");
      } else if (kind == "non_pd") {
        msg.components()[1].cov() = {0.01f, 0.05f, 0.0f, 0.01f, 0.0f, 0.01f};  // |xy| > sqrt(xx yy)
      } else if (kind == "weights") {
        for (auto& c : msg.components()) c.weight(c.weight() * 0.5f);
      } else if (kind == "seq_back") {
        if (skipped.empty()) {
          std::cerr << "seq_back needs a gap before it" << std::endl;
          return 2;
        }
        msg.sequence_number(skipped.front());
        skipped.erase(skipped.begin());
      } else if (kind != "good" && kind != "over_cap") {
        std::cerr << "unknown plan item " << kind << std::endl;
        return 2;
      }
      if (kind != "seq_back") ++seq;
      if (rate_hz > 0.0) {
        std::this_thread::sleep_until(
            start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(static_cast<double>(written + failures) / rate_hz)));
      }
      if (writer.write(msg)) {
        ++written;
      } else {
        ++failures;
      }
    }
  }
  std::cout << "{\"written\": " << written << ", \"failures\": " << failures << "}" << std::endl;
  const timespec limit{static_cast<time_t>(hold_s), 0};
  (void)sigtimedwait(&stop, nullptr, &limit);
  return failures == 0 ? 0 : 1;
}
