#include "hpt/pbvs_controller/pbvs_component.h"

#include <utility>

#include "hpt/core/state_vector.h"
#include "hpt/core/time.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/msg/settings.h"

namespace hpt::pbvs_controller {

using framework::PoseFromMsg;

Status PbvsComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("controller", controller.Validate());
  p.Check(hand_eye_xyz_mm.allFinite(), "hand_eye_xyz_mm", "must be finite");
  p.Check(hand_eye_ypr_deg.allFinite(), "hand_eye_ypr_deg", "must be finite");
  return p.ToStatus("pbvs component config");
}

Pose PbvsComponentConfig::X_F_C() const {
  return MakePose(RotationFromEulerZYX(DegToRad(hand_eye_ypr_deg[0]), DegToRad(hand_eye_ypr_deg[1]),
                                       DegToRad(hand_eye_ypr_deg[2])),
                  hand_eye_xyz_mm);
}

std::span<const EnumName<StepTrigger>> EnumNames(StepTrigger) {
  static constexpr EnumName<StepTrigger> kNames[] = {{StepTrigger::kRobotState, "robot_state"},
                                                     {StepTrigger::kTobState, "tob_state"}};
  return kNames;
}

bool TobHasWorldPose(const msg::TobState& s) {
  return (s.status() == msg::kTobFull || s.status() == msg::kTobPositionOnly) && s.sources_seen() > 0;
}

std::optional<Measurement> MeasurementFromTob(const msg::TobState& s) {
  if (!TobHasWorldPose(s)) return std::nullopt;
  Measurement m;
  m.X_C_G = PoseFromMsg(s.c_g());
  m.position_only = s.status() != msg::kTobFull;
  m.stamp_ns = s.header().stamp_ns();
  m.X_W_F_at_capture = PoseFromMsg(s.w_f());
  return m;
}

msg::FlangeScrew FlangeScrewMsg(const ControllerOutput& out, TimeNs stamp_ns, std::uint64_t seq) {
  msg::FlangeScrew screw;
  screw.header().stamp_ns(stamp_ns);
  screw.header().seq(seq);
  screw.header().frame_id(2);  // F
  screw.frame(msg::kScrewFlange);
  screw.v_mm_s({out.screw_f[0], out.screw_f[1], out.screw_f[2]});
  screw.w_deg_s({out.screw_f[3], out.screw_f[4], out.screw_f[5]});
  return screw;
}

msg::ControllerStatus ControllerStatusMsg(const ControllerOutput& out, TimeNs stamp_ns, std::uint64_t seq) {
  msg::ControllerStatus status;
  status.header().stamp_ns(stamp_ns);
  status.header().seq(seq);
  status.header().frame_id(2);  // F
  status.mode(static_cast<std::uint32_t>(out.mode));
  for (std::size_t i = 0; i < 6; ++i) {
    status.error_f()[i] = out.error_f[static_cast<Eigen::Index>(i)];
    status.screw_f()[i] = out.screw_f[static_cast<Eigen::Index>(i)];
  }
  status.saturated(out.saturated);
  return status;
}

Expected<std::unique_ptr<PbvsComponent>> PbvsComponent::Create(const PbvsComponentConfig& config,
                                                               std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "pbvs_controller: no participant");
  HPT_ASSIGN_OR_RETURN(auto controller, PbvsController::Create(config.controller));
  return std::unique_ptr<PbvsComponent>(new PbvsComponent(config, std::move(participant), std::move(controller)));
}

PbvsComponent::PbvsComponent(const PbvsComponentConfig& config, std::shared_ptr<framework::Participant> p,
                             std::unique_ptr<PbvsController> controller)
    : config_(config), X_F_C_(config.X_F_C()), participant_(std::move(p)), controller_(std::move(controller)) {}

PbvsComponent::~PbvsComponent() { Shutdown(); }

Status PbvsComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  HPT_TRY(open.Writer(framework::topics::kFlangeScrew, &screw_pub_));
  HPT_TRY(open.Writer(framework::topics::kControllerStatus, &status_pub_));
  HPT_TRY(open.Writer(framework::topics::kControllerSettingsApplied, &applied_pub_));
  HPT_TRY(open.Reader(framework::topics::kTobState, &tob_sub_, this, &PbvsComponent::OnTob));
  HPT_TRY(open.Reader(framework::topics::kControllerSettings, &settings_sub_, this, &PbvsComponent::OnSettings));
  HPT_TRY(open.Reader(framework::topics::kRobotState, &robot_sub_, this, &PbvsComponent::OnRobot));
  return Ok();
}

Status PbvsComponent::Activate() {
  active_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  PublishApplied();
  return Ok();
}

void PbvsComponent::PublishApplied() {
  if (!applied_pub_) return;
  const PbvsConfig& c = controller_->config();
  msg::ControllerSettings m;
  m.header().stamp_ns(MonotonicNowNs());
  m.header().seq(settings_received_);
  m.header().source_id(msg::kSettingsFromPbvs);
  m.zcamera_offset_mm(c.zcamera_offset_mm);
  m.offset_mm({c.offset_mm.x(), c.offset_mm.y(), c.offset_mm.z()});
  m.offset_deg({c.offset_deg.x(), c.offset_deg.y(), c.offset_deg.z()});
  m.stop_on_current_location(c.stop_on_current_location);
  (void)applied_pub_->Publish(m);
}

Status PbvsComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void PbvsComponent::Shutdown() {
  active_ = false;
  robot_sub_.reset();
  tob_sub_.reset();
  settings_sub_.reset();
  screw_pub_.reset();
  status_pub_.reset();
  applied_pub_.reset();
}

std::string PbvsComponent::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
}

std::optional<Pose> PbvsComponent::initial_flange_pose() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return controller_->initial_flange_pose();
}

void PbvsComponent::LinkLost() {
  std::lock_guard<std::mutex> lock(mutex_);
  const ControllerOutput out = controller_->LinkLost();
  const TimeNs now = MonotonicNowNs();
  if (screw_pub_) (void)screw_pub_->Publish(FlangeScrewMsg(out, mapping_ ? mapping_->LocalToRemote(now) : now, seq_));
  if (status_pub_) (void)status_pub_->Publish(ControllerStatusMsg(out, now, seq_));
  ++seq_;
}

void PbvsComponent::LinkRestored() {
  std::lock_guard<std::mutex> lock(mutex_);
  controller_->LinkRestored();
}

void PbvsComponent::OnTob(const msg::TobState& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++tob_samples_;
  if (config_.step_on == StepTrigger::kRobotState) {
    pending_ = MeasurementFromTob(s);
    pending_lost_ = !pending_.has_value();
    return;
  }
  if (!active_) return;
  ControllerInput in;
  in.now_ns = s.header().stamp_ns();
  in.X_F_C = X_F_C_;
  in.target = MeasurementFromTob(s);
  in.target_lost = !in.target.has_value();
  if (in.target) {
    in.X_W_F = *in.target->X_W_F_at_capture;  // the flange at the capture instant
  } else if (latest_X_W_F_) {
    in.X_W_F = *latest_X_W_F_;  // no world pose in the state: the robot's latest flange pose
  } else {
    in.flange_pose_known = false;  // none at all: hold, latch nothing
  }
  StepAndPublish(in, s.header().stamp_ns());
}

void PbvsComponent::OnSettings(const msg::ControllerSettings& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  PbvsConfig c = controller_->config();
  c.zcamera_offset_mm = s.zcamera_offset_mm();
  c.offset_mm = Eigen::Vector3d(s.offset_mm()[0], s.offset_mm()[1], s.offset_mm()[2]);
  c.offset_deg = Eigen::Vector3d(s.offset_deg()[0], s.offset_deg()[1], s.offset_deg()[2]);
  c.stop_on_current_location = s.stop_on_current_location();
  ++settings_received_;
  if (Status st = controller_->Reconfigure(c); !st) {
    last_error_ = st.error().message;
  } else {
    ++settings_applied_;
  }
  PublishApplied();
}

void PbvsComponent::OnRobot(const msg::RobotState& s) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++robot_samples_;
  if (config_.step_on == StepTrigger::kTobState) {
    latest_X_W_F_ = PoseFromMsg(s.w_f());
    return;
  }
  ControllerInput in;
  in.now_ns = mapping_ ? mapping_->RemoteToLocal(s.header().stamp_ns()) : s.header().stamp_ns();
  in.X_W_F = PoseFromMsg(s.w_f());
  in.X_F_C = X_F_C_;
  in.target = pending_;
  in.target_lost = pending_lost_;
  const TimeNs image_stamp = pending_ ? pending_->stamp_ns : in.now_ns;
  pending_.reset();
  pending_lost_ = false;
  StepAndPublish(in, image_stamp);
}

void PbvsComponent::StepAndPublish(const ControllerInput& in, TimeNs image_stamp_ns) {
  const ControllerOutput out = controller_->Step(in);
  // The adapter checks the image stamp on its own clock.
  const msg::FlangeScrew screw =
      FlangeScrewMsg(out, mapping_ ? mapping_->LocalToRemote(image_stamp_ns) : image_stamp_ns, seq_);
  const msg::ControllerStatus status = ControllerStatusMsg(out, in.now_ns, seq_);
  ++seq_;
  ++steps_;
  if (screw_pub_) (void)screw_pub_->Publish(screw);
  if (status_pub_) (void)status_pub_->Publish(status);
}

}  // namespace hpt::pbvs_controller
