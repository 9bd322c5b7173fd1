#pragma once
/// @file
/// Playback of a taught path: the torch tool tip T follows the path's vectors, one set point per
/// control cycle (28 ms, the ALTER cycle), within the robot's limits.
///
/// Interpolation between consecutive path poses A -> B: position linear, rotation slerp
/// (InterpolatePose), both with the same parameter s in [0, 1] advancing uniformly in time.
/// Each segment's duration is the longest of
///     |p_B - p_A| / v,                        (the tool's speed)
///     (|p_B - p_A| + theta |t_F_T|) / v,      (a bound on the flange's speed: its origin moves
///                                              by the tool's motion plus the turn of the lever
///                                              arm t_F_T, the tool's offset in F)
///     theta / w,                              (the turn, theta = angle between R_A and R_B)
/// with v = speed_fraction * linear_limit_mm_s and w = speed_fraction * angular_limit_deg_s,
/// rounded up to a whole number of cycles. So every path point is a set point exactly (the path
/// passes through every point), and no cycle moves faster than the limits. Zero-length segments
/// (repeated points) take no cycle. The flange target is X_W_F = X_W_T * X_F_T^-1.
///
/// Segments (path.h): only the moves between two points of one taught segment weld
/// (Move::kWeld). Where a break lies between two segments the tool rests at the segment's last
/// point for hold_cycles (Move::kHold: the torch off, the arm at rest), moves to the next
/// segment's first point (Move::kTransit, timed by the same limits, at least one cycle; nothing
/// was taught in the gap, so the move is a straight line with slerp, not a weld), and rests there
/// for hold_cycles again before welding on. The move from the start pose to the first point is a
/// transit too; the path ends at its last point (no hold after it). Every set point carries its
/// move and the segment it welds or approaches, so that a torch controller switches the arc by
/// them.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/path_store/path.h"

namespace hpt::path_store {

/// Playback settings.
struct PlaybackConfig {
  /// X_F_T, the torch tool in the flange: position mm and yaw, pitch, roll deg (finite).
  Eigen::Vector3d tool_xyz_mm = Eigen::Vector3d(0.0, 0.0, 250.0);
  Eigen::Vector3d tool_ypr_deg = Eigen::Vector3d::Zero();
  /// Robot limits (the paper's 100 mm/s and 60 deg/s), > 0.
  double linear_limit_mm_s = 100.0;
  double angular_limit_deg_s = 60.0;
  /// Fraction of the limits used, in (0, 1].
  double speed_fraction = 0.5;
  /// Control cycle, ms > 0 (the ALTER cycle, 28).
  double cycle_ms = 28.0;
  /// Cycles at rest at a segment's last point before a transit and at the next segment's first
  /// point after it, in [0, 10000] (5: 0.14 s, time for the arc to stop and to strike again).
  int hold_cycles = 5;
  /// Weld moves keep the path's own times where the limits allow: point B is due round((t_B -
  /// t_0) / T) cycles after its segment's first point (T the cycle), and the move to it takes the
  /// cycles left until then, or more when the limits need more (the next moves then catch up).
  /// So every point is reached within half a cycle of its time unless the limits forbid it. For
  /// a weld job (seam/weld_job.h), whose times are its travel speed with its acceleration
  /// limits; a taught path's times are the operator's, dwells included. Off: the limits alone.
  bool follow_path_times = false;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("tool_xyz_mm", &tool_xyz_mm);
    a->Visit("tool_ypr_deg", &tool_ypr_deg);
    a->Visit("linear_limit_mm_s", &linear_limit_mm_s);
    a->Visit("angular_limit_deg_s", &angular_limit_deg_s);
    a->Visit("speed_fraction", &speed_fraction);
    a->Visit("cycle_ms", &cycle_ms);
    a->Visit("hold_cycles", &hold_cycles);
    a->Visit("follow_path_times", &follow_path_times);
  }
  /// Every problem at once, each naming its field and value.
  Status Validate() const;
  /// X_F_T of tool_xyz_mm and tool_ypr_deg.
  Pose X_F_T() const;
};

/// What a set point's move does (idl/robot.idl kMove*).
enum class Move {
  kWeld = 0,     ///< Along a taught segment, between two of its points: the torch on.
  kTransit = 1,  ///< Between segments (across a break), or from the start pose to the first point.
  kHold = 2,     ///< At rest at a segment's end or start, around a transit.
};
std::span<const EnumName<Move>> EnumNames(Move);

/// One cycle's targets.
struct SetPoint {
  int cycle = 0;                    ///< 0, 1, 2, ...
  double time_s = 0.0;              ///< cycle * cycle_ms / 1000.
  int index = 0;                    ///< The path point being approached (reached when exact).
  bool at_point = false;            ///< This set point is path point `index` exactly (once per point).
  int segment = 0;                  ///< The segment of path point `index`.
  Move move = Move::kWeld;          ///< What the move to this set point is.
  Pose X_W_T = Pose::Identity();    ///< The tool wanted.
  Pose X_W_F = Pose::Identity();    ///< The flange wanted: X_W_T * X_F_T^-1.
};

/// Streams the set points of one path. Built only through Create(). Not thread-safe.
class PathPlayer {
 public:
  /// `start`: the tool's current pose, from which the first segment leaves; empty: the first set
  /// point is the path's first point. Errors: invalid config (kInvalidConfig), an empty path
  /// (kInvalidArgument).
  static Expected<std::unique_ptr<PathPlayer>> Create(const Path& path, const PlaybackConfig& config,
                                                      const std::optional<Pose>& start = std::nullopt);

  /// The next cycle's set point, or empty once the last point has been sent.
  std::optional<SetPoint> Next();

  /// Cycles the whole playback takes (set points Next() returns in total).
  int total_cycles() const { return total_cycles_; }
  /// Of those, the cycles of transit moves and of holds.
  int transit_cycles() const { return transit_cycles_; }
  int hold_cycles() const { return hold_cycles_; }

 private:
  // One move between two of poses_ (the same one for a hold).
  struct Leg {
    std::size_t from = 0, to = 0;
    int cycles = 0;
    Move move = Move::kWeld;
    int index = 0;    // the path point approached (or held at)
    int segment = 0;  // its segment
  };
  PathPlayer(const PlaybackConfig& config, std::vector<Pose> poses, const Path& path, bool has_start);
  int CyclesBetween(const Pose& a, const Pose& b) const;

  PlaybackConfig config_;
  Pose X_T_F_;                    // X_F_T^-1
  std::vector<Pose> poses_;       // start (if any) then the path's points
  std::vector<Leg> legs_;
  Move first_move_ = Move::kWeld;  // of the first set point, poses_[0]
  int first_segment_ = 0;
  bool first_at_point_ = true;
  std::size_t leg_ = 0;
  int step_ = 0;                  // cycles into the current leg
  int cycle_ = 0;
  int total_cycles_ = 0;
  int transit_cycles_ = 0;
  int hold_cycles_ = 0;
  bool started_ = false;
};

/// All set points of a playback (PathPlayer run to its end).
Expected<std::vector<SetPoint>> PlanPlayback(const Path& path, const PlaybackConfig& config,
                                             const std::optional<Pose>& start = std::nullopt);

}  // namespace hpt::path_store
