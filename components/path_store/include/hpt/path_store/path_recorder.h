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

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/time.h"
#include "hpt/path_store/path.h"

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

  template <typename A>
  void Serialize(A* a) {
    a->Visit("recording_delay_cycles", &recording_delay_cycles);
    a->Visit("record_of", &record_of);
    a->Visit("filter", &filter);
    a->Visit("outlier_sigma", &outlier_sigma);
    a->Visit("gate_floor_mm", &gate_floor_mm);
    a->Visit("gate_floor_deg", &gate_floor_deg);
    a->Visit("accept_position_only", &accept_position_only);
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
};

/// Records a path. Built only through Create(). Not thread-safe.
class PathRecorder {
 public:
  static Expected<std::unique_ptr<PathRecorder>> Create(const PathRecorderConfig& config);

  /// One control cycle, with the TOB state of the cycle (empty: not seen). Every
  /// recording_delay_cycles-th call closes a window; returns the vector recorded then, if any.
  /// The first call sets the recording's time origin (its `now_ns`).
  std::optional<PathPoint> AddCycle(TimeNs now_ns, const std::optional<TobSample>& sample);

  /// The vectors recorded so far.
  const Path& path() const { return path_; }

  /// Frames rejected as outliers so far.
  int rejected_frames() const { return rejected_; }

  /// Starts a new, empty path (the time origin is set again by the next cycle).
  void Clear();

 private:
  explicit PathRecorder(const PathRecorderConfig& config);
  std::optional<PathPoint> CloseWindow();

  PathRecorderConfig config_;
  Path path_;
  std::vector<TobSample> window_;  // capacity recording_delay_cycles, reserved once
  int cycles_in_window_ = 0;
  std::optional<TimeNs> t0_ns_;
  std::optional<Eigen::Matrix3d> last_rotation_;
  int rejected_ = 0;
};

/// The combination of a set of poses (steps 1-3 above for kRobustMean, the plain means for the
/// other filters); `kept` (optional) receives the indices of the poses used. An empty set gives
/// the identity. Exposed for tests and offline tools.
Pose CombinePoses(std::span<const Pose> poses, const PathRecorderConfig& config, std::vector<int>* kept = nullptr);

}  // namespace hpt::path_store
