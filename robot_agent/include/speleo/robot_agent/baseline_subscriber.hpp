#pragma once
/// @file baseline_subscriber.hpp
/// @brief Takes peers' OG or OM change-set chunks from the method's topic, validates and reassembles them
/// (idl::ChangeSetAssembler) and hands each chunk's voxels to the owner, on the DDS listener thread.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>

#include "speleo/baselines/map_method.hpp"
#include "speleo/idl/change_set_message.hpp"
#include "speleo/qos/change_set_reader.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::robot_agent {

struct BaselineSubscriberOptions {
  baselines::MapMethod method = baselines::MapMethod::kOg;  ///< og or om
  double resolution = 0.1;
  std::optional<std::uint32_t> ignore_robot_id;  ///< normally this robot's own id
};

/// Counters (stats.json "baseline").
struct BaselineSubscriberStats {
  idl::AssemblerStats assembler;
  std::uint64_t ignored_own = 0;
  std::map<std::string, std::uint64_t> rejected_by_reason;
};

class BaselineSubscriber {
 public:
  /// Called for every accepted chunk: its sender, its validated voxels (mission lattice), and whether it
  /// completed its change set.
  using Handler = std::function<void(std::uint32_t robot_id, std::span<const occupancy::KeyedLogOdds> voxels,
                                     bool set_complete)>;

  /// @throws std::invalid_argument for method gmm, std::runtime_error when DDS refuses an entity.
  BaselineSubscriber(qos::Participant& participant, const BaselineSubscriberOptions& options,
                     Handler handler);
  ~BaselineSubscriber();
  BaselineSubscriber(const BaselineSubscriber&) = delete;
  BaselineSubscriber& operator=(const BaselineSubscriber&) = delete;

  [[nodiscard]] BaselineSubscriberStats stats() const;

 private:
  template <typename Msg>
  void on_chunk(const Msg& chunk);

  BaselineSubscriberOptions options_;
  Handler handler_;
  mutable std::mutex mutex_;
  idl::ChangeSetAssembler assembler_;
  BaselineSubscriberStats stats_;
  // Last: destroyed first, so no callback reaches a dead member.
  std::unique_ptr<qos::ChangeSetReader> reader_;
};

}  // namespace speleo::robot_agent
