#pragma once
/// @file
/// Driver endpoint (tip) calibration of the TOB (the paper's section 4.1).
///
/// Frames: W world (robot base), G the TOB frame (eqs. 7-8), P the driver tip, parallel to G
/// (eq. 9, G_R_P = I), so the unknown is the tip position p_G = G_t_P (mm). During the procedure
/// the tip rests on a fixed point p_W (the geometric centre of a pattern, P' of eq. 10) while the
/// TOB is rotated about it; station i gives the TOB pose X_W_G[i] = X_W_F X_F_C X_C_G (eq. 12)
/// and, optionally, the three source centres measured in W.
///
/// Methods:
///  - PaperAveraging: eqs. (10)-(13): p_W is measured separately (eq. 10 per sample, averaged by
///    eq. 11), then p_G[i] = X_W_G[i]^-1 p_W (eq. 12) and p_G = mean p_G[i] (eq. 13).
///  - CalibratePivot: least squares. The algebraic start solves R_i p_G - p_W = -t_i for
///    (p_G, p_W) over all stations (3N x 6 linear least squares). The Ceres refinement is the
///    maximum-likelihood fit of the measured source centres m_ij (isotropic noise):
///      r_ij = R_i a_j + p_W - R_i p_G - m_ij,   unknowns p_G, p_W and every R_i,
///    i.e. every station's pose is constrained to pivot about p_W (a_j: the sources in G). When
///    no source centres are given it fits the poses instead (rotation and translation residuals
///    weighted by the given sigmas). This is the full maximum-likelihood model (each station's
///    translation is fixed by the pivot, t_i = p_W - R_i p_G) and it reaches the Cramer-Rao bound
///    (tests/unit/calibration/pivot_test.cc). Stations whose pivot residual is an outlier
///    (slipped tip) are rejected and the fit repeated: with source centres the residual
///    X_W_G[i] p_G - p_W is first whitened by the covariance that the rigid fit of the sources
///    gives the tip (it depends on the station's orientation: a small body and a long lever arm
///    make it strongly anisotropic), so that good stations are not rejected for their
///    orientation; without, its length is used.
///  - Both residual conventions are reported: the pivot residual |X_W_G[i] p_G - p_W| (RMS over
///    stations) and the source residual |r_ij| (RMS over sources). Neither is the tip accuracy:
///    the accuracy is the reported 1-sigma (covariance scaled by SSR / (M - P)).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::calib {

/// One station of the pivot procedure.
struct PivotStation {
  Pose X_W_G;                               ///< Measured TOB pose in the world (mm).
  std::vector<Eigen::Vector3d> sources_W;   ///< Measured source centres in W (mm), same order as
                                            ///< PivotOptions::sources_G; empty for pose-only.
};

/// Options of CalibratePivot.
struct PivotOptions {
  std::vector<Eigen::Vector3d> sources_G;   ///< Source centres in G (mm), needed with sources_W.
  double min_orientation_spread_deg = 15.0; ///< Gate: largest angle of a station from the mean orientation.
  double max_tip_scatter_mm = 5.0;          ///< Gate: RMS pivot residual of the inliers must stay below.
  double outlier_threshold = 4.0;           ///< Reject a station if its (whitened) residual > this x robust scale.
  double min_outlier_residual_mm = 0.5;     ///< ... and > this (no rejection inside the noise floor).
  bool reject_outliers = true;              ///< Drop slipped stations.
  bool refine = true;                       ///< Run the Ceres refinement.
  double pose_rotation_sigma_rad = 0.005;   ///< Pose-only refinement: rotation weight (rad, > 0).
  double pose_translation_sigma_mm = 0.25;  ///< Pose-only refinement: translation weight (mm, > 0).
};

/// Result of CalibratePivot.
struct PivotResult {
  Eigen::Vector3d p_G_mm = Eigen::Vector3d::Zero();  ///< Tip in the TOB frame (G_t_P), mm.
  Eigen::Vector3d p_W_mm = Eigen::Vector3d::Zero();  ///< Pivot point in the world, mm.
  Eigen::Vector3d p_G_algebraic_mm = Eigen::Vector3d::Zero();  ///< The algebraic solution (inliers).
  Eigen::Matrix3d p_G_covariance = Eigen::Matrix3d::Zero();    ///< mm^2, scaled by SSR / (M - P).
  Eigen::Vector3d p_G_std_mm = Eigen::Vector3d::Zero();        ///< sqrt of the diagonal.
  Eigen::Vector3d p_W_std_mm = Eigen::Vector3d::Zero();        ///< 1-sigma of p_W.
  std::vector<bool> inlier;                  ///< Per station.
  int num_outliers = 0;
  double orientation_spread_deg = 0.0;       ///< Largest angle of a station from the mean orientation.
  double pivot_rms_mm = 0.0;                 ///< RMS |X_W_G[i] p_G - p_W| over inliers (convention 1).
  double source_rms_mm = 0.0;                ///< RMS 3-D source residual over inliers (convention 2).
  std::vector<double> station_residual_mm;   ///< Per station pivot residual.
  bool covariance_valid = false;
  std::string solver_summary;
};

/// Result of the paper's averaging (eqs. 10-13).
struct PaperAveragingResult {
  Eigen::Vector3d p_W_mm;          ///< Eq. (11): mean of the measured pattern centres.
  Eigen::Vector3d p_G_mm;          ///< Eq. (13): mean of the per-station tips.
  Eigen::Vector3d p_G_scatter_mm;  ///< Per-axis standard deviation of the per-station tips (eq. 12).
  Eigen::Vector3d p_G_std_mm;      ///< Standard error of the mean, scatter / sqrt(N).
};

/// Rigid fit (Kabsch/Horn): the pose X_W_G minimising sum |X_W_G a_j - m_j|^2. Needs >= 3
/// non-collinear points; kInvalidArgument otherwise.
Expected<Pose> FitRigid(const std::vector<Eigen::Vector3d>& a_G, const std::vector<Eigen::Vector3d>& m_W);

/// The paper's two-step averaging. `p_W_samples` are the eq. (10) measurements of the pattern
/// centre P' (W frame, mm); `X_W_G` the TOB poses while the tip touches P'. kInvalidArgument if
/// either list is empty.
Expected<PaperAveragingResult> PaperAveraging(const std::vector<Eigen::Vector3d>& p_W_samples,
                                              const std::vector<Pose>& X_W_G);

/// Least-squares pivot calibration with outlier rejection and data gates. Errors
/// (kInvalidArgument): fewer than 4 stations, sources given without sources_G or with a wrong
/// count, orientation spread below min_orientation_spread_deg, tip scatter above
/// max_tip_scatter_mm (both with the measured value), too few inliers left.
Expected<PivotResult> CalibratePivot(const std::vector<PivotStation>& stations, const PivotOptions& options = {});

}  // namespace hpt::calib
