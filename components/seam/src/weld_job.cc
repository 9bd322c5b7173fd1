#include "hpt/seam/weld_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Eigenvalues>

#include "hpt/core/pose.h"

namespace hpt::seam {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

std::string Num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// The foot point of x on `p` refitted (line: the least-squares line; arc: the circle in its
// plane), without the clamp to the primitive's extent: the Jacobian's across-seam part.
Vector3d FootOnLine(const Line& l, const Vector3d& x) {
  return l.point_mm + l.direction * l.direction.dot(x - l.point_mm);
}
Vector3d FootOnCircle(const Arc& a, const Vector3d& x) {
  Vector3d r = x - a.centre_mm;
  r -= a.normal * a.normal.dot(r);
  return r.norm() > 0.0 ? Vector3d(a.centre_mm + a.radius_mm * r.normalized()) : a.centre_mm;
}

// Sorted by arc length: s and the values of one series.
struct Series {
  std::vector<double> s, y[3];
};

// Angles of consecutive samples made continuous (no jump of 360 deg).
void Unwrap(std::vector<double>* a) {
  for (std::size_t i = 1; i < a->size(); ++i) {
    while ((*a)[i] - (*a)[i - 1] > 180.0) (*a)[i] -= 360.0;
    while ((*a)[i] - (*a)[i - 1] < -180.0) (*a)[i] += 360.0;
  }
}

double Wrap180(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0.0) a += 360.0;
  return a - 180.0;
}

}  // namespace

Matrix3d SeamFrame(const Vector3d& tangent, const Vector3d& surface_normal) {
  const Vector3d t = tangent.normalized();
  const Vector3d n = (surface_normal - t * t.dot(surface_normal)).normalized();
  Matrix3d F;
  F.col(0) = t;
  F.col(1) = n.cross(t);
  F.col(2) = n;
  return F;
}

TorchAngles TorchAnglesOf(const Matrix3d& R_W_T, const Vector3d& tangent, const Vector3d& surface_normal) {
  const Matrix3d F = SeamFrame(tangent, surface_normal);
  const Vector3d u = R_W_T.col(2);
  const Vector3d uf = F.transpose() * u;
  TorchAngles a;
  a.travel_deg = std::asin(std::clamp(uf.x(), -1.0, 1.0)) * kRadToDeg;
  a.work_deg = std::atan2(uf.y(), uf.z()) * kRadToDeg;
  Vector3d x_ref = F.col(0) - u * u.dot(F.col(0));
  if (x_ref.norm() > 1e-9) {
    x_ref.normalize();
    const Vector3d y_ref = u.cross(x_ref);
    a.twist_deg = std::atan2(R_W_T.col(0).dot(y_ref), R_W_T.col(0).dot(x_ref)) * kRadToDeg;
  }
  return a;
}

Matrix3d TorchRotation(const TorchAngles& angles, const Vector3d& tangent, const Vector3d& surface_normal) {
  const Matrix3d F = SeamFrame(tangent, surface_normal);
  const double a = angles.travel_deg / kRadToDeg, w = angles.work_deg / kRadToDeg, tw = angles.twist_deg / kRadToDeg;
  const Vector3d u = F * Vector3d(std::sin(a), std::cos(a) * std::sin(w), std::cos(a) * std::cos(w));
  const Vector3d x_ref = (F.col(0) - u * u.dot(F.col(0))).normalized();
  const Vector3d y_ref = u.cross(x_ref);
  const Vector3d x = std::cos(tw) * x_ref + std::sin(tw) * y_ref;
  Matrix3d R;
  R.col(0) = x;
  R.col(1) = u.cross(x);
  R.col(2) = u;
  return R;
}

Status WeldJobConfig::Validate() const {
  std::string bad;
  const auto check = [&](bool ok, const char* field, double v, const char* range) {
    if (!ok) bad += std::string(bad.empty() ? "" : "; ") + field + " must be in " + range + ", got " + Num(v);
  };
  check(std::isfinite(spacing_mm) && spacing_mm > 0 && spacing_mm <= 100, "spacing_mm", spacing_mm, "(0, 100]");
  check(std::isfinite(angle_window_mm) && angle_window_mm >= 0 && angle_window_mm <= 10000, "angle_window_mm",
        angle_window_mm, "[0, 10000]");
  check(std::isfinite(travel_speed_mm_s) && travel_speed_mm_s > 0 && travel_speed_mm_s <= 100, "travel_speed_mm_s",
        travel_speed_mm_s, "(0, 100]");
  check(std::isfinite(accel_mm_s2) && accel_mm_s2 > 0 && accel_mm_s2 <= 10000, "accel_mm_s2", accel_mm_s2, "(0, 10000]");
  check(std::isfinite(turn_speed_deg_s) && turn_speed_deg_s > 0 && turn_speed_deg_s <= 60, "turn_speed_deg_s",
        turn_speed_deg_s, "(0, 60]");
  check(std::isfinite(stop_turn_deg) && stop_turn_deg >= 0 && stop_turn_deg <= 180, "stop_turn_deg", stop_turn_deg,
        "[0, 180]");
  if (surface_normal && !(surface_normal->allFinite() && surface_normal->norm() > 1e-9)) {
    bad += std::string(bad.empty() ? "" : "; ") + "surface_normal must be a finite non-zero vector";
  }
  if (auto s = smooth.Validate(); !s) bad += std::string(bad.empty() ? "" : "; ") + s.error().message;
  if (!bad.empty()) return MakeError(ErrorCode::kInvalidConfig, "weld job: " + bad);
  return Ok();
}

Expected<WeldJob> BuildWeldJob(std::span<const TaughtPose> taught, const Seam& seam, const WeldJobConfig& config,
                               double tolerance_mm) {
  if (auto s = config.Validate(); !s) return s.error();
  if (taught.size() < 2) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "weld job: a segment needs at least 2 taught poses, got " + std::to_string(taught.size()));
  }
  std::vector<Vector3d> xyz;
  for (std::size_t i = 0; i < taught.size(); ++i) {
    if (!taught[i].position_mm.allFinite() || !taught[i].R_W.allFinite() || !std::isfinite(taught[i].time_s)) {
      return MakeError(ErrorCode::kInvalidArgument, "weld job: taught pose " + std::to_string(i) + " is not finite");
    }
    xyz.push_back(taught[i].position_mm);
  }
  auto smoothed = SmoothOnSeam(xyz, seam, config.smooth, tolerance_mm);
  if (!smoothed) return MakeError(smoothed.error().code, "weld job: " + smoothed.error().message);

  WeldJob job;
  job.seam = seam;
  job.smoothed_max_moved_mm = smoothed->max_moved_mm;
  // The surface normal: the points' plane, or the mean torch axis across the seam.
  Vector3d mean_u = Vector3d::Zero(), centroid = Vector3d::Zero();
  for (const auto& p : taught) mean_u += p.R_W.col(2), centroid += p.position_mm;
  centroid /= static_cast<double>(taught.size());
  mean_u.normalize();
  Vector3d normal;
  if (config.surface_normal) {
    normal = config.surface_normal->normalized();
  } else {
    Matrix3d scatter = Matrix3d::Zero();
    for (const auto& p : taught) scatter += (p.position_mm - centroid) * (p.position_mm - centroid).transpose();
    scatter /= static_cast<double>(taught.size());
    const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(scatter);
    // A plane when the points spread across their main direction by more than the tolerance.
    if (std::sqrt(std::max(0.0, eig.eigenvalues()(1))) > 2.0 * tolerance_mm) {
      normal = eig.eigenvectors().col(0);
    } else {
      const Vector3d along = eig.eigenvectors().col(2);
      normal = mean_u - along * along.dot(mean_u);
      if (normal.norm() < 1e-6) normal = along.unitOrthogonal();
      normal.normalize();
    }
    if (normal.dot(mean_u) < 0.0) normal = -normal;
  }
  job.surface_normal = normal;

  const std::size_t np = seam.primitives.size();
  const double sigma = seam.point_sigma_mm;
  double s_offset = 0.0;
  for (std::size_t k = 0; k < np; ++k) {
    const Primitive& pr = seam.primitives[k];
    const double len = PrimitiveLength(pr);
    const bool corner_before = k > 0 || seam.HasClosingCorner();
    const bool corner_after = k + 1 < np || seam.HasClosingCorner();
    // The primitive's taught angles and smoothed deviations, by arc length.
    Series angles, dev;
    {
      std::vector<std::pair<double, std::size_t>> order;
      for (int i = pr.first_point; i <= pr.last_point; ++i) {
        order.emplace_back(ArcLengthOf(pr, xyz[static_cast<std::size_t>(i)]), static_cast<std::size_t>(i));
      }
      std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      for (const auto& [s, i] : order) {
        const TorchAngles a = TorchAnglesOf(taught[i].R_W, TangentAt(pr, s), normal);
        angles.s.push_back(s);
        angles.y[0].push_back(a.travel_deg), angles.y[1].push_back(a.work_deg), angles.y[2].push_back(a.twist_deg);
        const Vector3d d = smoothed->points[i].position_mm - PointAt(pr, s);
        dev.s.push_back(s);
        for (int c = 0; c < 3; ++c) dev.y[c].push_back(smoothed->points[i].primitive == static_cast<int>(k) ? d(c) : 0.0);
      }
      for (auto& y : angles.y) Unwrap(&y);
    }
    // The Jacobian of the across-seam position through the primitive's fit, column by column.
    const std::span<const Vector3d> pts(xyz.data() + pr.first_point,
                                        static_cast<std::size_t>(pr.last_point - pr.first_point + 1));
    const int steps = std::max(1, static_cast<int>(std::ceil(len / config.spacing_mm - 1e-9)));
    std::vector<Vector3d> nominal;
    for (int j = 0; j <= steps; ++j) {
      const double s = len * j / steps;
      Vector3d kept = Vector3d::Zero();
      if (config.smooth.keep_window_mm > 0.0) {
        for (int c = 0; c < 3; ++c) kept(c) = LocalLinear(dev.s, dev.y[c], s, 0.0).value;
      }
      nominal.push_back(PointAt(pr, s) + kept);
    }
    std::vector<Matrix3d> cov(nominal.size(), Matrix3d::Zero());
    if (sigma > 0.0) {
      const double h = 1e-4;
      std::vector<Vector3d> perturbed(pts.begin(), pts.end());
      const auto feet = [&](std::vector<Vector3d>* out) -> bool {
        out->clear();
        if (pr.kind == Primitive::Kind::kLine) {
          auto l = FitLine(perturbed);
          if (!l) return false;
          for (const Vector3d& x : nominal) out->push_back(FootOnLine(*l, x));
        } else {
          auto a = FitArc(perturbed);
          if (!a) return false;
          for (const Vector3d& x : nominal) out->push_back(FootOnCircle(*a, x));
        }
        return true;
      };
      std::vector<Vector3d> plus, minus;
      for (std::size_t i = 0; i < perturbed.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
          perturbed[i](c) += h;
          const bool ok_plus = feet(&plus);
          perturbed[i](c) -= 2 * h;
          const bool ok_minus = feet(&minus);
          perturbed[i](c) += h;
          if (!ok_plus || !ok_minus) continue;
          for (std::size_t j = 0; j < nominal.size(); ++j) {
            const Vector3d J = (plus[j] - minus[j]) / (2 * h);
            cov[j] += sigma * sigma * J * J.transpose();
          }
        }
      }
    }
    for (int j = 0; j <= steps; ++j) {
      const double s = len * j / steps;
      const bool at_start_corner = j == 0 && corner_before, at_end_corner = j == steps && corner_after;
      if (j == 0 && k > 0) {
        // The corner with the primitive before: kept twice only where the job stops.
        if (seam.corners[k - 1].turn_deg <= config.stop_turn_deg) continue;
      }
      WeldPoint w;
      w.primitive = static_cast<int>(k);
      w.s_mm = s_offset + s;
      w.position_mm = nominal[static_cast<std::size_t>(j)];
      w.tangent = TangentAt(pr, s);
      w.corner = at_start_corner || at_end_corner;
      if (w.corner) {
        const Corner& c = seam.corners[at_end_corner ? k : (k + np - 1) % np];
        w.position_cov_mm2 = c.position_cov_mm2;
      } else {
        // The primitive's shared offset moves the fitted line or circle, and so the point's foot
        // on it, across the seam.
        const Matrix3d across = Matrix3d::Identity() - w.tangent * w.tangent.transpose();
        w.position_cov_mm2 = cov[static_cast<std::size_t>(j)] + seam.shared_sigma_mm * seam.shared_sigma_mm * across;
        if (config.smooth.keep_window_mm > 0.0) {
          const double w2 = LocalLinear(dev.s, dev.y[0], s, config.smooth.keep_window_mm).sum_w2;
          w.position_cov_mm2 += sigma * sigma * w2 * across;
        }
      }
      w.angles.travel_deg = LocalLinear(angles.s, angles.y[0], s, config.angle_window_mm).value;
      w.angles.work_deg = Wrap180(LocalLinear(angles.s, angles.y[1], s, config.angle_window_mm).value);
      w.angles.twist_deg = Wrap180(LocalLinear(angles.s, angles.y[2], s, config.angle_window_mm).value);
      w.R_W_T = TorchRotation(w.angles, w.tangent, normal);
      job.points.push_back(w);
    }
    s_offset += len;
  }

  // The speed: at rest at the ends and at the corners kept twice, within the acceleration limit.
  auto& pts = job.points;
  const std::size_t n = pts.size();
  std::vector<double> v(n, config.travel_speed_mm_s);
  std::vector<bool> stop(n, false);
  stop.front() = stop.back() = true;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (pts[i + 1].s_mm - pts[i].s_mm <= 1e-12) stop[i] = stop[i + 1] = true;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (stop[i]) v[i] = 0.0;
  }
  const double a = config.accel_mm_s2;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    v[i + 1] = std::min(v[i + 1], std::sqrt(v[i] * v[i] + 2 * a * (pts[i + 1].s_mm - pts[i].s_mm)));
  }
  for (std::size_t i = n - 1; i > 0; --i) {
    v[i - 1] = std::min(v[i - 1], std::sqrt(v[i] * v[i] + 2 * a * (pts[i].s_mm - pts[i - 1].s_mm)));
  }
  double t = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) {
      const double ds = pts[i].s_mm - pts[i - 1].s_mm;
      if (ds <= 1e-12) {
        t += RotationAngleBetween(pts[i - 1].R_W_T, pts[i].R_W_T) * kRadToDeg / config.turn_speed_deg_s;
      } else if (v[i - 1] + v[i] > 1e-12) {
        t += 2 * ds / (v[i - 1] + v[i]);
      } else {
        t += 2 * std::sqrt(ds / a);  // from rest to rest: half the way speeding up, half slowing down
      }
    }
    pts[i].speed_mm_s = v[i];
    pts[i].time_s = t;
  }
  job.length_mm = pts.back().s_mm;
  job.duration_s = t;
  return job;
}

}  // namespace hpt::seam
