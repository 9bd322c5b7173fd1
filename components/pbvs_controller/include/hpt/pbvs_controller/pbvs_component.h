#pragma once
/// @file
/// The PBVS controller's DDS shell.
///
/// @system
///   inputs:  msg::TobState on topics::kTobState (step_on robot_state: the latest one is used at
///            the next cycle; step_on tob_state: each sample is one control cycle),
///            msg::RobotState on topics::kRobotState (step_on robot_state: each sample is one
///            control cycle, its stamp the cycle time, its w_f the current flange pose X_W_F;
///            step_on tob_state: the latest flange pose, used when a TobState carries none),
///            msg::ControllerSettings on topics::kControllerSettings (the GUI's live settings:
///            zcamera offset, X/Y/Z and yaw/pitch/roll offsets, "Stop on Current Location")
///   outputs: msg::FlangeScrew on topics::kFlangeScrew (frame kScrewFlange; header stamp = the
///            capture time of the image used, or the cycle time without one) and
///            msg::ControllerStatus on topics::kControllerStatus, both once per control cycle;
///            msg::ControllerSettings on topics::kControllerSettingsApplied (header source_id
///            msg::kSettingsFromPbvs, seq = the settings samples received): the zcamera offset,
///            offsets and lost policy in effect, at Activate() and after every settings sample
///            (a refused one changes nothing; last_error() says why); its record fields are 0
/// @endsystem
/// Before the first TobState it publishes zero screws in mode kIdle. TobState status kTobFull is
/// a full measurement, kTobPositionOnly a position; kTobLost and kTobNoWorldPose (seen, but no
/// flange pose at the capture time: its world poses are zero and never used) are a lost TOB,
/// handled by the lost policy (hold, or return to the initial flange pose). Handlers run on the
/// middleware's listener threads; the controller is guarded by one mutex.
///
/// Link lost. The session's watchdog on the robot states calls LinkLost() when they stop: the
/// component publishes a zero screw at once (the command topic keeps the last sample: the
/// adapter, when it runs again, finds that one, not a stale correction) and a status of mode
/// kControlLinkLost, and holds until LinkRestored(); then the controller re-acquires the TOB and
/// resumes on its ramp (pbvs_controller.h).
///
/// Clocks: TobState stamps are on this host's clock (the camera's), RobotState stamps on the
/// robot host's, and the adapter checks a screw's image stamp on its own clock. With a clock
/// mapping (SetClockMapping) a robot state's stamp is put on this host's clock as it arrives
/// (RemoteToLocal: the cycle time of step_on robot_state), so the controller compares times of
/// one clock, and each FlangeScrew's header stamp is put on the robot host's clock as it is
/// published (LocalToRemote). ControllerStatus stamps stay on this host's clock. Without a
/// mapping every stamp is taken as it is (one host).
///
/// Step triggers. step_on robot_state steps at each robot cycle: the screw of an image reaches
/// the robot two cycles after its capture. step_on tob_state steps as soon as a TobState
/// arrives, with X_W_F = the state's w_f (the flange pose at capture; with the camera triggered
/// by each robot STATUS that is the current one): one cycle from capture to CORRECTION. There a
/// state without a world pose steps with the latest RobotState's flange pose, or, before any,
/// with no flange pose (PbvsController holds and latches nothing).

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>

#include "hpt/framework/clock_sync.h"
#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/pbvs_controller/pbvs_controller.h"

namespace hpt::pbvs_controller {

/// What starts a control cycle.
enum class StepTrigger {
  kRobotState,  ///< each RobotState (the robot's cycle)
  kTobState,    ///< each TobState (each image)
};
std::span<const EnumName<StepTrigger>> EnumNames(StepTrigger);

/// True when a TobState's world poses (w_g, w_p, w_f) are meaningful: status kTobFull or
/// kTobPositionOnly with a source seen. False for kTobLost, kTobNoWorldPose and any unknown status.
bool TobHasWorldPose(const msg::TobState& s);

/// The component's config.
struct PbvsComponentConfig {
  PbvsConfig controller;
  /// robot_state | tob_state (see the file comment).
  StepTrigger step_on = StepTrigger::kRobotState;
  /// Hand-eye calibration X_F_C: position mm and yaw, pitch, roll deg (finite).
  Eigen::Vector3d hand_eye_xyz_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d hand_eye_ypr_deg = Eigen::Vector3d::Zero();
  /// Appended to every topic name (tests); usually empty.
  std::string topic_suffix;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("controller", &controller);
    a->Visit("step_on", &step_on);
    a->Visit("hand_eye_xyz_mm", &hand_eye_xyz_mm);
    a->Visit("hand_eye_ypr_deg", &hand_eye_ypr_deg);
    a->Visit("topic_suffix", &topic_suffix);
  }
  Status Validate() const;
  /// X_F_C of the hand-eye fields.
  Pose X_F_C() const;
};

/// The measurement a TobState carries for the controller: X_C_G = c_g (mm), position only
/// unless the status is kTobFull, stamp = the image's capture time, X_W_F at capture = w_f.
/// Empty unless TobHasWorldPose(s) (a lost TOB, or one without a flange pose at capture).
std::optional<Measurement> MeasurementFromTob(const msg::TobState& s);

/// The wire form of one controller step's screw V_F: frame kScrewFlange (header frame_id 2 = F),
/// v in mm/s, w in deg/s; header stamp `stamp_ns` (the capture time of the image used) and `seq`.
msg::FlangeScrew FlangeScrewMsg(const ControllerOutput& out, TimeNs stamp_ns, std::uint64_t seq);

/// The wire form of one controller step's status: mode, E_F (mm, deg), V_F (mm/s, deg/s) and
/// saturation, in F (header frame_id 2); header stamp `stamp_ns` (the cycle time) and `seq`.
msg::ControllerStatus ControllerStatusMsg(const ControllerOutput& out, TimeNs stamp_ns, std::uint64_t seq);

/// Subscribes to the TOB and robot states, publishes the flange screw every cycle.
class PbvsComponent final : public framework::Component {
 public:
  static Expected<std::unique_ptr<PbvsComponent>> Create(const PbvsComponentConfig& config,
                                                         std::shared_ptr<framework::Participant> participant);
  ~PbvsComponent() override;

  std::string name() const override { return "pbvs_controller"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

  /// TobState samples received so far.
  std::uint64_t tob_samples() const { return tob_samples_.load(); }
  /// RobotState samples received so far (while active).
  std::uint64_t robot_samples() const { return robot_samples_.load(); }
  /// Control cycles stepped so far.
  std::uint64_t steps() const { return steps_.load(); }
  /// Readers the screw and status writers have matched (0 before Configure): a volatile writer
  /// sends nothing to a reader it has not matched yet, whatever that reader has seen.
  int screw_readers() const { return screw_pub_ ? screw_pub_->matched() : 0; }
  int status_readers() const { return status_pub_ ? status_pub_->matched() : 0; }
  /// The initial flange pose the return policy goes back to, once latched.
  std::optional<Pose> initial_flange_pose() const;
  /// Settings samples applied so far (a refused one is not counted; see last_error()).
  std::uint64_t settings_applied() const { return settings_applied_.load(); }
  std::string last_error() const;
  /// The robot states stopped: zero screw and status kControlLinkLost now, hold until
  /// LinkRestored(); thread-safe.
  void LinkLost();
  /// The robot states arrive again: re-acquire and resume on the ramp; thread-safe.
  void LinkRestored();
  /// Maps robot-state stamps onto this host's clock and screw stamps onto the robot host's with
  /// `mapping` (remote = the robot host); null: stamps are taken as they are. Call before
  /// Activate().
  void SetClockMapping(std::shared_ptr<const framework::ClockMapping> mapping) { mapping_ = std::move(mapping); }

 private:
  PbvsComponent(const PbvsComponentConfig& config, std::shared_ptr<framework::Participant> p,
                std::unique_ptr<PbvsController> controller);
  void OnTob(const msg::TobState& s);
  void OnRobot(const msg::RobotState& s);
  void OnSettings(const msg::ControllerSettings& s);
  // Publishes the settings in effect (mutex_ held).
  void PublishApplied();
  // One control cycle and its two messages (mutex_ held).
  void StepAndPublish(const ControllerInput& in, TimeNs image_stamp_ns);

  PbvsComponentConfig config_;
  Pose X_F_C_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<PbvsController> controller_;
  std::unique_ptr<framework::Publisher<msg::FlangeScrew>> screw_pub_;
  std::unique_ptr<framework::Publisher<msg::ControllerStatus>> status_pub_;
  std::unique_ptr<framework::Publisher<msg::ControllerSettings>> applied_pub_;
  std::unique_ptr<framework::Subscriber<msg::TobState>> tob_sub_;
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_sub_;
  std::unique_ptr<framework::Subscriber<msg::ControllerSettings>> settings_sub_;
  std::shared_ptr<const framework::ClockMapping> mapping_;  // robot host -> this host; may be null
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> tob_samples_{0};
  std::atomic<std::uint64_t> settings_applied_{0};
  std::atomic<std::uint64_t> robot_samples_{0};
  std::atomic<std::uint64_t> steps_{0};
  mutable std::mutex mutex_;
  std::optional<Measurement> pending_;
  bool pending_lost_ = false;
  std::optional<Pose> latest_X_W_F_;  // step_on tob_state: the latest RobotState's flange pose
  std::uint64_t seq_ = 0;
  std::uint64_t settings_received_ = 0;
  std::string last_error_;
};

}  // namespace hpt::pbvs_controller
