/// @file relay_goodput_test.cpp
/// @brief Goodput of a saturated hop in real time (speleo-relay offer -> run -> earth over UDP loopback,
/// domain 106, 20x real time; tests/relay/goodput-mission.yaml): while the hop's queue is not empty, the wire
/// bytes it delivered, framing included, are at least 95 % of its capacity over that time, both as the
/// relay's hop CSV counts them and as the Earth station received them over DDS (each chunk's payload plus
/// its RTPS/UDP/IPv4 framing, by its arrival time); and the real-time Earth got what the discrete-event run
/// of the same mission delivers, within 1 %.

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "speleo/relay/framing.hpp"
#include "speleo/relay/relay_config.hpp"
#include "test_env.hpp"

namespace speleo::relay {
namespace {

std::vector<std::vector<double>> read_csv(const std::filesystem::path& p, std::size_t columns) {
  std::ifstream in(p);
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<double> row;
    std::string f;
    while (std::getline(ss, f, ',')) {
      try {
        row.push_back(std::stod(f));
      } catch (const std::exception&) {
        row.push_back(0.0);  // a class name
      }
    }
    EXPECT_EQ(row.size(), columns) << p << ": " << line;
    rows.push_back(std::move(row));
  }
  return rows;
}

std::filesystem::path relay_bin() {
  return test::binary_dir() / "relay" / "speleo-relay";
}

TEST(RelayGoodput, SaturatedHopInRealTimeDeliversAtLeast95PercentOfItsCapacity) {
  test::ScratchDir dir;
  const std::filesystem::path mission = test::source_dir() / "tests" / "relay" / "goodput-mission.yaml";
  const RelayConfig config = load_relay_config(mission);
  const Framing& framing = config.hops.at(0).framing;

  const auto des =
      test::run_command({relay_bin(), "des", mission, "--output", dir / "des", "--end-s", "300"}, 60);
  ASSERT_EQ(des.exit_code, 0) << des.output;
  const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  const std::string epoch = std::to_string(now_ns + 3'000'000'000LL);  // 3 s to start and discover
  const std::vector<std::string> dds = {"--epoch-ns", epoch, "--domain", "106", "--transport", "udp"};
  auto args = [&](std::vector<std::string> a) {
    a.insert(a.end(), dds.begin(), dds.end());
    return a;
  };
  const std::string rt = (dir / "rt").string();
  test::ChildProcess earth(args({relay_bin(), "earth", mission, "--output", rt}), dir / "earth.log");
  test::ChildProcess relay(args({relay_bin(), "run", mission, "--output", rt}), dir / "relay.log");
  test::ChildProcess offer(args({relay_bin(), "offer", mission}), dir / "offer.log");
  // end_s 300 at 20x: 15 s of wall time after the epoch.
  ASSERT_EQ(relay.wait(std::chrono::seconds(45)), 0) << relay.output();
  ASSERT_EQ(earth.wait(std::chrono::seconds(10)), 0) << earth.output();
  ASSERT_EQ(offer.wait(std::chrono::seconds(10)), 0) << offer.output();

  // The busy rows of the hop CSV: from the first offer (10 s, a row boundary) while the queue is not empty.
  // t_s,queue_bytes,offered_bytes,delivered_bytes,capacity_bytes,dropped_bytes,deadline_misses,
  // delivered_wire_bytes
  const auto rows = read_csv(dir / "rt" / "relay" / "hop-saturated.csv", 8);
  const double first_offer = config.load.at(0).start_s;
  double capacity = 0.0, model_wire = 0.0, busy_from = first_offer, busy_to = first_offer;
  for (const auto& r : rows) {
    if (r[0] <= first_offer + 1e-9) continue;
    if (r[1] <= 0.0) break;  // the queue ran dry: the busy interval ends at the row before
    capacity += r[4];
    model_wire += r[7];
    busy_to = r[0];
  }
  ASSERT_GE(busy_to - busy_from, 200.0) << "the hop was not saturated for long";
  EXPECT_NEAR(capacity, (busy_to - busy_from) * config.hops[0].rate_bps / 8.0, 10.0);
  EXPECT_GE(model_wire, 0.95 * capacity) << "relay hop CSV, framing included";

  // What the Earth process received over DDS in the busy interval, framing included.
  // uid,product_id,chunk_index,class,bytes,t_s,late
  double received_wire = 0.0, received = 0.0;
  for (const auto& r : read_csv(dir / "rt" / "earth" / "deliveries.csv", 7)) {
    if (r[5] > busy_from && r[5] <= busy_to)
      received_wire += static_cast<double>(wire_bytes(framing, static_cast<std::uint64_t>(r[4])));
    received += r[4];
  }
  EXPECT_GE(received_wire, 0.95 * capacity) << "Earth over DDS, framing included";
  EXPECT_LE(received_wire, capacity + 1.0);  // nothing faster than the link

  const auto des_summary = nlohmann::json::parse(test::read_file(dir / "des" / "relay" / "summary.json"));
  const auto rt_summary = nlohmann::json::parse(test::read_file(dir / "rt" / "relay" / "summary.json"));
  const double des_delivered = des_summary["bytes_delivered"].get<double>();
  EXPECT_NEAR(received, des_delivered, 0.01 * des_delivered);
  EXPECT_GE(rt_summary["hops"][0]["goodput_busy"].get<double>(), 0.95);
  std::cout << "busy " << busy_from << "-" << busy_to << " s, capacity " << capacity << " B, relay CSV "
            << model_wire / capacity << ", Earth over DDS " << received_wire / capacity << "\n";
}

}  // namespace
}  // namespace speleo::relay
