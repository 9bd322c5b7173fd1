#pragma once
/// @file
/// The TOB tracker's DDS shell.
///
/// @system
///   input:  msg::StereoPoints on topics::kStereoPoints (the points of one complex image), or,
///           with `triangulate` on, msg::BlobSet on topics::kBlobs, triangulated in the
///           handler by the triangulator algorithm (the triangulator and the tracker as one
///           stage in one process: no StereoPoints hop between them)
///           msg::RobotState on topics::kRobotState (flange pose X_W_F = w_f, stamped)
///   output: msg::TobState on topics::kTobState, one per StereoPoints, header stamp_ns = the
///           image's capture time; c_g always (position only: the mean of the seen points),
///           w_g / w_p / w_f when a flange pose is known at that time (TobStatusCode)
/// @endsystem
/// No flange pose at capture (none within max_flange_extrapolation_ms of the image's stamp, or
/// no robot state yet): a TOB seen in the image is published with status kTobNoWorldPose, header
/// frame_id 3 (C) and zero w_g / w_p / w_f, never as kTobFull / kTobPositionOnly with identity
/// world poses; consumers treat it as lost for the loop and never record it.
/// Nothing is published before the first StereoPoints. Both inputs arrive on listener threads;
/// a mutex serialises them.
/// Clocks: an image's stamp is on this host's clock (the camera's); a robot state's is on the
/// robot host's. With a clock mapping (SetClockMapping) each robot-state stamp is put on this
/// host's clock (ClockMapping::RemoteToLocal) before it enters the flange pose history; without
/// one, both are taken to be on one clock (one host).

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hpt/framework/clock_sync.h"
#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::tob_tracker {

/// The wire status of an estimate: kTobLost when nothing usable was seen, kTobNoWorldPose when
/// the TOB was seen but no flange pose was known at the capture time (`world_valid` false), else
/// kTobFull or kTobPositionOnly.
std::uint32_t TobStatusCode(const TobEstimate& e);

/// The component's config: the algorithm's, the optional in-process triangulator and the topic
/// suffix.
struct TobTrackerComponentConfig {
  TobTrackerConfig tracker;
  /// Read blob sets and triangulate them here (true) instead of reading stereo points (false).
  bool triangulate = false;
  triangulator::TriangulatorConfig triangulator;  ///< used when `triangulate` is on
  std::string topic_suffix;  ///< appended to every topic name (test isolation); usually empty

  template <typename A>
  void Serialize(A* a) {
    a->Visit("tracker", &tracker);
    a->Visit("triangulate", &triangulate);
    a->Visit("triangulator", &triangulator);
    a->Visit("topic_suffix", &topic_suffix);
  }
  Status Validate() const;
};

/// Subscribes to stereo points and robot state, publishes the TOB state.
class TobTrackerComponent final : public framework::Component {
 public:
  static Expected<std::unique_ptr<TobTrackerComponent>> Create(const TobTrackerComponentConfig& config,
                                                               std::shared_ptr<framework::Participant> participant);
  ~TobTrackerComponent() override;
  std::string name() const override { return "tob_tracker"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;
  /// Point sets (or, with `triangulate`, blob sets) handled so far.
  std::uint64_t point_sets() const { return point_sets_.load(); }
  /// Robot states received so far.
  std::uint64_t robot_states() const { return robot_states_.load(); }
  /// Puts robot-state stamps (the robot host's clock) on this host's clock with `mapping`
  /// (remote = the robot host); null: stamps are taken as they are. Call before Activate().
  void SetClockMapping(std::shared_ptr<const framework::ClockMapping> mapping) { mapping_ = std::move(mapping); }

 private:
  TobTrackerComponent(const TobTrackerComponentConfig& config, std::shared_ptr<framework::Participant> p,
                      TobTracker tracker, std::optional<triangulator::Triangulator> tri)
      : config_(config), participant_(std::move(p)), tracker_(std::move(tracker)), tri_(std::move(tri)) {}
  void OnPoints(const msg::StereoPoints& points);
  void OnBlobs(const msg::BlobSet& blobs);
  // Tracks `obs` and publishes the TobState of the image of `header` (mutex_ held).
  void TrackAndPublish(const msg::Header& header, std::span<const PointObservation> obs);
  void OnRobot(const msg::RobotState& state);

  TobTrackerComponentConfig config_;
  std::shared_ptr<framework::Participant> participant_;
  TobTracker tracker_;
  std::optional<triangulator::Triangulator> tri_;
  std::unique_ptr<framework::Publisher<msg::TobState>> publisher_;
  std::unique_ptr<framework::Subscriber<msg::StereoPoints>> points_subscriber_;
  std::unique_ptr<framework::Subscriber<msg::BlobSet>> blobs_subscriber_;
  std::vector<PointObservation> obs_;  // scratch, reused
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_subscriber_;
  std::shared_ptr<const framework::ClockMapping> mapping_;  // robot host -> this host; may be null
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> point_sets_{0};
  std::atomic<std::uint64_t> robot_states_{0};
  std::mutex mutex_;
  msg::TobState out_;
};

}  // namespace hpt::tob_tracker
