#pragma once
/// @file
/// The uncertainty of a taught vector (docs/architecture.md section 4, "The uncertainty of a
/// taught vector"): a 6x6 covariance of [position (mm); rotation error (rad)] in W, where the
/// rotation error is the rotation vector d of a left perturbation in W, R_true = Exp(d) R_est,
/// and the position error is p_true - p_est.
///
/// The chain, frame by frame and then per vector:
///  1. One frame's G in W (TobSample::cov_G_W): the tracker's covariances in the camera frame C
///     (its position from the three triangulated sources, eq. 4 and 5; its rotation error from
///     eq. 7) turned into W (tob_tracker::PoseCovarianceInW; TobState.cov_g_w on the wire).
///  2. The driver tip P = G * X_G_P (eq. 9): p_P = p_G + R_W_G p_G_P, so
///     dp_P = dp_G - [r]x d with r = R_W_G p_G_P, and P's rotation error is G's. Its covariance
///     is J C_G J^T, J = [[I, -[r]x], [0, I]]: the 120 mm lever turns G's angle noise into tip
///     position noise, and correlates the two.
///  3. The window's combination (the recorder's mean of N frames): the covariance of the mean,
///     (1 / N^2) sum_ij rho_ij (C_i + C_j) / 2, with rho_ii = 1 and, between two frames,
///     rho_ij = static_correlation * exp(-|c_i - c_j| / correlation_length_mm), c the TOB's
///     position in the camera frame C (TobSample::p_C_G_mm): a TOB that stays at one place in
///     the image shows the camera the same pixel phases, so part of the error (the centroids'
///     pixel-phase bias) repeats from frame to frame and does not average out; as the TOB moves
///     across pixels it decorrelates. The distance is in C, not W: the servo keeps the TOB near
///     one place in the image while it moves in W (within a fraction of a millimetre of D, while
///     a frame apart it has moved 0.7 mm in W at 25 mm/s).
///  4. What all frames of a vector share, added once: the tip calibration's position covariance
///     (tip_sigma_mm, isotropic in G, through R_W_G), the arm's repeatability at the flange
///     (flange_sigma_mm and flange_sigma_deg, isotropic in W, through the lever from the flange
///     to the recorded point) and the rounding of the flange pose in the robot states
///     (flange_resolution_mm and _deg, the same way), and the time alignment's error
///     (alignment_sigma_ms times the vector's speed and angular rate over its window).
///
/// Units: mm, rad and mm/s, rad/s in the code; the path files write mm and deg (path.h).
/// Errors: none; a zero matrix means "unknown" (a frame without a covariance makes its vector's
/// unknown).

#include <span>

#include <Eigen/Core>

#include "hpt/core/expected.h"

namespace hpt::path_store {

/// A 6x6 covariance of [position mm; rotation error rad] (see the file comment).
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Settings of the per-vector uncertainty (PathRecorderConfig::uncertainty).
struct UncertaintyConfig {
  /// The share of one frame's error that repeats in another frame with the TOB at the same
  /// place in the image, [0, 1]. The default is the twin's (docs/validation.md, "The uncertainty
  /// of each taught vector": 30 seeds, each with the TOB at another place in the image); a rig
  /// measures its own from a still TOB held at several places.
  double static_correlation = 0.12;
  /// How far the TOB moves in C (at its depth) before that shared part has decorrelated by 1/e,
  /// mm, > 0 (the twin's: a tenth of a millimetre, a sixth of a pixel at 600 mm).
  double correlation_length_mm = 0.1;
  /// The driver tip calibration's 1-sigma, per axis of G, mm, >= 0 (0: the twin's exact tip).
  double tip_sigma_mm = 0.0;
  /// The arm's repeatability at the flange, 1-sigma per axis of W, mm and deg, >= 0 (0: the
  /// twin's exact arm; a PUMA 761 is specified at +-0.2 mm).
  double flange_sigma_mm = 0.0;
  double flange_sigma_deg = 0.0;
  /// The resolution of the flange pose in the robot states, mm and deg, >= 0 (the ALTER STATUS
  /// carries 0.01 mm and 0.001 deg, puma_alter/alter.h): each frame's pose is rounded within it,
  /// a uniform error of sigma q / sqrt(12) per axis (2.9 um; 0.001 deg turns into 3.4 um at the
  /// demo's 665 mm from the flange to the TOB), which the frames of a vector at rest share.
  double flange_resolution_mm = 0.01;
  double flange_resolution_deg = 0.001;
  /// The error of an image's capture stamp against the flange poses it is paired with, 1-sigma,
  /// ms, >= 0 (the camera stamp's error; the robot state's sampling-instant estimate).
  double alignment_sigma_ms = 0.05;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("static_correlation", &static_correlation);
    a->Visit("correlation_length_mm", &correlation_length_mm);
    a->Visit("tip_sigma_mm", &tip_sigma_mm);
    a->Visit("flange_sigma_mm", &flange_sigma_mm);
    a->Visit("flange_sigma_deg", &flange_sigma_deg);
    a->Visit("flange_resolution_mm", &flange_resolution_mm);
    a->Visit("flange_resolution_deg", &flange_resolution_deg);
    a->Visit("alignment_sigma_ms", &alignment_sigma_ms);
  }
  /// Every problem at once, each naming its field and value.
  Status Validate() const;
};

/// Step 2 (eq. 9): the covariance of the point `p_W_mm` rigidly attached to G, from G's
/// covariance (the tip P: p_W_mm = p_W_P; also the flange's lever of step 4, reversed).
Matrix6d MoveCovarianceTo(const Matrix6d& cov_at_origin, const Eigen::Vector3d& origin_W_mm, const Eigen::Vector3d& p_W_mm);

/// Step 3: the covariance of the mean of frames with covariances `covs` and the TOB at `p_C_mm`
/// in the camera frame (the same size, >= 1).
Matrix6d WindowMeanCovariance(std::span<const Matrix6d> covs, std::span<const Eigen::Vector3d> p_C_mm,
                              const UncertaintyConfig& config);

/// Step 4: what the frames of one vector share: at the recorded point `p_W_mm` (G or, with
/// `of_tip`, P), the flange at `p_W_F_mm`, the vector's velocity over its window `v_mm_s` and
/// angular velocity `w_rad_s` (in W).
Matrix6d SharedCovariance(const Eigen::Vector3d& p_W_mm, const Eigen::Vector3d& p_W_F_mm, bool of_tip,
                          const Eigen::Vector3d& v_mm_s, const Eigen::Vector3d& w_rad_s, const UncertaintyConfig& config);

/// The 1-sigma of each component of `cov`, in the files' units: mm for position, deg for the
/// rotation error about W's x, y, z.
Eigen::Matrix<double, 6, 1> SigmasMmDeg(const Matrix6d& cov);

}  // namespace hpt::path_store
