#pragma once
/// @file
/// Rigid poses and rotations (docs/architecture.md section 2).
///
/// A pose `X_a_b` is the pose of frame b in frame a: it maps b-coordinates to a-coordinates,
/// p_a = X_a_b * p_b. Chains read inner names: X_W_G = X_W_F * X_F_C * X_C_G. Lengths are mm,
/// angles radians (user-facing state vectors use degrees, see state_vector.h).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hpt {

/// A rigid transform; translation in mm.
using Pose = Eigen::Isometry3d;

/// Builds a pose from a rotation matrix (orthonormal, det +1) and a translation in mm.
Pose MakePose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t_mm);

/// Builds a pure translation, mm.
Pose MakeTranslation(double x_mm, double y_mm, double z_mm);

/// SO(3) exponential: rotation by |w| radians about w/|w| (Rodrigues); exact near zero.
Eigen::Matrix3d RotationExp(const Eigen::Vector3d& w_rad);

/// SO(3) logarithm: the rotation vector w (|w| in [0, pi]) with RotationExp(w) = R.
/// Near |w| = pi the axis is taken from the symmetric part of R, so the result stays accurate.
Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R);

/// The angle of the relative rotation between two rotations, radians in [0, pi].
double RotationAngleBetween(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb);

/// Interpolates between two poses at t in [0, 1]: linear in translation, slerp in rotation.
Pose InterpolatePose(const Pose& a, const Pose& b, double t);

/// The pose at parameter s on the constant-velocity motion through a (s = 0) and b (s = 1):
/// translation a + s (b - a), rotation R_a Exp(s Log(R_a^T R_b)) (the relative rotation taken
/// in a's frame). s outside [0, 1] extrapolates; inside it equals InterpolatePose.
Pose ConstantVelocityPose(const Pose& a, const Pose& b, double s);

/// Re-orthonormalises a rotation matrix that drifted (nearest rotation, via SVD).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& M);

/// Skew-symmetric cross-product matrix [v]x, so [v]x * u = v x u.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

/// Degrees to radians and back.
constexpr double kPi = 3.14159265358979323846;
constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }
constexpr double kRadToDeg = 180.0 / kPi;  ///< deg per rad, for scaling vectors and covariances

}  // namespace hpt
