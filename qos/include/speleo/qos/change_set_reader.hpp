#pragma once
/// @file change_set_reader.hpp
/// @brief The reader of one baseline method's change-set topic, as the robot agents (BaselineSubscriber)
/// and the mothership (BaselineReceiver) both read it: og -> speleo::OgChangeSet on idl::kOgChangeSets,
/// om -> speleo::OctomapChangeSet on idl::kOctomapChangeSets.

#include <functional>
#include <memory>
#include <string>

#include "speleo/baselines/map_method.hpp"
#include "speleo/idl/speleo.h"
#include "speleo/qos/participant.hpp"

namespace speleo::qos {

/// @brief One TopicReader on the topic of the method given; deletes it in the destructor.
class ChangeSetReader {
 public:
  using OgHandler = std::function<void(const speleo::OgChangeSet&)>;
  using OmHandler = std::function<void(const speleo::OctomapChangeSet&)>;

  /// Reads @p method's topic; each chunk goes to @p og or @p om (on Fast DDS's listener thread).
  /// @throws std::invalid_argument "<owner>: method must be og or om" for method gmm;
  ///         std::runtime_error when DDS refuses an entity.
  ChangeSetReader(Participant& participant, baselines::MapMethod method, OgHandler og, OmHandler om,
                  const std::string& owner);
  /// The same with one handler callable with either message type (a generic lambda).
  template <typename Handler>
  ChangeSetReader(Participant& participant, baselines::MapMethod method, Handler handler,
                  const std::string& owner)
      : ChangeSetReader(participant, method, OgHandler(handler), OmHandler(handler), owner) {}
  ~ChangeSetReader();
  ChangeSetReader(const ChangeSetReader&) = delete;
  ChangeSetReader& operator=(const ChangeSetReader&) = delete;

 private:
  class Readers;  // the TopicReader (change_set_reader.cpp), so the PubSubTypes stay out of this header
  std::unique_ptr<Readers> readers_;
};

}  // namespace speleo::qos
