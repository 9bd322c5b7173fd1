#pragma once
/// @file
/// The adapter's link driver: the serial device, DDCMP and the ALTER adapter algorithm in one
/// loop (the thread the DDS shell or apps/alter_adapter runs). It opens the device, brings DDCMP
/// up (STRT until STACK, then ACK), answers every STATUS with the cycle's CORRECTION, asks with a
/// REP when a STATUS shows two CORRECTIONs unacknowledged, restarts DDCMP when the link
/// fails, and reopens the device after the line went away. On Stop it sends LEAVE and waits for
/// a STATUS out of ALTER (or leave_timeout_ms) before closing.
///
/// One cycle: STATUS read -> robot state out (the state callback: it triggers the camera) ->
/// while AlterAdapter::AwaitsFreshCommand(), wait for the screw of this cycle's image, at most
/// AlterAdapter::wait_budget_ns() after the STATUS -> CORRECTION written -> correction callback.
///
/// Threads: Run() in one thread; SetScrew/SetSetPoint/WriterGone/Stop/Stats from any thread.

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "hpt/puma_alter/alter_adapter.h"
#include "hpt/puma_alter/ddcmp_link.h"
#include "hpt/core/realtime.h"
#include "hpt/puma_alter/serial_port.h"

namespace hpt::puma_alter {

/// The link driver's configuration.
struct AdapterLinkConfig {
  std::string device = "/dev/ttyS0";   ///< serial device (or the emulator's link path)
  AdapterConfig adapter;
  DdcmpLinkConfig ddcmp = AlterDdcmpDefaults();  ///< latest-value resending
  /// SCHED_FIFO priority of the Run() thread (1..99), 0 = normal scheduling. Needs
  /// CAP_SYS_NICE; when refused the loop runs at normal priority and says so once on stderr
  /// (realtime.h).
  int realtime_priority = kDefaultRealtimePriority;
  /// Lock the process's memory (mlockall) when Run() starts; refused without CAP_IPC_LOCK or an
  /// unlimited RLIMIT_MEMLOCK, with a note on stderr.
  bool lock_memory = true;
  /// Pin the Run() thread to this CPU (-1: no pinning). Pinning both ends of a link to one CPU
  /// makes every hand-over a local wake-up (realtime.h).
  int cpu = -1;
  double reconnect_interval_ms = 100;  ///< retry period while the device is gone, ms, > 0
  double leave_timeout_ms = 500;       ///< wait for the controller to leave ALTER on Stop, ms, >= 0

  template <typename A>
  void Serialize(A* a) {
    a->Visit("device", &device);
    a->Visit("adapter", &adapter);
    a->Visit("ddcmp", &ddcmp);
    a->Visit("realtime_priority", &realtime_priority);
    a->Visit("lock_memory", &lock_memory);
    a->Visit("cpu", &cpu);
    a->Visit("reconnect_interval_ms", &reconnect_interval_ms);
    a->Visit("leave_timeout_ms", &leave_timeout_ms);
  }
  Status Validate() const;
};

/// Counters of the driver.
struct AdapterLinkStats {
  std::uint64_t statuses = 0;         ///< STATUS messages answered
  std::uint64_t statuses_skipped = 0; ///< older STATUS in a batch, not answered
  std::uint64_t commands_used = 0;
  std::uint64_t stale_commands = 0;   ///< cycles whose command was too old (zero correction sent)
  std::uint64_t same_cycle = 0;       ///< cycles answered with the screw of their own image
  std::uint64_t waits_expired = 0;    ///< waits for this cycle's screw that ran out
  /// Screws (or set points) that came for their cycle after its CORRECTION was decided.
  std::uint64_t late_commands = 0;
  TimeNs wait_budget_ns = 0;          ///< the wait of the last cycle (AlterAdapter::wait_budget_ns)
  std::uint64_t reconnects = 0;       ///< device reopened after the line went away
  std::uint64_t link_starts = 0;      ///< DDCMP start-ups begun
  std::uint64_t naks_sent = 0;
  std::uint64_t reps_sent = 0;
  std::uint64_t retransmissions = 0;
  std::uint64_t decode_errors = 0;    ///< bad STATUS payloads
  CommandCounts commands;             ///< the command checks: accepted, refused per reason
  bool link_up = false;
  bool in_alter = false;
  std::string last_error;             ///< the last device error (line went away, reopen failed)
};

/// Per-cycle timing, for benchmarks: STATUS reception time, the adapter's processing time (from
/// the read that completed STATUS to the CORRECTION handed to the device, less the wait) and the
/// time it waited for this cycle's screw.
struct AdapterCycleTiming {
  TimeNs status_rx_ns = 0;
  TimeNs processing_ns = 0;
  TimeNs wait_ns = 0;
};

/// One CORRECTION as it left, for diagnostics (the DDS shell publishes it as
/// msg::CorrectionReport).
struct CorrectionSample {
  TimeNs sent_ns = 0;        ///< handed to the device, adapter clock
  TimeNs wait_ns = 0;        ///< waited for this cycle's screw
  std::uint32_t cycle = 0;   ///< unwrapped controller cycle
  AdapterCycle cycle_result; ///< the state, the correction and the command it came from
};

/// The driver.
class AdapterLink {
 public:
  /// Validates the configuration (kInvalidConfig) and opens the device (the serial errors of
  /// serial_port.h: missing device, permission, not a tty, unsupported baud rate).
  static Expected<std::unique_ptr<AdapterLink>> Open(const AdapterLinkConfig& config);

  /// Runs until Stop(); leaves ALTER cleanly before returning.
  void Run();
  /// Asks Run() to leave ALTER and return.
  void Stop() { stop_.store(true); }

  /// AlterAdapter::SetScrew under the lock (received_ns is set here if 0): nothing when
  /// accepted, else what was wrong (counted in Stats().commands).
  std::optional<CommandProblem> SetScrew(ScrewCommand cmd);
  /// AlterAdapter::SetSetPoint under the lock, as SetScrew.
  std::optional<CommandProblem> SetSetPoint(SetPointCommand cmd);
  /// AlterAdapter::WriterGone under the lock.
  void WriterGone(const CommandSource& source);

  /// Called in the Run() thread for every STATUS answered (after its CORRECTION is written).
  void SetStateCallback(std::function<void(const RobotStateSample&)> cb) { on_state_ = std::move(cb); }
  /// Called in the Run() thread after each CORRECTION is written.
  void SetTimingCallback(std::function<void(const AdapterCycleTiming&)> cb) { on_timing_ = std::move(cb); }
  /// Called in the Run() thread after each CORRECTION is written.
  void SetCorrectionCallback(std::function<void(const CorrectionSample&)> cb) { on_correction_ = std::move(cb); }

  AdapterLinkStats Stats() const;

 private:
  AdapterLink(const AdapterLinkConfig& config, AlterAdapter adapter, SerialPort port);
  void StartLink(TimeNs now);
  bool Reconnect();
  void HandleBatch(const std::vector<std::vector<std::uint8_t>>& payloads, TimeNs rx_ns, std::vector<std::uint8_t>* tx);

  AdapterLinkConfig config_;
  AlterAdapter adapter_;
  SerialPort port_;
  DdcmpLink link_;
  DdcmpStreamDecoder decoder_;
  std::atomic<bool> stop_{false};
  bool last_in_alter_ = false;
  mutable std::mutex mu_;  // guards adapter_ commands and stats_
  std::condition_variable command_cv_;  // a command arrived (SetScrew/SetSetPoint)
  AdapterLinkStats stats_;
  std::optional<CorrectionSample> pending_correction_;  // written with the next tx, reported after
  std::vector<std::uint8_t> payload_;  // the CORRECTION payload, reused every cycle
  std::function<void(const RobotStateSample&)> on_state_;
  std::function<void(const AdapterCycleTiming&)> on_timing_;
  std::function<void(const CorrectionSample&)> on_correction_;
};

}  // namespace hpt::puma_alter
