// `speleo-bench evaluate --mission ... --products DIR`: every map message of the simulated flight as the
// relay's offered load (speleo-relay des --products FILE), one file per method and resolution.
#include <algorithm>
#include <sstream>

#include "mission_results.hpp"
#include "speleo/io/atomic_file.hpp"

namespace speleo::bench::mission_eval {
namespace {

/// `offered_s,class,robot_id,bytes` lines in time order (robots in id order at equal times).
std::string products_csv(std::vector<Message> messages, const std::string& data_class,
                         const std::string& what, const MissionResults& r) {
  std::stable_sort(messages.begin(), messages.end(), [](const Message& a, const Message& b) {
    return a.time_s < b.time_s || (a.time_s == b.time_s && a.robot < b.robot);
  });
  std::uint64_t total = 0;
  for (const Message& m : messages) total += m.bytes;
  std::ostringstream out;
  out.precision(12);
  out << "# speleo-bench evaluate --mission " << r.mission << " (" << r.world << "): " << what << ", "
      << messages.size() << " messages, " << total << " bytes, flight " << r.flight_s << " s\n"
      << "# offered_s,class,robot_id,bytes (speleo-relay des --products)\n";
  for (const Message& m : messages)
    out << m.time_s << ',' << data_class << ',' << m.robot << ',' << m.bytes << '\n';
  return out.str();
}

}  // namespace

void write_mission_products(const MissionResults& r, const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder);
  io::write_file_atomic(folder / "gmm_paper.csv",
                        products_csv(r.gmm_paper, "keyframe", "GMM keyframes, paper form (40 K + 28 B)", r));
  io::write_file_atomic(
      folder / "gmm_compact.csv",
      products_csv(r.gmm_compact, "keyframe", "GMM keyframes, compact form (68 + 17 K B)", r));
  for (const ResolutionResult& res : r.resolutions) {
    io::write_file_atomic(folder / ("og_" + res.label + ".csv"),
                          products_csv(res.og.messages, "og_changes",
                                       "OG change sets at " + res.label + " m (8 N + 24 B per frame)", r));
    io::write_file_atomic(
        folder / ("om_" + res.label + ".csv"),
        products_csv(res.om.messages, "octomap_changes",
                     "OctoMap change sets at " + res.label + " m (.ot stream per frame)", r));
  }
}

}  // namespace speleo::bench::mission_eval
