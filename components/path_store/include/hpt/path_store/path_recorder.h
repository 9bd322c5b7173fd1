#pragma once
/// @file
/// The path recorder: one state vector every N control cycles (the paper's "recording delay",
/// section 6: 10 cycles/vector), of G or of the driver tip P, combining the N frames in between.
///
/// Filter of a window (PathFilter::kRobustMean, the default), applied to the usable frames of the
/// window (full-pose frames; position-only frames only when accept_position_only):
///  1. Position: the per-axis median m; each frame's distance r_i = |p_i - m|; the robust scale
///     s = 1.4826 * median(r_i) (the MAD's normal-consistent scale); frames with
///     r_i > max(outlier_sigma * s, gate_floor_mm) are dropped.
///  2. Rotation: the chordal mean R_bar = NearestRotation(sum R_i) of the kept frames (Hartley,
///     Trumpf, Dai, Li, "Rotation averaging", IJCV 2013, sec. 5.3); each frame's angle to it
///     a_i; frames with a_i > max(outlier_sigma * 1.4826 * median(a_i), gate_floor_deg) are dropped
///     and the chordal mean recomputed.
///  3. The vector: the mean position and the chordal mean rotation of the frames kept, at the mean
///     time of those frames (for a TOB moving at constant velocity the mean is the pose at that
///     time, so the window adds no lag to the recorded time).
/// kMean skips the rejection; kLastSample keeps only the window's last usable frame (the paper's
/// plain sampling). A window with no usable frame records nothing.
///
/// Breaks (path.h). Teaching stops and resumes in a new segment, with the gap recorded:
///  - link_lost, automatically: two consecutive cycles' stamps further apart than
///    max_cycle_gap_ms (the TOB states stopped: no robot state, no image); the break spans the
///    gap and the new segment starts with the later cycle. The session's own watchdog on the
///    robot states (hpt_client) opens it sooner with BeginBreak.
///  - tob_lost, automatically: tob_lost_break_cycles consecutive cycles without a usable frame;
///    the break starts at the last cycle with one and ends at the next cycle with one.
///  - operator_stop, link_lost, reach_limit (or any reason), by the caller: BeginBreak(reason) ...
///    EndBreak(reason); Finish(reason) ends the path. Each reason is a hold of its own: a break
///    held for two reasons at once (the operator stops while the link is down) resumes only when
///    both have ended, and keeps the reason it opened with. The path store's shell opens
///    operator_stop from the settings' `record` and reach_limit from the robot states' limit flag
///    (path_store_component.h); the session opens link_lost from its watchdog.
/// Opening a break closes the window so far into a vector when it holds a usable frame (what was
/// taught up to the break is kept); the next segment starts with a fresh window. No break is
/// recorded before the first vector (there is no hole yet), and a gap is one break: a break
/// opened where the last one lies (no vector between) extends it and keeps its reason.
/// Times are the cycles' stamps (the TOB states' capture times), relative to the origin.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/time.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/uncertainty.h"

namespace hpt::path_store {

/// How a window of frames becomes one vector.
enum class PathFilter {
  kRobustMean,  ///< Outlier-gated mean position and chordal mean rotation (the default).
  kMean,        ///< Plain mean position and chordal mean rotation.
  kLastSample,  ///< The window's last usable frame (plain sampling).
};
std::span<const EnumName<PathFilter>> EnumNames(PathFilter);
std::span<const EnumName<PathOf>> EnumNames(PathOf);

/// Recorder settings.
struct PathRecorderConfig {
  /// Cycles per recorded vector N, in [1, 10000] (the paper's recording delay, 10).
  int recording_delay_cycles = 10;
  /// Record G or the driver tip P.
  PathOf record_of = PathOf::kG;
  PathFilter filter = PathFilter::kRobustMean;
  /// Outlier gate, in robust standard deviations, > 0.
  double outlier_sigma = 3.0;
  /// Smallest gate radius, mm > 0 and deg > 0 (so that a window of near-identical frames keeps them).
  double gate_floor_mm = 0.05;
  double gate_floor_deg = 0.05;
  /// Use one- and two-source (position-only) frames for the position when a window has no full
  /// frame; their orientation is then the last recorded one. Off by default: their position is
  /// the mean of the sources seen, not G.
  bool accept_position_only = false;
  /// Two consecutive cycles further apart than this break the path (link_lost), ms > 0. The
  /// default, 9 ALTER cycles, keeps a few dropped images on a loaded machine from breaking it;
  /// the client's robot-state watchdog detects a lost link within 3 cycles and breaks it first.
  double max_cycle_gap_ms = 250.0;
  /// Consecutive cycles without a usable frame that break the path (tob_lost), >= 1.
  int tob_lost_break_cycles = 10;
  /// Consecutive robot cycles with the controller's limit flag (RobotLimit) that break the path
  /// (reach_limit), >= 1. A single clamped step is no break; five in a row (0.14 s) is an arm
  /// that cannot follow the operator.
  int reach_limit_break_cycles = 5;
  /// How each vector's covariance is made from its frames' (uncertainty.h).
  UncertaintyConfig uncertainty;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("recording_delay_cycles", &recording_delay_cycles);
    a->Visit("record_of", &record_of);
    a->Visit("filter", &filter);
    a->Visit("outlier_sigma", &outlier_sigma);
    a->Visit("gate_floor_mm", &gate_floor_mm);
    a->Visit("gate_floor_deg", &gate_floor_deg);
    a->Visit("accept_position_only", &accept_position_only);
    a->Visit("max_cycle_gap_ms", &max_cycle_gap_ms);
    a->Visit("tob_lost_break_cycles", &tob_lost_break_cycles);
    a->Visit("reach_limit_break_cycles", &reach_limit_break_cycles);
    a->Visit("uncertainty", &uncertainty);
  }
  /// Every problem at once, each naming its field and value.
  Status Validate() const;
};

/// One control cycle's TOB state, as the tracker gives it.
struct TobSample {
  TimeNs stamp_ns = 0;             ///< Capture time of the image.
  Pose X_W_G = Pose::Identity();   ///< The TOB frame in W.
  Pose X_W_P = Pose::Identity();   ///< The driver tip in W (eq. 9).
  int sources_seen = 3;            ///< 0..3.
  bool position_only = false;      ///< One or two sources: only the position is meaningful.
  /// Covariance of G's pose in W from this image (uncertainty.h, steps 1-2 make P's from it);
  /// zero: unknown, and the vector it enters gets none.
  Matrix6d cov_G_W = Matrix6d::Zero();
  /// The flange's position in W when the image was captured (the lever of the arm's
  /// repeatability), mm.
  Eigen::Vector3d p_W_F_mm = Eigen::Vector3d::Zero();
  /// G in the camera frame C (where the TOB is in the image), mm: frames that show the TOB at
  /// the same place share part of their error (uncertainty.h, step 3).
  Eigen::Vector3d p_C_G_mm = Eigen::Vector3d::Zero();
};

/// Records a path. Built only through Create(). Not thread-safe.
class PathRecorder {
 public:
  static Expected<std::unique_ptr<PathRecorder>> Create(const PathRecorderConfig& config);

  /// One control cycle, with the TOB state of the cycle (empty: not seen). Every
  /// recording_delay_cycles-th call of a segment closes a window; returns the vector recorded
  /// then, if any (the last one, when a break closed a window too: path() has them all). The
  /// first call sets the recording's time origin (its `now_ns`, path().origin_ns). While a break
  /// opened by BeginBreak is open, cycles are not recorded (their time still counts).
  std::optional<PathPoint> AddCycle(TimeNs now_ns, const std::optional<TobSample>& sample);

  /// Opens a break of `reason` at the last cycle and holds it for `reason` until
  /// EndBreak(reason). A break already open (automatic or not) is kept, with its reason, and held
  /// for `reason` too.
  void BeginBreak(BreakReason reason);
  /// Releases the hold of `reason`; once no hold is left, the next cycle is recorded, the first
  /// of a new segment (the break's end time). No effect without one.
  void EndBreak(BreakReason reason);
  /// Releases every hold (EndBreak of each reason).
  void EndBreak();
  /// Ends the path: opens a break of `reason` at the last cycle (or keeps the open one) whose end
  /// time is `open_for_s` (>= 0) after its start: how long the session waited before ending.
  void Finish(BreakReason reason, double open_for_s = 0.0);
  /// One robot cycle's limit flag (msg::kRobotLimitHit: the controller clamped or refused the
  /// step: joint limits, reach, singularity). reach_limit_break_cycles consecutive cycles with it
  /// open a reach_limit break (or hold the open one) as BeginBreak(kReachLimit); the first cycle
  /// without it releases that hold (EndBreak(kReachLimit)).
  void RobotLimit(bool limit_hit);
  /// A break is open (automatic or not).
  bool in_break() const { return open_; }
  /// The index in path().breaks of the break still open, -1 when none is (or the path is
  /// finished: its last break is closed by Finish).
  int open_break() const { return finished_ ? -1 : open_index_; }

  /// The vectors and breaks recorded so far.
  const Path& path() const { return path_; }

  /// Frames rejected as outliers so far.
  int rejected_frames() const { return rejected_; }

  /// The capture times of the frames that made vector `index` of path() (the ones its robust
  /// mean kept), ns: what its truth is the mean of, when compared with a truth known at any
  /// instant (the vector is the mean pose over its window, not the pose at its time_s).
  /// Empty for an index out of range.
  std::span<const TimeNs> kept_frame_stamps(std::size_t index) const {
    if (index + 1 >= kept_begin_.size()) return {};
    return std::span<const TimeNs>(kept_stamps_).subspan(kept_begin_[index], kept_begin_[index + 1] - kept_begin_[index]);
  }

  /// Starts a new, empty path (the time origin is set again by the next cycle).
  void Clear();

 private:
  explicit PathRecorder(const PathRecorderConfig& config);
  std::optional<PathPoint> CloseWindow();
  // The covariance of the vector X combined from the frames `kept` of `use` (uncertainty.h);
  // zero when a frame has none.
  Matrix6d VectorCovariance(const std::vector<const TobSample*>& use, const std::vector<int>& kept, const Pose& X) const;
  bool Usable(const std::optional<TobSample>& sample) const;
  // Opens a break at `start_ns` (closing the window so far); returns the vector it closed, if any.
  std::optional<PathPoint> OpenBreak(BreakReason reason, TimeNs start_ns);
  // Closes the open break at `end_ns`.
  void CloseBreak(TimeNs end_ns);
  double RelativeS(TimeNs t) const;

  PathRecorderConfig config_;
  Path path_;
  std::vector<TobSample> window_;  // capacity recording_delay_cycles, reserved once
  int cycles_in_window_ = 0;
  std::optional<TimeNs> t0_ns_;
  std::optional<Eigen::Matrix3d> last_rotation_;
  int rejected_ = 0;
  // kept_frame_stamps(): every vector's stamps in one array, vector k's from kept_begin_[k] to
  // kept_begin_[k + 1] (amortised growth, no allocation per vector).
  std::vector<TimeNs> kept_stamps_;
  std::vector<std::size_t> kept_begin_{0};
  std::optional<TimeNs> last_cycle_ns_;  // the latest cycle's stamp
  TimeNs window_last_ns_ = 0;            // the latest cycle counted into the window
  std::optional<TimeNs> last_frame_ns_;  // the latest cycle with a usable frame
  int cycles_without_frame_ = 0;
  bool open_ = false;       // a break is open: cycles are not recorded
  unsigned holds_ = 0;      // ... held by BeginBreak, one bit per reason: it ends when none is left
  bool resume_ = false;     // the last hold released: the next cycle ends the break
  int open_index_ = -1;     // path_.breaks index of the open break, -1 when not recorded
  bool finished_ = false;   // Finish called
  int limit_cycles_ = 0;    // consecutive robot cycles with the limit flag
};

/// The combination of a set of poses (steps 1-3 above for kRobustMean, the plain means for the
/// other filters); `kept` (optional) receives the indices of the poses used. An empty set gives
/// the identity. Exposed for tests and offline tools.
Pose CombinePoses(std::span<const Pose> poses, const PathRecorderConfig& config, std::vector<int>* kept = nullptr);

}  // namespace hpt::path_store
