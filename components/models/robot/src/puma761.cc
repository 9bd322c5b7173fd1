#include "hpt/models/puma761.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "hpt/models/puma_dh.h"

namespace hpt::models {
namespace {

constexpr double kAlphaPrevRad[6] = {0.0, -kPi / 2, 0.0, -kPi / 2, kPi / 2, -kPi / 2};

// Rotation about x by +90 deg: used to bring R_3_6 into the Y-Z-Y form (see below).
Eigen::Matrix3d RotX90() {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return R;
}

}  // namespace

Status Puma761Params::Validate() const {
  ConfigProblems p;
  p.Check(a2_mm > 0.0, "a2_mm", ValueToString(a2_mm) + " must be > 0");
  p.Check(d4_mm > 0.0, "d4_mm", ValueToString(d4_mm) + " must be > 0");
  p.Check(flange_mm >= 0.0, "flange_mm", ValueToString(flange_mm) + " must be >= 0");
  for (int i = 0; i < 6; ++i) {
    std::string idx = "[";
    idx += std::to_string(i);
    idx += ']';
    p.Check(joint_min_deg[i] < joint_max_deg[i], "joint_min_deg" + idx,
            ValueToString(joint_min_deg[i]) + " must be < joint_max_deg" + idx + " = " + ValueToString(joint_max_deg[i]));
    p.Check(joint_speed_deg_s[i] > 0.0, "joint_speed_deg_s" + idx, ValueToString(joint_speed_deg_s[i]) + " must be > 0");
  }
  p.Check(wrist_singular_deg > 0.0 && wrist_singular_deg < 90.0, "wrist_singular_deg",
          ValueToString(wrist_singular_deg) + " is outside (0, 90)");
  p.Check(elbow_singular_mm >= 0.0, "elbow_singular_mm", ValueToString(elbow_singular_mm) + " must be >= 0");
  p.Check(shoulder_singular_mm >= 0.0, "shoulder_singular_mm", ValueToString(shoulder_singular_mm) + " must be >= 0");
  return p.ToStatus("PUMA 761 parameters");
}

PumaConfiguration PumaConfiguration::FromIndex(int index) {
  HPT_DEMAND(index >= 0 && index < 8, "configuration index outside 0..7");
  return {(index & 4) ? -1 : 1, (index & 2) ? -1 : 1, (index & 1) ? -1 : 1};
}

std::string PumaConfiguration::ToString() const {
  std::ostringstream os;
  os << "shoulder " << (shoulder > 0 ? '+' : '-') << ", elbow " << (elbow > 0 ? '+' : '-') << ", wrist "
     << (wrist > 0 ? '+' : '-');
  return os.str();
}

std::string PumaSingularities::ToString() const {
  std::ostringstream os;
  os << "|sin theta5| = " << wrist_sin5 << (wrist ? " (wrist singular)" : "") << ", elbow term = " << elbow_mm
     << " mm" << (elbow ? " (elbow singular)" : "") << ", shoulder term = " << shoulder_mm << " mm"
     << (shoulder ? " (shoulder singular)" : "");
  return os.str();
}

Expected<Puma761> Puma761::Create(const Puma761Params& params) {
  HPT_TRY(params.Validate());
  return Puma761(params);
}

PumaJoints Puma761::ToDhTheta(const PumaJoints& q) const {
  PumaJoints t;
  for (int i = 0; i < 6; ++i) t[i] = q[i] + DegToRad(params_.theta_offset_deg[static_cast<std::size_t>(i)]);
  return t;
}

std::array<Pose, 7> Puma761::LinkFrames(const PumaJoints& q) const {
  const PumaJoints t = ToDhTheta(q);
  const double a_prev[6] = {0.0, 0.0, params_.a2_mm, params_.a3_mm, 0.0, 0.0};
  const double d[6] = {0.0, 0.0, params_.d3_mm, params_.d4_mm, 0.0, 0.0};
  std::array<Pose, 7> frames;
  Pose X = Pose::Identity();
  for (int i = 0; i < 6; ++i) {
    X = X * ModifiedDhTransform(kAlphaPrevRad[i], a_prev[i], d[i], t[i]);
    frames[static_cast<std::size_t>(i)] = X;
  }
  frames[6] = X * MakeTranslation(0.0, 0.0, params_.flange_mm);
  return frames;
}

Pose Puma761::ForwardKinematics(const PumaJoints& q) const { return LinkFrames(q)[6]; }

Expected<PumaJoints> Puma761::InverseKinematics(const Pose& X_B_F, const PumaConfiguration& config,
                                                const PumaJoints* near) const {
  const double a2 = params_.a2_mm, a3 = params_.a3_mm, d3 = params_.d3_mm, d4 = params_.d4_mm;
  const Eigen::Matrix3d R = X_B_F.linear();
  // Wrist centre (origin of frames 4, 5, 6): the flange minus the flange offset along z6.
  const Eigen::Vector3d p = X_B_F.translation() - params_.flange_mm * R.col(2);
  const double px = p.x(), py = p.y(), pz = p.z();
  auto unreachable = [&](const char* why) {
    std::ostringstream os;
    os << "PUMA 761 IK (" << config.ToString() << "): wrist centre (" << px << ", " << py << ", " << pz
       << ") mm is out of reach: " << why;
    return MakeError(ErrorCode::kOutOfRange, os.str());
  };
  // theta1 (Craig 4.7): -s1 px + c1 py = d3.
  const double rho2 = px * px + py * py;
  const double D = rho2 - d3 * d3;
  if (D < 0.0) return unreachable("closer to the J1 axis than the shoulder offset d3");
  const double th1 = std::atan2(py, px) - std::atan2(d3, config.shoulder * std::sqrt(D));
  // theta3: K = a3 c3 - d4 s3.
  const double K = (rho2 + pz * pz - a2 * a2 - a3 * a3 - d3 * d3 - d4 * d4) / (2.0 * a2);
  const double E = a3 * a3 + d4 * d4 - K * K;
  if (E < 0.0) return unreachable("beyond the reach of the upper arm and forearm");
  const double th3 = std::atan2(a3, d4) - std::atan2(K, config.elbow * std::sqrt(E));
  // theta2: in the arm's plane (r, -pz) = Rot(theta2) (X, Y) with X = a2 + a3 c3 - d4 s3,
  // Y = a3 s3 + d4 c3 (expanding Craig's eq. 4.50 position column).
  const double c1 = std::cos(th1), s1 = std::sin(th1);
  const double c3 = std::cos(th3), s3 = std::sin(th3);
  const double r = c1 * px + s1 * py;
  const double th2 = std::atan2(-pz, r) - std::atan2(a3 * s3 + d4 * c3, a2 + a3 * c3 - d4 * s3);
  // Wrist: R_3_6 = R_0_3^T R. With alpha3 = -90, alpha4 = +90, alpha5 = -90 deg,
  // R_3_6 = RotX(-90) Rz(t4) RotX(90) Rz(t5) RotX(-90) Rz(t6) = Ry(t4) Rz(t5) Ry(t6) RotX(-90),
  // because RotX(-90) Rz(t) RotX(90) = Ry(t). So M = R_3_6 RotX(90) = Ry(t4) Rz(t5) Ry(t6), whose
  // entries are M11 = c5, M01 = -s5 c4, M21 = s5 s4, M10 = s5 c6, M12 = s5 s6.
  PumaJoints partial = PumaJoints::Zero();
  partial[0] = th1 - DegToRad(params_.theta_offset_deg[0]);
  partial[1] = th2 - DegToRad(params_.theta_offset_deg[1]);
  partial[2] = th3 - DegToRad(params_.theta_offset_deg[2]);
  const Eigen::Matrix3d R03 = LinkFrames(partial)[2].linear();
  const Eigen::Matrix3d M = R03.transpose() * R * RotX90();
  const double s5abs = std::hypot(M(1, 0), M(1, 2));
  const double sign = config.wrist >= 0 ? 1.0 : -1.0;
  const double th5 = std::atan2(sign * s5abs, M(1, 1));
  double th4, th6;
  const double off4 = DegToRad(params_.theta_offset_deg[3]);
  const double off6 = DegToRad(params_.theta_offset_deg[5]);
  if (s5abs < 1e-12) {
    // Wrist singular: M = Ry(t4 +- t6) (t5 = 0 or pi); keep theta4 where it was.
    th4 = near != nullptr ? (*near)[3] + off4 : 0.0;
    const double sum = std::atan2(M(0, 2), M(0, 0));
    th6 = M(1, 1) > 0.0 ? sum - th4 : th4 - sum;
  } else {
    th4 = std::atan2(sign * M(2, 1), -sign * M(0, 1));
    th6 = std::atan2(sign * M(1, 2), sign * M(1, 0));
  }
  PumaJoints q;
  q[0] = WrapToPi(th1 - DegToRad(params_.theta_offset_deg[0]));
  q[1] = WrapToPi(th2 - DegToRad(params_.theta_offset_deg[1]));
  q[2] = WrapToPi(th3 - DegToRad(params_.theta_offset_deg[2]));
  q[3] = th4 - off4;
  q[4] = WrapToPi(th5 - DegToRad(params_.theta_offset_deg[4]));
  q[5] = th6 - off6;
  // J4 and J6 span more than a turn: pick the 2 pi multiple nearest the reference, within limits
  // if one is.
  for (int i : {3, 5}) {
    const double ref = near != nullptr ? (*near)[i] : 0.0;
    const double lo = DegToRad(params_.joint_min_deg[static_cast<std::size_t>(i)]);
    const double hi = DegToRad(params_.joint_max_deg[static_cast<std::size_t>(i)]);
    const double base = ref + WrapToPi(q[i] - ref);
    double best = base;
    double best_cost = std::numeric_limits<double>::infinity();
    for (int k = -2; k <= 2; ++k) {
      const double cand = base + 2.0 * kPi * k;
      const double cost = std::abs(cand - ref) + ((cand < lo || cand > hi) ? 100.0 : 0.0);
      if (cost < best_cost) {
        best_cost = cost;
        best = cand;
      }
    }
    q[i] = best;
  }
  return q;
}

std::vector<PumaIkSolution> Puma761::SolveAll(const Pose& X_B_F, const PumaJoints* near) const {
  std::vector<PumaIkSolution> out;
  out.reserve(8);
  for (int i = 0; i < 8; ++i) {
    const PumaConfiguration cfg = PumaConfiguration::FromIndex(i);
    auto q = InverseKinematics(X_B_F, cfg, near);
    if (!q) continue;
    out.push_back(PumaIkSolution{*q, cfg, static_cast<bool>(CheckLimits(*q))});
  }
  return out;
}

Expected<PumaIkSolution> Puma761::SolveNearest(const Pose& X_B_F, const PumaJoints& current) const {
  const auto all = SolveAll(X_B_F, &current);
  if (all.empty()) {
    auto e = InverseKinematics(X_B_F, PumaConfiguration{}, &current);
    return e ? MakeError(ErrorCode::kOutOfRange, "PUMA 761 IK: pose unreachable") : e.error();
  }
  const PumaIkSolution* best = nullptr;
  const PumaIkSolution* best_any = nullptr;
  double best_cost = std::numeric_limits<double>::infinity();
  double best_any_cost = best_cost;
  for (const auto& s : all) {
    const double cost = (s.q - current).squaredNorm();
    if (cost < best_any_cost) {
      best_any_cost = cost;
      best_any = &s;
    }
    if (s.within_limits && cost < best_cost) {
      best_cost = cost;
      best = &s;
    }
  }
  if (best == nullptr) {
    Status st = CheckLimits(best_any->q);
    return MakeError(ErrorCode::kOutOfRange, "PUMA 761 IK: no configuration within the joint limits; nearest (" +
                                                 best_any->config.ToString() + "): " + st.error().message);
  }
  return *best;
}

PumaConfiguration Puma761::ConfigurationOf(const PumaJoints& q) const {
  const PumaJoints t = ToDhTheta(q);
  const Eigen::Vector3d p = LinkFrames(q)[3].translation();
  const double r = std::cos(t[0]) * p.x() + std::sin(t[0]) * p.y();
  const double y = params_.a3_mm * std::sin(t[2]) + params_.d4_mm * std::cos(t[2]);
  return {r >= 0.0 ? 1 : -1, y >= 0.0 ? 1 : -1, std::sin(t[4]) >= 0.0 ? 1 : -1};
}

Status Puma761::CheckLimits(const PumaJoints& q) const {
  std::string msg;
  for (int i = 0; i < 6; ++i) {
    const double v = RadToDeg(q[i]);
    const double lo = params_.joint_min_deg[static_cast<std::size_t>(i)];
    const double hi = params_.joint_max_deg[static_cast<std::size_t>(i)];
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << (msg.empty() ? "" : "; ") << "J" << (i + 1) << " = " << v << " deg is outside [" << lo << ", " << hi << "]";
      msg += os.str();
    }
  }
  if (msg.empty()) return Ok();
  return MakeError(ErrorCode::kOutOfRange, "joint limit: " + msg);
}

PumaJacobian Puma761::Jacobian(const PumaJoints& q) const {
  const auto frames = LinkFrames(q);
  const Eigen::Vector3d pF = frames[6].translation();
  PumaJacobian J;
  for (int i = 0; i < 6; ++i) {
    // Modified DH: joint i rotates about z of frame i, through its origin.
    const Eigen::Vector3d z = frames[static_cast<std::size_t>(i)].linear().col(2);
    const Eigen::Vector3d o = frames[static_cast<std::size_t>(i)].translation();
    J.block<3, 1>(0, i) = z.cross(pF - o);
    J.block<3, 1>(3, i) = z;
  }
  return J;
}

PumaSingularities Puma761::Singularities(const PumaJoints& q) const {
  const PumaJoints t = ToDhTheta(q);
  const Eigen::Vector3d p = LinkFrames(q)[3].translation();
  PumaSingularities s;
  s.wrist_sin5 = std::abs(std::sin(t[4]));
  s.elbow_mm = std::abs(params_.a3_mm * std::sin(t[2]) + params_.d4_mm * std::cos(t[2]));
  s.shoulder_mm = std::abs(std::cos(t[0]) * p.x() + std::sin(t[0]) * p.y());
  s.wrist = s.wrist_sin5 < std::sin(DegToRad(params_.wrist_singular_deg));
  s.elbow = s.elbow_mm < params_.elbow_singular_mm;
  s.shoulder = s.shoulder_mm < params_.shoulder_singular_mm;
  return s;
}

std::array<double, 6> Puma761::ToDegrees(const PumaJoints& q) {
  std::array<double, 6> d{};
  for (int i = 0; i < 6; ++i) d[static_cast<std::size_t>(i)] = RadToDeg(q[i]);
  return d;
}

PumaJoints Puma761::FromDegrees(const std::array<double, 6>& q_deg) {
  PumaJoints q;
  for (int i = 0; i < 6; ++i) q[i] = DegToRad(q_deg[static_cast<std::size_t>(i)]);
  return q;
}

}  // namespace hpt::models
