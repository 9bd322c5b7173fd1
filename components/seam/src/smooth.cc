#include "hpt/seam/smooth.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "hpt/core/pose.h"

namespace hpt::seam {
namespace {

using Eigen::Vector3d;

// The arc's in-plane axes: u0 toward its start, v0 = normal x u0 (a quarter turn ahead,
// counter-clockwise about the normal), and the direction of travel sigma = sign(sweep).
struct ArcAxes {
  Vector3d u0, v0;
  double sigma;
};
ArcAxes AxesOf(const Arc& a) {
  ArcAxes ax;
  ax.u0 = (a.start_mm - a.centre_mm).normalized();
  ax.v0 = a.normal.cross(ax.u0).normalized();
  ax.sigma = a.sweep_deg < 0.0 ? -1.0 : 1.0;
  return ax;
}

}  // namespace

double PrimitiveLength(const Primitive& p) {
  if (p.kind == Primitive::Kind::kLine) return (p.line.end_mm - p.line.start_mm).norm();
  return p.arc.radius_mm * std::abs(p.arc.sweep_deg) / kRadToDeg;
}

Vector3d PointAt(const Primitive& p, double s_mm) {
  const double s = std::clamp(s_mm, 0.0, PrimitiveLength(p));
  if (p.kind == Primitive::Kind::kLine) {
    const Vector3d d = p.line.end_mm - p.line.start_mm;
    const double len = d.norm();
    return len > 0.0 ? Vector3d(p.line.start_mm + d * (s / len)) : p.line.start_mm;
  }
  const ArcAxes ax = AxesOf(p.arc);
  const double a = ax.sigma * s / p.arc.radius_mm;
  return p.arc.centre_mm + p.arc.radius_mm * (std::cos(a) * ax.u0 + std::sin(a) * ax.v0);
}

Vector3d TangentAt(const Primitive& p, double s_mm) {
  if (p.kind == Primitive::Kind::kLine) {
    const Vector3d d = p.line.end_mm - p.line.start_mm;
    return d.norm() > 0.0 ? Vector3d(d.normalized()) : p.line.direction;
  }
  const ArcAxes ax = AxesOf(p.arc);
  const double s = std::clamp(s_mm, 0.0, PrimitiveLength(p));
  const double a = ax.sigma * s / p.arc.radius_mm;
  return ax.sigma * (-std::sin(a) * ax.u0 + std::cos(a) * ax.v0);
}

double ArcLengthOf(const Primitive& p, const Vector3d& q) {
  const double len = PrimitiveLength(p);
  if (p.kind == Primitive::Kind::kLine) {
    const Vector3d d = p.line.end_mm - p.line.start_mm;
    if (!(len > 0.0)) return 0.0;
    return std::clamp((q - p.line.start_mm).dot(d) / len, 0.0, len);
  }
  const ArcAxes ax = AxesOf(p.arc);
  const Vector3d r = q - p.arc.centre_mm;
  // The angle travelled from the start, in [0, 2 pi).
  double theta = ax.sigma * std::atan2(r.dot(ax.v0), r.dot(ax.u0));
  if (theta < 0.0) theta += 2.0 * std::numbers::pi;
  const double sweep = std::abs(p.arc.sweep_deg) / kRadToDeg;
  if (theta > sweep) theta = theta > 0.5 * (sweep + 2.0 * std::numbers::pi) ? 0.0 : sweep;
  return std::clamp(theta * p.arc.radius_mm, 0.0, len);
}

LocalFit LocalLinear(std::span<const double> s, std::span<const double> y, double at_s, double window_mm) {
  const std::size_t n = s.size();
  LocalFit f;
  if (n == 0) return f;
  if (n == 1) return {y[0], 1.0};
  if (window_mm <= 0.0) {
    // Linear interpolation between the neighbours (s is sorted by the callers; clamp outside).
    std::size_t hi = static_cast<std::size_t>(std::lower_bound(s.begin(), s.end(), at_s) - s.begin());
    if (hi == 0) return {y[0], 1.0};
    if (hi >= n) return {y[n - 1], 1.0};
    const std::size_t lo = hi - 1;
    const double span = s[hi] - s[lo];
    const double t = span > 0.0 ? (at_s - s[lo]) / span : 0.0;
    return {y[lo] * (1.0 - t) + y[hi] * t, (1.0 - t) * (1.0 - t) + t * t};
  }
  std::vector<std::size_t> in;
  for (std::size_t j = 0; j < n; ++j) {
    if (std::abs(s[j] - at_s) <= 0.5 * window_mm) in.push_back(j);
  }
  if (in.size() < 3) {
    in.resize(n);
    for (std::size_t j = 0; j < n; ++j) in[j] = j;
    std::sort(in.begin(), in.end(),
              [&](std::size_t a, std::size_t b) { return std::abs(s[a] - at_s) < std::abs(s[b] - at_s); });
    in.resize(std::min<std::size_t>(3, n));
  }
  const double m = static_cast<double>(in.size());
  double s_mean = 0.0, y_mean = 0.0;
  for (std::size_t j : in) s_mean += s[j], y_mean += y[j];
  s_mean /= m, y_mean /= m;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t j : in) sxx += (s[j] - s_mean) * (s[j] - s_mean), sxy += (s[j] - s_mean) * (y[j] - y_mean);
  // Weights of the least-squares line's value at at_s: 1/m + (at_s - mean)(s_j - mean) / sxx.
  const double slope = sxx > 1e-12 ? sxy / sxx : 0.0;
  f.value = y_mean + slope * (at_s - s_mean);
  f.sum_w2 = 1.0 / m + (sxx > 1e-12 ? (at_s - s_mean) * (at_s - s_mean) / sxx : 0.0);
  return f;
}

Status SmoothConfig::Validate() const {
  if (!(std::isfinite(keep_window_mm) && keep_window_mm >= 0.0 && keep_window_mm <= 10000.0)) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "smooth: keep_window_mm must be in [0, 10000], got " + std::to_string(keep_window_mm));
  }
  return Ok();
}

Expected<SmoothedSegment> SmoothOnSeam(std::span<const Vector3d> points, const Seam& seam,
                                       const SmoothConfig& config, double tolerance_mm) {
  if (auto s = config.Validate(); !s) return s.error();
  if (!(std::isfinite(tolerance_mm) && tolerance_mm > 0.0)) {
    return MakeError(ErrorCode::kInvalidArgument, "smooth: tolerance_mm must be > 0, got " + std::to_string(tolerance_mm));
  }
  if (seam.primitives.empty()) return MakeError(ErrorCode::kInvalidArgument, "smooth: the seam has no primitive");
  const int n = static_cast<int>(points.size());
  const std::size_t np = seam.primitives.size();
  for (std::size_t k = 0; k < np; ++k) {
    const Primitive& p = seam.primitives[k];
    if (p.first_point < 0 || p.last_point >= n || p.first_point > p.last_point) {
      return MakeError(ErrorCode::kInvalidArgument, "smooth: primitive " + std::to_string(k + 1) + " spans points " +
                                                        std::to_string(p.first_point) + "-" + std::to_string(p.last_point) +
                                                        ", outside the " + std::to_string(n) + " points given");
    }
  }
  SmoothedSegment out;
  out.points.resize(points.size());
  // Each point's primitive: the one of those whose range holds it (two at a shared point) that
  // lies nearest to it.
  std::vector<int> owner(points.size(), -1);
  std::vector<double> owner_distance(points.size(), 0.0);
  for (std::size_t k = 0; k < np; ++k) {
    const Primitive& p = seam.primitives[k];
    for (int i = p.first_point; i <= p.last_point; ++i) {
      const std::size_t u = static_cast<std::size_t>(i);
      const double dist = (points[u] - PointAt(p, ArcLengthOf(p, points[u]))).norm();
      if (owner[u] < 0 || dist < owner_distance[u]) owner[u] = static_cast<int>(k), owner_distance[u] = dist;
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (owner[i] < 0) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "smooth: point " + std::to_string(i) + " lies in no primitive's range of points");
    }
  }
  for (std::size_t k = 0; k < np; ++k) {
    const Primitive& p = seam.primitives[k];
    const double len = PrimitiveLength(p);
    const bool corner_before = k > 0 || seam.HasClosingCorner();
    const bool corner_after = k + 1 < np || seam.HasClosingCorner();
    // Foot points and deviations of all the primitive's points (the fit of the deviations uses
    // every point of the primitive, also a shared one smoothed on its neighbour).
    std::vector<double> s, d[3];
    std::vector<int> index;
    for (int i = p.first_point; i <= p.last_point; ++i) {
      const Vector3d& q = points[static_cast<std::size_t>(i)];
      const double si = ArcLengthOf(p, q);
      const Vector3d dev = q - PointAt(p, si);
      s.push_back(si);
      for (int c = 0; c < 3; ++c) d[c].push_back(dev(c));
      index.push_back(i);
    }
    // LocalLinear wants the arc lengths in order: sort a permutation.
    std::vector<std::size_t> order(s.size());
    for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s[a] < s[b]; });
    std::vector<double> ss, dd[3];
    for (std::size_t j : order) {
      ss.push_back(s[j]);
      for (int c = 0; c < 3; ++c) dd[c].push_back(d[c][j]);
    }
    for (std::size_t j = 0; j < s.size(); ++j) {
      const std::size_t i = static_cast<std::size_t>(index[j]);
      if (owner[i] != static_cast<int>(k)) continue;
      Vector3d kept = Vector3d::Zero();
      if (config.keep_window_mm > 0.0) {
        for (int c = 0; c < 3; ++c) kept(c) = LocalLinear(ss, dd[c], s[j], config.keep_window_mm).value;
        // Only the part across the seam: along it the arc length says where the point is.
        const Vector3d t = TangentAt(p, s[j]);
        kept -= t * t.dot(kept);
        const double half = 0.5 * config.keep_window_mm;
        double fade = 1.0;
        if (corner_before) fade = std::min(fade, s[j] / half);
        if (corner_after) fade = std::min(fade, (len - s[j]) / half);
        kept *= std::clamp(fade, 0.0, 1.0);
        if (kept.norm() > tolerance_mm) kept *= tolerance_mm / kept.norm();
      }
      SmoothedPoint& o = out.points[i];
      o.position_mm = PointAt(p, s[j]) + kept;
      o.primitive = static_cast<int>(k);
      o.s_mm = s[j];
      o.moved_mm = (o.position_mm - points[i]).norm();
    }
  }
  // The corners, where the path turns from one primitive to the next.
  for (std::size_t i = 1; i < points.size(); ++i) {
    for (int k = out.points[i - 1].primitive; k < out.points[i].primitive; ++k) {
      out.corners.push_back({static_cast<int>(i), seam.corners[static_cast<std::size_t>(k)].position_mm});
    }
  }
  if (seam.HasClosingCorner()) {
    const Vector3d closing = seam.corners.back().position_mm;
    out.corners.insert(out.corners.begin(), {0, closing});
    out.corners.push_back({static_cast<int>(points.size()), closing});
  }
  double sum2 = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    sum2 += out.points[i].moved_mm * out.points[i].moved_mm;
    out.max_moved_mm = std::max(out.max_moved_mm, out.points[i].moved_mm);
  }
  out.rms_moved_mm = points.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(points.size()));
  return out;
}

std::vector<Vector3d> SmoothedPolyline(const SmoothedSegment& segment) {
  std::vector<Vector3d> line;
  std::size_t c = 0;
  for (std::size_t i = 0; i <= segment.points.size(); ++i) {
    while (c < segment.corners.size() && segment.corners[c].before_point == static_cast<int>(i)) {
      line.push_back(segment.corners[c++].position_mm);
    }
    if (i < segment.points.size()) line.push_back(segment.points[i].position_mm);
  }
  return line;
}

}  // namespace hpt::seam
