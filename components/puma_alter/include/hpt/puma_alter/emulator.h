#pragma once
/// @file
/// The PUMA controller end of the ALTER link on a pseudo-terminal (the library behind
/// apps/puma_sim, also run in-process by the system tests).
///
/// It opens a pty master (posix_openpt), keeps the slave open itself so that a host closing
/// and reopening the device never hangs the master up, optionally links the slave at a chosen
/// path, answers DDCMP start-up, and then runs the ALTER cycle on an absolute grid
/// t_k = t_0 + k * cycle_ms of CLOCK_MONOTONIC (every wait is computed from that grid, so lateness
/// never accumulates): at t_k it starts STATUS k; cycle k ends when its CORRECTION has arrived
/// before deadline_k (alter_profile.h), or at deadline_k as a miss (AlterController::EndCycle).
///
/// Line model: output bytes leave at the configured rate, byte i of a message being due when its
/// 10 bit times have elapsed; no byte reaches the host before it is due. With `line_writes`
/// per_byte (the default) the loop wakes for every byte and writes it when it is due; with
/// per_message it wakes once per message (a STATUS, an ACK, a burst of garbage), `spin_us` before
/// its last byte is due, hands over every byte due by then in one piece and the rest as each falls
/// due while it spins to the last: the host completes the message at the same time with a few
/// hand-overs instead of one per byte and one wake-up instead of sixty. Input bytes are stamped with the time they would have finished arriving at that
/// rate (arrival_i = max(read time, arrival_{i-1}) + char time). A STATUS that cannot start
/// within `max_status_delay_ms` of t_k because the line is still busy is skipped.
///
/// Hand-over: bytes written to a pty master reach the slave's reader only after the kernel's
/// flip-buffer worker (a kworker at normal priority) has run, which a loaded machine delays by
/// milliseconds (measured up to 22 ms at load 7 on 2 cores). With `pty_input` inject (the
/// default) the emulator puts its bytes straight into the slave's input queue with TIOCSTI on the
/// slave it holds open (the call returns with the bytes readable by the host, no worker); this
/// needs CAP_SYS_ADMIN and falls back to writing the master, saying so once. The host's bytes
/// (CORRECTION) still come through the master and its worker.
///
/// Timing: the loop waits for the next event (cycle tick, write due, link timer, deadline) on an
/// absolute CLOCK_MONOTONIC timer (timerfd, TFD_TIMER_ABSTIME) together with the line's input,
/// wakes `spin_us` before a write and spins (polling the input) to its due time, under SCHED_FIFO
/// `realtime_priority` with its memory locked (`lock_memory`), on CPU `cpu` if set, as far as
/// the process may.
///
/// Entering ALTER (alter_entry). link_up, the default: the controller's program enters ALTER at
/// the first cycle of every DDCMP link session (each completed start-up), before that cycle's
/// STATUS is composed, so the host's first STATUS already reports ALTER, misses count only from
/// there, and a host that speaks only the reference's profile (no ENTER bit) can drive the arm;
/// a hold after too many misses lasts until the next start-up (the host restarts the link), a
/// console request (RequestEnter: apps/puma_sim's stdin command "enter"), or, the project's
/// extension, an ENTER correction (ControllerConfig::accept_enter). host: only ENTER (or the
/// console, or ControllerConfig::start_in_alter) enters ALTER, the behaviour before link_up.
///
/// Sampling and the correction's phase. The controller samples the arm `sample_lead_ms` before
/// it starts STATUS k at t_k (the STATUS carries that instant's joints and pose), and, with
/// `apply_at` deadline (the default), applies the CORRECTION of cycle k at deadline_k, the fixed
/// phase at which a trajectory generator takes its next set point, whenever within the deadline
/// its last byte arrived. At 38 400 bps deadline_k = t_k + 16.15 + 20 ms = t_{k+1} + 8.15 ms,
/// after STATUS k+1 was sampled and before STATUS k+2 is: the correction answering STATUS k is
/// seen in STATUS k+2, always: a constant lag of one correction between what the host last sent
/// and the pose it answers, 37.15 ms from the sampling of STATUS k (t_k - 1 ms) to the effect.
/// With `apply_at` arrival a correction is applied as soon as its last byte is in, so whether
/// STATUS k+1 shows it depends on when it landed (before or after t_{k+1} - lead).
///
/// Faults (config or InjectFault): a bad data CRC in STATUS k, a dropped STATUS, a delayed STATUS,
/// garbage bytes before STATUS, dropped CORRECTIONs (the controller ignores the next n), and a
/// line hang-up (the pty is closed for a while and a new one is linked at the same path).

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/puma_alter/alter_controller.h"
#include "hpt/puma_alter/ddcmp_link.h"
#include "hpt/core/realtime.h"

namespace hpt::puma_alter {

/// Kinds of injected fault.
enum class FaultKind { kBadCrc, kDropStatus, kDelayStatus, kGarbage, kDropCorrection, kHangUp };
std::span<const EnumName<FaultKind>> EnumNames(FaultKind);

/// One fault, applied when cycle `cycle` starts.
struct FaultSpec {
  FaultKind kind = FaultKind::kBadCrc;
  std::int64_t cycle = 0;   ///< cycle (counted from the emulator's start) of the STATUS it hits, >= 0
  int count = 1;            ///< kDropCorrection: how many corrections in a row, >= 1
  double delay_ms = 10.0;   ///< kDelayStatus: extra delay, ms, >= 0
  int garbage_bytes = 16;   ///< kGarbage: how many random bytes, >= 1
  double duration_ms = 400; ///< kHangUp: how long the line stays down, ms, >= 0

  template <typename A>
  void Serialize(A* a) {
    a->Visit("kind", &kind);
    a->Visit("cycle", &cycle);
    a->Visit("count", &count);
    a->Visit("delay_ms", &delay_ms);
    a->Visit("garbage_bytes", &garbage_bytes);
    a->Visit("duration_ms", &duration_ms);
  }
  Status Validate() const;
};

/// How paced output reaches the pty (see the line model above).
enum class LineWrites { kPerByte, kPerMessage };
std::span<const EnumName<LineWrites>> EnumNames(LineWrites);

/// Where the emulator's output enters the pty (see the hand-over above).
enum class PtyInput { kInject, kMaster };
std::span<const EnumName<PtyInput>> EnumNames(PtyInput);

/// How ALTER is entered (see the file comment).
enum class AlterEntry { kLinkUp, kHost };
std::span<const EnumName<AlterEntry>> EnumNames(AlterEntry);

/// When a CORRECTION that arrived in time is applied (see the file comment).
enum class ApplyAt { kDeadline, kArrival };
std::span<const EnumName<ApplyAt>> EnumNames(ApplyAt);

/// The emulator's configuration (YAML: the keys below).
struct EmulatorConfig {
  ControllerConfig controller;
  DdcmpLinkConfig ddcmp = AlterDdcmpDefaults();  ///< latest-value resending
  /// SCHED_FIFO priority of the Run() thread (1..99), 0 = normal scheduling. Needs
  /// CAP_SYS_NICE; when refused the loop runs at normal priority and says so once on stderr.
  int realtime_priority = kDefaultRealtimePriority;
  /// Lock the process's memory (mlockall) when Run() starts; refused without CAP_IPC_LOCK or an
  /// unlimited RLIMIT_MEMLOCK (said once on stderr, the loop runs on).
  bool lock_memory = true;
  /// Run the loop on this CPU (>= 0), -1 = any. The host's loop on the same CPU makes every
  /// hand-over a local wake-up (realtime.h); refused for a CPU the process may not use (said
  /// once on stderr, the loop runs on any CPU).
  int cpu = -1;
  /// Wake this long before each write and spin to its due time, us, 0..5000 (0, the default:
  /// sleep to the write; robot_link_bench uses 2000 with per_message). Waking from a sleep is late by up to the machine's scheduling latency (measured
  /// p99 0.3-0.5 ms on a loaded 2-core virtual machine), spinning is not; other events are
  /// computed on the grid and need no spin. Costs about spin_us of CPU per message written
  /// (one per cycle per_message: 7 % of a CPU at 2 ms; every byte per_byte).
  double spin_us = 0;
  std::string link_path;            ///< symlink to the pty slave ("" none), replaced atomically
  bool pace_line = true;            ///< model the line rate (false: bytes go out at once)
  /// See the line model. per_byte is the default; robot_link_bench sets per_message. (With
  /// per_message the live demo's playback once failed its 0.5 mm bound in half of its runs: the
  /// STATUS pose lagging one CORRECTION, which cumulative set points no longer count twice.)
  LineWrites line_writes = LineWrites::kPerByte;
  PtyInput pty_input = PtyInput::kInject;            ///< see the hand-over
  double max_status_delay_ms = 14;  ///< skip a STATUS that cannot start this soon after t_k, ms, >= 0
  std::vector<FaultSpec> faults;    ///< faults to inject
  std::uint64_t seed = 1;           ///< garbage bytes generator seed
  AlterEntry alter_entry = AlterEntry::kLinkUp;  ///< who enters ALTER (file comment)
  ApplyAt apply_at = ApplyAt::kDeadline;         ///< when a CORRECTION is applied (file comment)
  /// The arm is sampled this long before STATUS starts, ms, 0..14 (composing the STATUS; the
  /// reference gives no figure: 1 ms is the project's assumption of a plausible controller).
  double sample_lead_ms = 1.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("controller", &controller);
    a->Visit("ddcmp", &ddcmp);
    a->Visit("realtime_priority", &realtime_priority);
    a->Visit("lock_memory", &lock_memory);
    a->Visit("cpu", &cpu);
    a->Visit("spin_us", &spin_us);
    a->Visit("link_path", &link_path);
    a->Visit("pace_line", &pace_line);
    a->Visit("line_writes", &line_writes);
    a->Visit("pty_input", &pty_input);
    a->Visit("max_status_delay_ms", &max_status_delay_ms);
    a->Visit("faults", &faults);
    a->Visit("seed", &seed);
    a->Visit("alter_entry", &alter_entry);
    a->Visit("apply_at", &apply_at);
    a->Visit("sample_lead_ms", &sample_lead_ms);
  }
  Status Validate() const;
};

/// A consistent copy of the emulator's state, for tests and logs.
struct EmulatorSnapshot {
  std::int64_t cycle = -1;             ///< last ALTER cycle ended
  models::PumaJoints joints = models::PumaJoints::Zero();
  Pose X_W_F = Pose::Identity();       ///< the true flange pose
  bool link_running = false;
  bool in_alter = false;
  bool error = false;
  int consecutive_missed = 0;
  std::uint64_t total_missed = 0;      ///< misses since ALTER was last entered
  std::uint64_t all_missed = 0;        ///< misses since start
  std::uint64_t moves = 0;             ///< cycles in which the arm moved
  std::uint64_t refusals = 0;          ///< corrections refused (limits, singularity)
  std::uint64_t clamps = 0;            ///< corrections clamped to the per-cycle limits
  std::uint64_t holds = 0;             ///< times the controller held the arm after misses
  std::uint64_t entries = 0;           ///< times ALTER was entered (by the program or by ENTER)
  std::uint64_t program_entries = 0;   ///< of them by the program (link up, console)
  std::uint64_t statuses_sent = 0;
  std::uint64_t statuses_skipped = 0;  ///< line still busy at the cycle start
  std::uint64_t corrections_valid = 0;
  std::uint64_t corrections_late = 0;  ///< arrived after their deadline
  std::uint64_t corrections_stale = 0; ///< echoed an older cycle
  std::uint64_t hangups = 0;
  /// Slack of the CORRECTIONs of their own cycle: deadline minus arrival, ns (min and the sum
  /// over `margin_count` of them; negative = late).
  TimeNs min_margin_ns = 0;
  double sum_margin_ns = 0;
  std::uint64_t margin_count = 0;
  /// The last late CORRECTIONs: cycle, slack (negative, ns), and when the emulator read it
  /// relative to the end of its STATUS (ns): a large value is a delay before the host's answer
  /// reached the emulator (host or pseudo-terminal scheduling), not line time.
  struct Late {
    std::int64_t cycle;
    TimeNs margin_ns;
    TimeNs read_after_status_ns;
  };
  std::vector<Late> late_log;
  std::uint64_t naks_sent = 0;
  std::uint64_t naks_received = 0;
  std::uint64_t retransmissions = 0;
  std::uint64_t unacked_dropped = 0;   ///< STATUS forgotten on NAK, their number reused by a newer one
  std::uint64_t link_restarts = 0;     ///< DDCMP start-ups completed
  std::string last_refusal;
  std::string slave_path;
};

/// Called in the emulator thread after every cycle with the cycle's report and the state.
using CycleObserver = std::function<void(std::int64_t cycle, const CycleReport&, const EmulatorSnapshot&)>;

/// When the last byte of a STATUS went to the line (for benchmarks that split the host's cycle
/// jitter into the emulator's lateness and the transfer to the host).
struct StatusWrite {
  std::int64_t cycle = 0;  ///< cycle of the STATUS
  TimeNs due_ns = 0;       ///< when its last byte is due by the line model (CLOCK_MONOTONIC)
  TimeNs written_ns = 0;   ///< when write() of its last byte returned (CLOCK_MONOTONIC)
  TimeNs sampled_ns = 0;   ///< when the arm it reports was sampled (grid: t_k - sample_lead_ms)
};
using StatusWriteObserver = std::function<void(const StatusWrite&)>;

/// The emulated controller on a pseudo-terminal.
class PumaEmulator {
 public:
  /// Validates, opens the pty and links it. Errors: kInvalidConfig, kIoError (pty, symlink).
  static Expected<std::unique_ptr<PumaEmulator>> Create(const EmulatorConfig& config);

  /// The same controller on a connected stream descriptor instead of a pty (one end of a
  /// socketpair; the emulator owns and closes it): a peer link for benchmarks that measure what
  /// the pseudo-terminal adds. `link_path` must be empty and no hang-up fault can be injected
  /// (there is no device to reopen). Errors: kInvalidConfig (also for those two), kInvalidArgument
  /// for a negative descriptor.
  static Expected<std::unique_ptr<PumaEmulator>> CreateOnPeer(const EmulatorConfig& config, int fd);
  ~PumaEmulator();

  /// The device the host should open (the link path if set, else the slave; "" on a peer).
  std::string device_path() const;

  /// Runs the loop in the calling thread until `stop` becomes true (checked at least every 5 ms).
  void Run(const std::atomic<bool>& stop);

  /// Schedules a fault (thread-safe); `cycle` < 0 means "at the next cycle".
  void InjectFault(FaultSpec fault);

  /// The console: the program enters ALTER before the next STATUS is sampled (as at link-up:
  /// clears a hold's error; refused without arm power), or leaves it (thread-safe).
  void RequestEnter();
  void RequestLeave();

  /// Called after each cycle; set before Run.
  void SetCycleObserver(CycleObserver observer) { observer_ = std::move(observer); }
  /// Called after the last byte of each STATUS is written; set before Run.
  void SetStatusWriteObserver(StatusWriteObserver observer);

  /// Thread-safe copy of the state.
  EmulatorSnapshot Snapshot() const;

 private:
  explicit PumaEmulator(const EmulatorConfig& config, AlterController controller);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  CycleObserver observer_;
};

}  // namespace hpt::puma_alter
