#include "hpt/path_store/path_player.h"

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
  return p.ToStatus("playback config");
}

Pose PlaybackConfig::X_F_T() const {
  return MakePose(RotationFromEulerZYX(DegToRad(tool_ypr_deg[0]), DegToRad(tool_ypr_deg[1]), DegToRad(tool_ypr_deg[2])),
                  tool_xyz_mm);
}

Expected<std::unique_ptr<PathPlayer>> PathPlayer::Create(const Path& path, const PlaybackConfig& config,
                                                         const std::optional<Pose>& start) {
  HPT_TRY(config.Validate());
  if (path.points.empty()) return MakeError(ErrorCode::kInvalidArgument, "path playback: the path has no points");
  std::vector<Pose> poses;
  if (start) poses.push_back(*start);
  for (const PathPoint& p : path.points) poses.push_back(ToPose(p.w));
  auto player = std::unique_ptr<PathPlayer>(new PathPlayer(config, std::move(poses)));
  player->first_index_ = start ? -1 : 0;
  return player;
}

PathPlayer::PathPlayer(const PlaybackConfig& config, std::vector<Pose> poses)
    : config_(config), X_T_F_(config.X_F_T().inverse()), poses_(std::move(poses)) {
  const double v = config_.speed_fraction * config_.linear_limit_mm_s;
  const double w = config_.speed_fraction * config_.angular_limit_deg_s;
  const double dt = config_.cycle_ms * 1e-3;
  const double lever_mm = config_.tool_xyz_mm.norm();
  total_cycles_ = 1;  // the first pose
  for (std::size_t i = 0; i + 1 < poses_.size(); ++i) {
    const double d = (poses_[i + 1].translation() - poses_[i].translation()).norm();
    const double th = RotationAngleBetween(poses_[i].rotation(), poses_[i + 1].rotation());
    const double t = std::max({d / v, (d + th * lever_mm) / v, RadToDeg(th) / w});
    // Rounded up (a hair of slack against rounding, so an exact multiple is not pushed up a cycle).
    const int n = static_cast<int>(std::ceil(t / dt - 1e-9));
    cycles_.push_back(n);
    total_cycles_ += n;
  }
}

std::optional<SetPoint> PathPlayer::Next() {
  SetPoint sp;
  sp.cycle = cycle_;
  sp.time_s = cycle_ * config_.cycle_ms * 1e-3;
  if (!started_) {
    started_ = true;
    sp.X_W_T = poses_[0];
    sp.index = std::max(first_index_, 0);
    sp.at_point = first_index_ == 0;
  } else {
    // Skip finished (and zero-length) segments.
    while (segment_ < static_cast<int>(cycles_.size()) && step_ >= cycles_[static_cast<std::size_t>(segment_)]) {
      ++segment_;
      step_ = 0;
    }
    if (segment_ >= static_cast<int>(cycles_.size())) return std::nullopt;
    ++step_;
    const int n = cycles_[static_cast<std::size_t>(segment_)];
    const auto i = static_cast<std::size_t>(segment_);
    sp.at_point = step_ == n;
    sp.X_W_T = sp.at_point ? poses_[i + 1] : InterpolatePose(poses_[i], poses_[i + 1], static_cast<double>(step_) / n);
    sp.index = segment_ + 1 + first_index_;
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
