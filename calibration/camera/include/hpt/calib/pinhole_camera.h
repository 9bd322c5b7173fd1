#pragma once
/// @file
/// The pinhole camera with OpenCV-convention lens distortion, used by the Zhang calibration, the
/// synthetic board renderer and the hand-eye reprojection refinement.
///
/// Conventions (the same as cv::projectPoints with a 5-coefficient distortion vector):
///   camera frame C: origin at the optical centre, z along the optical axis, x right, y down;
///   a point p_C = (X, Y, Z) with Z > 0 has normalised coordinates x = X/Z, y = Y/Z;
///   r^2 = x^2 + y^2, radial = 1 + k1 r^2 + k2 r^4 + k3 r^6,
///   x_d = x radial + 2 p1 x y + p2 (r^2 + 2 x^2),  y_d = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y,
///   u = fx x_d + skew y_d + cx,  v = fy y_d + cy   (pixels; pixel centres at integers).
/// OpenCV has no skew; with skew = 0 the model is exactly OpenCV's.

#include <array>
#include <vector>

#include <Eigen/Core>

namespace hpt::calib {

/// Indices into the 5-element intrinsics block used by the solvers: [fx, fy, cx, cy, skew] (px).
enum IntrinsicIndex : int { kFx = 0, kFy = 1, kCx = 2, kCy = 3, kSkew = 4 };

/// Indices into the distortion block: [k1, k2, p1, p2, k3] (unitless, OpenCV order).
enum DistortionIndex : int { kK1 = 0, kK2 = 1, kP1 = 2, kP2 = 3, kK3 = 4 };

/// A calibrated (or true) camera: intrinsics in pixels, distortion unitless, image size in pixels.
struct PinholeCamera {
  double fx_px = 800.0;    ///< Focal length along u, px (> 0).
  double fy_px = 800.0;    ///< Focal length along v, px (> 0).
  double cx_px = 320.0;    ///< Principal point u, px.
  double cy_px = 240.0;    ///< Principal point v, px.
  double skew_px = 0.0;    ///< Axis skew (Zhang's gamma), px; 0 for OpenCV's model.
  std::array<double, 5> distortion{};  ///< k1, k2, p1, p2, k3 (OpenCV order).
  int width_px = 640;      ///< Image width, px.
  int height_px = 480;     ///< Image height, px.

  /// The intrinsics block [fx, fy, cx, cy, skew].
  std::array<double, 5> IntrinsicsBlock() const { return {fx_px, fy_px, cx_px, cy_px, skew_px}; }
  /// Sets the intrinsics from a block [fx, fy, cx, cy, skew].
  void SetIntrinsicsBlock(const double* k);
  /// The 3x3 camera matrix K.
  Eigen::Matrix3d K() const;
};

/// Applies the distortion of the header comment to normalised coordinates (x, y) -> (x_d, y_d).
template <typename T>
void DistortNormalized(const T* dist, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + r2 * (dist[kK1] + r2 * (dist[kK2] + r2 * dist[kK3]));
  const T xy = x * y;
  *xd = x * radial + T(2.0) * dist[kP1] * xy + dist[kP2] * (r2 + T(2.0) * x * x);
  *yd = y * radial + dist[kP1] * (r2 + T(2.0) * y * y) + T(2.0) * dist[kP2] * xy;
}

/// Projects a camera-frame point p_C (any length unit, Z > 0) to pixels with intrinsics block
/// `k` = [fx, fy, cx, cy, skew] and distortion `dist` = [k1, k2, p1, p2, k3]. Templated for
/// Ceres autodiff.
template <typename T>
void ProjectPoint(const T* k, const T* dist, const T* p_C, T* uv) {
  const T x = p_C[0] / p_C[2];
  const T y = p_C[1] / p_C[2];
  T xd, yd;
  DistortNormalized(dist, x, y, &xd, &yd);
  uv[0] = k[kFx] * xd + k[kSkew] * yd + k[kCx];
  uv[1] = k[kFy] * yd + k[kCy];
}

/// Projects p_C (Z > 0) through `camera` to pixels.
Eigen::Vector2d Project(const PinholeCamera& camera, const Eigen::Vector3d& p_C);

/// Inverts the distortion: the normalised undistorted coordinates (x, y) whose projection is
/// pixel `uv`. Newton iteration on the distortion map (converges to ~1e-14 for the moderate
/// distortion of real lenses; returns the last iterate otherwise).
Eigen::Vector2d Unproject(const PinholeCamera& camera, const Eigen::Vector2d& uv);

}  // namespace hpt::calib
