#pragma once
/// @file
/// The PUMA 560 in Corke's standard DH table (Corke, "Robotics, Vision and Control", 2nd ed.,
/// sec. 7.2; Robotics Toolbox `mdl_puma560`), with the base height d1 = 0.6718 m of the reference.
/// It serves as a second, independently published fixture for the DH and FK code. Lengths mm,
/// angles radians; joints are Corke's theta directly (no offsets).

#include <Eigen/Core>

#include "hpt/core/pose.h"

namespace hpt::models {

/// Standard DH parameters of one link (Corke's order: theta, d, a, alpha).
struct StandardDhLink {
  double d_mm;
  double a_mm;
  double alpha_rad;
};

/// Corke's PUMA 560: d = [0.6718, 0, 0.15005, 0.4318, 0, 0] m, a = [0, 0.4318, 0.0203, 0, 0, 0] m,
/// alpha = [90, 0, -90, 90, -90, 0] deg.
class Puma560 {
 public:
  /// The six links of the table, in mm.
  static const StandardDhLink* Links();

  /// X_B_6 = A1 A2 ... A6 for joint angles theta (radians); no tool transform.
  static Pose ForwardKinematics(const Eigen::Matrix<double, 6, 1>& theta);
};

}  // namespace hpt::models
