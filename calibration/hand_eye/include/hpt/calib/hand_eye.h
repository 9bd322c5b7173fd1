#pragma once
/// @file
/// Hand-eye calibration of the PSVS camera on the robot flange (docs/architecture.md section 8).
///
/// Frames: W robot world (base), F flange, C camera, B calibration board (fixed in W).
/// Inputs per station i: the robot pose X_W_F[i] (from the controller) and the board pose
/// X_C_B[i] (from PnP on the board corners, or the corners themselves). Unknowns: X_F_C (the
/// hand-eye transform, "X") and X_W_B (the board in the world, "Y"). The closed loop is
///   X_W_F[i] * X_F_C * X_C_B[i] = X_W_B          for every i,
/// i.e. Zhuang's AX = YB (Zhuang, Roth, Sudhakar, IEEE T-RA 10(4), 1994; the paper's ref. [42])
/// with A = X_W_F[i], B = X_C_B[i]^-1; relative motions between stations give AX = XB
/// (A = X_W_F[i]^-1 X_W_F[j], B = X_C_B[i] X_C_B[j]^-1).
///
/// Closed forms: OpenCV's cv::calibrateHandEye (Tsai, Park, Horaud, Andreff, Daniilidis) for
/// AX = XB and cv::calibrateRobotWorldHandEye (Shah, Li) for AX = YB, used as starting points.
///
/// Refinement (maximum likelihood): errors-in-variables over all stations. Variables X_F_C,
/// X_W_B and, per station, the true robot pose X_W_F[i]*. Residuals, each divided by its noise
/// sigma (HandEyeNoise):
///   robot prior      W vee(R_meas^T R*),  (t* - t_meas) / s_robot_trans;
///   camera (poses)   W vee(R_meas^T R_pred), (t_pred - t_meas) / s_cam_trans, with
///                    X_C_B_pred = X_F_C^-1 * X_W_F[i]*^-1 * X_W_B;
///   camera (corners) (project(X_C_B_pred * p_B) - uv) / s_px, when corners and intrinsics are given.
/// vee(R) = 0.5 (R32 - R23, R13 - R31, R21 - R12) is the rotation vector of R to third order in
/// the (small) residual angle; W = J_r(w_meas)^-1 / s_rot whitens noise added to the measured
/// rotation vector w_meas (first order), or I / s_rot for isotropic tangent noise. Rotations in rad, translations in the caller's length unit (mm in
/// the project; any unit works if the sigmas use the same one).

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "hpt/calib/pinhole_camera.h"
#include "hpt/calib/zhang.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::calib {

/// Closed-form methods (OpenCV's names).
enum class HandEyeMethod { kTsai, kPark, kHoraud, kAndreff, kDaniilidis };
enum class RobotWorldMethod { kShah, kLi };

/// How rotation noise enters a measured pose.
enum class RotationNoiseModel {
  kRotationVector,  ///< Added to the reported rotation vector (rx, ry, rz), as controllers and
                    ///< OpenCV's own test report it; whitened with the inverse right Jacobian.
  kTangent,         ///< Isotropic body-frame perturbation R_meas = R Exp(n).
};

/// Measurement noise (1-sigma per component) used to weight the refinement.
struct HandEyeNoise {
  RotationNoiseModel rotation_model = RotationNoiseModel::kRotationVector;  ///< See the enum.
  double camera_rotation_rad = 0.002;   ///< Board pose rotation noise, rad (> 0).
  double camera_translation = 5.0;      ///< Board pose translation noise, length unit (> 0).
  double robot_rotation_rad = 0.001;    ///< Flange pose rotation noise, rad (> 0).
  double robot_translation = 1.0;       ///< Flange pose translation noise, length unit (> 0).
  double pixel_px = 0.5;                ///< Corner noise, px (> 0), for the corner residuals.
};

/// Options of the hand-eye solvers.
struct HandEyeOptions {
  HandEyeMethod start = HandEyeMethod::kPark;          ///< AX = XB closed form used as the start.
  RobotWorldMethod robot_world_start = RobotWorldMethod::kShah;  ///< AX = YB closed form start.
  HandEyeNoise noise;                                  ///< Residual weights.
  bool refine = true;                                  ///< Run the maximum-likelihood refinement.
  bool refine_robot_poses = true;                      ///< Treat robot poses as noisy (errors in variables).
  double min_rotation_deg = 10.0;      ///< Degeneracy gate: largest relative rotation must reach this.
  double min_axis_separation_deg = 15.0;  ///< Two motions with axes at least this far apart needed.
  int max_iterations = 100;            ///< Solver iteration cap.
};

/// Result of a hand-eye solve.
struct HandEyeResult {
  Pose X_F_C;            ///< Camera in the flange frame.
  Pose X_W_B;            ///< Board in the world frame.
  Pose X_F_C_start;      ///< The closed-form start.
  Pose X_W_B_start;      ///< Its board pose.
  std::vector<double> rotation_residual_rad;  ///< Per station: angle of X_C_B_meas^-1 X_C_B_pred.
  std::vector<double> translation_residual;   ///< Per station: |t_pred - t_meas| (length unit).
  std::vector<double> reprojection_rms_px;    ///< Per station, when corners were used (else empty).
  std::array<double, 6> X_F_C_std{};  ///< 1-sigma of X_F_C: rotation vector (rad) then translation.
  double reduced_chi2 = 0.0;           ///< Weighted SSR / (M - P); ~1 when the sigmas are right.
  bool covariance_valid = false;
  std::string solver_summary;
};

/// Refuses data sets that cannot determine X_F_C: fewer than 3 stations, mismatched counts, or
/// too little rotation spread (no relative motion of at least min_rotation_deg, or all such
/// motions about axes within min_axis_separation_deg of each other). kInvalidArgument with the
/// measured spread in the message.
Status CheckHandEyeData(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                        const HandEyeOptions& options);

/// OpenCV's AX = XB closed form (cv::calibrateHandEye). Errors: kInternal if OpenCV throws.
Expected<Pose> HandEyeClosedForm(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                                 HandEyeMethod method);

/// OpenCV's AX = YB closed form (cv::calibrateRobotWorldHandEye): returns {X_F_C, X_W_B}.
Expected<std::pair<Pose, Pose>> RobotWorldClosedForm(const std::vector<Pose>& X_W_F,
                                                     const std::vector<Pose>& X_C_B,
                                                     RobotWorldMethod method);

/// AX = XB: closed-form start (options.start), X_W_B from the mean of the closed loops, then the
/// refinement on pose residuals.
Expected<HandEyeResult> CalibrateHandEye(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                                         const HandEyeOptions& options = {});

/// Corner observations for the reprojection refinement of AX = YB.
struct CornerObservations {
  PinholeCamera camera;               ///< Calibrated intrinsics and distortion (held fixed).
  std::vector<BoardView> views;       ///< One per station, same order as X_W_F.
};

/// AX = YB (Zhuang): closed-form start (options.robot_world_start), refined on reprojection error
/// when `corners` is given (X_C_B is then used only for the start), on pose residuals otherwise.
Expected<HandEyeResult> CalibrateRobotWorldHandEye(const std::vector<Pose>& X_W_F,
                                                   const std::vector<Pose>& X_C_B,
                                                   const HandEyeOptions& options = {},
                                                   const CornerObservations* corners = nullptr);

}  // namespace hpt::calib
