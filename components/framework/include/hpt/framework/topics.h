#pragma once
/// @file
/// Every HumanPT topic, its wire type and its QoS kind, in one place (docs/architecture.md sections 4 and 6).
/// Components name topics through these constants, never through string literals.

#include <string>
#include <string_view>

namespace hpt::framework {

/// QoS presets, one per kind of stream (see qos in participant.cc for the exact policies).
enum class QosKind {
  kSensor,    ///< images, blobs, points, TOB state: best effort, keep last 4, volatile
  kState,     ///< robot state every cycle: reliable, keep last 8, volatile (no DDS deadline: hpt_client's
              ///< watchdog finds a stopped robot-state stream within 3 ALTER cycles)
  kCommand,   ///< screws and set points: reliable, keep last 1, volatile (no DDS deadline)
  kPath,      ///< path points and breaks: reliable, transient local, keep last 100000 (a late reader gets the path)
  kSettings,  ///< live settings: reliable, transient local, keep last 1
  kEvent,     ///< status, commands between tools, truth: reliable, keep last 64, volatile
};

/// The policies behind a QoS kind (also what raw endpoints take directly).
struct RawQos {
  bool reliable = true;         ///< RELIABLE, else BEST_EFFORT
  bool transient_local = false; ///< TRANSIENT_LOCAL, else VOLATILE
  int depth = 64;               ///< KEEP_LAST depth (also the resource limit)
  /// Reliable only: repair a lost sample within a robot cycle. The writer heartbeats every
  /// 2 ms while a sample is unacknowledged and answers a NACK at once; the reader answers a
  /// heartbeat at once (Fast DDS's defaults wait 5 ms at each end, and the heartbeat every
  /// 20 ms). On for the state and command kinds, the ALTER loop's two hops, on the UDP profiles
  /// only: on `shm` nothing is lost, and the extra heartbeats cost the one-host loop (p99 4.0-36
  /// ms with them, 2.8-5.3 ms without, three alternating demo runs each).
  bool fast_repair = false;
  /// The preset of a QoS kind.
  static RawQos FromKind(QosKind kind);
};

/// A topic: its DDS name and QoS kind. The wire type is the template argument of the endpoint.
struct Topic {
  std::string name;
  QosKind qos = QosKind::kEvent;

  /// The same topic with `suffix` appended to its name (tests isolate themselves this way).
  Topic WithSuffix(std::string_view suffix) const { return Topic{name + std::string(suffix), qos}; }
};

/// The project's topics. Names start with "hpt/" so that tools can tell HumanPT topics apart.
namespace topics {
// Vision chain (client PC).
inline const Topic kComplexImageVga{"hpt/vision/complex_image_vga", QosKind::kSensor};    ///< msg::ComplexImageVga
inline const Topic kComplexImageSxga{"hpt/vision/complex_image_sxga", QosKind::kSensor};  ///< msg::ComplexImageSxga
inline const Topic kBlobs{"hpt/vision/blobs", QosKind::kSensor};                          ///< msg::BlobSet
inline const Topic kStereoPoints{"hpt/vision/points", QosKind::kSensor};                  ///< msg::StereoPoints
inline const Topic kTobState{"hpt/vision/tob_state", QosKind::kSensor};                   ///< msg::TobState
/// The blob extractor's live settings: requests (an operator's console) and what it applies.
inline const Topic kExtractorSettings{"hpt/vision/extractor_settings", QosKind::kSettings};  ///< msg::ExtractorSettings
inline const Topic kExtractorSettingsApplied{"hpt/vision/extractor_settings_applied",
                                             QosKind::kSettings};  ///< msg::ExtractorSettings
// Robot (server PC).
inline const Topic kRobotState{"hpt/robot/state", QosKind::kState};                       ///< msg::RobotState
inline const Topic kFlangeScrew{"hpt/robot/screw", QosKind::kCommand};                    ///< msg::FlangeScrew
inline const Topic kPathSetPoint{"hpt/robot/set_point", QosKind::kCommand};               ///< msg::PathSetPoint
inline const Topic kRobotCorrection{"hpt/robot/correction", QosKind::kState};             ///< msg::CorrectionReport
// Teaching.
inline const Topic kPathPoint{"hpt/teach/path_point", QosKind::kPath};                    ///< msg::PathPoint
inline const Topic kPathBreak{"hpt/teach/path_break", QosKind::kPath};                    ///< msg::PathBreak
inline const Topic kControllerStatus{"hpt/teach/controller_status", QosKind::kEvent};     ///< msg::ControllerStatus
inline const Topic kControllerSettings{"hpt/teach/controller_settings", QosKind::kSettings};  ///< msg::ControllerSettings
/// What the PBVS controller (header source_id msg::kSettingsFromPbvs) and the path store
/// (msg::kSettingsFromPathStore) apply of ControllerSettings, each its own fields.
inline const Topic kControllerSettingsApplied{"hpt/teach/controller_settings_applied",
                                              QosKind::kSettings};  ///< msg::ControllerSettings
/// The operator's requests to the teaching session (hpt_client), e.g. play back.
inline const Topic kSessionCommand{"hpt/teach/session_command", QosKind::kCommand};  ///< msg::SessionCommand
// Simulation and tools.
inline const Topic kSimTruth{"hpt/sim/truth", QosKind::kEvent};                           ///< msg::SimTruth
/// The truth writer's history for late readers (EndpointOptions::transient_local): an observer
/// that matches after the session began (discovery and the DDS Security handshake can take
/// seconds on two PCs) still gets the truth of its first frames; about 9 min at 35 Hz. Readers
/// that render or act on the truth stay volatile and get only what follows their match.
inline constexpr int kSimTruthHistory = 20000;
/// The emulated arm's true flange pose every ALTER cycle (msg::SimTruth; only w_f and the
/// header are set: stamp_ns = the cycle's instant, seq = the cycle), from apps/puma_sim.
inline const Topic kSimFlange{"hpt/sim/flange", QosKind::kState};
inline const Topic kRecorderCommand{"hpt/tools/recorder_command", QosKind::kEvent};       ///< msg::RecorderCommand
inline const Topic kFrameReport{"hpt/tools/frame_report", QosKind::kEvent};               ///< msg::FrameReport
// Clocks across hosts (best effort: a late exchange is worthless, a retransmitted one worse).
inline const Topic kClockRequest{"hpt/system/clock_request", QosKind::kSensor};           ///< msg::ClockRequest
inline const Topic kClockReply{"hpt/system/clock_reply", QosKind::kSensor};               ///< msg::ClockReply
}  // namespace topics

}  // namespace hpt::framework
