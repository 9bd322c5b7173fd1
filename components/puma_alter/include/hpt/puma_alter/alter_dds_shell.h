#pragma once
/// @file
/// The thin DDS shell of the ALTER adapter: it converts messages and calls the link driver.
///
/// Inputs: hpt::msg::FlangeScrew on topics::kFlangeScrew (v in mm/s, w in deg/s, frame F or W)
/// and hpt::msg::PathSetPoint on topics::kPathSetPoint (X_W_T). Each is stamped with the time it
/// was received here, on this host's monotonic clock: the adapter refuses commands older than one
/// cycle (alter_adapter.h), whatever their header says.
/// A screw's header stamp is the time of the image it came from (the stamp of the robot state
/// that triggered the camera): the adapter waits for the screw of each cycle's image
/// (alter_adapter.h, "Same-cycle answers").
/// Outputs: hpt::msg::RobotState on topics::kRobotState, one per STATUS answered, stamped at the
/// STATUS reception (frame_id 1 = W), published before the CORRECTION is written; and
/// hpt::msg::CorrectionReport on topics::kRobotCorrection after each CORRECTION. Nothing is
/// published before the first STATUS.

#include <memory>
#include <string>

#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/puma_alter/adapter_link.h"

namespace hpt::puma_alter {

/// Converts a state sample to the wire type.
msg::RobotState ToMessage(const RobotStateSample& s, std::uint32_t source_id);
/// Converts a state sample and its correction to the report.
msg::CorrectionReport ToMessage(const CorrectionSample& c, std::uint32_t source_id);
/// Converts a wire screw (received now, `received_ns`; capture_ns from its header stamp).
ScrewCommand FromMessage(const msg::FlangeScrew& m, TimeNs received_ns);
/// Converts a wire set point (a torch tip target X_W_T).
SetPointCommand FromMessage(const msg::PathSetPoint& m, TimeNs received_ns);

/// The shell. Owns its endpoints; `link` must outlive it.
class AlterDdsShell {
 public:
  /// Creates the endpoints (topic names get `topic_suffix`) and installs the state callback on
  /// `link`. Errors: those of the participant's endpoint creation.
  static Expected<std::unique_ptr<AlterDdsShell>> Create(std::shared_ptr<framework::Participant> participant,
                                                         AdapterLink* link, const std::string& topic_suffix = "",
                                                         std::uint32_t source_id = 1);

  /// Robot states published so far.
  std::uint64_t published() const { return published_; }

 private:
  AlterDdsShell() = default;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Publisher<msg::RobotState>> state_pub_;
  std::unique_ptr<framework::Publisher<msg::CorrectionReport>> correction_pub_;
  std::unique_ptr<framework::Subscriber<msg::FlangeScrew>> screw_sub_;
  std::unique_ptr<framework::Subscriber<msg::PathSetPoint>> set_point_sub_;
  std::atomic<std::uint64_t> published_{0};
};

}  // namespace hpt::puma_alter
