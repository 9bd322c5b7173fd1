#include "operator.h"

#include <cmath>
#include <random>

namespace hpt::world {

std::span<const EnumName<OperatorPathKind>> EnumNames(OperatorPathKind) {
  static constexpr EnumName<OperatorPathKind> kNames[] = {
      {OperatorPathKind::kStationary, "stationary"}, {OperatorPathKind::kTrapezium, "trapezium"}, {OperatorPathKind::kLine, "line"}};
  return kNames;
}

Status OperatorConfig::Validate() const {
  ConfigProblems p;
  p.Check(b1_mm > 0, "b1_mm", ValueToString(b1_mm) + " must be > 0");
  p.Check(b2_mm > 0 && b2_mm <= b1_mm, "b2_mm", ValueToString(b2_mm) + " must be in (0, b1_mm]");
  p.Check(h_mm > 0, "h_mm", ValueToString(h_mm) + " must be > 0");
  p.Check(scale > 0, "scale", ValueToString(scale) + " must be > 0");
  p.Check(line_length_mm > 0, "line_length_mm", ValueToString(line_length_mm) + " must be > 0");
  p.Check(length_mm >= 0, "length_mm", ValueToString(length_mm) + " must be >= 0");
  p.Check(speed_mm_s > 0, "speed_mm_s", ValueToString(speed_mm_s) + " must be > 0");
  p.Check(accel_mm_s2 > 0, "accel_mm_s2", ValueToString(accel_mm_s2) + " must be > 0");
  p.Check(hold_start_s >= 0, "hold_start_s", ValueToString(hold_start_s) + " must be >= 0");
  p.Check(hold_end_s >= 0, "hold_end_s", ValueToString(hold_end_s) + " must be >= 0");
  p.Check(jitter_mm >= 0, "jitter_mm", ValueToString(jitter_mm) + " must be >= 0");
  p.Check(jitter_deg >= 0, "jitter_deg", ValueToString(jitter_deg) + " must be >= 0");
  return p.ToStatus("operator");
}

Expected<VirtualOperator> VirtualOperator::Create(const OperatorConfig& config) {
  HPT_TRY(config.Validate());
  VirtualOperator op(config);
  const double k = config.scale;
  std::vector<Eigen::Vector3d> v;
  switch (config.path) {
    case OperatorPathKind::kStationary:
      v = {Eigen::Vector3d::Zero()};
      break;
    case OperatorPathKind::kTrapezium: {
      const double b1 = config.b1_mm * k / 2, b2 = config.b2_mm * k / 2, h = config.h_mm * k;
      v = {{0, 0, 0}, {b1, 0, 0}, {b2, h, 0}, {-b2, h, 0}, {-b1, 0, 0}, {0, 0, 0}};
      break;
    }
    case OperatorPathKind::kLine:
      v = {{0, 0, 0}, {config.line_length_mm * k, 0, 0}};
      break;
  }
  // Cut the path after length_mm.
  if (config.length_mm > 0 && v.size() > 1) {
    std::vector<Eigen::Vector3d> cut{v[0]};
    double s = 0;
    for (std::size_t i = 1; i < v.size(); ++i) {
      const double l = (v[i] - v[i - 1]).norm();
      if (s + l >= config.length_mm) {
        cut.push_back(v[i - 1] + (v[i] - v[i - 1]) * ((config.length_mm - s) / l));
        break;
      }
      cut.push_back(v[i]);
      s += l;
    }
    v = cut;
  }
  op.vertices_ = v;
  double t = config.hold_start_s;
  const double a = config.accel_mm_s2;
  for (std::size_t i = 1; i < v.size(); ++i) {
    Segment seg;
    seg.a = v[i - 1];
    seg.b = v[i];
    seg.length_mm = (seg.b - seg.a).norm();
    if (seg.length_mm <= 0) continue;
    seg.v_peak = config.speed_mm_s;
    seg.t_acc = seg.v_peak / a;
    const double d_acc = 0.5 * a * seg.t_acc * seg.t_acc;
    if (2 * d_acc >= seg.length_mm) {
      seg.v_peak = std::sqrt(a * seg.length_mm);
      seg.t_acc = seg.v_peak / a;
      seg.duration_s = 2 * seg.t_acc;
    } else {
      seg.duration_s = 2 * seg.t_acc + (seg.length_mm - 2 * d_acc) / seg.v_peak;
    }
    seg.t0_s = t;
    t += seg.duration_s;
    op.total_length_mm_ += seg.length_mm;
    op.segments_.push_back(seg);
  }
  op.duration_s_ = t + config.hold_end_s;
  std::mt19937_64 rng(config.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  for (auto& axis : op.phases_) {
    for (auto& ph : axis) ph = phase(rng);
  }
  return op;
}

void VirtualOperator::Anchor(const Pose& X_W_G0, const Eigen::Matrix3d& R_W_A, const Pose& X_G_P) {
  X_W_G0_ = X_W_G0;
  R_W_A_ = R_W_A;
  X_G_P_ = X_G_P;
  X_P_G_ = X_G_P.inverse();
}

double VirtualOperator::DistanceAt(const Segment& s, double tau) const {
  const double a = s.v_peak / s.t_acc;
  if (tau <= 0) return 0;
  if (tau >= s.duration_s) return s.length_mm;
  if (tau < s.t_acc) return 0.5 * a * tau * tau;
  const double d_acc = 0.5 * a * s.t_acc * s.t_acc;
  if (tau < s.duration_s - s.t_acc) return d_acc + s.v_peak * (tau - s.t_acc);
  const double r = s.duration_s - tau;
  return s.length_mm - 0.5 * a * r * r;
}

OperatorSample VirtualOperator::At(double t_s) const {
  OperatorSample out;
  Eigen::Vector3d q = vertices_.back();
  if (t_s <= config_.hold_start_s || segments_.empty()) q = vertices_.front();
  int segment = 0;
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const Segment& s = segments_[i];
    if (t_s < s.t0_s) break;
    segment = static_cast<int>(i);
    if (t_s <= s.t0_s + s.duration_s) {
      q = s.a + (s.b - s.a) * (DistanceAt(s, t_s - s.t0_s) / s.length_mm);
      break;
    }
    q = s.b;
  }
  if (t_s > config_.hold_start_s && !segments_.empty() && t_s > segments_.back().t0_s + segments_.back().duration_s) {
    segment = static_cast<int>(segments_.size()) - 1;
  }
  // Hand jitter: three sines per axis with RMS = jitter (each sine has RMS 1/sqrt(2); three of
  // them, equal amplitude, sum to RMS amplitude * sqrt(3/2)).
  const double kHz[3] = {0.7, 1.9, 4.3};
  const double t = std::max(t_s, 0.0);
  auto jitter = [&](int axis, double rms) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) sum += std::sin(2.0 * kPi * kHz[k] * t + phases_[static_cast<std::size_t>(axis)][static_cast<std::size_t>(k)]);
    return sum * rms / std::sqrt(1.5);
  };
  const Eigen::Vector3d jp(jitter(0, config_.jitter_mm), jitter(1, config_.jitter_mm), jitter(2, config_.jitter_mm));
  const double jr = DegToRad(config_.jitter_deg);
  const Eigen::Vector3d jw(jitter(3, jr), jitter(4, jr), jitter(5, jr));
  const Pose X_W_P0 = X_W_G0_ * X_G_P_;
  const Eigen::Vector3d p_W_P = X_W_P0.translation() + R_W_A_ * q + jp;
  const Eigen::Matrix3d R_W_P = X_W_P0.linear() * RotationExp(jw);
  out.X_W_P = MakePose(R_W_P, p_W_P);
  out.X_W_G = out.X_W_P * X_P_G_;
  out.segment = segment;
  out.done = t_s >= duration_s_;
  return out;
}

}  // namespace hpt::world
