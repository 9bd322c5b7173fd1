#pragma once
/// @file
/// The player's core, without DDS: reads a recording (through its index when it has one, else
/// linearly) and hands each selected message to a sink at its recorded time, scaled by a rate
/// factor, within a time window, looping if asked, with pause and a step mode (one message per
/// Step() call) for tests. apps/replay connects the sink to raw DDS publishers.
///
/// Timing: message i is due at W0 + (t_i - t_first) / rate on the player's clock, where t_i is its
/// log time and W0 the time at which the pass's first message was sent (shifted by the time spent
/// paused). A message later than due is sent at once (the lag shows in stats()).
///
/// Precision (what tests/bench/recorder measures): the thread that calls Run() only waits and
/// hands messages to the sink; a read-ahead thread reads and decompresses the file into a bounded
/// queue, so that loading a chunk never delays a message. The wait sleeps on a condition variable
/// until `spin_ms` before the due time and then polls the clock (pacing kSpin), with the thread's
/// timer slack set to `timer_slack_ns` (the kernel's default, 50 us, lets a sleep end that much
/// late) and optionally at SCHED_FIFO priority `realtime_priority`, so that a loaded machine's
/// other threads cannot hold the player off the CPU at its due time. Without CAP_SYS_NICE (or
/// RLIMIT_RTPRIO) the priority is refused, reported in stats().notes, and playing goes on at the
/// normal priority. Thread settings are restored when Run() returns. The spin polls the given
/// Clock: with a clock that only moves when told (ManualClock), use step mode or pacing kSleep.
///
/// With `wake_ahead_ms` > 0 and an awake-window hook (SetAwakeWindowHook), the player announces
/// to the hook, for each due time, the window from that long before it to 1 ms after it, so that
/// the hook's owner keeps the CPUs awake then (apps/replay injects hpt::host::KeepCpusAwake): a
/// halted CPU wakes for the player's timer, and for the wake-ups its writes send to the
/// subscribers' reception threads on the other CPUs, late (on the 2-vCPU virtual machine here a
/// thread-to-thread hand-off of this schedule without DDS had an inter-arrival error p99 of
/// 0.62-1.06 ms, and 0.018-0.072 ms kept awake). The player itself does nothing to the host.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/time.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/topic_filter.h"

namespace hpt::recorder {

/// How the player waits for a message's due time.
enum class Pacing {
  kSleep,  ///< "sleep": a condition-variable wait until the due time (ends up to a scheduler wake-up late)
  kSpin,   ///< "spin": sleep until spin_ms before the due time, then poll the clock until it
};
std::span<const EnumName<Pacing>> EnumNames(Pacing);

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
  /// How to wait for the due time (see the file comment).
  Pacing pacing = Pacing::kSpin;
  /// With kSpin: the last part of each wait spent polling the clock, ms, [0, 50].
  double spin_ms = 0.5;
  /// Timer slack of the playing thread (PR_SET_TIMERSLACK), ns, [0, 1e9]; 0 leaves it as it is.
  int64_t timer_slack_ns = 1;
  /// SCHED_FIFO priority of the playing thread, [0, 99]; 0 = the normal (SCHED_OTHER) policy.
  int realtime_priority = 0;
  /// Bytes of messages read ahead by the read-ahead thread, MiB, [0, 4096]; 0 reads in the
  /// playing thread (a chunk's decompression then delays the message that needs it). Playing
  /// starts once half of it is filled (or the window is read whole), so the first due times
  /// never wait on a cold read.
  double read_ahead_mib = 64.0;
  /// How long before each due time the awake window announced to the awake-window hook opens,
  /// ms, [0, 50]; 0 = no windows (it closes 1 ms after the due time). The replay keeps every CPU
  /// the process may use awake in them (hpt::host::KeepCpusAwake: a SCHED_IDLE polling thread
  /// per CPU, and the PM QoS wake-up latency request): a halted CPU wakes the playing thread, and
  /// the subscribers' reception threads that its writes wake on the other CPUs, up to
  /// milliseconds late; CPUs kept busy all the time instead get a virtual machine's vCPUs
  /// preempted by its host. Without a hook it has no effect.
  double wake_ahead_ms = 0.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("rate", &rate);
    a->Visit("start_s", &start_s);
    a->Visit("end_s", &end_s);
    a->Visit("allow", &allow);
    a->Visit("deny", &deny);
    a->Visit("loop", &loop);
    a->Visit("step", &step);
    a->Visit("pacing", &pacing);
    a->Visit("spin_ms", &spin_ms);
    a->Visit("timer_slack_ns", &timer_slack_ns);
    a->Visit("realtime_priority", &realtime_priority);
    a->Visit("read_ahead_mib", &read_ahead_mib);
    a->Visit("wake_ahead_ms", &wake_ahead_ms);
  }
  /// Every bad field, by name. Errors: kInvalidConfig.
  Status Validate() const;
};

/// Counts of a Player.
struct PlayerStats {
  uint64_t sent = 0;        ///< messages handed to the sink
  uint64_t loops = 0;       ///< completed passes
  int64_t max_lateness_ns = 0;  ///< largest delay of a send past its due time
  /// Delay past the due time at which the wait ended (before the sink), ns: median and 99th
  /// percentile over every timed send (1 us resolution up to 50 ms, then 50 ms).
  int64_t lateness_p50_ns = 0;
  int64_t lateness_p99_ns = 0;
  /// True when the playing thread ran at SCHED_FIFO realtime_priority.
  bool realtime = false;
  /// What could not be applied (a refused priority or timer slack), "" when all was.
  std::string notes;
};

/// Plays one recording. Run() blocks; Pause/Resume/Step/Stop may be called from other threads.
class Player {
 public:
  /// Receives each message: its channel (topic, metadata "dds_type", "qos"), schema, payload.
  using Sink = std::function<Status(const MessageView& message)>;
  /// Receives, with wake_ahead_ms > 0, the window [from_ns, until_ns) on the monotonic clock
  /// (MonotonicNowNs) around each timed message's due time: from wake_ahead_ms before it to 1 ms
  /// after it. Called on the playing thread before it waits, windows in time order; it must
  /// return at once (KeepCpusAwake::During is lock-free).
  using AwakeWindowHook = std::function<void(TimeNs from_ns, TimeNs until_ns)>;

  /// Errors: kInvalidConfig.
  static Expected<std::unique_ptr<Player>> Create(McapReader* reader, const PlayerConfig& config, const Clock& clock,
                                                  Sink sink);
  ~Player();
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  /// Plays until the end (or forever with loop) or Stop(). Errors: the sink's first error, or the
  /// reader's (a damaged file: messages before the damage are played).
  Status Run();
  void Pause();
  void Resume();
  /// In step mode: allows `n` more messages.
  void Step(uint64_t n = 1);
  /// Ends Run() as soon as possible.
  void Stop();
  /// Installs the awake-window hook (see AwakeWindowHook); call before Run(). Null removes it.
  void SetAwakeWindowHook(AwakeWindowHook hook);
  PlayerStats stats() const;

 private:
  Player(McapReader* reader, PlayerConfig config, const Clock& clock, Sink sink);
  struct Pass;
  struct Queued;
  class ReadAhead;
  bool WaitUntilDue(TimeNs due_ns);  // false when stopped
  bool WaitForStep();                // false when stopped
  // Waits for and sends one message of a pass; false ends the pass (stopped or a sink error).
  bool Play(const MessageView& m, Pass* pass);
  Status PlayPass(const ReadFilter& window);
  void RecordLateness(TimeNs lateness_ns);  // with mutex_ held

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
  std::atomic<bool> interrupt_{false};  // Pause/Stop: ends a spin at once
  PlayerStats stats_;
  std::vector<uint32_t> lateness_us_;  // histogram, 1 us buckets; the last holds the overflow
  AwakeWindowHook awake_window_;  // called by WaitUntilDue with wake_ahead_ms > 0
};

}  // namespace hpt::recorder
