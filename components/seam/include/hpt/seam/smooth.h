#pragma once
/// @file
/// Smoothing a taught segment on its seam: the operator's hand jitter removed within the seam's
/// tolerance, without rounding a corner (docs/architecture.md section 4, "The seam's geometry").
///
/// Design. FitSeam splits the segment into lines and arcs that keep every taught point within
/// `SeamConfig::tolerance_mm`. Each taught point is smoothed on its own primitive only, never
/// across a corner:
///  1. its foot point on the primitive, at arc length s from the primitive's start (clamped to
///     the primitive's extent, which runs from corner to corner: a point of an operator's dwell
///     at a corner lands on the corner, not beyond it);
///  2. plus, when `keep_window_mm` > 0, the deviation d = q - foot that persists over that arc
///     length: a local linear least-squares fit of the deviations of the primitive's points
///     within +-keep_window_mm / 2 of s (Savitzky-Golay of order 1 on the arc length), faded
///     linearly to zero over the half window next to a corner and limited to the tolerance.
/// So every smoothed point lies within the seam's tolerance of the primitive, and a point that
/// FitSeam kept within the tolerance of it moves by at most twice the tolerance (plus, at a
/// corner, the way from a point taught past the corner back to it); the corners are FitSeam's
/// (between two lines, their intersection) and are part of the smoothed path. A jitter whose wavelength along the seam is
/// shorter than the window is removed; a real bow of the seam within the tolerance and longer
/// than the window stays. With the default (0, projection only) every smoothed point is on the
/// fitted line or arc.
///
/// Arc length. A primitive is parametrised by its arc length s in [0, length] from its start
/// (Line::start_mm, Arc::start_mm) in the direction it was taught.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "hpt/core/expected.h"
#include "hpt/seam/seam.h"

namespace hpt::seam {

/// The point of `primitive` at arc length `s_mm` from its start (clamped to [0, length]), mm, W.
Eigen::Vector3d PointAt(const Primitive& primitive, double s_mm);
/// The unit tangent (the direction of travel) of `primitive` at arc length `s_mm`.
Eigen::Vector3d TangentAt(const Primitive& primitive, double s_mm);
/// The arc length of the foot point of `q_mm` on `primitive`, clamped to [0, length], mm. For an
/// arc, a point whose angle lies outside the sweep is clamped to the nearer end.
double ArcLengthOf(const Primitive& primitive, const Eigen::Vector3d& q_mm);
/// The primitive's length from its start to its end, mm (|end - start| for a line, radius times
/// the sweep for an arc).
double PrimitiveLength(const Primitive& primitive);

/// A local linear least-squares fit of y(s) over the samples with |s_j - s| <= window_mm / 2
/// (at least the 3 nearest when fewer lie within), evaluated at s: the value and the sum of the
/// squared weights of the samples in it (the variance of the value is sigma^2 times that sum for
/// independent samples of sigma). `s` and `y` have equal sizes, at least 1; window_mm >= 0 (0:
/// linear interpolation between the neighbours, the sum of squared weights then of those two).
struct LocalFit {
  double value = 0.0;   ///< the fitted line's value at the given s, in the unit of y
  double sum_w2 = 0.0;  ///< sum of the squared weights of the samples in the value, > 0
};
LocalFit LocalLinear(std::span<const double> s, std::span<const double> y, double at_s, double window_mm);

/// Settings of the smoothing.
struct SmoothConfig {
  /// Deviations from the primitive that persist over this arc length are kept, mm, [0, 10000];
  /// 0: every point is projected on its primitive.
  double keep_window_mm = 0.0;

  /// kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// One smoothed point.
struct SmoothedPoint {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  ///< W
  int primitive = 0;   ///< the primitive it was smoothed on
  double s_mm = 0.0;   ///< arc length of its foot point from the primitive's start
  double moved_mm = 0.0;  ///< |smoothed - taught|
};

/// A corner of the smoothed path: FitSeam's corner, placed before a smoothed point.
struct SmoothedCorner {
  int before_point = 0;  ///< it lies before this point (points.size(): after the last)
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  ///< W
};

/// A smoothed segment: one point per taught point, in the same order, and the corners between
/// them (a closed seam's closing corner both first and last).
struct SmoothedSegment {
  std::vector<SmoothedPoint> points;
  std::vector<SmoothedCorner> corners;  ///< in path order
  double max_moved_mm = 0.0;  ///< the largest move
  double rms_moved_mm = 0.0;  ///< RMS of the moves
};

/// Smooths the taught `points` of one segment on `seam`, the FitSeam result of exactly these
/// points (see the file comment); `tolerance_mm` is the fit's (SeamConfig::tolerance_mm), the
/// most a kept deviation may be. A point shared by two primitives (the last of one, the first
/// of the next) is smoothed on the one nearer to it. Errors (kInvalidArgument): a seam without
/// primitives, a primitive whose point range does not lie in `points` (names it), an invalid
/// config (kInvalidConfig).
Expected<SmoothedSegment> SmoothOnSeam(std::span<const Eigen::Vector3d> points, const Seam& seam,
                                       const SmoothConfig& config = {}, double tolerance_mm = 0.3);

/// The smoothed path in order: the points with the corners where they lie, mm, W. A polyline
/// through it keeps the corners (no chord cuts one).
std::vector<Eigen::Vector3d> SmoothedPolyline(const SmoothedSegment& segment);

}  // namespace hpt::seam
