#include "hpt/models/puma_dh.h"

#include <cmath>

namespace hpt::models {

Pose ModifiedDhTransform(double alpha_prev_rad, double a_prev_mm, double d_mm, double theta_rad) {
  const double ca = std::cos(alpha_prev_rad), sa = std::sin(alpha_prev_rad);
  const double ct = std::cos(theta_rad), st = std::sin(theta_rad);
  // Craig eq. 3.6, written out so that no rounding of composed rotations enters.
  Eigen::Matrix4d T;
  T << ct, -st, 0.0, a_prev_mm,
       st * ca, ct * ca, -sa, -sa * d_mm,
       st * sa, ct * sa, ca, ca * d_mm,
       0.0, 0.0, 0.0, 1.0;
  Pose X;
  X.matrix() = T;
  return X;
}

Pose StandardDhTransform(double theta_rad, double d_mm, double a_mm, double alpha_rad) {
  const double ca = std::cos(alpha_rad), sa = std::sin(alpha_rad);
  const double ct = std::cos(theta_rad), st = std::sin(theta_rad);
  Eigen::Matrix4d T;
  T << ct, -st * ca, st * sa, a_mm * ct,
       st, ct * ca, -ct * sa, a_mm * st,
       0.0, sa, ca, d_mm,
       0.0, 0.0, 0.0, 1.0;
  Pose X;
  X.matrix() = T;
  return X;
}

double WrapToPi(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

}  // namespace hpt::models
