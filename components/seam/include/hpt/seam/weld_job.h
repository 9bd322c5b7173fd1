#pragma once
/// @file
/// The weld job of a taught segment: its seam smoothed and resampled at constant arc length, the
/// torch's orientation as travel and work angles against the seam (smoothed), and a travel speed
/// within acceleration limits (docs/architecture.md section 4, "The weld job").
///
/// Frames and angles. W is the world. The taught frame (G or the tip P, parallel to G) has its z
/// axis toward the camera: the driver points along -z (X_G_P = (0, 0, -120) mm, eq. 9), so the
/// torch axis u, from the tip up to the torch body, is the taught frame's +z. Along the seam,
/// at arc length s, the seam frame is
///     t  the unit tangent (the direction of travel),
///     n  the surface normal made perpendicular to t (n_surface - (n_surface . t) t, normalised),
///     b  = n x t (to the left of the travel, seen from the torch's side),
/// with (t, b, n) right-handed. In it the torch axis is u = (sin a, cos a sin w, cos a cos w):
///  - travel angle a = asin(u . t), deg: positive when the torch body leans ahead of its tip,
///    the tip pointing back at the deposited metal (drag, pull); negative: push;
///  - work angle w = atan2(u . b, u . n), deg: the tilt of the plane holding the seam and the
///    torch axis away from the surface normal, positive toward b;
///  - twist, deg: the turn of the taught frame's x axis about u from the seam's direction seen
///    along u (t - (t . u) u, normalised), counter-clockwise about u.
/// TorchRotation rebuilds R_W_T from the three angles exactly (TorchAngles of its result gives
/// them back), so a job's points carry the whole taught orientation.
///
/// The surface normal is the segment's plane (the least-variance direction of its taught points)
/// when the points span one, otherwise the mean torch axis made perpendicular to the seam; it is
/// turned toward the torch (n . mean u > 0). WeldJobConfig::surface_normal overrides it.
///
/// Resampling. Each primitive is resampled at a constant spacing (its length over the whole
/// number of steps that keeps the spacing at most `spacing_mm`), from corner to corner, so every
/// corner is a job point exactly and no chord cuts a corner. The points lie on the smoothed seam
/// (SmoothOnSeam: the primitive, plus the kept deviation interpolated in arc length). At a
/// corner where the job stops (below), the corner appears twice: the end of one primitive with
/// its angles, then the start of the next with its own (the torch turns on the spot).
///
/// Angles are smoothed per primitive, never across a corner: the taught points' angles fitted
/// locally linearly in arc length over `angle_window_mm` (LocalLinear), evaluated at each job
/// point.
///
/// Speed. The travel speed is `travel_speed_mm_s` where the acceleration limit allows it: the
/// job starts and ends at rest, stops at every corner that turns more than `stop_turn_deg`, and
/// between consecutive points speeds up or slows down at constant acceleration of at most
/// `accel_mm_s2` (a forward and a backward pass of v_{i+1}^2 <= v_i^2 + 2 a ds). The time between
/// two points is 2 ds / (v_i + v_{i+1}); at a corner's two points, the turn of the torch between
/// them over `turn_speed_deg_s`.
///
/// Covariances. A job point's 3x3 position covariance is the taught points' noise (isotropic,
/// the seam's point_sigma_mm) propagated to first order by a central-difference Jacobian through
/// the fit of its primitive (the foot point of the point on the refitted primitive), plus the
/// primitive's shared offset across the seam (the seam's shared_sigma_mm, isotropic in the plane
/// normal to the tangent) and the kept deviation's variance across the seam; a corner's is
/// FitSeam's corner covariance.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hpt/core/expected.h"
#include "hpt/seam/seam.h"
#include "hpt/seam/smooth.h"

namespace hpt::seam {

/// One taught pose of the segment: the taught frame (G or P) in W.
struct TaughtPose {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_W = Eigen::Matrix3d::Identity();  ///< orthonormal, det +1
  double time_s = 0.0;                                 ///< from the recording's origin
};

/// The torch's orientation against the seam (see the file comment), deg.
struct TorchAngles {
  double travel_deg = 0.0;
  double work_deg = 0.0;
  double twist_deg = 0.0;
};

/// The seam frame (t, b, n) at a point: columns tangent, n x t, normal (see the file comment).
/// `tangent` unit; `surface_normal` not parallel to it.
Eigen::Matrix3d SeamFrame(const Eigen::Vector3d& tangent, const Eigen::Vector3d& surface_normal);
/// The angles of the torch R_W_T (its z axis the torch axis u) against the seam frame of
/// `tangent` and `surface_normal`. When u is along t (a travel angle of +-90 deg) the twist is 0.
TorchAngles TorchAnglesOf(const Eigen::Matrix3d& R_W_T, const Eigen::Vector3d& tangent,
                          const Eigen::Vector3d& surface_normal);
/// The torch rotation R_W_T of `angles` against the seam frame of `tangent` and
/// `surface_normal`: TorchAnglesOf(TorchRotation(a, t, n), t, n) == a for |travel| < 90 deg.
Eigen::Matrix3d TorchRotation(const TorchAngles& angles, const Eigen::Vector3d& tangent,
                              const Eigen::Vector3d& surface_normal);

/// Settings of a weld job.
struct WeldJobConfig {
  /// Largest distance between consecutive job points along the seam, mm, (0, 100].
  double spacing_mm = 2.0;
  /// The angles' local linear fit spans this arc length, mm, [0, 10000] (0: interpolated).
  double angle_window_mm = 20.0;
  /// Travel speed, mm/s, (0, 100] (the robot's 100 mm/s limit).
  double travel_speed_mm_s = 10.0;
  /// Largest acceleration and deceleration along the seam, mm/s^2, (0, 10000].
  double accel_mm_s2 = 50.0;
  /// Speed of the torch's turn on the spot at a corner, deg/s, (0, 60] (the robot's limit).
  double turn_speed_deg_s = 30.0;
  /// Corners that turn more than this are passed at rest, deg, [0, 180].
  double stop_turn_deg = 5.0;
  /// The surface normal in W (see the file comment); empty: from the points.
  std::optional<Eigen::Vector3d> surface_normal;
  /// The smoothing of the positions.
  SmoothConfig smooth;

  /// Every problem at once, each naming its field and value (kInvalidConfig).
  Status Validate() const;
};

/// One point of a weld job.
struct WeldPoint {
  int primitive = 0;     ///< index into WeldJob::seam.primitives
  double s_mm = 0.0;     ///< arc length from the segment's start
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();          ///< W
  Eigen::Matrix3d position_cov_mm2 = Eigen::Matrix3d::Zero();     ///< W, mm^2
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();             ///< unit, W
  TorchAngles angles;    ///< smoothed
  Eigen::Matrix3d R_W_T = Eigen::Matrix3d::Identity();            ///< the torch of `angles`
  double speed_mm_s = 0.0;  ///< travel speed at the point
  double time_s = 0.0;      ///< from the job's start
  bool corner = false;      ///< the point is a corner of the seam
};

/// The weld job of one segment.
struct WeldJob {
  Seam seam;                       ///< FitSeam of the taught positions
  std::vector<WeldPoint> points;   ///< in the order of travel
  Eigen::Vector3d surface_normal = Eigen::Vector3d::UnitZ();  ///< unit, W
  double length_mm = 0.0;          ///< the seam's length (the last point's s_mm)
  double duration_s = 0.0;         ///< the last point's time
  double smoothed_max_moved_mm = 0.0;  ///< SmoothOnSeam's largest move of a taught point
};

/// The weld job of the taught poses of one segment and their seam (FitSeam of exactly their
/// positions, with `tolerance_mm`). Errors: fewer than 2 poses, a non-finite value (kInvalidArgument
/// naming the pose), a seam that does not match the poses, an invalid config (kInvalidConfig).
Expected<WeldJob> BuildWeldJob(std::span<const TaughtPose> taught, const Seam& seam, const WeldJobConfig& config,
                               double tolerance_mm = 0.3);

}  // namespace hpt::seam
