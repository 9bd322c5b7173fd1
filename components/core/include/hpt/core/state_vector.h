#pragma once
/// @file
/// The paper's six-component state vector X = (x, y, z, yaw, pitch, roll) (section 4, steps 9-10):
/// position in mm, angles in degrees, with R = Rz(yaw) * Ry(pitch) * Rx(roll) (Z-Y-X, intrinsic).

#include <array>
#include <string>

#include "hpt/core/pose.h"

namespace hpt {

/// A pose as the paper writes it. Angles: yaw in (-180, 180], pitch in [-90, 90], roll in (-180, 180].
struct StateVector {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double z_mm = 0.0;
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;

  /// {x, y, z, yaw, pitch, roll} in the units above.
  std::array<double, 6> ToArray() const { return {x_mm, y_mm, z_mm, yaw_deg, pitch_deg, roll_deg}; }
  static StateVector FromArray(const std::array<double, 6>& a) { return {a[0], a[1], a[2], a[3], a[4], a[5]}; }
};

/// Yaw, pitch, roll (radians) of a rotation matrix, with R = Rz(yaw) Ry(pitch) Rx(roll).
/// At gimbal lock (|pitch| = 90 deg, cos(pitch) below 1e-10) only yaw - roll (pitch = +90) or
/// yaw + roll (pitch = -90) is defined; roll is then set to 0 and yaw carries the whole angle,
/// so RotationFromEulerZYX of the result reproduces R exactly.
Eigen::Vector3d EulerZYXFromRotation(const Eigen::Matrix3d& R);

/// Rz(yaw) * Ry(pitch) * Rx(roll), angles in radians.
Eigen::Matrix3d RotationFromEulerZYX(double yaw_rad, double pitch_rad, double roll_rad);

/// The state vector of a pose (mm, degrees).
StateVector ToStateVector(const Pose& X);

/// The pose of a state vector.
Pose ToPose(const StateVector& s);

/// "x=.. y=.. z=.. yaw=.. pitch=.. roll=.." with the given number of decimals.
std::string ToString(const StateVector& s, int decimals = 3);

}  // namespace hpt
