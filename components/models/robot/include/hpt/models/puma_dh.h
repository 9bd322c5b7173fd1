#pragma once
/// @file
/// Denavit-Hartenberg link transforms used by the PUMA models. Lengths in mm, angles in radians.

#include "hpt/core/pose.h"

namespace hpt::models {

/// Craig's modified DH link transform (Craig, "Introduction to Robotics", 3rd ed., eq. 3.6):
/// T_{i-1}_i = RotX(alpha_{i-1}) * TransX(a_{i-1}) * RotZ(theta_i) * TransZ(d_i).
Pose ModifiedDhTransform(double alpha_prev_rad, double a_prev_mm, double d_mm, double theta_rad);

/// The standard (distal) DH link transform (Corke, "Robotics, Vision and Control", sec. 7.1.1):
/// A_i = RotZ(theta_i) * TransZ(d_i) * TransX(a_i) * RotX(alpha_i).
Pose StandardDhTransform(double theta_rad, double d_mm, double a_mm, double alpha_rad);

/// Wraps an angle into (-pi, pi].
double WrapToPi(double angle_rad);

}  // namespace hpt::models
