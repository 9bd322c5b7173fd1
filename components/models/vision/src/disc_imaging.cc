#include "hpt/models/disc_imaging.h"

#include <algorithm>
#include <cmath>

#include "hpt/core/pose.h"

namespace hpt::models {

ImagedDisc ImageDisc(const PsvsCamera& camera, int view, const Eigen::Vector3d& centre_C,
                     const Eigen::Matrix3d& R_C_G, double radius_mm, int boundary_points) {
  ImagedDisc t;
  const ParallelCamera& V = view == 0 ? camera.right() : camera.left();
  const Eigen::Vector3d n = R_C_G.col(2);
  if (!(n.dot(V.centre_mm - centre_C) > 0.0)) return t;  // seen from behind: dark
  const auto c = V.Project(centre_C);
  if (!c) return t;
  t.centre_ideal_px = *c;
  t.centre_px = camera.Distort(*c);
  // Green's theorem on the distorted boundary polygon, coordinates relative to the projected
  // centre for accuracy: A = 1/2 sum(x_i y_j - x_j y_i), centroid = 1/(6A) sum((p_i + p_j)(x_i y_j - x_j y_i)).
  const Eigen::Vector3d e1 = R_C_G.col(0), e2 = R_C_G.col(1);
  const int N = std::max(8, boundary_points);
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  double area2 = 0.0;
  Eigen::Vector2d acc = Eigen::Vector2d::Zero();
  Eigen::Vector2d first = Eigen::Vector2d::Zero(), prev = Eigen::Vector2d::Zero();
  for (int i = 0; i <= N; ++i) {
    Eigen::Vector2d p;
    if (i < N) {
      const double a = 2.0 * kPi * i / N;
      const auto q = V.Project(centre_C + radius_mm * (std::cos(a) * e1 + std::sin(a) * e2));
      if (!q) return ImagedDisc{};
      const Eigen::Vector2d d = camera.Distort(*q);
      umin = std::min(umin, d.x());
      umax = std::max(umax, d.x());
      vmin = std::min(vmin, d.y());
      vmax = std::max(vmax, d.y());
      p = d - t.centre_px;
    } else {
      p = first;
    }
    if (i == 0) {
      first = p;
    } else {
      const double cr = prev.x() * p.y() - p.x() * prev.y();
      area2 += cr;
      acc += (prev + p) * cr;
    }
    prev = p;
  }
  if (!(std::abs(area2) > 0.0)) return ImagedDisc{};
  t.area_px2 = std::abs(area2) / 2.0;
  t.area_centroid_px = t.centre_px + acc / (3.0 * area2);
  t.bbox_px = Eigen::Vector4d(umin, vmin, umax, vmax);
  t.visible = true;
  return t;
}

}  // namespace hpt::models
