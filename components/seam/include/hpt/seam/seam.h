#pragma once
/// @file
/// The seam's geometry from a taught segment: straight lines and circular arcs, the corners
/// between them, each with its covariance (docs/architecture.md section 4, "The seam's
/// geometry"). The paper's experiments are a trapezium (four lines) and an arc (section 6).
///
/// Points are positions in W, mm, in the order they were taught. Every result's covariance is
/// the taught points' noise propagated through the whole fit (the split, the fits and the
/// intersections), to first order: each point's error is an independent, isotropic part with
/// the standard deviation `point_sigma_mm` (the taught vectors' position sigma), or, when that
/// is 0, the one the fits' residuals show (RMS of the perpendicular deviations, corrected for
/// the fitted parameters), plus an isotropic offset of `shared_sigma_mm` that all points of a
/// primitive share (one per primitive, independent between primitives; a closed seam's side
/// in two parts has one).

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hpt/core/expected.h"

namespace hpt::seam {

/// A straight line through `point_mm` along the unit `direction` (pointing the way it was
/// taught), from `start_mm` to `end_mm`.
struct Line {
  Eigen::Vector3d point_mm = Eigen::Vector3d::Zero();      ///< the centroid of its points
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();    ///< unit
  Eigen::Vector3d start_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_mm = Eigen::Vector3d::Zero();
};

/// A circular arc of centre `centre_mm` and radius `radius_mm` in the plane of unit `normal`,
/// swept from `start_mm` by `sweep_deg` (positive: counter-clockwise about `normal`).
struct Arc {
  Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();       ///< unit
  double radius_mm = 0.0;
  double sweep_deg = 0.0;
  Eigen::Vector3d start_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_mm = Eigen::Vector3d::Zero();
};

/// One primitive of a seam with its points and uncertainties.
struct Primitive {
  enum class Kind { kLine, kArc };
  Kind kind = Kind::kLine;
  Line line;  ///< when kind == kLine
  Arc arc;    ///< when kind == kArc
  int first_point = 0;  ///< index of its first taught point in the input
  /// Index of its last taught point: shared with the next primitive, or, where two lines meet
  /// at a corner that fell between two taught points, the one before the next's first.
  int last_point = 0;
  /// Its length along the seam between its end points (the corners where it meets its
  /// neighbours; the projections of the first and last points at the seam's open ends), mm,
  /// and that length's standard deviation.
  double length_mm = 0.0;
  double length_sigma_mm = 0.0;
  /// Arcs: the radius's standard deviation, mm, and the centre's 3x3 covariance, mm^2.
  double radius_sigma_mm = 0.0;
  Eigen::Matrix3d centre_cov_mm2 = Eigen::Matrix3d::Zero();
  /// The deviation of its points from it, mm: RMS and largest (perpendicular distance).
  double rms_deviation_mm = 0.0;
  double max_deviation_mm = 0.0;
};

/// Where two primitives meet.
struct Corner {
  int before = 0;  ///< index of the primitive ending here; after = before + 1 (or 0, closed)
  /// The corner: between two lines the midpoint of their closest points (their intersection);
  /// otherwise the shared taught point. mm, W.
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d position_cov_mm2 = Eigen::Matrix3d::Zero();
  /// The angle between the directions of travel on either side, deg, [0, 180].
  double turn_deg = 0.0;
};

/// A seam split into primitives.
struct Seam {
  std::vector<Primitive> primitives;
  /// primitives.size() when HasClosingCorner() (the last, `before` = size - 1, joins the last
  /// primitive to the first), else primitives.size() - 1.
  std::vector<Corner> corners;
  /// The seam ends where it started (within the tolerance or one median spacing of the points)
  /// and has at least two primitives.
  bool closed = false;
  /// A closed seam taught from inside one of its straight sides (an operator who starts mid-side,
  /// as a welder ties a closed seam in away from a corner): its last primitive runs on into its
  /// first. The two are that side's two parts, fitted as one line (the same point and
  /// direction; each its own end points and length), and no corner lies between them.
  bool closes_inside_line = false;
  /// When it does: that whole side's length between its two corners (the first corner, and the
  /// one before the last primitive) and its standard deviation, mm.
  double closing_line_length_mm = 0.0;
  double closing_line_length_sigma_mm = 0.0;
  /// The point sigma used for the covariances, mm (given, or estimated from the residuals).
  double point_sigma_mm = 0.0;
  /// The shared offset's sigma used for them, mm (SeamConfig::shared_sigma_mm).
  double shared_sigma_mm = 0.0;

  /// Whether a corner joins the last primitive to the first.
  bool HasClosingCorner() const { return closed && !closes_inside_line && primitives.size() > 1; }
};

/// Settings of the split.
struct SeamConfig {
  /// A primitive's points deviate from it by at most this, mm (> 0): the stated tolerance of
  /// the fit. About four times the taught points' noise keeps noise from splitting a side.
  double tolerance_mm = 0.3;
  /// An arc is kept only if it sweeps at least this, deg (> 0); below, a piece that is not a
  /// line within the tolerance is split.
  double min_arc_sweep_deg = 10.0;
  /// Pieces of fewer points than this are not split further, [3, 1000].
  int min_points = 4;
  /// The taught points' standard deviation per axis, mm (>= 0); 0: estimate it from the
  /// residuals.
  double point_sigma_mm = 0.0;
  /// The part of the points' error that all points of one primitive share, per axis, mm (>= 0):
  /// a bias of the vision that holds while the operator moves steadily along a side, which the
  /// residuals cannot show (the fit absorbs it) and which does not average out over the side's
  /// points. A side's offset moves the corners with its neighbours and so their lengths. The
  /// default is the twin's (docs/validation.md, "The seam's geometry on lockstep's taught
  /// paths": 0.032 mm RMS across the side at the tip, 48 sides of 12 seeded trapeziums); 0 for
  /// independent points.
  double shared_sigma_mm = 0.025;

  /// kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// The least-squares line through `points` (at least 2): the centroid and the principal
/// direction, oriented from the first point to the last. kInvalidArgument for fewer than 2 or
/// coincident points.
Expected<Line> FitLine(std::span<const Eigen::Vector3d> points);

/// The least-squares circle through `points` (at least 3): the plane by SVD, then the circle in
/// it, first algebraically (Kasa) and then geometrically (Gauss-Newton on the distances).
/// kInvalidArgument for fewer than 3 or collinear points.
Expected<Arc> FitArc(std::span<const Eigen::Vector3d> points);

/// Splits the taught `points` of one segment into lines and arcs within the tolerance
/// (recursive split at the point farthest from the chord, then neighbours that fit as one
/// primitive merged; a short piece between two lines whose points they can share out within the
/// tolerance, where a corner fell between two taught points, is given to them by splitting them
/// anew around it), finds the corners and propagates the points' noise to every result. A closed
/// seam whose last and first pieces are lines that are one line within the tolerance closes
/// inside that line (Seam::closes_inside_line).
/// Errors (kInvalidArgument): fewer than 2 points, a non-finite coordinate (names the index),
/// or an invalid config.
Expected<Seam> FitSeam(std::span<const Eigen::Vector3d> points, const SeamConfig& config = {});

}  // namespace hpt::seam
