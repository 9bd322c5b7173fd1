#pragma once
/// @file
/// Joint calibration of the PSVS (the paper's section 2, eqs. 1-6; model in
/// hpt/models/psvs_camera.h): both virtual views share the real camera's intrinsics (a_u, a_v,
/// skew, distortion centre u0, v0) and distortion (k1, k2, p1, p2, k3); each view has its own
/// image centre (u0R, v0R), (u0L, v0L); the view centres in C are R = (b/2, 0, -b/2) and
/// L = (-b/2 - m, 0, -b/2 + l) (eq. 3). Every board view is one pose X_C_B seen by both views.
///
/// Residual per board corner and view: ProjectDistorted(X_C_B p_B) - measured (px), i.e.
/// eq. (3)'s parallel pinhole in the view, then the real camera's lens distortion.
///
/// Gauge: moving every board by (d, 0, -d) and setting b' = b - 2d, m' = m + 2d leaves all
/// projections unchanged, so only b + m (and l) are determined by images. m is therefore held at
/// its eq. (5) value (or a given one) and b, l are estimated; `l` can be held at eq. (6) too.
/// Standard deviations come from ceres::Covariance scaled by SSR / (M - P).
///
/// The start: each view calibrated on its own with Zhang (zhang.h), the baseline from the
/// relative board positions in the two view frames (O_L - O_R = t_R - t_L for parallel views),
/// which is also the "each view on its own" result reported for comparison.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "hpt/calib/zhang.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/models/psvs_camera.h"

namespace hpt::calib {

/// One board view in the complex image: corners in the right and in the left virtual view.
struct PsvsBoardView {
  std::vector<Eigen::Vector3d> board_points;  ///< Board frame, z = 0 (mm).
  std::vector<Eigen::Vector2d> right_px;      ///< Measured (distorted) pixels in the right view.
  std::vector<Eigen::Vector2d> left_px;       ///< Measured (distorted) pixels in the left view.
};

/// Options of CalibratePsvs.
struct PsvsCalibrationOptions {
  models::PsvsCameraConfig nominal;  ///< Image size, mirror geometry (eqs. 5-6) and switches.
  bool estimate_l = true;            ///< Estimate l (false: hold it at eq. (6)).
  bool estimate_skew = false;        ///< Estimate the skew c (false: 0).
  bool estimate_k3 = false;          ///< Estimate k3 (false: held at the nominal value; boards
                                     ///< seen by both views rarely reach the image corners).
};

/// The paper's mirrors alignment check, from the joint fit.
struct MirrorAlignmentReport {
  double v_centre_offset_px = 0.0;   ///< v0L - v0R: vertical misalignment of the views.
  double u_centre_offset_px = 0.0;   ///< u0L - u0R.
  double right_rms_u_px = 0.0, right_rms_v_px = 0.0;  ///< Residual RMS per view and axis.
  double left_rms_u_px = 0.0, left_rms_v_px = 0.0;
  double l_minus_eq6_mm = 0.0;       ///< Estimated l - eq. (6) l.
  double l_sigma_mm = 0.0;           ///< Its 1-sigma.
  bool aligned = true;               ///< Residuals isotropic (v RMS within 1.5x of u RMS per view)
                                     ///< and l within 3 sigma of eq. (6).
  std::string text;                  ///< One-screen report.
};

/// Result of CalibratePsvs.
struct PsvsCalibrationResult {
  models::PsvsCameraConfig config;   ///< The calibrated model (m_mm, l_mm set explicitly).
  std::vector<Pose> X_C_B;           ///< Board poses in C.
  double b_std_mm = 0.0, l_std_mm = 0.0;
  double u0R_std_px = 0.0, v0R_std_px = 0.0, u0L_std_px = 0.0, v0L_std_px = 0.0;
  double a_u_std_px = 0.0, a_v_std_px = 0.0;
  double rms_px = 0.0;               ///< sqrt(SSR / number of corner observations).
  double sigma_px = 0.0;             ///< sqrt(SSR / (M - P)).
  int num_residuals = 0, num_parameters = 0;
  bool covariance_valid = false;     ///< False if ceres::Covariance failed; the stds are then 0.
  // Each view on its own (the start), for comparison.
  double separate_b_mm = 0.0;        ///< -(O_L - O_R).x - m.
  double separate_l_mm = 0.0;        ///< (O_L - O_R).z.
  double separate_u0R_px = 0.0, separate_v0R_px = 0.0, separate_u0L_px = 0.0, separate_v0L_px = 0.0;
  MirrorAlignmentReport alignment;
  std::string solver_summary;
};

/// Joint calibration. Errors: kInvalidArgument (fewer than 3 views, mismatched point counts,
/// naming the view), kInvalidConfig (nominal config invalid), kNotConverged.
Expected<PsvsCalibrationResult> CalibratePsvs(const std::vector<PsvsBoardView>& views,
                                              const PsvsCalibrationOptions& options);

}  // namespace hpt::calib
