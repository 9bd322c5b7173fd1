#include "hpt/calib/pinhole_camera.h"

#include <cmath>

#include <Eigen/LU>

namespace hpt::calib {

void PinholeCamera::SetIntrinsicsBlock(const double* k) {
  fx_px = k[kFx];
  fy_px = k[kFy];
  cx_px = k[kCx];
  cy_px = k[kCy];
  skew_px = k[kSkew];
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << fx_px, skew_px, cx_px, 0.0, fy_px, cy_px, 0.0, 0.0, 1.0;
  return K;
}

Eigen::Vector2d Project(const PinholeCamera& camera, const Eigen::Vector3d& p_C) {
  const auto k = camera.IntrinsicsBlock();
  Eigen::Vector2d uv;
  ProjectPoint(k.data(), camera.distortion.data(), p_C.data(), uv.data());
  return uv;
}

Eigen::Vector2d Unproject(const PinholeCamera& camera, const Eigen::Vector2d& uv) {
  // Target distorted normalised coordinates (invert the affine part exactly).
  const double yd = (uv.y() - camera.cy_px) / camera.fy_px;
  const double xd = (uv.x() - camera.cx_px - camera.skew_px * yd) / camera.fx_px;
  const double* d = camera.distortion.data();
  Eigen::Vector2d p(xd, yd);
  // Newton on f(p) = D(p) - (xd, yd), Jacobian by central differences of the closed form.
  for (int it = 0; it < 30; ++it) {
    double fx, fy;
    DistortNormalized(d, p.x(), p.y(), &fx, &fy);
    const Eigen::Vector2d f(fx - xd, fy - yd);
    if (f.norm() < 1e-15) break;
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[kK1] + r2 * (d[kK2] + r2 * d[kK3]));
    const double dradial_dr2 = d[kK1] + 2.0 * d[kK2] * r2 + 3.0 * d[kK3] * r2 * r2;
    Eigen::Matrix2d J;
    J(0, 0) = radial + x * dradial_dr2 * 2.0 * x + 2.0 * d[kP1] * y + d[kP2] * 6.0 * x;
    J(0, 1) = x * dradial_dr2 * 2.0 * y + 2.0 * d[kP1] * x + d[kP2] * 2.0 * y;
    J(1, 0) = y * dradial_dr2 * 2.0 * x + d[kP1] * 2.0 * x + 2.0 * d[kP2] * y;
    J(1, 1) = radial + y * dradial_dr2 * 2.0 * y + d[kP1] * 6.0 * y + 2.0 * d[kP2] * x;
    p -= J.lu().solve(f);
  }
  return p;
}

}  // namespace hpt::calib
