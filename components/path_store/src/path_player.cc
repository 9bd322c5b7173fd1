#include "hpt/path_store/path_player.h"

#include <algorithm>
#include <cmath>

#include "hpt/core/state_vector.h"

namespace hpt::path_store {

Status PlaybackConfig::Validate() const {
  ConfigProblems p;
  p.Check(tool_xyz_mm.allFinite(), "tool_xyz_mm", "must be finite");
  p.Check(tool_ypr_deg.allFinite(), "tool_ypr_deg", "must be finite");
  p.Check(linear_limit_mm_s > 0.0, "linear_limit_mm_s", ValueToString(linear_limit_mm_s) + " must be > 0");
  p.Check(angular_limit_deg_s > 0.0, "angular_limit_deg_s", ValueToString(angular_limit_deg_s) + " must be > 0");
  p.Check(speed_fraction > 0.0 && speed_fraction <= 1.0, "speed_fraction",
          ValueToString(speed_fraction) + " is outside (0, 1]");
  p.Check(cycle_ms > 0.0, "cycle_ms", ValueToString(cycle_ms) + " must be > 0");
  p.Check(hold_cycles >= 0 && hold_cycles <= 10000, "hold_cycles", ValueToString(hold_cycles) + " is outside [0, 10000]");
  return p.ToStatus("playback config");
}

Pose PlaybackConfig::X_F_T() const {
  return MakePose(RotationFromEulerZYX(DegToRad(tool_ypr_deg[0]), DegToRad(tool_ypr_deg[1]), DegToRad(tool_ypr_deg[2])),
                  tool_xyz_mm);
}

std::span<const EnumName<Move>> EnumNames(Move) {
  static constexpr EnumName<Move> kNames[] = {{Move::kWeld, "weld"}, {Move::kTransit, "transit"}, {Move::kHold, "hold"}};
  return kNames;
}

Expected<std::unique_ptr<PathPlayer>> PathPlayer::Create(const Path& path, const PlaybackConfig& config,
                                                         const std::optional<Pose>& start) {
  HPT_TRY(config.Validate());
  if (path.points.empty()) return MakeError(ErrorCode::kInvalidArgument, "path playback: the path has no points");
  std::vector<Pose> poses;
  if (start) poses.push_back(*start);
  for (const PathPoint& p : path.points) poses.push_back(ToPose(p.w));
  return std::unique_ptr<PathPlayer>(new PathPlayer(config, std::move(poses), path, start.has_value()));
}

int PathPlayer::CyclesBetween(const Pose& a, const Pose& b) const {
  const double v = config_.speed_fraction * config_.linear_limit_mm_s;
  const double w = config_.speed_fraction * config_.angular_limit_deg_s;
  const double dt = config_.cycle_ms * 1e-3;
  const double lever_mm = config_.tool_xyz_mm.norm();
  const double d = (b.translation() - a.translation()).norm();
  const double th = RotationAngleBetween(a.rotation(), b.rotation());
  const double t = std::max({d / v, (d + th * lever_mm) / v, RadToDeg(th) / w});
  // Rounded up (a hair of slack against rounding, so an exact multiple is not pushed up a cycle).
  return static_cast<int>(std::ceil(t / dt - 1e-9));
}

PathPlayer::PathPlayer(const PlaybackConfig& config, std::vector<Pose> poses, const Path& path, bool has_start)
    : config_(config), X_T_F_(config.X_F_T().inverse()), poses_(std::move(poses)) {
  const std::size_t off = has_start ? 1 : 0;
  first_segment_ = path.points[0].segment;
  first_move_ = has_start ? Move::kTransit : Move::kWeld;
  first_at_point_ = !has_start;
  const auto add = [&](std::size_t from, std::size_t to, int cycles, Move move) {
    if (cycles <= 0) return;
    const int index = static_cast<int>(to - off);
    legs_.push_back({from, to, cycles, move, index, path.points[to - off].segment});
  };
  if (has_start) add(0, 1, CyclesBetween(poses_[0], poses_[1]), Move::kTransit);
  std::size_t segment_start = 0;  // the index in path.points of the current segment's first point
  long segment_cycles = 0;        // cycles from that point on
  for (std::size_t i = 1; i < path.points.size(); ++i) {
    const std::size_t a = i - 1 + off, b = i + off;
    if (path.points[i].segment != path.points[i - 1].segment) {
      segment_start = i;
      segment_cycles = 0;
      add(a, a, config_.hold_cycles, Move::kHold);
      // At least one cycle, so that the next segment's first point is a set point of its own
      // (at_point) even where the TOB was seen again where it was lost.
      add(a, b, std::max(1, CyclesBetween(poses_[a], poses_[b])), Move::kTransit);
      add(b, b, config_.hold_cycles, Move::kHold);
    } else {
      int cycles = CyclesBetween(poses_[a], poses_[b]);
      if (config_.follow_path_times) {
        // Point i is due at its time from the segment's first point, rounded to a cycle; the
        // move takes the cycles left until then. A move the limits make longer (two points
        // closer in time than a cycle) is caught up by the next ones.
        const double T = config_.cycle_ms * 1e-3;
        const long due = std::lround((path.points[i].time_s - path.points[segment_start].time_s) / T);
        cycles = std::max(cycles, static_cast<int>(due - segment_cycles));
      }
      segment_cycles += cycles;
      add(a, b, cycles, Move::kWeld);
    }
  }
  // A hold belongs to the point it rests at: its index and segment.
  for (Leg& l : legs_) {
    if (l.move == Move::kHold) l.index = static_cast<int>(l.to - off), l.segment = path.points[l.to - off].segment;
  }
  total_cycles_ = 1;  // the first pose
  for (const Leg& l : legs_) {
    total_cycles_ += l.cycles;
    if (l.move == Move::kTransit) transit_cycles_ += l.cycles;
    if (l.move == Move::kHold) hold_cycles_ += l.cycles;
  }
  if (has_start) ++transit_cycles_;  // the first set point, at the start pose
}

std::optional<SetPoint> PathPlayer::Next() {
  SetPoint sp;
  sp.cycle = cycle_;
  sp.time_s = cycle_ * config_.cycle_ms * 1e-3;
  if (!started_) {
    started_ = true;
    sp.X_W_T = poses_[0];
    sp.index = 0;
    sp.at_point = first_at_point_;
    sp.segment = first_segment_;
    sp.move = first_move_;
  } else {
    while (leg_ < legs_.size() && step_ >= legs_[leg_].cycles) {
      ++leg_;
      step_ = 0;
    }
    if (leg_ >= legs_.size()) return std::nullopt;
    const Leg& l = legs_[leg_];
    ++step_;
    const bool arrived = step_ == l.cycles;
    if (l.move == Move::kHold) {
      sp.X_W_T = poses_[l.to];
    } else {
      sp.at_point = arrived;
      sp.X_W_T = arrived ? poses_[l.to] : InterpolatePose(poses_[l.from], poses_[l.to], static_cast<double>(step_) / l.cycles);
    }
    sp.index = l.index;
    sp.segment = l.segment;
    sp.move = l.move;
  }
  sp.X_W_F = sp.X_W_T * X_T_F_;
  ++cycle_;
  return sp;
}

Expected<std::vector<SetPoint>> PlanPlayback(const Path& path, const PlaybackConfig& config,
                                             const std::optional<Pose>& start) {
  HPT_ASSIGN_OR_RETURN(auto player, PathPlayer::Create(path, config, start));
  std::vector<SetPoint> out;
  out.reserve(static_cast<std::size_t>(player->total_cycles()));
  while (auto sp = player->Next()) out.push_back(*sp);
  return out;
}

}  // namespace hpt::path_store
