#include "hpt/path_store/path_recorder.h"

#include <algorithm>
#include <cmath>

#include "hpt/core/state_vector.h"

namespace hpt::path_store {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lo + hi);
}

constexpr double kMadToSigma = 1.4826;  // sigma = 1.4826 MAD for normal data

Eigen::Matrix3d ChordalMean(std::span<const Pose> poses, const std::vector<int>& idx) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int i : idx) sum += poses[static_cast<std::size_t>(i)].rotation();
  return NearestRotation(sum);
}

}  // namespace

std::span<const EnumName<PathFilter>> EnumNames(PathFilter) {
  static constexpr EnumName<PathFilter> kNames[] = {
      {PathFilter::kRobustMean, "robust_mean"}, {PathFilter::kMean, "mean"}, {PathFilter::kLastSample, "last_sample"}};
  return kNames;
}

std::span<const EnumName<PathOf>> EnumNames(PathOf) {
  static constexpr EnumName<PathOf> kNames[] = {{PathOf::kG, "G"}, {PathOf::kP, "P"}};
  return kNames;
}

Status PathRecorderConfig::Validate() const {
  ConfigProblems p;
  p.Check(recording_delay_cycles >= 1 && recording_delay_cycles <= 10000, "recording_delay_cycles",
          ValueToString(recording_delay_cycles) + " is outside [1, 10000]");
  p.Check(outlier_sigma > 0.0, "outlier_sigma", ValueToString(outlier_sigma) + " must be > 0");
  p.Check(gate_floor_mm > 0.0, "gate_floor_mm", ValueToString(gate_floor_mm) + " must be > 0");
  p.Check(gate_floor_deg > 0.0, "gate_floor_deg", ValueToString(gate_floor_deg) + " must be > 0");
  p.Check(std::isfinite(max_cycle_gap_ms) && max_cycle_gap_ms > 0.0, "max_cycle_gap_ms",
          ValueToString(max_cycle_gap_ms) + " must be finite and > 0");
  p.Check(tob_lost_break_cycles >= 1, "tob_lost_break_cycles", ValueToString(tob_lost_break_cycles) + " must be >= 1");
  p.Check(reach_limit_break_cycles >= 1, "reach_limit_break_cycles",
          ValueToString(reach_limit_break_cycles) + " must be >= 1");
  p.Merge("uncertainty", uncertainty.Validate());
  return p.ToStatus("path recorder config");
}

Pose CombinePoses(std::span<const Pose> poses, const PathRecorderConfig& config, std::vector<int>* kept_out) {
  std::vector<int> idx(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) idx[i] = static_cast<int>(i);
  if (poses.empty()) {
    if (kept_out) kept_out->clear();
    return Pose::Identity();
  }
  if (config.filter == PathFilter::kRobustMean && poses.size() >= 3) {
    // 1. Position gate around the per-axis median.
    Eigen::Vector3d m;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> c;
      for (const Pose& p : poses) c.push_back(p.translation()[a]);
      m[a] = Median(c);
    }
    std::vector<double> r;
    for (const Pose& p : poses) r.push_back((p.translation() - m).norm());
    const double gate = std::max(config.outlier_sigma * kMadToSigma * Median(r), config.gate_floor_mm);
    std::vector<int> kept;
    for (int i : idx)
      if (r[static_cast<std::size_t>(i)] <= gate) kept.push_back(i);
    idx = kept;
    // 2. Rotation gate around the chordal mean of those.
    const Eigen::Matrix3d R0 = ChordalMean(poses, idx);
    std::vector<double> ang;
    for (int i : idx) ang.push_back(RadToDeg(RotationAngleBetween(poses[static_cast<std::size_t>(i)].rotation(), R0)));
    const double agate = std::max(config.outlier_sigma * kMadToSigma * Median(ang), config.gate_floor_deg);
    kept.clear();
    for (std::size_t k = 0; k < idx.size(); ++k)
      if (ang[k] <= agate) kept.push_back(idx[k]);
    idx = kept;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : idx) mean += poses[static_cast<std::size_t>(i)].translation();
  mean /= static_cast<double>(idx.size());
  if (kept_out) *kept_out = idx;
  return MakePose(ChordalMean(poses, idx), mean);
}

Expected<std::unique_ptr<PathRecorder>> PathRecorder::Create(const PathRecorderConfig& config) {
  HPT_TRY(config.Validate());
  return std::unique_ptr<PathRecorder>(new PathRecorder(config));
}

PathRecorder::PathRecorder(const PathRecorderConfig& config) : config_(config) {
  path_.of = config.record_of;
  window_.reserve(static_cast<std::size_t>(config.recording_delay_cycles));
}

void PathRecorder::Clear() {
  path_.points.clear();
  kept_stamps_.clear();
  kept_begin_.assign(1, 0);
  path_.breaks.clear();
  path_.origin_ns = 0;
  window_.clear();
  cycles_in_window_ = 0;
  t0_ns_.reset();
  last_rotation_.reset();
  rejected_ = 0;
  last_cycle_ns_.reset();
  last_frame_ns_.reset();
  cycles_without_frame_ = 0;
  open_ = resume_ = false;
  holds_ = 0;
  open_index_ = -1;
  finished_ = false;
  limit_cycles_ = 0;
}

double PathRecorder::RelativeS(TimeNs t) const { return NsToSeconds(t - t0_ns_.value_or(t)); }

bool PathRecorder::Usable(const std::optional<TobSample>& sample) const {
  if (!sample || sample->sources_seen <= 0) return false;
  return !sample->position_only || (config_.accept_position_only && config_.record_of == PathOf::kG);
}

std::optional<PathPoint> PathRecorder::OpenBreak(BreakReason reason, TimeNs start_ns) {
  std::optional<PathPoint> p = CloseWindow();
  window_.clear();
  cycles_in_window_ = 0;
  open_ = true;
  resume_ = false;
  open_index_ = -1;
  const int before = static_cast<int>(path_.points.size());
  if (before == 0) return p;  // nothing taught yet: no hole
  if (!path_.breaks.empty() && path_.breaks.back().before_index == before) {
    open_index_ = static_cast<int>(path_.breaks.size()) - 1;  // the same gap: extend that break
    return p;
  }
  PathBreak b;
  b.before_index = before;
  b.reason = reason;
  b.start_time_s = RelativeS(start_ns);
  b.end_time_s = b.start_time_s;
  path_.breaks.push_back(b);
  open_index_ = static_cast<int>(path_.breaks.size()) - 1;
  return p;
}

void PathRecorder::CloseBreak(TimeNs end_ns) {
  if (open_index_ >= 0) {
    PathBreak& b = path_.breaks[static_cast<std::size_t>(open_index_)];
    b.end_time_s = std::max(b.start_time_s, RelativeS(end_ns));
  }
  open_ = resume_ = false;
  holds_ = 0;
  open_index_ = -1;
  cycles_without_frame_ = 0;
}

namespace {
unsigned HoldBit(BreakReason reason) { return 1u << static_cast<unsigned>(reason); }
}  // namespace

void PathRecorder::BeginBreak(BreakReason reason) {
  if (!open_) (void)OpenBreak(reason, last_cycle_ns_.value_or(t0_ns_.value_or(0)));
  holds_ |= HoldBit(reason);
  resume_ = false;
}

void PathRecorder::EndBreak(BreakReason reason) {
  if (!open_ || holds_ == 0) return;
  holds_ &= ~HoldBit(reason);
  if (holds_ == 0) resume_ = true;  // the next cycle ends the break
}

void PathRecorder::EndBreak() {
  if (!open_ || holds_ == 0) return;
  holds_ = 0;
  resume_ = true;
}

void PathRecorder::RobotLimit(bool limit_hit) {
  if (!limit_hit) {
    if (limit_cycles_ >= config_.reach_limit_break_cycles) EndBreak(BreakReason::kReachLimit);
    limit_cycles_ = 0;
    return;
  }
  if (++limit_cycles_ == config_.reach_limit_break_cycles) BeginBreak(BreakReason::kReachLimit);
}

void PathRecorder::Finish(BreakReason reason, double open_for_s) {
  BeginBreak(reason);
  finished_ = true;
  if (open_index_ >= 0) {
    PathBreak& b = path_.breaks[static_cast<std::size_t>(open_index_)];
    b.end_time_s = b.start_time_s + std::max(0.0, open_for_s);
  }
}

std::optional<PathPoint> PathRecorder::AddCycle(TimeNs now_ns, const std::optional<TobSample>& sample) {
  if (!t0_ns_) {
    t0_ns_ = now_ns;
    path_.origin_ns = now_ns;
  }
  std::optional<PathPoint> closed;
  // The stream stopped for a while: one break spans the gap, this cycle starts the new segment.
  if (last_cycle_ns_ && holds_ == 0 && !resume_ && NsToSeconds(now_ns - *last_cycle_ns_) * 1000.0 > config_.max_cycle_gap_ms) {
    if (!open_) closed = OpenBreak(BreakReason::kLinkLost, *last_cycle_ns_);
    CloseBreak(now_ns);
  }
  last_cycle_ns_ = now_ns;
  const bool usable = Usable(sample);
  if (open_) {
    if (holds_ != 0) return closed;              // held by the caller
    if (!resume_ && !usable) return closed;      // the TOB still lost
    CloseBreak(now_ns);
  } else if (!usable && ++cycles_without_frame_ >= config_.tob_lost_break_cycles) {
    auto p = OpenBreak(BreakReason::kTobLost, last_frame_ns_.value_or(now_ns));
    return p ? p : closed;
  }
  if (usable) {
    cycles_without_frame_ = 0;
    last_frame_ns_ = now_ns;
  }
  if (sample && sample->sources_seen > 0) window_.push_back(*sample);
  window_last_ns_ = now_ns;
  if (++cycles_in_window_ < config_.recording_delay_cycles) return closed;
  std::optional<PathPoint> p = CloseWindow();
  window_.clear();
  cycles_in_window_ = 0;
  return p ? p : closed;
}

Matrix6d PathRecorder::VectorCovariance(const std::vector<const TobSample*>& use, const std::vector<int>& kept,
                                        const Pose& X) const {
  const bool of_tip = config_.record_of == PathOf::kP;
  std::vector<Matrix6d> covs;
  std::vector<Eigen::Vector3d> in_camera;
  Eigen::Vector3d p_F = Eigen::Vector3d::Zero();
  for (int i : kept) {
    const TobSample& s = *use[static_cast<std::size_t>(i)];
    if (s.cov_G_W.isZero(0.0)) return Matrix6d::Zero();  // one frame unknown: the vector's too
    covs.push_back(of_tip ? MoveCovarianceTo(s.cov_G_W, s.X_W_G.translation(), s.X_W_P.translation()) : s.cov_G_W);
    in_camera.push_back(s.p_C_G_mm);
    p_F += s.p_W_F_mm;
  }
  p_F /= static_cast<double>(kept.size());
  // The vector's velocity over its window: from its first to its last frame kept.
  Eigen::Vector3d v = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  const TobSample& a = *use[static_cast<std::size_t>(kept.front())];
  const TobSample& b = *use[static_cast<std::size_t>(kept.back())];
  if (b.stamp_ns > a.stamp_ns) {
    const double dt = NsToSeconds(b.stamp_ns - a.stamp_ns);
    const Pose& pa = of_tip ? a.X_W_P : a.X_W_G;
    const Pose& pb = of_tip ? b.X_W_P : b.X_W_G;
    v = (pb.translation() - pa.translation()) / dt;
    w = RotationLog(pb.linear() * pa.linear().transpose()) / dt;
  }
  return WindowMeanCovariance(covs, in_camera, config_.uncertainty) +
         SharedCovariance(X.translation(), p_F, of_tip, v, w, config_.uncertainty);
}

std::optional<PathPoint> PathRecorder::CloseWindow() {
  // Usable frames: full-pose ones; position-only ones only for G, when allowed and when the
  // window has no full frame.
  std::vector<const TobSample*> use;
  for (const TobSample& s : window_)
    if (!s.position_only) use.push_back(&s);
  bool position_only = false;
  if (use.empty() && config_.accept_position_only && config_.record_of == PathOf::kG) {
    for (const TobSample& s : window_) use.push_back(&s);
    position_only = true;
  }
  if (use.empty()) return std::nullopt;
  if (config_.filter == PathFilter::kLastSample) use.erase(use.begin(), use.end() - 1);

  std::vector<Pose> poses;
  for (const TobSample* s : use) poses.push_back(config_.record_of == PathOf::kG ? s->X_W_G : s->X_W_P);
  std::vector<int> kept;
  Pose X = CombinePoses(poses, config_, &kept);
  rejected_ += static_cast<int>(poses.size() - kept.size());
  if (position_only) X.linear() = last_rotation_.value_or(Eigen::Matrix3d::Identity());
  last_rotation_ = X.rotation();

  // Time and sources over the frames kept.
  double t_sum = 0.0;
  int fewest = 3;
  for (int i : kept) {
    const TobSample* s = use[static_cast<std::size_t>(i)];
    kept_stamps_.push_back(s->stamp_ns);
    t_sum += NsToSeconds(s->stamp_ns - *t0_ns_);
    fewest = std::min(fewest, s->sources_seen);
  }
  PathPoint p;
  p.index = static_cast<int>(path_.points.size());
  p.segment = static_cast<int>(path_.breaks.size());  // every recorded break lies before this vector
  p.last_cycle_ns = window_last_ns_;
  p.time_s = t_sum / static_cast<double>(kept.size());
  p.w = ToStateVector(X);
  p.sources_seen = fewest;
  p.frames_used = static_cast<int>(kept.size());
  if (!position_only) p.cov = VectorCovariance(use, kept, X);
  path_.points.push_back(p);
  kept_begin_.push_back(kept_stamps_.size());
  return p;
}

}  // namespace hpt::path_store
