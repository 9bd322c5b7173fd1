#pragma once
/// @file
/// The path store's DDS shell: recording while teaching, playback afterwards.
///
/// @system
///   inputs:  msg::TobState on topics::kTobState: each sample is one cycle of the recorder
///            (kTobLost and kTobNoWorldPose, a TOB seen without a flange pose at its capture
///            time whose world poses are zero, count as cycles without a frame: never recorded);
///            msg::ControllerSettings on topics::kControllerSettings: `record` starts and stops
///            recording (stopping it while recording opens an operator_stop break, starting it
///            again resumes in a new segment), `record_of` and `recording_delay_cycles` set what
///            and how often (a change of either starts a new path);
///            msg::RobotState on topics::kRobotState: the cycle clock of playback and the flange
///            pose it starts from; while recording, its kRobotLimitHit flag
///            (PathRecorder::RobotLimit: recorder.reach_limit_break_cycles in a row open a
///            reach_limit break, the first cycle without it ends the break)
///   outputs: msg::PathPoint on topics::kPathPoint (reliable, transient local) per recorded vector,
///            with its segment (breaks before it: path_recorder.h);
///            msg::PathBreak on topics::kPathBreak (reliable, transient local) per break, when it
///            opens and again when it closes (header.seq = its number);
///            msg::PathSetPoint on topics::kPathSetPoint, one per RobotState while playing back,
///            with its segment and move (weld, transit between segments, hold: path_player.h);
///            msg::ControllerSettings on topics::kControllerSettingsApplied (header source_id
///            msg::kSettingsFromPathStore, seq = the settings samples received): record on/off,
///            record_of and recording_delay_cycles in effect, at Activate() and after every
///            settings sample (a delay the recorder refuses leaves the one before); its PBVS
///            fields are 0
/// @endsystem
/// Publishes nothing before recording or playback starts. The component never touches files:
/// the app saves path() with WritePathText / WritePathCsv and loads a path to play back.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/path_store/path_player.h"
#include "hpt/path_store/path_recorder.h"

namespace hpt::path_store {

/// The component's config.
struct PathStoreComponentConfig {
  PathRecorderConfig recorder;
  PlaybackConfig playback;
  /// Record from Activate() on, without waiting for a settings sample.
  bool record_on_start = false;
  /// Appended to every topic name (tests); usually empty.
  std::string topic_suffix;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("recorder", &recorder);
    a->Visit("playback", &playback);
    a->Visit("record_on_start", &record_on_start);
    a->Visit("topic_suffix", &topic_suffix);
  }
  Status Validate() const;
};

/// Records the taught path and plays paths back.
class PathStoreComponent final : public framework::Component {
 public:
  static Expected<std::unique_ptr<PathStoreComponent>> Create(const PathStoreComponentConfig& config,
                                                              std::shared_ptr<framework::Participant> participant);
  ~PathStoreComponent() override;

  std::string name() const override { return "path_store"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

  /// A copy of the path recorded so far.
  Path path() const;
  /// Opens a break of `reason` in the path being recorded (PathRecorder::BeginBreak): cycles are
  /// not recorded until EndBreak(reason). The session calls it when its watchdog finds the robot
  /// states lost; thread-safe.
  void BeginBreak(BreakReason reason);
  /// Releases the hold of `reason` (PathRecorder::EndBreak): once no hold is left (the operator's
  /// stop, the reach limit), recording resumes in a new segment from the next cycle on;
  /// thread-safe.
  void EndBreak(BreakReason reason);
  /// Ends the path with a break of `reason` (PathRecorder::Finish); thread-safe.
  void FinishPath(BreakReason reason, double open_for_s = 0.0);
  /// Plays `path` back from the next RobotState on, starting at that cycle's tool pose.
  /// Errors: an empty path (kInvalidArgument).
  Status StartPlayback(const Path& path);
  /// True while set points are being published.
  bool playing() const;
  /// TobState samples received.
  std::uint64_t tob_samples() const { return tob_samples_.load(); }
  /// RobotState samples received (and handled).
  std::uint64_t robot_samples() const { return robot_samples_.load(); }

 private:
  PathStoreComponent(const PathStoreComponentConfig& config, std::shared_ptr<framework::Participant> p,
                     std::unique_ptr<PathRecorder> recorder);
  void OnTob(const msg::TobState& s);
  void OnSettings(const msg::ControllerSettings& s);
  void OnRobot(const msg::RobotState& s);
  // Publishes the settings in effect (mutex_ held).
  void PublishApplied();
  // Publishes the vectors recorded since the last call, then the breaks new or changed since
  // then (mutex_ held).
  void PublishNewPoints(TimeNs stamp_ns);
  void PublishChangedBreaks(TimeNs stamp_ns);

  PathStoreComponentConfig config_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Publisher<msg::PathPoint>> point_pub_;
  std::unique_ptr<framework::Publisher<msg::PathBreak>> break_pub_;
  std::unique_ptr<framework::Publisher<msg::PathSetPoint>> set_point_pub_;
  std::unique_ptr<framework::Publisher<msg::ControllerSettings>> applied_pub_;
  std::unique_ptr<framework::Subscriber<msg::TobState>> tob_sub_;
  std::unique_ptr<framework::Subscriber<msg::ControllerSettings>> settings_sub_;
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_sub_;
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> tob_samples_{0};
  std::atomic<std::uint64_t> robot_samples_{0};
  mutable std::mutex mutex_;
  std::unique_ptr<PathRecorder> recorder_;
  bool recording_ = false;
  std::optional<Path> pending_playback_;
  std::unique_ptr<PathPlayer> player_;
  std::uint64_t set_point_seq_ = 0;
  std::uint64_t settings_received_ = 0;
  std::size_t published_points_ = 0;
  // The breaks as last published (with their open flag), to publish each change once.
  struct PublishedBreak {
    PathBreak b;
    bool open = false;
  };
  std::vector<PublishedBreak> published_breaks_;
};

}  // namespace hpt::path_store
