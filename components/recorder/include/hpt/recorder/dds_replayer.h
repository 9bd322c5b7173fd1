#pragma once
/// @file
/// The player's DDS shell: republishes a recording on its topics with raw (serialized) writers,
/// so that ordinary typed subscribers of the components receive the recorded CDR payloads as the
/// original publishers sent them.
///
/// Inputs: an MCAP file (channels with "dds_type" and "qos" metadata, as DdsRecorder writes them;
/// the schema name stands in for a missing "dds_type"). Outputs: one writer per selected channel,
/// on the channel's topic (+ topic_suffix) with the recorded type name and QoS. Before playing,
/// the domain is checked: a topic that already carries another type there is a clear error
/// (kInvalidArgument naming the topic and both types), never a silent non-match.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/time.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/player.h"

namespace hpt::recorder {

/// Settings of the DDS replayer (apps/replay's config file).
struct DdsReplayerConfig {
  /// Timing, window, filters, loop, step.
  PlayerConfig player;
  /// Appended to every topic name (tests); "" in production.
  std::string topic_suffix;
  /// Before playing, wait until every writer has this many matched readers, [0, 1000].
  int wait_for_readers = 0;
  /// How long to wait for them (and for discovery before the type check), s, [0, 600].
  double wait_s = 2.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("player", &player);
    a->Visit("topic_suffix", &topic_suffix);
    a->Visit("wait_for_readers", &wait_for_readers);
    a->Visit("wait_s", &wait_s);
  }
  /// Errors: kInvalidConfig naming each bad field.
  Status Validate() const;
};

/// Republishes one recording. Create() opens the file, checks the domain's types and creates the
/// writers; Run() plays.
class DdsReplayer {
 public:
  /// Errors: kInvalidConfig; the file's open/summary error; kInvalidArgument for a type conflict
  /// on the domain or a channel without a type name; writer creation errors (names topic, type).
  static Expected<std::unique_ptr<DdsReplayer>> Create(std::shared_ptr<framework::Participant> participant,
                                                       const std::string& path, const DdsReplayerConfig& config,
                                                       const Clock& clock = SteadyClock::Instance());
  ~DdsReplayer();

  /// Waits for readers (wait_for_readers), then plays. Errors: a publish failure naming the topic,
  /// a type conflict discovered while playing, reader errors.
  Status Run();
  /// The player, for Pause/Resume/Step/Stop from another thread.
  Player& player() { return *player_; }
  /// Topics that will be played (with suffix).
  std::vector<std::string> topics() const;

 private:
  DdsReplayer() = default;
  Status CheckDomainTypes() const;

  std::shared_ptr<framework::Participant> participant_;
  DdsReplayerConfig config_;
  std::unique_ptr<McapReader> reader_;
  std::unique_ptr<Player> player_;
  struct Writer {
    std::string topic;
    std::string type_name;
    std::unique_ptr<framework::RawPublisher> publisher;
  };
  std::map<std::string, Writer> writers_;  // by recorded topic
};

}  // namespace hpt::recorder
