#pragma once
/// @file
/// Position-based (pseudo stereo) visual servoing: the paper's section 5.
///
/// Frames: W world, F flange, C camera, G TOB, D desired point. D lies on C's z axis at
/// zcamera_offset_mm plus the GUI offsets (PbvsConfig); X_F_G = X_F_C * X_C_G and
/// X_F_D = X_F_C * X_C_D (the paper's FTG = FTC . CTG, FTD = FTC . CTD).
///
/// The screw V_F = (v, w): v is the velocity of the flange origin and w the angular velocity of
/// the flange, both in F coordinates, in mm/s and deg/s. The robot is assumed to move the flange
/// as  p_W_F' = R_W_F v,  R_W_F' = R_W_F [w]x  (body-frame rates).
///
/// Sign of the law (why V_F = +K E_F, while the paper writes V_F = -K E_F). A still TOB has
/// X_F_G = X_W_F^-1 X_W_G, so its position and orientation in F change as
///     d/dt p_F_G = -v - w x p_F_G,        d/dt R_F_G = -[w]x R_F_G.
/// D is fixed in F. With the position error e_p = p_F_G - p_F_D and the rotation error
/// R_e = R_F_G R_F_D^T = Exp(theta_u):
///     d/dt e_p = -v - w x p_F_G,           d/dt R_e = -[w]x R_e.
/// Choosing w = K_r theta_u gives R_e(t) = Exp(exp(-K_r t) theta_u): the angle decays. Choosing
/// v = K_p e_p - w x p_F_G (= K_p e_p + p_F_G x w, the rotation compensation) gives
/// d/dt e_p = -K_p e_p: the position error decays too. So with E_F = X_FG - X_FD the flange moves
/// *along* the error (toward G) and V_F = +K E_F; the paper's minus sign belongs to the opposite
/// error convention (X_FD - X_FG, or the target's motion relative to the flange). Without the
/// compensation (compensate_rotation = false) the law is the paper's plain V_F = K E_F, which
/// still converges (w decays and the position loop absorbs w x p_F_G).
///
/// With RotationError::kEulerDifference the rotation error is the paper's small-angle difference
/// d = (yaw_FG - yaw_FD, pitch_FG - pitch_FD, roll_FG - roll_FD) (wrapped to (-180, 180]) and
/// theta_u = J(yaw_FD, pitch_FD) d, J = [z, Rz(yaw) y, Rz(yaw) Ry(pitch) x] the Z-Y-X rate
/// Jacobian at D's angles (R(a_D + d) ~ Exp(J d) R(a_D) to first order), so that the loop drives
/// the angles the way their differences say, whatever the camera's mounting on the flange.
///
/// Limits: the screw is scaled by min(1, v_max/|v|, w_max/|w|) (direction kept), `saturated`
/// reported. Lost TOB: stop on the current location (zero screw in the same cycle) or return to
/// the initial flange pose (config); re-acquired after reacquire_cycles good measurements.
/// One or two sources: position only (w = 0). A cycle without a known flange pose
/// (ControllerInput::flange_pose_known false) is a lost cycle that holds (zero screw).
///
/// Link lost and the resume ramp. LinkLost() (the session's watchdog found the robot states
/// stopped) holds: zero screw, mode kLinkLost, the measurement forgotten, until LinkRestored().
/// Steps further apart than max_step_gap_cycles * cycle_ms are a gap in which the arm held too.
/// After any hold (kLostHold, kLostReturn, kLinkLost, a gap) the TOB is re-acquired after
/// reacquire_cycles good measurements, and the screw then starts from the last one sent (zero
/// after a hold or gap) and changes by at most resume_accel * dt per step until it meets the
/// law's screw: the arm resumes from where it is, within the speed limits (the ramp is a convex
/// combination of two screws within them) and the ramp's acceleration, instead of jumping to
/// catch up with a target that moved during the hold. From kIdle (the first measurement) there
/// is no ramp.

#include <Eigen/Core>
#include <memory>
#include <optional>

#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/time.h"
#include "hpt/pbvs_controller/pbvs_config.h"

namespace hpt::pbvs_controller {

/// 6-vectors (x, y, z, rx, ry, rz).
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The controller's state, as ControllerStatus.mode (kControl* of idl/teach.idl).
enum class Mode {
  kIdle = 0,          ///< No TOB seen yet: zero screw.
  kTracking = 1,      ///< Full pose: position and rotation controlled.
  kPositionOnly = 2,  ///< One or two sources (or control_rotation off): position only.
  kLostHold = 3,      ///< Lost, "Stop on Current Location": zero screw.
  kLostReturn = 4,    ///< Lost, returning to (or resting at) the initial flange pose.
  kLinkLost = 6,      ///< Robot states lost (LinkLost()): zero screw until LinkRestored(). (5 is playback.)
};

/// What the tracker measured in one image.
struct Measurement {
  /// X_C_G (eq. 8), mm. With position_only only its translation is used (the mean of the seen
  /// sources).
  Pose X_C_G = Pose::Identity();
  /// Only a position is known (one or two sources seen).
  bool position_only = false;
  /// Capture time of the image, ns (same clock as ControllerInput::now_ns).
  TimeNs stamp_ns = 0;
  /// X_W_F at the capture time, when known (the tracker's time-aligned flange pose); the error is
  /// then carried to the current flange pose. Empty: taken at the current flange pose.
  std::optional<Pose> X_W_F_at_capture;
};

/// One control cycle's inputs.
struct ControllerInput {
  TimeNs now_ns = 0;                     ///< This cycle's time, ns.
  Pose X_W_F = Pose::Identity();         ///< Current flange pose, mm (meaningful only if known).
  /// X_W_F is a real flange pose. False (a TobState of status kTobNoWorldPose stepping the loop:
  /// no flange pose near its capture time): the cycle counts as a lost TOB whatever `target`
  /// says, the screw is zero (kLostHold; kIdle before any TOB was seen, since neither a carried
  /// measurement nor a return can be computed without the flange pose) and X_W_F is never
  /// latched as the initial flange pose.
  bool flange_pose_known = true;
  Pose X_F_C = Pose::Identity();         ///< Hand-eye calibration, mm.
  std::optional<Measurement> target;     ///< A new measurement this cycle, or none.
  bool target_lost = false;              ///< The tracker reported the TOB lost this cycle.
};

/// One control cycle's outputs.
struct ControllerOutput {
  Mode mode = Mode::kIdle;
  /// V_F: linear mm/s (0..2) and angular deg/s (3..5), in F. Zero when idle, holding or arrived.
  Vector6d screw_f = Vector6d::Zero();
  /// E_F: position mm (0..2), rotation deg (3..5): the rotation vector about F's x, y, z for
  /// kSo3Log; (d_yaw, d_pitch, d_roll) for kEulerDifference. During a return: the flange's error
  /// to its initial pose, in F. Zero when idle or holding.
  Vector6d error_f = Vector6d::Zero();
  bool saturated = false;     ///< The screw was scaled down to the limits.
  bool ramped = false;        ///< The resume ramp limited the screw's change this step.
  double scale = 1.0;         ///< The factor applied, (0, 1].
  Pose X_F_D = Pose::Identity();  ///< The desired frame used.
};

/// The PBVS controller. Built only through Create(). Not thread-safe.
class PbvsController {
 public:
  /// Validates `config` (kInvalidConfig naming each bad field).
  static Expected<std::unique_ptr<PbvsController>> Create(const PbvsConfig& config);

  /// One cycle. Never fails: a stale or missing measurement is a lost TOB.
  ControllerOutput Step(const ControllerInput& in);

  /// Applies new live settings (the GUI's); validated first, the state is kept.
  Status Reconfigure(const PbvsConfig& config);

  /// The flange pose the return policy goes back to. Without a call, the flange pose of the first
  /// Step() whose flange pose is known (ControllerInput::flange_pose_known) is used.
  void SetInitialFlangePose(const Pose& X_W_F);

  /// Back to kIdle; forgets the last measurement and the initial pose.
  void Reset();

  /// The robot states stopped: hold (zero screw, kLinkLost) until LinkRestored(); returns the
  /// output to send now (a zero screw that replaces the last one the robot side holds).
  ControllerOutput LinkLost();
  /// Robot states arrive again: the next steps re-acquire the TOB and resume on the ramp.
  void LinkRestored();
  /// LinkLost() without LinkRestored() since.
  bool link_lost() const { return link_lost_; }

  /// The flange pose the return policy goes back to, once latched or set.
  const std::optional<Pose>& initial_flange_pose() const { return initial_X_W_F_; }

  /// X_C_D of the current settings.
  Pose DesiredInCamera() const;

  const PbvsConfig& config() const { return config_; }
  Mode mode() const { return mode_; }

 private:
  explicit PbvsController(const PbvsConfig& config) : config_(config) {}
  ControllerOutput Track(const ControllerInput& in, const Pose& X_F_G, bool position_only);
  ControllerOutput Lost(const ControllerInput& in);
  void Limit(ControllerOutput* out) const;
  // The resume ramp on `out` (from prev_screw_ over dt_s).
  void Ramp(ControllerOutput* out, double dt_s);

  PbvsConfig config_;
  Mode mode_ = Mode::kIdle;
  std::optional<Measurement> last_;
  std::optional<Pose> initial_X_W_F_;
  int good_streak_ = 0;
  bool link_lost_ = false;
  bool ramping_ = false;
  Vector6d prev_screw_ = Vector6d::Zero();  // the screw of the previous step
  std::optional<TimeNs> prev_now_ns_;       // the previous step's time
};

}  // namespace hpt::pbvs_controller
