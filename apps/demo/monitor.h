#pragma once
/// @file
/// The demo's observer on the session's DDS domain: it subscribes to every topic of the live
/// session (robot state, truth, TOB state, screws, the adapter's correction reports, controller status,
/// path points, set points)
/// and keeps what the report needs, each sample with its reception time on this host's
/// CLOCK_MONOTONIC. Every time it hands out is on this host's clock: it measures the robot
/// host's clock as the client does (a framework::ClockSyncClient asking the adapter's clock
/// server) and Snapshot() puts the robot side's stamps (robot states, correction reports, and the
/// screws' image stamps, which the client sends on the robot host's clock) on this host's clock
/// with the offset measured by then; without a reply they are taken as they are (one clock).
/// Thread-safe.

#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/time.h"
#include "hpt/framework/clock_sync.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"

namespace hpt::demo {

struct RobotSample {
  TimeNs stamp_ns = 0;   ///< the controller's sampling instant (adapter's estimate)
  std::uint32_t cycle = 0;
  std::uint32_t flags = 0;
  Pose X_W_F = Pose::Identity();
};
struct TruthSample {
  TimeNs stamp_ns = 0;   ///< exposure instant
  Pose X_W_G = Pose::Identity();
  Pose X_W_P = Pose::Identity();
  bool done = false;
};
struct TobSample {
  TimeNs stamp_ns = 0;   ///< capture time
  TimeNs rx_ns = 0;      ///< arrival here
  std::uint32_t status = 0;
  std::uint32_t sources = 0;
};
struct ScrewSample {
  TimeNs capture_ns = 0;  ///< stamp of the image the screw came from
  TimeNs rx_ns = 0;
};
struct CorrectionSample {
  TimeNs sent_ns = 0;           ///< CORRECTION handed to the line (adapter)
  TimeNs status_ns = 0;         ///< the STATUS it answers
  TimeNs command_stamp_ns = 0;  ///< image time of the screw it came from (0: none)
  TimeNs wait_ns = 0;           ///< the adapter's wait for this cycle's screw
  std::uint32_t kind = 0;       ///< msg::kCorrection*
  bool same_cycle = false;
};
struct StatusSample {
  TimeNs stamp_ns = 0;
  std::uint32_t mode = 0;
  double position_error_mm = 0;  ///< |E_F| position part
  double rotation_error_deg = 0; ///< |E_F| rotation part
};
struct PathPointSample {
  std::uint32_t index = 0;
  TimeNs stamp_ns = 0;   ///< capture time of the window's last image
  std::uint32_t sources = 0;
  std::uint32_t frames = 0;
  std::vector<TimeNs> kept_stamps_ns;  ///< the frames the vector combines (empty: not sent)
};
struct SetPointSample {
  TimeNs rx_ns = 0;
  std::uint32_t index = 0;
  std::uint32_t move = 0;  ///< msg::kMove*: weld, transit between segments, hold
};

/// Everything observed.
struct MonitorData {
  std::vector<RobotSample> robot;
  std::vector<TruthSample> truth;
  std::vector<TobSample> tob;
  std::vector<ScrewSample> screws;
  std::vector<CorrectionSample> corrections;
  std::vector<StatusSample> status;
  std::vector<PathPointSample> points;
  std::vector<SetPointSample> set_points;
  /// The robot host's clock as measured here (remote = the robot host); empty without a reply.
  std::optional<ClockOffset> robot_clock;
  /// How long before the adapter had its STATUS a robot state is stamped, ns (the adapter's
  /// AdapterConfig::SamplingBeforeEndNs: 17.15 ms at 38 400 bps; 0 for reception stamps). The
  /// report measures the loop's latencies from the STATUS reception, the camera's trigger.
  TimeNs robot_stamp_lead_ns = 0;
};

/// The observer.
class SessionMonitor {
 public:
  static Expected<std::unique_ptr<SessionMonitor>> Create(std::shared_ptr<framework::Participant> participant);
  /// A copy of what was observed so far.
  MonitorData Snapshot() const;

  /// The progress line's values.
  struct Progress {
    std::size_t robot_states = 0, points = 0, set_points = 0, tob_states = 0;
    std::uint32_t cycle = 0, sources = 0, mode = 0, flags = 0;
    double position_error_mm = 0;
    bool truth_done = false;
  };
  Progress Now() const;

 private:
  SessionMonitor() = default;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::ClockSyncClient> clock_;  // null when it could not be made
  mutable std::mutex mu_;
  MonitorData data_;
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_;
  std::unique_ptr<framework::Subscriber<msg::SimTruth>> truth_;
  std::unique_ptr<framework::Subscriber<msg::TobState>> tob_;
  std::unique_ptr<framework::Subscriber<msg::FlangeScrew>> screw_;
  std::unique_ptr<framework::Subscriber<msg::CorrectionReport>> corrections_;
  std::unique_ptr<framework::Subscriber<msg::ControllerStatus>> status_;
  std::unique_ptr<framework::Subscriber<msg::PathPoint>> points_;
  std::unique_ptr<framework::Subscriber<msg::PathSetPoint>> set_points_;
};

}  // namespace hpt::demo
