#include "hpt/core/pose.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace hpt {

Pose MakePose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t_mm) {
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = t_mm;
  return X;
}

Pose MakeTranslation(double x_mm, double y_mm, double z_mm) {
  return MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x_mm, y_mm, z_mm));
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Eigen::Matrix3d RotationExp(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = Skew(w);
  if (theta < 1e-8) {
    // Second-order Taylor expansion of Rodrigues' formula.
    return Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
  }
  return Eigen::Matrix3d::Identity() + (std::sin(theta) / theta) * W +
         ((1.0 - std::cos(theta)) / (theta * theta)) * W * W;
}

Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R) {
  // theta from atan2(sin, cos) stays accurate at both ends, where acos(cos) alone does not.
  const Eigen::Vector3d vee(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double cos_theta = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double theta = std::atan2(0.5 * vee.norm(), cos_theta);
  if (theta < 1e-6) {
    return 0.5 * vee;  // sin(theta)/theta -> 1
  }
  if (theta > kPi - 1e-3) {
    // Near pi the antisymmetric part vanishes; take the axis from R + I = 2 a a^T (+ O(pi-theta)).
    const Eigen::Matrix3d S = 0.5 * (R + R.transpose());
    const Eigen::Matrix3d B = (S - cos_theta * Eigen::Matrix3d::Identity()) / (1.0 - cos_theta);
    Eigen::Index k = 0;
    B.diagonal().maxCoeff(&k);
    Eigen::Vector3d axis = B.col(k) / std::sqrt(std::max(B(k, k), 1e-300));
    if (axis.dot(vee) < 0.0) axis = -axis;  // the sign from the small antisymmetric part
    return theta * axis.normalized();
  }
  return (theta / (2.0 * std::sin(theta))) * vee;
}

double RotationAngleBetween(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb) {
  return RotationLog(Ra.transpose() * Rb).norm();
}

Pose InterpolatePose(const Pose& a, const Pose& b, double t) {
  const Eigen::Quaterniond qa(a.linear());
  const Eigen::Quaterniond qb(b.linear());
  return MakePose(qa.slerp(t, qb).toRotationMatrix(),
                  (1.0 - t) * a.translation() + t * b.translation());
}

Pose ConstantVelocityPose(const Pose& a, const Pose& b, double s) {
  const Eigen::Vector3d w = RotationLog(a.linear().transpose() * b.linear());
  return MakePose(a.linear() * RotationExp(s * w), a.translation() + s * (b.translation() - a.translation()));
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace hpt
