#pragma once
/// @file
/// The client's vision stages that have no DDS shell of their own yet, written as small
/// framework::Component shells around the algorithms:
///
/// GrabberTwinStage (the grabber with the complex-image twin as its camera)
///   input:  msg::SimTruth on topics::kSimTruth: one exposure per sample (the world triggers the
///           camera at each robot cycle); X_W_G = w_g, X_W_F = w_f at that instant
///   output: msg::ComplexImageVga on topics::kComplexImageVga, stamp = the truth's stamp (the
///           exposure instant, CLOCK_MONOTONIC), seq from 0, source_id 1
///   Rendering runs on the stage's own thread (latest truth wins, none queued), so a slow frame
///   never blocks the middleware's threads; after each frame the thread prepares the next one's
///   noise and background (ComplexImageTwin::PrepareNextFrame), so an exposure renders only
///   the windows around the discs.
///
/// TrackerStage (triangulator + TOB tracker)
///   inputs: msg::BlobSet on topics::kBlobs; msg::RobotState on topics::kRobotState (flange poses
///           for the time alignment of eq. (8)'s X_W_F)
///   output: msg::TobState on topics::kTobState, one per BlobSet, stamp = the image's
///
/// ImageLoopStage (the PBVS controller stepped on each image instead of each robot cycle)
///   input:  msg::TobState on topics::kTobState
///   outputs: msg::FlangeScrew on topics::kFlangeScrew (frame F, stamp = capture time) and
///            msg::ControllerStatus on topics::kControllerStatus, once per TobState, at once
///   The camera is triggered at each STATUS (the world's truth), so the flange pose of the image
///   is the current one and the screw reaches the adapter a few ms later, in time for the next
///   CORRECTION: one cycle from capture to CORRECTION instead of the two of PbvsComponent, which
///   steps on the next RobotState and whose screw then waits for the CORRECTION after that. The
///   GUI's live settings are not taken (the session fixes them in its file).
///
/// All count what they did; none throws.

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "hpt/framework/component.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/pbvs_controller/pbvs_component.h"
#include "hpt/pbvs_controller/pbvs_controller.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::client {

/// Message <-> pose conversions (state vectors in mm, deg).
inline Pose FromMsg(const msg::StateVector& s) { return framework::PoseFromMsg(s); }
inline msg::StateVector ToMsg(const Pose& X) { return framework::PoseToMsg(X); }

/// The grabber: renders the twin at each truth sample and publishes the complex image.
class GrabberTwinStage final : public framework::Component {
 public:
  static Expected<std::unique_ptr<GrabberTwinStage>> Create(const psvs_grabber::TwinConfig& config,
                                                            std::shared_ptr<framework::Participant> participant);
  ~GrabberTwinStage() override;
  std::string name() const override { return "grabber_twin"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

  std::uint64_t frames() const { return frames_.load(); }
  /// The latest truth seen (for the session's phase logic: the operator's `done`).
  std::optional<msg::SimTruth> latest_truth() const;

 private:
  GrabberTwinStage(std::unique_ptr<psvs_grabber::ComplexImageTwin> twin, std::shared_ptr<framework::Participant> p)
      : twin_(std::move(twin)), participant_(std::move(p)) {}
  void OnTruth(const msg::SimTruth& t);
  void Loop();

  std::unique_ptr<psvs_grabber::ComplexImageTwin> twin_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Publisher<msg::ComplexImageVga>> image_pub_;
  std::unique_ptr<framework::Subscriber<msg::SimTruth>> truth_sub_;
  std::unique_ptr<msg::ComplexImageVga> image_;  // used when loans are not available
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<msg::SimTruth> pending_;
  std::optional<msg::SimTruth> latest_;
  bool stop_ = false;
  std::atomic<bool> active_{false};
  std::thread thread_;
  std::atomic<std::uint64_t> frames_{0};
};

/// Triangulator + tracker.
class TrackerStage final : public framework::Component {
 public:
  static Expected<std::unique_ptr<TrackerStage>> Create(const triangulator::TriangulatorConfig& tri,
                                                        const tob_tracker::TobTrackerConfig& tracker,
                                                        std::shared_ptr<framework::Participant> participant);
  ~TrackerStage() override;
  std::string name() const override { return "tracker"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

  std::uint64_t states() const { return states_.load(); }
  std::uint64_t full_states() const { return full_.load(); }
  /// The latest robot state (the session watches its flags).
  std::optional<msg::RobotState> latest_robot() const;
  /// The latest TOB status (kTobFull, ...) and sources seen; 0 before the first.
  std::uint32_t latest_status() const { return latest_status_.load(); }
  std::uint32_t latest_sources() const { return latest_sources_.load(); }

 private:
  TrackerStage(triangulator::Triangulator tri, tob_tracker::TobTracker tracker, std::shared_ptr<framework::Participant> p)
      : tri_(std::move(tri)), tracker_(std::move(tracker)), participant_(std::move(p)) {}
  void OnBlobs(const msg::BlobSet& s);
  void OnRobot(const msg::RobotState& s);

  triangulator::Triangulator tri_;
  tob_tracker::TobTracker tracker_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Publisher<msg::TobState>> tob_pub_;
  std::unique_ptr<framework::Subscriber<msg::BlobSet>> blob_sub_;
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_sub_;
  mutable std::mutex mutex_;
  std::optional<msg::RobotState> latest_robot_;
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> states_{0};
  std::atomic<std::uint64_t> full_{0};
  std::atomic<std::uint32_t> latest_status_{0};
  std::atomic<std::uint32_t> latest_sources_{0};
};

/// PBVS on each image (see above).
class ImageLoopStage final : public framework::Component {
 public:
  static Expected<std::unique_ptr<ImageLoopStage>> Create(const pbvs_controller::PbvsConfig& config, const Pose& X_F_C,
                                                          std::shared_ptr<framework::Participant> participant);
  ~ImageLoopStage() override;
  std::string name() const override { return "pbvs_on_image"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

 private:
  ImageLoopStage(std::unique_ptr<pbvs_controller::PbvsController> c, const Pose& X_F_C, std::shared_ptr<framework::Participant> p)
      : controller_(std::move(c)), X_F_C_(X_F_C), participant_(std::move(p)) {}
  void OnTob(const msg::TobState& s);

  std::unique_ptr<pbvs_controller::PbvsController> controller_;
  Pose X_F_C_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Publisher<msg::FlangeScrew>> screw_pub_;
  std::unique_ptr<framework::Publisher<msg::ControllerStatus>> status_pub_;
  std::unique_ptr<framework::Subscriber<msg::TobState>> tob_sub_;
  std::mutex mutex_;
  std::atomic<bool> active_{false};
  std::uint64_t seq_ = 0;
};

}  // namespace hpt::client
