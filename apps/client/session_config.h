#pragma once
/// @file
/// The teaching session's configuration: one YAML file read by hpt_client (the client PC: grabber
/// twin, blob extractor, triangulator, TOB tracker, PBVS controller, path store) and by hpt_world
/// (the virtual operator), so that both sides agree on the rig (camera, TOB, hand-eye X_F_C).
/// The operator's script (`operator`, hpt::sim_world::SimWorldConfig) is placed by hpt_world
/// with SimWorld::Place at the TOB's start pose in front of the camera; its tip_mm is the twin's.
///
/// Frames: W world (the robot's), F flange, C camera, G TOB, P driver tip, T torch tip. Lengths
/// mm, angles deg (yaw, pitch, roll, Z-Y-X). The twin's camera, TOB and X_F_C are the truth of
/// the simulated rig and are also what the client's algorithms use (a perfectly calibrated rig):
/// Complete() copies them into the triangulator's and tracker's configs.

#include <string>

#include "hpt/blob_extractor/blob_extractor_config.h"
#include "hpt/core/config.h"
#include "hpt/path_store/path_store_component.h"
#include "hpt/pbvs_controller/pbvs_config.h"
#include "hpt/psvs_grabber/camera_timing.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/sim_world/sim_world.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::client {

/// The session's own knobs (timing and safety of the teaching and playback phases).
struct SessionSettings {
  double robot_timeout_s = 30.0;    ///< wait for the robot in ALTER, s > 0
  double acquire_timeout_s = 20.0;  ///< wait for the TOB in view and tracked, s > 0
  double teach_timeout_s = 240.0;   ///< longest teaching phase, s > 0
  double playback_timeout_s = 240.0;  ///< longest playback, s > 0
  double lost_timeout_s = 2.0;      ///< the TOB lost this long stops the session, s > 0
  int limit_cycles = 3;             ///< consecutive robot cycles flagged limit or error that stop it, >= 1
  bool playback = true;             ///< play the taught path back after teaching
  /// Step the PBVS controller on each image (PbvsComponent step_on tob_state: one cycle from
  /// capture to CORRECTION) instead of on each robot state (step_on robot_state: two cycles).
  bool loop_on_image = true;
  /// The robot-state watchdog: no robot state for this long while teaching is a lost link
  /// (recording stops with a link_lost break, the PBVS holds with a zero screw, the status says
  /// kControlLinkLost), ms in (0, 1000]. The default, 3 ALTER cycles of 28 ms.
  double robot_state_timeout_ms = 84.0;
  /// A link lost this long ends the session: the path up to the break is saved and hpt_client
  /// exits 9. s > 0, and longer than robot_state_timeout_ms.
  double link_lost_timeout_s = 5.0;
  /// After the link returns, recording resumes (a new segment) once this many consecutive
  /// controller statuses are kControlTracking with a position error |E_F| under resume_error_mm;
  /// cycles >= 1 and mm > 0. The operator's hand at 25 mm/s leaves the P loop (2/s) 12.5 mm
  /// behind: the default bound is above that lag and far below a target that ran away.
  int resume_cycles = 5;
  double resume_error_mm = 20.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("robot_timeout_s", &robot_timeout_s);
    a->Visit("acquire_timeout_s", &acquire_timeout_s);
    a->Visit("teach_timeout_s", &teach_timeout_s);
    a->Visit("playback_timeout_s", &playback_timeout_s);
    a->Visit("lost_timeout_s", &lost_timeout_s);
    a->Visit("limit_cycles", &limit_cycles);
    a->Visit("playback", &playback);
    a->Visit("loop_on_image", &loop_on_image);
    a->Visit("robot_state_timeout_ms", &robot_state_timeout_ms);
    a->Visit("link_lost_timeout_s", &link_lost_timeout_s);
    a->Visit("resume_cycles", &resume_cycles);
    a->Visit("resume_error_mm", &resume_error_mm);
  }
  Status Validate() const {
    ConfigProblems p;
    p.Check(robot_timeout_s > 0, "robot_timeout_s", ValueToString(robot_timeout_s) + " must be > 0");
    p.Check(acquire_timeout_s > 0, "acquire_timeout_s", ValueToString(acquire_timeout_s) + " must be > 0");
    p.Check(teach_timeout_s > 0, "teach_timeout_s", ValueToString(teach_timeout_s) + " must be > 0");
    p.Check(playback_timeout_s > 0, "playback_timeout_s", ValueToString(playback_timeout_s) + " must be > 0");
    p.Check(lost_timeout_s > 0, "lost_timeout_s", ValueToString(lost_timeout_s) + " must be > 0");
    p.Check(limit_cycles >= 1, "limit_cycles", ValueToString(limit_cycles) + " must be >= 1");
    p.Check(robot_state_timeout_ms > 0 && robot_state_timeout_ms <= 1000, "robot_state_timeout_ms",
            ValueToString(robot_state_timeout_ms) + " is outside (0, 1000]");
    p.Check(link_lost_timeout_s > 0 && link_lost_timeout_s * 1000.0 > robot_state_timeout_ms, "link_lost_timeout_s",
            ValueToString(link_lost_timeout_s) + " must be > 0 and longer than robot_state_timeout_ms (" +
                ValueToString(robot_state_timeout_ms) + " ms)");
    p.Check(resume_cycles >= 1, "resume_cycles", ValueToString(resume_cycles) + " must be >= 1");
    p.Check(resume_error_mm > 0, "resume_error_mm", ValueToString(resume_error_mm) + " must be > 0");
    return p.ToStatus("session");
  }
};

/// The robot host's clock (section `clock_sync`): how the client measures the offset of the
/// ALTER adapter's CLOCK_MONOTONIC from its own (hpt::framework::ClockSyncClient) before it
/// tracks, and whether it maps the robot side's stamps with it (docs/architecture.md section 10,
/// "Time across hosts"). On one host the offset is 0 within a few microseconds.
struct ClockSyncSettings {
  /// Measure the robot host's clock and refuse to track without an offset within
  /// max_uncertainty_ms. false: no clock exchange, every stamp taken as it is (one clock).
  bool enabled = true;
  /// Put robot-state stamps on this host's clock and screw stamps on the robot host's with the
  /// measured offset. false (tests only): measure and report the offset but map nothing, which
  /// breaks a session whose hosts' clocks differ.
  bool map_stamps = true;
  /// The largest uncertainty of the offset the session starts with, ms, (0, 1000]. One ALTER
  /// cycle is 28 ms; the flange moves at most 0.1 mm in 1 ms (100 mm/s).
  double max_uncertainty_ms = 1.0;
  /// How long the client waits for that offset before it refuses (exit 10), s, (0, 600].
  double timeout_s = 20.0;
  /// Time between clock requests, ms, [10, 60000]; the requests go on all session long.
  int period_ms = 100;
  /// The clock server asked (the adapter's --clock-server-id, 1 by default), >= 1.
  int server_id = 1;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("enabled", &enabled);
    a->Visit("map_stamps", &map_stamps);
    a->Visit("max_uncertainty_ms", &max_uncertainty_ms);
    a->Visit("timeout_s", &timeout_s);
    a->Visit("period_ms", &period_ms);
    a->Visit("server_id", &server_id);
  }
  Status Validate() const {
    ConfigProblems p;
    p.Check(max_uncertainty_ms > 0 && max_uncertainty_ms <= 1000, "max_uncertainty_ms",
            ValueToString(max_uncertainty_ms) + " is outside (0, 1000]");
    p.Check(timeout_s > 0 && timeout_s <= 600, "timeout_s", ValueToString(timeout_s) + " is outside (0, 600]");
    p.Check(period_ms >= 10 && period_ms <= 60000, "period_ms", ValueToString(period_ms) + " is outside [10, 60000]");
    p.Check(server_id >= 1, "server_id", ValueToString(server_id) + " must be >= 1");
    return p.ToStatus("clock_sync");
  }
};

/// The whole session file.
struct SessionConfig {
  psvs_grabber::TwinConfig twin;                 ///< the simulated PSVS, TOB and hand-eye (truth)
  /// The twin camera's timing (trigger, exposure with motion blur, transfer, stamp error;
  /// docs/architecture.md section 3); false: an instantaneous exposure at each STATUS arrival.
  bool camera_timing_enabled = true;
  psvs_grabber::CameraTimingConfig camera_timing;
  blob_extractor::BlobExtractorConfig extractor; ///< its width/height must match twin.camera
  triangulator::TriangulatorConfig triangulator; ///< camera and tob are taken from twin
  tob_tracker::TobTrackerConfig tracker;         ///< camera, tob and x_f_c are taken from twin
  pbvs_controller::PbvsConfig pbvs;
  path_store::PathStoreComponentConfig path_store;
  sim_world::SimWorldConfig operator_script;     ///< the virtual operator (hpt_world), key `operator`
  SessionSettings session;
  ClockSyncSettings clock_sync;                  ///< the robot host's clock, key `clock_sync`

  template <typename A>
  void Serialize(A* a) {
    a->Visit("twin", &twin);
    a->Visit("camera_timing_enabled", &camera_timing_enabled);
    a->Visit("camera_timing", &camera_timing);
    a->Visit("extractor", &extractor);
    a->Visit("triangulator", &triangulator);
    a->Visit("tracker", &tracker);
    a->Visit("pbvs", &pbvs);
    a->Visit("path_store", &path_store);
    a->Visit("operator", &operator_script);
    a->Visit("session", &session);
    a->Visit("clock_sync", &clock_sync);
  }

  /// Copies the rig truth (twin.camera, twin.tob, twin.x_f_c_*) into the algorithm configs and
  /// the TOB's tip into the operator's script.
  void Complete() {
    operator_script.tip_mm = twin.tob.tip_mm;
    triangulator.camera = twin.camera;
    triangulator.tob = twin.tob;
    tracker.camera = twin.camera;
    tracker.tob = twin.tob;
    tracker.x_f_c_mm = twin.x_f_c_mm;
    tracker.x_f_c_ypr_deg = twin.x_f_c_ypr_deg;
  }

  /// Every problem at once (after Complete()), by dotted field path.
  Status Validate() const {
    ConfigProblems p;
    p.Merge("twin", twin.Validate());
    p.Merge("camera_timing", camera_timing.Validate());
    p.Merge("extractor", extractor.Validate());
    p.Check(extractor.width_px == twin.camera.image_width_px && extractor.height_px == twin.camera.image_height_px,
            "extractor.width_px", ValueToString(extractor.width_px) + "x" + ValueToString(extractor.height_px) +
                                      " differs from the camera's " + ValueToString(twin.camera.image_width_px) + "x" +
                                      ValueToString(twin.camera.image_height_px));
    p.Check(twin.camera.image_width_px == 640 && twin.camera.image_height_px == 480, "twin.camera.image_width_px",
            "the session streams 640x480 complex images (ComplexImageVga)");
    p.Merge("triangulator", triangulator.Validate());
    p.Merge("tracker", tracker.Validate());
    p.Merge("pbvs", pbvs.Validate());
    p.Merge("path_store", path_store.Validate());
    p.Merge("operator", operator_script.Validate());
    p.Merge("session", session.Validate());
    p.Merge("clock_sync", clock_sync.Validate());
    return p.ToStatus("session config");
  }

  /// X_F_C of the twin.
  Pose X_F_C() const {
    const Eigen::Vector3d r = twin.x_f_c_ypr_deg * (kPi / 180.0);
    return MakePose(RotationFromEulerZYX(r.x(), r.y(), r.z()), twin.x_f_c_mm);
  }
};

/// Loads and completes a session file (errors name the file and the fields).
inline Expected<SessionConfig> LoadSessionConfig(const std::string& path) {
  HPT_ASSIGN_OR_RETURN(SessionConfig c, LoadConfig<SessionConfig>(path));
  c.Complete();
  HPT_TRY(c.Validate());
  return c;
}

}  // namespace hpt::client
