#pragma once
/// @file
/// Zhang camera calibration from views of a planar board (Z. Zhang, "A flexible new technique for
/// camera calibration", IEEE TPAMI 22(11), 2000; the paper's section 2 uses it for the real
/// camera of the PSVS).
///
/// Pipeline: (1) a normalised DLT homography per view (Hartley's normalisation); (2) the
/// closed-form intrinsics from the homographies (Zhang 2000, sec. 3.1, with pixel coordinates
/// pre-scaled so that B is well conditioned; zero skew imposed as an extra equation unless skew
/// is estimated); (3) per-view extrinsics from H (sec. 3.1, projected onto SO(3)); (4) a Ceres
/// Levenberg-Marquardt refinement of the intrinsics, distortion and all view poses (angle-axis)
/// minimising the sum of squared 2-D reprojection distances, optionally under a robust loss;
/// (5) outlier flagging (FlagOutliers: a chi-square test on each point's residual against the
/// robust noise scale of its view) and optional rejection followed by a plain least-squares
/// re-solve; (5b) noisy-view flagging (FlagNoisyViews: a robust z-score of each view's log noise
/// scale over the views) and by default exclusion of flagged views from a final re-solve;
/// (6) parameter covariance from ceres::Covariance scaled by the residual variance
/// sigma^2 = SSR / (M - P) (M scalar residuals, P free parameters), so the reported standard
/// deviations follow from the data, not from an assumed noise level.
///
/// Frames: board frame B (points on z = 0, any length unit, typically mm); camera frame C as in
/// pinhole_camera.h. Each view's pose is X_C_B (board in camera).

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hpt/calib/pinhole_camera.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::calib {

/// One view of the board: corresponding board points (z = 0) and image points.
struct BoardView {
  std::vector<Eigen::Vector3d> board_points;  ///< Points in the board frame, z = 0 (mm).
  std::vector<Eigen::Vector2d> image_points;  ///< Their observed pixels (px).
};

/// Robust loss applied to each point's 2-D residual during the first solve.
enum class RobustLoss { kNone, kHuber, kCauchy };

/// Options of CalibrateZhang.
struct ZhangOptions {
  bool estimate_skew = false;            ///< Estimate Zhang's gamma (false: fixed at 0, OpenCV).
  std::array<bool, 5> fix_distortion{};  ///< Per coefficient k1,k2,p1,p2,k3: hold at initial value.
  std::array<double, 5> initial_distortion{};  ///< Start (and fixed) values of the distortion.
  RobustLoss loss = RobustLoss::kNone;   ///< Robust loss for the first solve.
  double loss_scale_px = 1.0;            ///< Scale of the robust loss, px (> 0).
  /// Probability with which a point that follows the noise model is flagged (in (0, 1)); see
  /// FlagOutliers. 1e-4: threshold 4.29 sigma of the point's view.
  double outlier_probability = 1e-4;
  bool reject_outliers = false;          ///< Drop flagged points and re-solve without robust loss.
  /// Robust z-score of ln(view sigma) over the views above which a view is flagged as noisy (> 0);
  /// see FlagNoisyViews (3.5: the usual modified-z cut).
  double noisy_view_z = 3.5;
  /// A view is never flagged within this factor of the views' median sigma (> 1; 8: honest views
  /// differ up to ~10x, i.e. ~3x around the median, with room for the median's own scatter).
  double noisy_view_min_ratio = 8.0;
  /// Leave flagged noisy views out of the final solve (their points stay in residuals_px; their
  /// pose is that of the first solve). False: flag and report them only.
  bool exclude_noisy_views = true;
  bool compute_covariance = true;        ///< Run ceres::Covariance for the standard deviations.
  int max_iterations = 200;              ///< Levenberg-Marquardt iteration cap.
  int num_threads = 1;                   ///< Threads for Ceres.
};

/// Result of CalibrateZhang. Standard deviations are 1-sigma, scaled by the residual variance.
struct ZhangResult {
  PinholeCamera camera;                 ///< Estimated intrinsics and distortion.
  std::vector<Pose> X_C_B;              ///< Per view: board pose in the camera frame (mm).
  double rms_px = 0.0;                  ///< sqrt(sum |r|^2 / N) over inlier points (OpenCV's RMS).
  double sigma_px = 0.0;                ///< sqrt(SSR / (M - P)): per-coordinate noise estimate.
  std::vector<double> view_rms_px;      ///< Per view RMS over its inlier points.
  std::vector<std::vector<Eigen::Vector2d>> residuals_px;  ///< Per view, per point: projected - observed.
  std::vector<std::vector<bool>> outlier;  ///< Per view, per point: flagged as outlier.
  int num_outliers = 0;                 ///< Number of flagged points.
  /// Per view: its robust per-coordinate noise scale after the first solve (px; FlagOutliers).
  std::vector<double> view_sigma_px;
  std::vector<bool> noisy_view;         ///< Per view: flagged by FlagNoisyViews.
  int num_noisy_views = 0;              ///< Number of flagged views.
  int num_excluded_views = 0;           ///< Flagged views left out of the final solve.
  int num_residuals = 0;                ///< M: scalar residuals in the final solve.
  int num_parameters = 0;               ///< P: free parameters in the final solve.
  std::array<double, 5> intrinsics_std{};  ///< 1-sigma of [fx, fy, cx, cy, skew] (0 when fixed).
  std::array<double, 5> distortion_std{};  ///< 1-sigma of [k1, k2, p1, p2, k3] (0 when fixed).
  Eigen::Matrix<double, 10, 10> covariance = Eigen::Matrix<double, 10, 10>::Zero();  ///< [intr; dist].
  bool covariance_valid = false;        ///< False if ceres::Covariance failed (rank deficient).
  int iterations = 0;                   ///< Solver iterations (both solves).
  std::string solver_summary;           ///< Ceres BriefReport of the final solve.
};

/// Estimates the homography H (image ~ H * [X, Y, 1]) of one view by the normalised DLT.
/// Errors: kInvalidArgument with fewer than 4 points or mismatched sizes.
Expected<Eigen::Matrix3d> EstimateHomography(const BoardView& view);

/// The closed-form start (Zhang 2000, sec. 3.1): intrinsics (distortion zero) and per-view poses.
/// Needs >= 3 views (>= 2 with zero skew). Errors: kInvalidArgument (too few views/points),
/// kNotConverged (degenerate view set: B not positive definite).
Expected<ZhangResult> ClosedFormZhang(const std::vector<BoardView>& views, int width_px,
                                      int height_px, bool estimate_skew);

/// Flags outlier points from their squared 2-D residual norms q_px2[view][point] (px^2). Noise
/// model: in view v each residual is isotropic Gaussian with per-coordinate sigma_v, so
/// q / sigma_v^2 is chi-square with 2 degrees of freedom, and a point is flagged when
/// q > -2 ln(probability) sigma_v^2 (the chi2_2 quantile: a point that follows the model is
/// flagged with `probability`). sigma_v^2 = max(global scale, the view's scale): corner errors
/// differ between views (square size in pixels, blur, tilt), and a view cleaner than the rest
/// keeps the global scale. The scales start from medians (median of chi2_2 = 2 ln 2, robust to
/// up to half the points being outliers) and are then re-estimated from the points kept (mean of
/// the truncated chi2_2) until the flags no longer change. Scales are floored at 1e-6 px (below,
/// residuals are the numerical noise of an exact fit). Writes the flags with q_px2's shape and
/// returns their count. Residuals include the fit's own leverage (each point's residual variance
/// is sigma^2 (1 - h), h ~ 2P/M); it only lowers the false-flag rate. If view_sigma_px is given it
/// receives each view's own scale sigma_v (px, from its kept points, floored at 1e-6 px; 1e-6 for
/// a view without points), before the max with the global scale.
int FlagOutliers(const std::vector<std::vector<double>>& q_px2, double probability,
                 std::vector<std::vector<bool>>* outlier,
                 std::vector<double>* view_sigma_px = nullptr);

/// Flags views whose noise scale is implausible against the other views' (a board that moved
/// during the exposure, a wrong or mis-ordered detection: every corner of the view is off, so
/// FlagOutliers, which judges a point against its own view, flags none of them). A robust z-score
/// of log sigma over the views: with l_v = ln(view_sigma_px[v]), m = median(l) and
/// s = max(1.4826 median|l - m|, ln(min_ratio) / max_z), view v is flagged when
/// (l_v - m) / s > max_z, i.e. when sigma_v > median sigma * max(min_ratio, exp(max_z 1.4826 MAD)).
/// One-sided: a view cleaner than the rest is never flagged. 1.4826 MAD estimates the standard
/// deviation of normally distributed log scales, so a set whose honest views differ widely gets a
/// wider bound; min_ratio is the allowance for honest differences when the views agree closely
/// (corner error varies ~10x between views with square size in pixels, blur and tilt, and the MAD
/// of a few views can be small by chance). Measured false-alarm rates per view at the defaults
/// (max_z 3.5, min_ratio 8; 10^6 seeded sets of 15 views): log scales uniform over a 10x range
/// (0.05-0.5 px) 7e-8; normal log scales, standard deviation 0.5 (about +-1.6x) 2.2e-5, 1.0 (about
/// +-2.7x) 3.3e-3; equal noise (54 corners per view, ln sigma scatter 0.07) 0. Robust to up to
/// half the views being noisy. Units: px in, flags out (one per view; empty input: empty).
/// Non-positive or non-finite scales are treated as 1e-6 px. Preconditions (checked by
/// CalibrateZhang for its options): max_z > 0, min_ratio > 1.
std::vector<bool> FlagNoisyViews(const std::vector<double>& view_sigma_px, double max_z, double min_ratio);

/// Full calibration (closed form then Ceres refinement; noisy views flagged and, with
/// exclude_noisy_views, left out of a final re-solve). Errors: those of ClosedFormZhang,
/// kInvalidConfig for bad options (naming them), kNotConverged if the solver reports failure,
/// kInvalidArgument if the points left do not exceed the free parameters.
Expected<ZhangResult> CalibrateZhang(const std::vector<BoardView>& views, int width_px,
                                     int height_px, const ZhangOptions& options = {});

}  // namespace hpt::calib
