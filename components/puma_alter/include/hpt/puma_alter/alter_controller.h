#pragma once
/// @file
/// The controller side of ALTER without any I/O: the arm state, one cycle's correction applied
/// through the PUMA 761 inverse kinematics with the per-cycle limits, the joint limits,
/// singularity refusal and the missed-cycle policy. The emulator (emulator.h) wraps it in a
/// pseudo-terminal and a clock; tests drive it directly.
///
/// ALTER is entered by the controller's program (Enter: what the VAL program's ALTER
/// instruction does; the emulator calls it when the DDCMP link comes up, emulator.h), or, as the
/// project's extension (accept_enter), by a correction with the ENTER bit. Entering clears a
/// previous hold's error, makes the current location the nominal one and restarts the missed
/// counters.
///
/// Per cycle (EndCycle):
///  - not in ALTER: a correction with ENTER enters ALTER when accept_enter is set; anything else
///    is ignored, and no cycle counts as missed;
///  - in ALTER, no valid correction: a miss (zero correction); after max_consecutive_misses in a
///    row the controller leaves ALTER, holds the arm and sets the error flag;
///  - in ALTER, a correction: the target (incremental: from the current location; cumulative:
///    from the nominal one) is limited to max_translation_mm_s and max_rotation_deg_s per cycle
///    (limit flag when clamped), solved by IK in the arm's current configuration, and refused (arm
///    held where it is, limit flag, the refusal text kept) when it would leave the joint limits,
///    exceed a joint speed, or enter a singularity. LEAVE leaves ALTER after the correction.

#include <optional>
#include <string>

#include "hpt/core/config.h"
#include "hpt/models/puma761.h"
#include "hpt/puma_alter/alter.h"
#include "hpt/puma_alter/alter_profile.h"

namespace hpt::puma_alter {

/// The emulated controller's configuration.
struct ControllerConfig {
  AlterProfileConfig profile;
  models::Puma761Params arm;
  /// Joints at power-up (VAL, deg); must be within limits and not singular. The default stands
  /// the flange about 0.8 m in front of the base, tool pointing down and forward.
  std::array<double, 6> initial_joints_deg{0.0, 30.0, 60.0, 0.0, 45.0, 0.0};
  bool arm_power = true;  ///< the arm power flag reported in STATUS
  /// Start in ALTER at power-up (as if the VAL program had executed ALTER before any host was
  /// there), so that misses count from the first cycle, before a host can answer. Off by
  /// default: the program enters ALTER when the link comes up (emulator.h, alter_entry).
  bool start_in_alter = false;
  /// Honour the mode word's ENTER (bit 14) and LEAVE (bit 15), the project's extension of the
  /// reference profile: ENTER enters ALTER (and so clears a hold's error), LEAVE leaves it. Off:
  /// both bits are ignored and only the program enters or leaves ALTER.
  bool accept_enter = true;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("profile", &profile);
    a->Visit("arm", &arm);
    a->Visit("initial_joints_deg", &initial_joints_deg);
    a->Visit("arm_power", &arm_power);
    a->Visit("start_in_alter", &start_in_alter);
    a->Visit("accept_enter", &accept_enter);
  }
  Status Validate() const;
};

/// What one cycle did.
struct CycleReport {
  bool had_correction = false;  ///< a valid correction was given
  bool missed = false;          ///< in ALTER without a valid correction
  bool moved = false;           ///< the arm moved
  bool clamped = false;         ///< the step was limited to the per-cycle limits
  bool refused = false;         ///< joint limit / joint speed / singularity: arm held
  bool entered = false;         ///< entered ALTER this cycle
  bool left = false;            ///< left ALTER this cycle (LEAVE or hold)
  bool held = false;            ///< left ALTER because of too many misses (error set)
  std::string refusal;          ///< why, when refused
};

/// The ALTER controller state machine and the arm it moves.
class AlterController {
 public:
  /// Validates the config (kInvalidConfig naming the field).
  static Expected<AlterController> Create(const ControllerConfig& config);

  /// The STATUS for cycle `cycle` (flags reflect the last EndCycle).
  AlterStatus MakeStatus(std::uint16_t cycle) const;

  /// Ends a cycle with the correction that arrived in time, or none.
  CycleReport EndCycle(const std::optional<AlterCorrection>& correction);

  /// Leaves ALTER and holds the arm with the error flag (line lost).
  void Hold();
  /// The program enters ALTER (the VAL ALTER instruction): clears the error, the current
  /// location becomes the nominal one, the missed counters restart. Re-entering while in ALTER
  /// does the same. Refused (false, nothing changes) without arm power.
  bool Enter();
  /// The program leaves ALTER (no error); false when it was not in ALTER.
  bool Leave();

  const models::PumaJoints& joints() const { return q_; }
  const Pose& X_W_F() const { return X_W_F_; }
  bool in_alter() const { return in_alter_; }
  bool error() const { return error_; }
  bool limit_hit() const { return limit_hit_; }
  int consecutive_missed() const { return consecutive_missed_; }
  std::uint64_t total_missed() const { return total_missed_; }
  std::uint64_t corrections_applied() const { return applied_; }
  std::uint64_t refusals() const { return refusals_; }
  const std::string& last_refusal() const { return last_refusal_; }
  const models::Puma761& arm() const { return arm_; }
  const ControllerConfig& config() const { return config_; }

 private:
  AlterController(const ControllerConfig& config, models::Puma761 arm);
  ControllerConfig config_;
  models::Puma761 arm_;
  models::PumaJoints q_;
  Pose X_W_F_;
  Pose X_nominal_;
  bool in_alter_ = false;
  bool error_ = false;
  bool limit_hit_ = false;
  int consecutive_missed_ = 0;
  std::uint64_t total_missed_ = 0;
  std::uint64_t applied_ = 0;
  std::uint64_t refusals_ = 0;
  std::string last_refusal_;
};

}  // namespace hpt::puma_alter
