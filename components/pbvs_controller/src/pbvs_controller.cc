#include "hpt/pbvs_controller/pbvs_controller.h"

#include <algorithm>
#include <cmath>

#include "hpt/core/state_vector.h"

namespace hpt::pbvs_controller {
namespace {

double WrapRad(double a) {
  a = std::remainder(a, 2.0 * kPi);  // (-pi, pi]
  return a;
}

}  // namespace

Expected<std::unique_ptr<PbvsController>> PbvsController::Create(const PbvsConfig& config) {
  HPT_TRY(config.Validate());
  return std::unique_ptr<PbvsController>(new PbvsController(config));
}

Status PbvsController::Reconfigure(const PbvsConfig& config) {
  HPT_TRY(config.Validate());
  config_ = config;
  return Ok();
}

void PbvsController::SetInitialFlangePose(const Pose& X_W_F) { initial_X_W_F_ = X_W_F; }

void PbvsController::Reset() {
  mode_ = Mode::kIdle;
  last_.reset();
  initial_X_W_F_.reset();
  good_streak_ = 0;
  link_lost_ = false;
  ramping_ = false;
  prev_screw_.setZero();
  prev_now_ns_.reset();
}

ControllerOutput PbvsController::LinkLost() {
  link_lost_ = true;
  last_.reset();
  good_streak_ = 0;
  prev_screw_.setZero();  // the robot side holds the arm
  mode_ = Mode::kLinkLost;
  ControllerOutput out;
  out.mode = mode_;
  return out;
}

void PbvsController::LinkRestored() { link_lost_ = false; }

void PbvsController::Ramp(ControllerOutput* out, double dt_s) {
  const Vector6d d = out->screw_f - prev_screw_;
  const double lin = d.head<3>().norm(), ang = d.tail<3>().norm();
  double s = 1.0;
  if (lin > config_.resume_accel_mm_s2 * dt_s) s = std::min(s, config_.resume_accel_mm_s2 * dt_s / lin);
  if (ang > config_.resume_accel_deg_s2 * dt_s) s = std::min(s, config_.resume_accel_deg_s2 * dt_s / ang);
  if (s >= 1.0) {
    ramping_ = false;  // the law's screw is reached
    return;
  }
  out->screw_f = prev_screw_ + s * d;
  out->ramped = true;
}

Pose PbvsController::DesiredInCamera() const {
  const Eigen::Matrix3d R_base =
      config_.desired_faces_camera ? Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal().toDenseMatrix()
                                   : Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d R_off = RotationFromEulerZYX(
      DegToRad(config_.offset_deg[0]), DegToRad(config_.offset_deg[1]), DegToRad(config_.offset_deg[2]));
  const Eigen::Vector3d t = config_.offset_mm + Eigen::Vector3d(0.0, 0.0, config_.zcamera_offset_mm);
  return MakePose(R_base * R_off, t);
}

void PbvsController::Limit(ControllerOutput* out) const {
  const double v = out->screw_f.head<3>().norm();
  const double w = out->screw_f.tail<3>().norm();
  double s = 1.0;
  if (v > config_.linear_limit_mm_s) s = std::min(s, config_.linear_limit_mm_s / v);
  if (w > config_.angular_limit_deg_s) s = std::min(s, config_.angular_limit_deg_s / w);
  out->scale = s;
  out->saturated = s < 1.0;
  if (out->saturated) out->screw_f *= s;
}

ControllerOutput PbvsController::Track(const ControllerInput& in, const Pose& X_F_G, bool position_only) {
  ControllerOutput out;
  // The dither: D on a circle in C, d(t) = r (cos wt, sin wt, 0), and its velocity d'(t).
  Pose X_C_D = DesiredInCamera();
  Eigen::Vector3d dither_velocity_C = Eigen::Vector3d::Zero();
  if (config_.dither_mm > 0.0) {
    const double w = 2.0 * kPi / (config_.dither_period_ms * 1e-3);
    const double phase = w * std::fmod(NsToSeconds(in.now_ns), config_.dither_period_ms * 1e-3);
    const double r = config_.dither_mm;
    X_C_D.translation() += Eigen::Vector3d(r * std::cos(phase), r * std::sin(phase), 0.0);
    dither_velocity_C = Eigen::Vector3d(-r * w * std::sin(phase), r * w * std::cos(phase), 0.0);
  }
  out.X_F_D = in.X_F_C * X_C_D;  // X_F_D = X_F_C * X_C_D
  const Eigen::Vector3d p_F_G = X_F_G.translation();
  const Eigen::Vector3d e_p = p_F_G - out.X_F_D.translation();
  Eigen::Vector3d theta_rad = Eigen::Vector3d::Zero();  // rotation vector in F
  Eigen::Vector3d err_rot_deg = Eigen::Vector3d::Zero();
  if (!position_only) {
    const Eigen::Matrix3d R_F_G = X_F_G.rotation(), R_F_D = out.X_F_D.rotation();
    if (config_.rotation_error == RotationError::kSo3Log) {
      theta_rad = RotationLog(R_F_G * R_F_D.transpose());
      err_rot_deg = theta_rad * (180.0 / kPi);
    } else {
      // The paper's E_F: differences of yaw, pitch, roll of X_FG and X_FD.
      const Eigen::Vector3d a_G = EulerZYXFromRotation(R_F_G), a_D = EulerZYXFromRotation(R_F_D);
      const Eigen::Vector3d d(WrapRad(a_G[0] - a_D[0]), WrapRad(a_G[1] - a_D[1]), WrapRad(a_G[2] - a_D[2]));
      // Z-Y-X rate Jacobian at D: w = yaw' z + pitch' Rz(yaw) y + roll' Rz(yaw) Ry(pitch) x.
      const Eigen::Matrix3d Rz = RotationFromEulerZYX(a_D[0], 0.0, 0.0);
      const Eigen::Matrix3d Rzy = RotationFromEulerZYX(a_D[0], a_D[1], 0.0);
      Eigen::Matrix3d J;
      J.col(0) = Eigen::Vector3d::UnitZ();
      J.col(1) = Rz * Eigen::Vector3d::UnitY();
      J.col(2) = Rzy * Eigen::Vector3d::UnitX();
      theta_rad = J * d;
      err_rot_deg = d * (180.0 / kPi);
    }
  }
  out.error_f << e_p, err_rot_deg;
  Vector6d e_ctrl;
  e_ctrl << e_p, theta_rad * (180.0 / kPi);
  out.screw_f = config_.gain_per_s * e_ctrl;  // V_F = +K E_F (see the header for the sign)
  if (position_only) out.screw_f.tail<3>().setZero();
  if (config_.compensate_rotation) {
    // v = K_p e_p + p_F_G x w keeps G still in F while the flange turns.
    const Eigen::Vector3d w_rad = out.screw_f.tail<3>() * (kPi / 180.0);
    out.screw_f.head<3>() += p_F_G.cross(w_rad);
  }
  // D moving at d' in C keeps the error still when the flange moves at -R_F_C d' (G at rest:
  // p_F_G' = -v).
  out.screw_f.head<3>() -= in.X_F_C.rotation() * dither_velocity_C;
  Limit(&out);
  out.mode = position_only ? Mode::kPositionOnly : Mode::kTracking;
  return out;
}

ControllerOutput PbvsController::Lost(const ControllerInput& in) {
  ControllerOutput out;
  out.X_F_D = in.X_F_C * DesiredInCamera();
  if (mode_ == Mode::kIdle) {
    out.mode = Mode::kIdle;
    return out;
  }
  if (config_.stop_on_current_location || !initial_X_W_F_) {
    out.mode = Mode::kLostHold;
    return out;
  }
  // Return to the initial flange pose X_W_I: the error of F to I in F coordinates,
  // e_p = R_W_F^T (p_W_I - p_W_F) and R_W_F^T R_W_I = Exp(phi); v = k e_p, w = k phi make both decay
  // (p_W_F' = R_W_F v, R_W_F' = R_W_F [w]x).
  out.mode = Mode::kLostReturn;
  const Pose X_F_I = in.X_W_F.inverse() * *initial_X_W_F_;
  const Eigen::Vector3d e_p = X_F_I.translation();
  const Eigen::Vector3d phi_deg = RotationLog(X_F_I.rotation()) * (180.0 / kPi);
  out.error_f << e_p, phi_deg;
  if (e_p.norm() <= config_.return_tolerance_mm && phi_deg.norm() <= config_.return_tolerance_deg) return out;
  out.screw_f = config_.return_gain_per_s * out.error_f;
  Limit(&out);
  return out;
}

ControllerOutput PbvsController::Step(const ControllerInput& in) {
  const double cycle_s = config_.cycle_ms * 1e-3;
  const double dt_s = prev_now_ns_ ? NsToSeconds(in.now_ns - *prev_now_ns_) : cycle_s;
  const bool gap = prev_now_ns_ && dt_s > config_.max_step_gap_cycles * cycle_s;
  prev_now_ns_ = in.now_ns;
  if (gap) {
    prev_screw_.setZero();  // nothing reached the arm in between: it held
    if (mode_ != Mode::kIdle) ramping_ = true;
  }
  if (link_lost_ || !in.flange_pose_known) {
    // Link lost: hold until restored. No flange pose: neither the measurement carried to the
    // flange nor the return to the initial pose can be computed: a lost cycle that holds, and
    // nothing is latched.
    last_.reset();
    good_streak_ = 0;
    ControllerOutput out;
    out.X_F_D = in.X_F_C * DesiredInCamera();
    out.mode = link_lost_ ? Mode::kLinkLost : (mode_ == Mode::kIdle ? Mode::kIdle : Mode::kLostHold);
    mode_ = out.mode;
    prev_screw_.setZero();
    return out;
  }
  if (!initial_X_W_F_) initial_X_W_F_ = in.X_W_F;
  if (in.target_lost) {
    last_.reset();
  } else if (in.target) {
    if (in.target->position_only && !config_.position_only_allowed) {
      last_.reset();
    } else {
      last_ = in.target;
      ++good_streak_;
    }
  }
  if (last_ && NsToSeconds(in.now_ns - last_->stamp_ns) * 1000.0 > config_.max_measurement_age_ms) last_.reset();
  if (!last_) good_streak_ = 0;

  const bool was_lost = mode_ == Mode::kLostHold || mode_ == Mode::kLostReturn || mode_ == Mode::kLinkLost;
  ControllerOutput out;
  if (!last_ || (was_lost && good_streak_ < config_.reacquire_cycles)) {
    out = Lost(in);
    ramping_ = out.mode != Mode::kIdle;  // a hold: the next tracking step starts on the ramp
  } else {
    // X_F_G now = X_W_F(now)^-1 X_W_F(capture) X_F_C X_C_G: the measurement carried to the
    // current flange pose.
    const Pose X_W_F_cap = last_->X_W_F_at_capture.value_or(in.X_W_F);
    const Pose X_F_G = in.X_W_F.inverse() * X_W_F_cap * in.X_F_C * last_->X_C_G;
    out = Track(in, X_F_G, last_->position_only || !config_.control_rotation);
    if (was_lost) ramping_ = true;
    if (ramping_) Ramp(&out, std::min(dt_s, cycle_s));
  }
  mode_ = out.mode;
  prev_screw_ = out.screw_f;
  return out;
}

}  // namespace hpt::pbvs_controller
