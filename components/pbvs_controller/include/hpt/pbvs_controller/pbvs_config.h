#pragma once
/// @file
/// Configuration of the PBVS controller (the paper's section 5 and the GUI of Figure 5:
/// "Zcamera-offset", the X/Y/Z and yaw/pitch/roll offsets, "Stop on Current Location").

#include <Eigen/Core>
#include <span>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"

namespace hpt::pbvs_controller {

/// The rotation part of the error E_F.
enum class RotationError {
  /// The SO(3) logarithm of R_F_G * R_F_D^T: a rotation vector in F (exact for any angle).
  kSo3Log,
  /// The paper's difference of yaw, pitch and roll of X_FG and X_FD, valid for small angles
  /// (section 5, [43]); mapped to an angular velocity through the Z-Y-X rate Jacobian.
  kEulerDifference,
};
std::span<const EnumName<RotationError>> EnumNames(RotationError);

/// 6x6 gain matrix K: V_F = K * E_F; rows/columns (x, y, z, rx, ry, rz); 1/s.
using Gain = Eigen::Matrix<double, 6, 6>;

/// Every knob of the controller.
struct PbvsConfig {
  /// Distance of the desired point D along C's z axis, mm > 0 (the paper's 600).
  double zcamera_offset_mm = 600.0;
  /// X, Y, Z offsets of D in C, mm (added to (0, 0, zcamera_offset_mm)), finite.
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
  /// Yaw, pitch, roll offsets of D's frame, deg in [-180, 180], applied in D's own frame:
  /// R_C_D = R_base * Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Vector3d offset_deg = Eigen::Vector3d::Zero();
  /// D's base orientation. true: parallel to C turned half a turn about C's x axis
  /// (R_base = diag(1, -1, -1)), so that D's z axis faces the camera as the TOB's w does (eq. 7)
  /// and the zero-offset equilibrium is the TOB square to the optical axis with u along C's x.
  /// false: exactly parallel to C (R_base = I), as the paper words it.
  bool desired_faces_camera = true;
  /// Rotation error form (default: the SO(3) log).
  RotationError rotation_error = RotationError::kSo3Log;
  /// Gain K, 1/s; must have a positive diagonal. Default 2/s on every axis.
  Gain gain_per_s = Gain::Identity() * 2.0;
  /// Adds p_F_G x w to the linear part so that turning the camera does not sweep the TOB
  /// sideways (exact decoupling for a still target); false gives the paper's plain V_F = K E_F.
  bool compensate_rotation = true;
  /// Robot limits: |v| <= linear_limit_mm_s and |w| <= angular_limit_deg_s (Euclidean norms),
  /// both > 0 (the paper's 100 mm/s and 60 deg/s). Exceeding either scales the whole screw.
  double linear_limit_mm_s = 100.0;
  double angular_limit_deg_s = 60.0;
  /// Control the rotation when all three sources are seen (false: position only always).
  bool control_rotation = true;
  /// Track the position of what one or two sources give (false: treat as lost).
  bool position_only_allowed = true;
  /// "Stop on Current Location": when the TOB is lost, stop (true) or return to the initial
  /// flange pose (false).
  bool stop_on_current_location = true;
  /// Gain of the return to the initial location, 1/s > 0, and its arrival tolerances (mm, deg > 0).
  double return_gain_per_s = 1.0;
  double return_tolerance_mm = 0.05;
  double return_tolerance_deg = 0.02;
  /// A measurement older than this (by its stamp) counts as lost, ms > 0. Between images the last
  /// measurement is reused, carried to the current flange pose.
  double max_measurement_age_ms = 100.0;
  /// Consecutive good measurements needed to re-acquire a lost TOB, >= 1.
  int reacquire_cycles = 1;
  /// The control cycle, ms > 0 (the ALTER cycle, 28): the longest step the resume ramp credits.
  double cycle_ms = 28.0;
  /// Steps further apart than this many cycles mean the arm held in between (no robot state, no
  /// correction: a lost link); the screw then resumes from zero, ramped. >= 1.
  int max_step_gap_cycles = 3;
  /// The resume ramp: after a hold (TOB lost, link lost, or a gap between steps) the screw's
  /// change per step is at most accel * dt (dt the time since the previous step, at most
  /// cycle_ms), linear mm/s^2 > 0 and angular deg/s^2 > 0, until the controller's screw is
  /// reached. The defaults take a screw from 0 to the 100 mm/s limit in 0.4 s (15 cycles).
  double resume_accel_mm_s2 = 250.0;
  double resume_accel_deg_s2 = 150.0;
  /// Dither: while tracking, D moves on a circle of this radius in C's x-y plane, mm in
  /// [0, 2] (0: D stays), once every dither_period_ms (> 0), and the circle's velocity is fed
  /// forward to the flange, so that the TOB traces it in the image. A TOB held at one place in
  /// the image shows the camera the same pixel phases frame after frame, and their centroids'
  /// bias does not average out over a recording window or along a side; on a circle of a
  /// fraction of a pixel it does (docs/validation.md, "Dithering the desired point").
  double dither_mm = 0.0;
  double dither_period_ms = 280.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("zcamera_offset_mm", &zcamera_offset_mm);
    a->Visit("offset_mm", &offset_mm);
    a->Visit("offset_deg", &offset_deg);
    a->Visit("desired_faces_camera", &desired_faces_camera);
    a->Visit("rotation_error", &rotation_error);
    a->Visit("gain_per_s", &gain_per_s);
    a->Visit("compensate_rotation", &compensate_rotation);
    a->Visit("linear_limit_mm_s", &linear_limit_mm_s);
    a->Visit("angular_limit_deg_s", &angular_limit_deg_s);
    a->Visit("control_rotation", &control_rotation);
    a->Visit("position_only_allowed", &position_only_allowed);
    a->Visit("stop_on_current_location", &stop_on_current_location);
    a->Visit("return_gain_per_s", &return_gain_per_s);
    a->Visit("return_tolerance_mm", &return_tolerance_mm);
    a->Visit("return_tolerance_deg", &return_tolerance_deg);
    a->Visit("max_measurement_age_ms", &max_measurement_age_ms);
    a->Visit("reacquire_cycles", &reacquire_cycles);
    a->Visit("cycle_ms", &cycle_ms);
    a->Visit("max_step_gap_cycles", &max_step_gap_cycles);
    a->Visit("resume_accel_mm_s2", &resume_accel_mm_s2);
    a->Visit("resume_accel_deg_s2", &resume_accel_deg_s2);
    a->Visit("dither_mm", &dither_mm);
    a->Visit("dither_period_ms", &dither_period_ms);
  }

  /// Every problem at once, each naming its field and value (kInvalidConfig).
  Status Validate() const;
};

}  // namespace hpt::pbvs_controller
