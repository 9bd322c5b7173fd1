#pragma once
/// @file
/// The player's core, without DDS: reads a recording (through its index when it has one, else
/// linearly) and hands each selected message to a sink at its recorded time, scaled by a rate
/// factor, within a time window, looping if asked, with pause and a step mode (one message per
/// Step() call) for tests. apps/replay connects the sink to raw DDS publishers.
///
/// Timing: message i is due at W0 + (t_i - t_first) / rate on the player's clock, where t_i is its
/// log time and W0 the time at which the pass's first message was sent (shifted by the time spent
/// paused). A
/// message later than due is sent at once (the lag shows in stats().max_lateness_ns).

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/time.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/topic_filter.h"

namespace hpt::recorder {

/// Settings of a Player (the `player` section of apps/replay's config).
struct PlayerConfig {
  /// Speed factor, (0, 1000]: 2 plays twice as fast; ignored in step mode.
  double rate = 1.0;
  /// Window start, s after the first message of the recording, >= 0.
  double start_s = 0.0;
  /// Window end, s after the first message; 0 = to the end. Must exceed start_s when set.
  double end_s = 0.0;
  /// Topics to play (patterns; empty = all).
  std::vector<std::string> allow;
  /// Topics not to play (patterns).
  std::vector<std::string> deny;
  /// Start again from the window start after the last message.
  bool loop = false;
  /// Send one message per Step() instead of by time.
  bool step = false;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("rate", &rate);
    a->Visit("start_s", &start_s);
    a->Visit("end_s", &end_s);
    a->Visit("allow", &allow);
    a->Visit("deny", &deny);
    a->Visit("loop", &loop);
    a->Visit("step", &step);
  }
  /// Every bad field, by name. Errors: kInvalidConfig.
  Status Validate() const;
};

/// Counts of a Player.
struct PlayerStats {
  uint64_t sent = 0;        ///< messages handed to the sink
  uint64_t loops = 0;       ///< completed passes
  int64_t max_lateness_ns = 0;  ///< largest delay of a send past its due time
};

/// Plays one recording. Run() blocks; Pause/Resume/Step/Stop may be called from other threads.
class Player {
 public:
  /// Receives each message: its channel (topic, metadata "dds_type", "qos"), schema, payload.
  using Sink = std::function<Status(const MessageView& message)>;

  /// Errors: kInvalidConfig.
  static Expected<std::unique_ptr<Player>> Create(McapReader* reader, const PlayerConfig& config, const Clock& clock,
                                                  Sink sink);

  /// Plays until the end (or forever with loop) or Stop(). Errors: the sink's first error, or the
  /// reader's (a damaged file: messages before the damage are played).
  Status Run();
  void Pause();
  void Resume();
  /// In step mode: allows `n` more messages.
  void Step(uint64_t n = 1);
  /// Ends Run() as soon as possible.
  void Stop();
  PlayerStats stats() const;

 private:
  Player(McapReader* reader, PlayerConfig config, const Clock& clock, Sink sink);
  bool WaitUntilDue(TimeNs due_ns);  // false when stopped
  bool WaitForStep();                // false when stopped

  McapReader* reader_;
  PlayerConfig config_;
  TopicFilter filter_;
  const Clock& clock_;
  Sink sink_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool paused_ = false;
  bool stopped_ = false;
  uint64_t steps_ = 0;
  TimeNs paused_at_ = 0;
  TimeNs pause_total_ = 0;
  PlayerStats stats_;
};

}  // namespace hpt::recorder
