#include "hpt/core/state_vector.h"

#include <cmath>
#include <cstdio>

namespace hpt {

Eigen::Vector3d EulerZYXFromRotation(const Eigen::Matrix3d& R) {
  // R = [cy cp, cy sp sr - sy cr, cy sp cr + sy sr;
  //      sy cp, sy sp sr + cy cr, sy sp cr - cy sr;
  //      -sp,   cp sr,            cp cr]
  const double cp = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), cp);
  if (cp > 1e-10) {
    return {std::atan2(R(1, 0), R(0, 0)), pitch, std::atan2(R(2, 1), R(2, 2))};
  }
  // Gimbal lock: with roll = 0, R(0,1) = -sin(yaw) and R(1,1) = cos(yaw) for either sign of pitch.
  return {std::atan2(-R(0, 1), R(1, 1)), pitch, 0.0};
}

Eigen::Matrix3d RotationFromEulerZYX(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

StateVector ToStateVector(const Pose& X) {
  const Eigen::Vector3d ypr = EulerZYXFromRotation(X.linear());
  const Eigen::Vector3d t = X.translation();
  return {t.x(), t.y(), t.z(), RadToDeg(ypr[0]), RadToDeg(ypr[1]), RadToDeg(ypr[2])};
}

Pose ToPose(const StateVector& s) {
  return MakePose(RotationFromEulerZYX(DegToRad(s.yaw_deg), DegToRad(s.pitch_deg), DegToRad(s.roll_deg)),
                  Eigen::Vector3d(s.x_mm, s.y_mm, s.z_mm));
}

std::string ToString(const StateVector& s, int decimals) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "x=%.*f y=%.*f z=%.*f yaw=%.*f pitch=%.*f roll=%.*f", decimals, s.x_mm,
                decimals, s.y_mm, decimals, s.z_mm, decimals, s.yaw_deg, decimals, s.pitch_deg, decimals,
                s.roll_deg);
  return buf;
}

}  // namespace hpt
