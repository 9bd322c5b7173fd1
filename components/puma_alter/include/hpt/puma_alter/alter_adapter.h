#pragma once
/// @file
/// The server-PC side of ALTER, as a plain algorithm (no I/O, no threads, no DDS): every STATUS
/// becomes a robot state sample and the cycle's CORRECTION.
///
/// Inputs: the latest commanded flange screw (v in mm/s, w in deg/s, in the flange frame F or in
/// W) or the latest path set point (an absolute X_W_T or X_W_F target), each stamped with the
/// time the adapter received it on its own monotonic clock. Outputs per STATUS: a
/// RobotStateSample stamped at the estimated instant the controller sampled the arm (below), and
/// a CORRECTION echoing the STATUS cycle.
///
/// Robot state stamps. The controller samples the arm, starts STATUS sampling_lead_ms later, and
/// the STATUS's last byte is on the line its line time after that (16.15 ms for 62 bytes at
/// 38 400 bps 8N1, status_line_ms to override); the adapter reads it later still by the serial
/// driver's hand-over. The stamp is the sampling instant estimated from the phase estimate of
/// the end of STATUS (the earliest reception of the last kPhaseWindow cycles on the 28 ms grid,
/// below): stamp = end-of-STATUS estimate - status line time - sampling_lead_ms. So the stamps
/// lie on the controller's grid, 28 ms apart, without the reception's jitter; the estimate is
/// late by the smallest hand-over delay of the window (tens of microseconds on a pseudo-terminal
/// with injected input, a USB adapter's latency timer on real hardware: fold that into
/// sampling_lead_ms). A command is still aged against the STATUS reception.
/// Before any command arrives, and whenever the latest one is older than max_command_age_ms at
/// the STATUS reception (default: one cycle), the correction is zero: the arm never moves on a
/// stale command.
///
/// Same-cycle answers. The vision client's camera is triggered by the robot state of a STATUS,
/// so the screw computed from that image arrives a few ms after the STATUS. A cycle is therefore
/// split in two: BeginCycle (at STATUS: the robot state, published at once) and FinishCycle (the
/// CORRECTION). While the latest command is a screw from an earlier image (capture_ns older than
/// this STATUS), AwaitsFreshCommand() is true and the link driver waits up to CommandWaitNs() for
/// the screw of this cycle's image before it finishes the cycle with whatever it then holds. The
/// wait is bounded so that the CORRECTION still reaches the controller 1 ms before its deadline
/// (alter_profile.h: at 38 400 bps the CORRECTION takes 9.90 ms of the 20 ms); so capture ->
/// CORRECTION is the vision latency instead of one whole cycle more. A path set point computed
/// for a robot state (status_ns = that state's stamp) is waited for the same way: playback sends
/// one set point per robot state, and the CORRECTION of each STATUS takes the set point of that
/// STATUS. Without the wait, a set point that sometimes beats the CORRECTION and sometimes not
/// makes the arm hold one cycle and double-step the next (a jerk of one set-point spacing, about
/// 1.2 mm at playback speed).
///
/// The deadline runs from the end of STATUS on the line, which the adapter sees late by however
/// long the serial driver took to hand the bytes over. So the wait ends at a fixed phase of the
/// controller's cycle, not at a fixed time after reception: the earliest reception of the last
/// kPhaseWindow cycles (reception minus cycle x cycle_ms, minimised) estimates the end of
/// STATUS of each cycle, and the wait ends CommandWaitNs() after that estimate
/// (CommandWaitUntilNs). A STATUS received 5 ms late leaves 3 ms of an 8 ms wait; one received
/// 8 ms late is answered at once.
///
/// The wait can follow the link (adaptive_wait, off by default). The adapter knows when each
/// cycle began (the phase
/// estimate above) and when the screw of that cycle's image arrived, so it keeps the arrival
/// delays of the last kDelayWindow screws (and set points) that came for the cycle still open,
/// and waits for the second latest of them plus command_wait_margin_ms, at least
/// command_wait_ms and never past the deadline's limit (AdapterConfig::CommandWaitLimitNs: at
/// 38 400 bps 9.10 ms). On one host the loop answers within about 3 ms and the wait stays
/// command_wait_ms; over a slow link it grows towards the limit instead of answering the
/// cycles whose screw comes after command_wait_ms with the screw of the image before. Taking
/// the second latest lets one straggler (a sample the link repaired late) pass without raising
/// the wait. The price is the guard: at the limit a CORRECTION reaches the controller 1 ms
/// before its deadline instead of 2.1 ms, and a late screw only reuses the previous one while a
/// missed deadline is a zero correction (five in a row hold the arm); measured on a loaded
/// two-core machine, one-host sessions then missed deadlines, so it is for a quiet server PC.
///
/// Screw to correction (first order over one cycle of dt = cycle_ms): d = v dt, r = w dt, sent in
/// tool mode for a flange-frame screw (X' = X C, C = (exp([r]x), d)) and in world mode for a
/// world-frame screw. Both are scaled (direction kept) to step_margin times the per-cycle limits,
/// so the controller never has to clamp; screws are sent in incremental mode.
///
/// Set points are sent in cumulative mode (world frame: the whole offset from the nominal
/// location, where ALTER was entered), because the STATUS of the next cycle does not show the
/// last CORRECTION yet: the deadline runs from the end of STATUS (16.1 ms on the line at
/// 38 400 bps) and so past the next cycle's start, and a controller that applies corrections at
/// their deadline (the emulator's default) applies it after the next STATUS was sampled; one
/// that applies them on arrival does so for some and not others. An incremental "target minus
/// STATUS pose" would then count it twice; a cumulative target does not depend on which
/// corrections the STATUS shows. The step from the last target
/// (the STATUS pose for the first) is limited as above. The nominal location is the pose of the
/// first STATUS in ALTER after one out of it, or after the link's start-up (Reset) when the
/// controller's program enters ALTER at every start-up (controller_enters_on_link_up); no motion
/// is sent before it. Otherwise an adapter that meets a controller already in ALTER does not
/// know it and sends set points incrementally from the STATUS pose.
///
/// Command checks. Every screw and set point is checked when it arrives (SetScrew,
/// SetSetPoint), before it touches the adapter's state; a refused command leaves the one held
/// before in place (which ages out as usual, after which the arm holds: a zero correction), is
/// counted per reason (CommandCounts) and is described (CommandProblem) for the caller's log.
/// The checks, in this order, the first failure counted:
///  1. Source. The first writer whose command the adapter accepts while the controller is in
///     ALTER is latched, one per command kind (one screw writer, one set-point writer: teaching
///     and playback are different writers); a command of that kind from any other writer is
///     refused (kOtherWriter) until the latched writer is gone (WriterGone: the DDS shell calls
///     it when the writer unmatches, i.e. it was deleted or its participant's lease expired) or
///     a STATUS out of ALTER is seen. Out of ALTER nothing is latched (nothing moves the arm
///     there). Without DDS Security a writer's GUID is not authenticated: this rule stops a
///     second, stray commander (a forgotten test tool, a replay, a second client on the domain),
///     not an attacker.
///  2. Finite values (kNonFinite): every component of v_mm_s, w_deg_s, and of the set point's
///     X_W_target (translation and rotation).
///  3. A rotation (kNotARotation): the set point's rotation must be orthonormal with determinant
///     +1 (|R^T R - I| <= 1e-6 in every entry), which a pose built from a zero or non-unit
///     quaternion is not.
///  4. Stamps, when given (capture_ns of a screw, put on the adapter's clock by the vision
///     client; status_ns of a set point, echoing a robot state's stamp): refused when later than
///     the reception by more than max_future_stamp_ms (kFutureStamp: no image is taken after its
///     screw arrived) or older than the reception by more than max_stamp_age_ms (kStaleStamp: a
///     screw from an old image, a replayed recording).
/// A held command's age is checked again at every cycle, as before: it counts only when received
/// by the decision time and at most max_command_age_ms before the STATUS (else stale_command,
/// a zero correction). ClampCorrection zeroes any non-finite correction, and the encoder sends
/// NaN as zero, as two last lines of defence.

#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include "hpt/core/config.h"
#include "hpt/core/time.h"
#include "hpt/puma_alter/alter.h"
#include "hpt/puma_alter/alter_profile.h"

namespace hpt::puma_alter {

/// Robot state flag bits, the same values as hpt::msg::kRobot* in idl/robot.idl.
constexpr std::uint32_t kStateInAlter = 1;
constexpr std::uint32_t kStateArmPower = 2;
constexpr std::uint32_t kStateError = 4;
constexpr std::uint32_t kStateLimitHit = 8;
constexpr std::uint32_t kStateLinkUp = 16;

/// The adapter's configuration.
struct AdapterConfig {
  AlterProfileConfig profile;
  double max_command_age_ms = 28.0;  ///< a command older than this at STATUS is stale, ms, > 0
  /// A stamped command whose stamp is older than its reception by more than this is refused, ms,
  /// > 0 (the image or robot state it was computed for is too old to act on).
  double max_stamp_age_ms = 100.0;
  /// A stamped command whose stamp is later than its reception by more than this is refused,
  /// ms, >= 0.
  double max_future_stamp_ms = 1.0;
  /// Longest wait after STATUS for the screw of this cycle's image, ms, >= 0 (0: answer at once).
  /// Bounded at run time by the deadline (CommandWaitNs).
  double command_wait_ms = 8.0;
  /// Let the wait grow past command_wait_ms to the second latest of the recent screws' arrival
  /// delays plus command_wait_margin_ms, up to the deadline's limit (file comment). Off by
  /// default: it leaves the CORRECTION 1 ms of guard instead of 2.1 ms, which a loaded machine
  /// does not always keep (missed deadlines, and after five in a row the controller holds).
  bool adaptive_wait = false;
  /// Added to the observed arrival delay by the adaptive wait, ms, >= 0.
  double command_wait_margin_ms = 0.5;
  double step_margin = 0.99;         ///< fraction of the per-cycle limits used, (0, 1]
  /// Send ENTER (the project's extension of the mode word) while the controller is not in
  /// ALTER. A controller whose program enters ALTER itself (the emulator's default) needs it
  /// only to clear a hold without a link restart.
  bool auto_enter = true;
  /// The controller's program enters ALTER at every DDCMP start-up (the emulator's alter_entry
  /// link_up), so the first STATUS in ALTER after the adapter's link start shows the nominal
  /// location of cumulative set points. Off: only a STATUS in ALTER after one out of it does.
  bool controller_enters_on_link_up = true;
  /// Stamp robot states at the estimated sampling instant (file comment); off: at reception.
  bool stamp_at_sampling = true;
  /// The controller samples the arm this long before STATUS starts, ms, 0..14 (the emulator's
  /// sample_lead_ms; no figure for a PUMA is known, 1 ms is the project's assumption).
  double sampling_lead_ms = 1.0;
  /// Line time of STATUS, ms, 0..100; 0: from the profile's rate (62 bytes of 10 bits: 16.15 ms at
  /// 38 400 bps, 32.29 ms at 19 200).
  double status_line_ms = 0;
  /// X_F_T, the tool (torch tip) in the flange frame, for X_W_T set points: x, y, z (mm), yaw,
  /// pitch, roll (deg).
  std::array<double, 6> tool_f_t{0, 0, 0, 0, 0, 0};

  template <typename A>
  void Serialize(A* a) {
    a->Visit("profile", &profile);
    a->Visit("max_command_age_ms", &max_command_age_ms);
    a->Visit("max_stamp_age_ms", &max_stamp_age_ms);
    a->Visit("max_future_stamp_ms", &max_future_stamp_ms);
    a->Visit("command_wait_ms", &command_wait_ms);
    a->Visit("adaptive_wait", &adaptive_wait);
    a->Visit("command_wait_margin_ms", &command_wait_margin_ms);
    a->Visit("step_margin", &step_margin);
    a->Visit("auto_enter", &auto_enter);
    a->Visit("controller_enters_on_link_up", &controller_enters_on_link_up);
    a->Visit("stamp_at_sampling", &stamp_at_sampling);
    a->Visit("sampling_lead_ms", &sampling_lead_ms);
    a->Visit("status_line_ms", &status_line_ms);
    a->Visit("tool_f_t", &tool_f_t);
  }
  Status Validate() const;

  /// The wait actually used, ns: command_wait_ms, but never more than the deadline leaves after
  /// the CORRECTION's line time and a 1 ms guard (at 19 200 bps nothing is left: 0).
  TimeNs CommandWaitNs() const;
  /// The STATUS line time used for the stamps, ns (status_line_ms, or from the rate).
  TimeNs StatusLineNs() const;
  /// From the sampling instant to the end of STATUS on the line, ns: line time + sampling lead.
  TimeNs SamplingBeforeEndNs() const;
  /// The longest wait the deadline allows, ns: the deadline less the CORRECTION's line time and a
  /// 1 ms guard (9.10 ms at 38 400 bps, 0 at 19 200 bps).
  TimeNs CommandWaitLimitNs() const;
};

/// The writer a command came from: the DDS writer's GUID (framework::WriterGuid, 16 bytes). All
/// zero: not from DDS (an in-process source, such as the adapter app's test pattern).
using CommandSource = std::array<std::uint8_t, 16>;

/// A command source as hex digits, the 12-byte GUID prefix and the entity id apart:
/// "010f78fdad1d8bf800000000.00000603" (for log lines).
std::string ToString(const CommandSource& source);

/// Why a command was refused (see the file comment, "Command checks").
enum class CommandRefusal {
  kOtherWriter,    ///< not from the writer latched for its kind
  kNonFinite,      ///< a NaN or infinite component
  kNotARotation,   ///< a set point whose rotation is not orthonormal with determinant +1
  kFutureStamp,    ///< stamped later than its reception by more than max_future_stamp_ms
  kStaleStamp,     ///< stamped earlier than its reception by more than max_stamp_age_ms
};

/// A short name of the reason ("other writer", "non-finite", ...).
const char* ToString(CommandRefusal reason);

/// What was wrong with a refused command.
struct CommandProblem {
  CommandRefusal reason = CommandRefusal::kNonFinite;
  const char* field = "";  ///< the command's field: "v_mm_s[1]", "X_W_target.rotation", "capture_ns"
  /// The offending value: the component (kNonFinite), the largest |R^T R - I| entry or the
  /// determinant when negative (kNotARotation), the stamp minus the reception in ms (stamps).
  double value = 0;
  CommandSource writer{};   ///< the refused command's source
  CommandSource latched{};  ///< kOtherWriter: the latched writer
  double bound = 0;         ///< stamps: the bound exceeded, ms
  /// "v_mm_s[1] = nan (non-finite)", or the stamp's age and its bound, or the two writers.
  std::string ToString() const;
};

/// Counts of the command checks since the adapter was made (never reset).
struct CommandCounts {
  std::uint64_t accepted = 0;        ///< commands that passed every check
  std::uint64_t other_writer = 0;    ///< refused: not the latched writer
  std::uint64_t non_finite = 0;      ///< refused: NaN or infinite component
  std::uint64_t not_a_rotation = 0;  ///< refused: set point rotation not a rotation
  std::uint64_t future_stamp = 0;    ///< refused: stamped in the future
  std::uint64_t stale_stamp = 0;     ///< refused: stamp too old
  /// All refusals.
  std::uint64_t refused() const { return other_writer + non_finite + not_a_rotation + future_stamp + stale_stamp; }
};

/// A commanded screw (the PBVS output V_F).
struct ScrewCommand {
  bool world_frame = false;                              ///< false: F, true: W
  Eigen::Vector3d v_mm_s = Eigen::Vector3d::Zero();      ///< linear velocity, mm/s
  Eigen::Vector3d w_deg_s = Eigen::Vector3d::Zero();     ///< angular velocity, deg/s
  TimeNs received_ns = 0;                                ///< adapter clock, at reception
  /// Stamp of the image the screw was computed from: the stamp of the robot state that triggered
  /// the camera (so the adapter's clock). 0: not from an image (never waited for).
  TimeNs capture_ns = 0;
  CommandSource source{};  ///< the writer it came from
};

/// A path set point.
struct SetPointCommand {
  bool is_tool = true;            ///< true: X_W_T (converted with tool_f_t), false: X_W_F
  Pose X_W_target = Pose::Identity();
  std::uint32_t index = 0;        ///< path point index
  TimeNs received_ns = 0;
  /// Stamp of the robot state the set point was computed for (adapter clock): the STATUS whose
  /// CORRECTION should carry it. 0: not tied to a cycle (never waited for).
  TimeNs status_ns = 0;
  CommandSource source{};  ///< the writer it came from
};

/// Checks a screw's values: every component finite (nothing when it passes).
std::optional<CommandProblem> CheckScrewValues(const ScrewCommand& cmd);
/// Checks a set point's values: finite, and a rotation (nothing when it passes).
std::optional<CommandProblem> CheckSetPointValues(const SetPointCommand& cmd);

/// The robot state of one cycle (what the DDS shell publishes as hpt::msg::RobotState).
struct RobotStateSample {
  /// The estimated instant the controller sampled the arm (alter_adapter.h, "Robot state
  /// stamps"; with stamp_at_sampling off: the STATUS reception), adapter clock.
  TimeNs stamp_ns = 0;
  std::uint64_t seq = 0;        ///< samples since start
  std::uint32_t cycle = 0;      ///< controller cycle, unwrapped from 16 bits
  std::uint32_t flags = 0;      ///< kState* bits
  std::uint32_t missed_cycles = 0;  ///< consecutive misses reported by the controller
  std::uint32_t total_missed = 0;   ///< misses seen since ALTER was entered (sum of new misses)
  std::array<double, 6> joints_deg{};
  StateVector w_f;              ///< X_W_F
};

/// What one STATUS produced.
struct AdapterCycle {
  RobotStateSample state;
  AlterCorrection correction;
  bool command_used = false;   ///< a fresh command shaped the correction
  bool stale_command = false;  ///< a command existed but was too old
  bool set_point = false;      ///< the command used was a set point (else a screw)
  bool same_cycle = false;     ///< the command used came from this cycle's image (or was its set point)
  TimeNs command_capture_ns = 0;   ///< capture_ns of the screw used (0: none or a set point)
  TimeNs command_received_ns = 0;  ///< reception of the command used (0: none)
};

/// The adapter algorithm.
class AlterAdapter {
 public:
  static Expected<AlterAdapter> Create(const AdapterConfig& config);

  /// Latest screw wins (replaces a set point), once it passed the command checks (file
  /// comment). Returns nothing when accepted, else what was wrong (the command held before
  /// stays; the refusal is counted in command_counts()).
  std::optional<CommandProblem> SetScrew(const ScrewCommand& cmd);
  /// Latest set point wins (replaces a screw), once it passed the command checks; as SetScrew.
  std::optional<CommandProblem> SetSetPoint(const SetPointCommand& cmd);
  /// The writer `source` is gone: its latch is released and a command held from it is dropped
  /// (the arm holds until another writer commands).
  void WriterGone(const CommandSource& source);
  /// The writers latched for screws and for set points (none: the next accepted one latches).
  const std::optional<CommandSource>& screw_writer() const { return screw_writer_; }
  const std::optional<CommandSource>& set_point_writer() const { return set_point_writer_; }
  /// Counts of the command checks.
  const CommandCounts& command_counts() const { return counts_; }
  /// From now on every correction carries LEAVE.
  void RequestLeave() { leave_requested_ = true; }
  bool leave_requested() const { return leave_requested_; }
  /// Forget commands and the cycle counter (the line was re-established). The writer latches
  /// stay: the controller may still be in ALTER.
  void Reset();

  /// One STATUS received at `received_ns`, answered at once (BeginCycle then
  /// FinishCycle(received_ns)).
  AdapterCycle OnStatus(const AlterStatus& status, TimeNs received_ns, bool link_up);

  /// First half of a cycle: the robot state of a STATUS received at `received_ns`.
  RobotStateSample BeginCycle(const AlterStatus& status, TimeNs received_ns, bool link_up);
  /// When the wait for this cycle's screw ends, adapter clock (see the file comment). Valid after
  /// BeginCycle.
  TimeNs CommandWaitUntilNs() const { return status_end_estimate_ns_ + wait_budget_ns_; }
  /// This cycle's wait, ns: AdapterConfig::CommandWaitNs(), or with adaptive_wait what the recent
  /// arrival delays ask for (file comment). Set by BeginCycle.
  TimeNs wait_budget_ns() const { return wait_budget_ns_; }
  /// Screws (and set points) that arrived for their cycle's image after that cycle's CORRECTION
  /// was decided: too late for their own cycle (never reset).
  std::uint64_t late_commands() const { return late_commands_; }
  /// Arrival delays kept for the adaptive wait.
  static constexpr std::size_t kDelayWindow = 64;
  /// How late this cycle's STATUS arrived against the cycle's phase estimate, ns (>= 0).
  TimeNs status_lateness_ns() const { return received_ns_ - status_end_estimate_ns_; }
  /// Cycles over which the earliest reception phase is taken.
  static constexpr std::size_t kPhaseWindow = 64;

  /// True between BeginCycle and FinishCycle while waiting can help: the cycle is in ALTER, no
  /// leave is pending, and the latest command is a screw from an image captured before this
  /// STATUS or a set point computed for an earlier STATUS.
  bool AwaitsFreshCommand() const;
  /// Second half: the CORRECTION from the commands held at `now_ns` (>= the STATUS reception).
  /// A command counts when it was received by now_ns and is at most max_command_age_ms older
  /// than the STATUS. Precondition: BeginCycle was called.
  AdapterCycle FinishCycle(TimeNs now_ns);

  const AdapterConfig& config() const { return config_; }

 private:
  explicit AlterAdapter(const AdapterConfig& config);
  // The source check of a command of one kind against its latch (nothing when it passes).
  std::optional<CommandProblem> CheckSource(const CommandSource& source, const std::optional<CommandSource>& latch) const;
  // The stamp checks (nothing when it passes or is unstamped).
  std::optional<CommandProblem> CheckStamp(TimeNs stamp_ns, TimeNs received_ns, const char* field) const;
  // Counts a refusal, returning it.
  std::optional<CommandProblem> Refuse(CommandProblem problem, const CommandSource& source);
  bool LatchEnabled() const { return have_cycle_ && status_.flags.in_alter; }
  // Notes the arrival of a command computed for the STATUS stamped `stamp_ns` (adaptive wait,
  // late count).
  void NoteArrival(TimeNs stamp_ns, TimeNs received_ns);
  AdapterConfig config_;
  CommandCounts counts_;
  std::optional<CommandSource> screw_writer_;
  std::optional<CommandSource> set_point_writer_;
  Pose X_F_T_;
  std::optional<ScrewCommand> screw_;
  std::optional<SetPointCommand> set_point_;
  std::optional<Pose> nominal_;      // where ALTER was entered (cumulative set points)
  std::optional<Pose> last_target_;  // the flange target of the last cumulative set point
  bool seen_out_of_alter_ = false;   // a STATUS out of ALTER was seen (so the entry will be)
  bool leave_requested_ = false;
  bool have_cycle_ = false;
  std::uint16_t last_cycle16_ = 0;
  std::uint32_t cycle32_ = 0;
  std::uint64_t seq_ = 0;
  std::uint32_t total_missed_ = 0;
  std::uint8_t last_missed_ = 0;
  // The cycle between BeginCycle and FinishCycle.
  AlterStatus status_;
  RobotStateSample state_;
  TimeNs received_ns_ = 0;  // its reception
  // Reception phase of the last kPhaseWindow cycles (received - cycle * cycle_ns), a ring.
  std::array<TimeNs, kPhaseWindow> phases_{};
  std::size_t phase_count_ = 0;
  std::size_t phase_next_ = 0;
  TimeNs status_end_estimate_ns_ = 0;
  // The adaptive wait: arrival delays after the phase estimate of the last kDelayWindow
  // commands that came for the open cycle, a ring; the cycle last noted; the cycle's budget.
  std::array<TimeNs, kDelayWindow> delays_{};
  std::size_t delay_count_ = 0;
  std::size_t delay_next_ = 0;
  std::uint64_t noted_seq_ = 0;  // seq + 1 of the cycle last noted, 0: none
  bool cycle_decided_ = false;  // FinishCycle ran for the open cycle
  std::uint64_t late_commands_ = 0;
  TimeNs wait_budget_ns_ = 0;
};

}  // namespace hpt::puma_alter
