#include "hpt/seam/seam.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "hpt/core/pose.h"

namespace hpt::seam {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Points = std::span<const Vector3d>;

// Lines meeting at less than this are treated as one direction: their intersection is ill
// defined, so the corner is the shared taught point.
constexpr double kParallelDeg = 1.0;

// Centroid and the scatter's eigen-decomposition (eigenvalues ascending).
struct Scatter {
  Vector3d centroid = Vector3d::Zero();
  Eigen::Vector3d values = Eigen::Vector3d::Zero();
  Eigen::Matrix3d vectors = Eigen::Matrix3d::Identity();
};

Scatter ScatterOf(Points p) {
  Scatter s;
  for (const Vector3d& q : p) s.centroid += q;
  s.centroid /= static_cast<double>(p.size());
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const Vector3d& q : p) m += (q - s.centroid) * (q - s.centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
  s.values = es.eigenvalues();
  s.vectors = es.eigenvectors();
  return s;
}

double LineDistance(const Line& l, const Vector3d& p) {
  const Vector3d d = p - l.point_mm;
  return (d - d.dot(l.direction) * l.direction).norm();
}

double ArcDistance(const Arc& a, const Vector3d& p) {
  const Vector3d d = p - a.centre_mm;
  const double h = d.dot(a.normal);
  const double radial = (d - h * a.normal).norm() - a.radius_mm;
  return std::hypot(h, radial);
}

Vector3d ProjectOnLine(const Line& l, const Vector3d& p) {
  return l.point_mm + (p - l.point_mm).dot(l.direction) * l.direction;
}

Vector3d ProjectOnArc(const Arc& a, const Vector3d& p) {
  const Vector3d d = p - a.centre_mm;
  Vector3d radial = d - d.dot(a.normal) * a.normal;
  if (radial.norm() < 1e-12) radial = a.start_mm - a.centre_mm;
  return a.centre_mm + a.radius_mm * radial.normalized();
}

// The in-plane angle of p about the arc's centre, from the arc's start, rad.
double AngleOnArc(const Arc& a, const Vector3d& p) {
  const Vector3d u = (a.start_mm - a.centre_mm).normalized();
  const Vector3d v = a.normal.cross(u);
  const Vector3d d = p - a.centre_mm;
  return std::atan2(d.dot(v), d.dot(u));
}

// Unit direction of travel at p on the primitive.
Vector3d Tangent(const Primitive& pr, const Vector3d& p) {
  if (pr.kind == Primitive::Kind::kLine) return pr.line.direction;
  const Vector3d radial = p - pr.arc.centre_mm;
  return pr.arc.normal.cross(radial).normalized();
}

double Distance(const Primitive& pr, const Vector3d& p) {
  return pr.kind == Primitive::Kind::kLine ? LineDistance(pr.line, p) : ArcDistance(pr.arc, p);
}

double MaxDistance(const Primitive& pr, Points p) {
  double m = 0.0;
  for (const Vector3d& q : p) m = std::max(m, Distance(pr, q));
  return m;
}

// A piece of the split: its kind and its inclusive range of points.
struct Piece {
  Primitive::Kind kind = Primitive::Kind::kLine;
  int first = 0;
  int last = 0;
};

Points Range(Points p, int first, int last) {
  return p.subspan(static_cast<std::size_t>(first), static_cast<std::size_t>(last - first + 1));
}

// Fits a piece of the given kind; an arc that cannot be fitted falls back to a line.
Primitive FitPiece(Points all, const Piece& piece) {
  Primitive pr;
  pr.first_point = piece.first;
  pr.last_point = piece.last;
  const Points p = Range(all, piece.first, piece.last);
  if (piece.kind == Primitive::Kind::kArc) {
    if (auto a = FitArc(p)) {
      pr.kind = Primitive::Kind::kArc;
      pr.arc = *a;
      return pr;
    }
  }
  pr.kind = Primitive::Kind::kLine;
  if (auto l = FitLine(p)) pr.line = *l;
  return pr;
}

// Whether `p` is one line within the tolerance.
bool IsLineWithin(Points p, const SeamConfig& c) {
  auto l = FitLine(p);
  if (!l) return false;
  Primitive pr;
  pr.line = *l;
  return MaxDistance(pr, p) <= c.tolerance_mm;
}

// The kind that fits points [first, last] within the tolerance, if any: a line first, then an
// arc of enough sweep.
std::optional<Primitive::Kind> KindWithin(Points all, int first, int last, const SeamConfig& c) {
  const Points p = Range(all, first, last);
  if (IsLineWithin(p, c)) return Primitive::Kind::kLine;
  if (p.size() >= 3) {
    if (auto a = FitArc(p)) {
      Primitive pr;
      pr.kind = Primitive::Kind::kArc;
      pr.arc = *a;
      if (std::abs(a->sweep_deg) >= c.min_arc_sweep_deg && MaxDistance(pr, p) <= c.tolerance_mm) {
        return Primitive::Kind::kArc;
      }
    }
  }
  return std::nullopt;
}

void Split(Points all, int first, int last, const SeamConfig& c, std::vector<Piece>* out) {
  if (auto kind = KindWithin(all, first, last, c)) {
    out->push_back({*kind, first, last});
    return;
  }
  if (last - first + 1 < c.min_points) {
    out->push_back({Primitive::Kind::kLine, first, last});
    return;
  }
  // The point farthest from the chord (from the first point when the chord is degenerate: a
  // closed seam).
  const Vector3d a = all[static_cast<std::size_t>(first)];
  const Vector3d chord = all[static_cast<std::size_t>(last)] - a;
  const double chord_len = chord.norm();
  int split = first + 1;
  double best = -1.0;
  for (int i = first + 1; i < last; ++i) {
    const Vector3d d = all[static_cast<std::size_t>(i)] - a;
    const double dist = chord_len > c.tolerance_mm ? d.cross(chord).norm() / chord_len : d.norm();
    if (dist > best) {
      best = dist;
      split = i;
    }
  }
  Split(all, first, split, c, out);
  Split(all, split, last, c, out);
}

// Merges neighbours that fit as one primitive within the tolerance, until none do.
void Merge(Points all, const SeamConfig& c, std::vector<Piece>* pieces) {
  bool merged = true;
  while (merged && pieces->size() > 1) {
    merged = false;
    for (std::size_t i = 0; i + 1 < pieces->size(); ++i) {
      const Piece& a = (*pieces)[i];
      const Piece& b = (*pieces)[i + 1];
      if (auto kind = KindWithin(all, a.first, b.last, c)) {
        (*pieces)[i] = {*kind, a.first, b.last};
        pieces->erase(pieces->begin() + static_cast<std::ptrdiff_t>(i) + 1);
        merged = true;
        break;
      }
    }
  }
}

// The largest distance of points [first, last] from their least-squares line, or empty when they
// are no line within the tolerance.
std::optional<double> LineDeviation(Points all, int first, int last, const SeamConfig& c) {
  if (last - first + 1 < 2) return std::nullopt;
  const Points p = Range(all, first, last);
  auto l = FitLine(p);
  if (!l) return std::nullopt;
  Primitive pr;
  pr.line = *l;
  const double d = MaxDistance(pr, p);
  if (d > c.tolerance_mm) return std::nullopt;
  return d;
}

// A piece between two lines whose points the two lines can share out within the tolerance is a
// sliver where a corner fell between two taught points: no point lies on both sides (the
// nearest to the corner are up to a spacing apart, and each is off the other side by more than
// the tolerance), so the split kept the points around the corner as a short piece of their own,
// a false corner beside the true one. The two lines are split anew around it at the point
// (shared, or between two points) that leaves both sides lines within the tolerance with the
// least deviation; their corner is then their intersection. A real side cannot be shared out:
// its points lie off both neighbours by more than the tolerance.
void AbsorbSlivers(Points all, const SeamConfig& c, std::vector<Piece>* pieces) {
  for (std::size_t i = 1; i + 1 < pieces->size();) {
    const Piece s = (*pieces)[i], a = (*pieces)[i - 1], b = (*pieces)[i + 1];
    if (a.kind != Primitive::Kind::kLine || b.kind != Primitive::Kind::kLine) {
      ++i;
      continue;
    }
    double best = std::numeric_limits<double>::infinity();
    Piece best_a, best_b;
    for (int k = s.first; k <= s.last; ++k) {
      for (int gap = 0; gap <= 1; ++gap) {
        if (k + gap > s.last) continue;
        auto da = LineDeviation(all, a.first, k, c);
        auto db = LineDeviation(all, k + gap, b.last, c);
        if (da && db && std::max(*da, *db) < best) {
          best = std::max(*da, *db);
          best_a = {Primitive::Kind::kLine, a.first, k};
          best_b = {Primitive::Kind::kLine, k + gap, b.last};
        }
      }
    }
    if (!std::isfinite(best)) {
      ++i;
      continue;
    }
    (*pieces)[i - 1] = best_a;
    (*pieces)[i] = best_b;
    pieces->erase(pieces->begin() + static_cast<std::ptrdiff_t>(i) + 1);
  }
}

// The corner between primitives a (ending at shared point `shared`) and b.
Corner CornerOf(const Primitive& a, const Primitive& b, const Vector3d& shared) {
  Corner k;
  k.position_mm = shared;
  const Vector3d ta = Tangent(a, shared), tb = Tangent(b, shared);
  k.turn_deg = std::acos(std::clamp(ta.dot(tb), -1.0, 1.0)) * kRadToDeg;
  if (a.kind == Primitive::Kind::kLine && b.kind == Primitive::Kind::kLine && k.turn_deg > kParallelDeg &&
      k.turn_deg < 180.0 - kParallelDeg) {
    // Closest points of the two lines: p1 + s d1 and p2 + t d2.
    const Vector3d w = a.line.point_mm - b.line.point_mm;
    const Vector3d& d1 = a.line.direction;
    const Vector3d& d2 = b.line.direction;
    const double bb = d1.dot(d2), d = d1.dot(w), e = d2.dot(w);
    const double den = 1.0 - bb * bb;
    const double s = (bb * e - d) / den, t = (e - bb * d) / den;
    k.position_mm = 0.5 * ((a.line.point_mm + s * d1) + (b.line.point_mm + t * d2));
  }
  return k;
}

// Every result of a fixed split as computed from `all`: the primitives with their end points
// and lengths, the corners.
struct Evaluated {
  std::vector<Primitive> primitives;
  std::vector<Corner> corners;
  double closing_line_length_mm = 0.0;  // closing inside a line: that whole side's length
};

// The points of a closed seam's last piece followed by its first: the side it closes inside,
// in the order of travel.
std::vector<Vector3d> ClosingSide(Points all, const std::vector<Piece>& pieces) {
  const Points last = Range(all, pieces.back().first, pieces.back().last);
  const Points first = Range(all, pieces.front().first, pieces.front().last);
  std::vector<Vector3d> side(last.begin(), last.end());
  side.insert(side.end(), first.begin(), first.end());
  return side;
}

// `closed`: the seam is closed; `inside_line`: it closes inside a line (its first and last
// pieces are that line's parts).
Evaluated Evaluate(Points all, const std::vector<Piece>& pieces, bool closed, bool inside_line) {
  Evaluated ev;
  for (const Piece& piece : pieces) ev.primitives.push_back(FitPiece(all, piece));
  const std::size_t n = ev.primitives.size();
  if (inside_line) {
    if (auto side = FitLine(ClosingSide(all, pieces))) ev.primitives.front().line = ev.primitives.back().line = *side;
    closed = false;  // from here on its ends are the first and last points, as an open seam's
  }
  const std::size_t n_corners = closed && n > 1 ? n : n - 1;
  for (std::size_t i = 0; i < n_corners; ++i) {
    const Primitive& a = ev.primitives[i];
    const Primitive& b = ev.primitives[(i + 1) % n];
    Corner k = CornerOf(a, b, all[static_cast<std::size_t>(a.last_point)]);
    k.before = static_cast<int>(i);
    ev.corners.push_back(k);
  }
  for (std::size_t i = 0; i < n; ++i) {
    Primitive& pr = ev.primitives[i];
    const bool has_before = i > 0 || (closed && n > 1);
    const bool has_after = i + 1 < n || (closed && n > 1);
    const Vector3d first = all[static_cast<std::size_t>(pr.first_point)];
    const Vector3d last = all[static_cast<std::size_t>(pr.last_point)];
    const Vector3d start = has_before ? ev.corners[(i + n - 1) % n].position_mm : first;
    const Vector3d end = has_after ? ev.corners[i].position_mm : last;
    if (pr.kind == Primitive::Kind::kLine) {
      pr.line.start_mm = ProjectOnLine(pr.line, start);
      pr.line.end_mm = ProjectOnLine(pr.line, end);
      pr.length_mm = (pr.line.end_mm - pr.line.start_mm).norm();
    } else {
      Arc& arc = pr.arc;
      const Vector3d s = ProjectOnArc(arc, start), e = ProjectOnArc(arc, end);
      // The sweep from the new start to the new end, kept near the fitted sweep.
      const double fitted = arc.sweep_deg / kRadToDeg;
      const double a0 = AngleOnArc(arc, s);
      double a1 = AngleOnArc(arc, e);
      while (a1 - a0 < fitted - std::numbers::pi) a1 += 2.0 * std::numbers::pi;
      while (a1 - a0 > fitted + std::numbers::pi) a1 -= 2.0 * std::numbers::pi;
      arc.start_mm = s;
      arc.end_mm = e;
      arc.sweep_deg = (a1 - a0) * kRadToDeg;
      pr.length_mm = arc.radius_mm * std::abs(a1 - a0);
    }
    double sum2 = 0.0, worst = 0.0;
    const Points p = Range(all, pr.first_point, pr.last_point);
    for (const Vector3d& q : p) {
      const double d = Distance(pr, q);
      sum2 += d * d;
      worst = std::max(worst, d);
    }
    pr.rms_deviation_mm = std::sqrt(sum2 / static_cast<double>(p.size()));
    pr.max_deviation_mm = worst;
  }
  if (inside_line && n >= 3) {
    const Line& side = ev.primitives.front().line;
    ev.closing_line_length_mm =
        (ProjectOnLine(side, ev.corners.front().position_mm) - ProjectOnLine(side, ev.corners.back().position_mm)).norm();
  }
  return ev;
}

// The results whose covariance is propagated, flattened: per primitive its length, radius and
// centre; per corner its position; the length of the side a closed seam closes inside.
Eigen::VectorXd Flatten(const Evaluated& ev) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(5 * ev.primitives.size() + 3 * ev.corners.size() + 1));
  Eigen::Index k = 0;
  for (const Primitive& pr : ev.primitives) {
    v(k++) = pr.length_mm;
    v(k++) = pr.kind == Primitive::Kind::kArc ? pr.arc.radius_mm : 0.0;
    const Vector3d c = pr.kind == Primitive::Kind::kArc ? pr.arc.centre_mm : Vector3d::Zero();
    v.segment<3>(k) = c;
    k += 3;
  }
  for (const Corner& c : ev.corners) {
    v.segment<3>(k) = c.position_mm;
    k += 3;
  }
  v(k) = ev.closing_line_length_mm;
  return v;
}

}  // namespace

Status SeamConfig::Validate() const {
  if (!(tolerance_mm > 0.0) || !std::isfinite(tolerance_mm)) {
    return MakeError(ErrorCode::kInvalidConfig, "seam: tolerance_mm must be > 0, got " + std::to_string(tolerance_mm));
  }
  if (!(min_arc_sweep_deg > 0.0) || !(min_arc_sweep_deg < 360.0)) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "seam: min_arc_sweep_deg must be in (0, 360), got " + std::to_string(min_arc_sweep_deg));
  }
  if (min_points < 3 || min_points > 1000) {
    return MakeError(ErrorCode::kInvalidConfig, "seam: min_points must be in [3, 1000], got " + std::to_string(min_points));
  }
  if (!(point_sigma_mm >= 0.0) || !std::isfinite(point_sigma_mm)) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "seam: point_sigma_mm must be >= 0, got " + std::to_string(point_sigma_mm));
  }
  if (!(shared_sigma_mm >= 0.0) || !std::isfinite(shared_sigma_mm)) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "seam: shared_sigma_mm must be >= 0, got " + std::to_string(shared_sigma_mm));
  }
  return Ok();
}

Expected<Line> FitLine(std::span<const Eigen::Vector3d> points) {
  if (points.size() < 2) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "seam: a line needs at least 2 points, got " + std::to_string(points.size()));
  }
  const Scatter s = ScatterOf(points);
  if (!(s.values(2) > 1e-18)) return MakeError(ErrorCode::kInvalidArgument, "seam: a line's points coincide");
  Line l;
  l.point_mm = s.centroid;
  l.direction = s.vectors.col(2).normalized();
  if ((points.back() - points.front()).dot(l.direction) < 0.0) l.direction = -l.direction;
  l.start_mm = ProjectOnLine(l, points.front());
  l.end_mm = ProjectOnLine(l, points.back());
  return l;
}

Expected<Arc> FitArc(std::span<const Eigen::Vector3d> points) {
  if (points.size() < 3) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "seam: an arc needs at least 3 points, got " + std::to_string(points.size()));
  }
  const Scatter s = ScatterOf(points);
  if (!(s.values(1) > 1e-12 * s.values(2)) || !(s.values(2) > 1e-18)) {
    return MakeError(ErrorCode::kInvalidArgument, "seam: an arc's points are collinear");
  }
  Vector3d n = s.vectors.col(0).normalized();
  const Vector3d u = s.vectors.col(2).normalized();
  Vector3d v = n.cross(u);
  const auto n_pts = static_cast<Eigen::Index>(points.size());
  std::vector<Vector2d> q(points.size());
  // Kasa: x^2 + y^2 + a x + b y + c = 0 in the least-squares sense.
  Eigen::MatrixXd A(n_pts, 3);
  Eigen::VectorXd rhs(n_pts);
  for (Eigen::Index i = 0; i < n_pts; ++i) {
    const Vector3d d = points[static_cast<std::size_t>(i)] - s.centroid;
    q[static_cast<std::size_t>(i)] = {d.dot(u), d.dot(v)};
    const Vector2d& p = q[static_cast<std::size_t>(i)];
    A.row(i) << p.x(), p.y(), 1.0;
    rhs(i) = -p.squaredNorm();
  }
  const Eigen::Vector3d abc = A.colPivHouseholderQr().solve(rhs);
  Vector2d c(-abc(0) / 2.0, -abc(1) / 2.0);
  const double r2 = c.squaredNorm() - abc(2);
  if (!(r2 > 0.0) || !std::isfinite(r2)) return MakeError(ErrorCode::kInvalidArgument, "seam: no circle fits the points");
  double r = std::sqrt(r2);
  // Gauss-Newton on the geometric distances |p - c| - r.
  for (int iter = 0; iter < 50; ++iter) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const Vector2d& p : q) {
      const Vector2d d = p - c;
      const double dist = d.norm();
      if (dist < 1e-12) continue;
      const Eigen::Vector3d J(-d.x() / dist, -d.y() / dist, -1.0);
      JtJ += J * J.transpose();
      Jtr += J * (dist - r);
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    c += step.head<2>();
    r += step(2);
    if (step.norm() < 1e-12 * std::max(1.0, r)) break;
  }
  if (!(r > 0.0) || !std::isfinite(r)) return MakeError(ErrorCode::kInvalidArgument, "seam: no circle fits the points");
  // Angles about the centre, unwrapped along the points; the normal turned so that the sweep
  // is positive.
  double prev = std::atan2(q.front().y() - c.y(), q.front().x() - c.x());
  const double first = prev;
  double total = first;
  for (std::size_t i = 1; i < q.size(); ++i) {
    const double a = std::atan2(q[i].y() - c.y(), q[i].x() - c.x());
    double da = a - prev;
    while (da > std::numbers::pi) da -= 2.0 * std::numbers::pi;
    while (da < -std::numbers::pi) da += 2.0 * std::numbers::pi;
    total += da;
    prev = a;
  }
  double sweep = total - first;
  if (sweep < 0.0) {
    n = -n;
    v = -v;
    c.y() = -c.y();
    for (Vector2d& p : q) p.y() = -p.y();
    sweep = -sweep;
  }
  Arc arc;
  arc.centre_mm = s.centroid + c.x() * u + c.y() * v;
  arc.normal = n;
  arc.radius_mm = r;
  arc.sweep_deg = sweep * kRadToDeg;
  const auto on_circle = [&](const Vector2d& p) {
    const Vector2d d = (p - c).normalized();
    return Vector3d(arc.centre_mm + r * (d.x() * u + d.y() * v));
  };
  arc.start_mm = on_circle(q.front());
  arc.end_mm = on_circle(q.back());
  return arc;
}

Expected<Seam> FitSeam(std::span<const Eigen::Vector3d> points, const SeamConfig& config) {
  if (auto valid = config.Validate(); !valid) return Unexpected(valid.error());
  if (points.size() < 2) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "seam: a seam needs at least 2 points, got " + std::to_string(points.size()));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return MakeError(ErrorCode::kInvalidArgument, "seam: point " + std::to_string(i) + " is not finite (" +
                                                        std::to_string(points[i].x()) + ", " +
                                                        std::to_string(points[i].y()) + ", " +
                                                        std::to_string(points[i].z()) + ")");
    }
  }
  const int n = static_cast<int>(points.size());
  std::vector<Piece> pieces;
  Split(points, 0, n - 1, config, &pieces);
  Merge(points, config, &pieces);
  AbsorbSlivers(points, config, &pieces);
  Merge(points, config, &pieces);
  // Closed when the seam ends within the tolerance, or within one median spacing of the taught
  // vectors, of where it started: the recorder samples at its own rate, so the last vector of a
  // closed seam falls anywhere within one spacing of the first.
  std::vector<double> gaps;
  for (int i = 1; i < n; ++i) gaps.push_back((points[static_cast<std::size_t>(i)] - points[static_cast<std::size_t>(i - 1)]).norm());
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
  const double closing = std::max(config.tolerance_mm, gaps[gaps.size() / 2]);
  const bool closed = n >= 4 && pieces.size() > 1 && (points.back() - points.front()).norm() <= closing;
  const bool inside_line = closed && pieces.size() >= 3 && pieces.front().kind == Primitive::Kind::kLine &&
                           pieces.back().kind == Primitive::Kind::kLine &&
                           IsLineWithin(ClosingSide(points, pieces), config);

  Evaluated ev = Evaluate(points, pieces, closed, inside_line);
  Seam seam;
  seam.closed = closed;
  seam.closes_inside_line = inside_line;

  // The point sigma: given, or pooled from the perpendicular residuals (two components per
  // point; a line has 4 parameters, an arc 6).
  double sigma = config.point_sigma_mm;
  if (sigma <= 0.0) {
    double sum2 = 0.0;
    double dof = 0.0;
    for (const Primitive& pr : ev.primitives) {
      const Points p = Range(points, pr.first_point, pr.last_point);
      for (const Vector3d& q : p) sum2 += Distance(pr, q) * Distance(pr, q);
      dof += 2.0 * static_cast<double>(p.size()) - (pr.kind == Primitive::Kind::kLine ? 4.0 : 6.0);
    }
    sigma = dof > 0.0 ? std::sqrt(sum2 / dof) : 0.0;
  }
  seam.point_sigma_mm = sigma;
  seam.shared_sigma_mm = config.shared_sigma_mm;

  // First-order propagation of the points' noise: the Jacobian of every result with respect to
  // every coordinate, by central differences, the split held fixed.
  const Eigen::VectorXd f0 = Flatten(ev);
  Eigen::MatrixXd J(f0.size(), 3 * n);
  std::vector<Vector3d> work(points.begin(), points.end());
  constexpr double kStepMm = 1e-4;
  for (int i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const double keep = work[static_cast<std::size_t>(i)](axis);
      work[static_cast<std::size_t>(i)](axis) = keep + kStepMm;
      const Eigen::VectorXd fp = Flatten(Evaluate(work, pieces, closed, inside_line));
      work[static_cast<std::size_t>(i)](axis) = keep - kStepMm;
      const Eigen::VectorXd fm = Flatten(Evaluate(work, pieces, closed, inside_line));
      work[static_cast<std::size_t>(i)](axis) = keep;
      J.col(3 * i + axis) = (fp - fm) / (2.0 * kStepMm);
    }
  }
  Eigen::MatrixXd cov = sigma * sigma * J * J.transpose();
  if (config.shared_sigma_mm > 0.0) {
    // One offset per primitive, shared by its points (a point two primitives share goes with
    // the first; a side a closed seam closes inside is one group): the results move by the sum
    // of their sensitivities to its points, per axis.
    const int np = static_cast<int>(pieces.size());
    std::vector<bool> taken(static_cast<std::size_t>(n), false);
    Eigen::MatrixXd by_offset = Eigen::MatrixXd::Zero(f0.size(), 3 * np);  // per group and axis
    for (int k = 0; k < np; ++k) {
      const int g = inside_line && k + 1 == np ? 0 : k;
      for (int i = pieces[static_cast<std::size_t>(k)].first; i <= pieces[static_cast<std::size_t>(k)].last; ++i) {
        if (taken[static_cast<std::size_t>(i)]) continue;
        taken[static_cast<std::size_t>(i)] = true;
        by_offset.middleCols<3>(3 * g) += J.middleCols<3>(3 * i);
      }
    }
    cov += config.shared_sigma_mm * config.shared_sigma_mm * by_offset * by_offset.transpose();
  }
  Eigen::Index k = 0;
  for (Primitive& pr : ev.primitives) {
    pr.length_sigma_mm = std::sqrt(std::max(0.0, cov(k, k)));
    if (pr.kind == Primitive::Kind::kArc) {
      pr.radius_sigma_mm = std::sqrt(std::max(0.0, cov(k + 1, k + 1)));
      pr.centre_cov_mm2 = cov.block<3, 3>(k + 2, k + 2);
    }
    k += 5;
  }
  for (Corner& c : ev.corners) {
    c.position_cov_mm2 = cov.block<3, 3>(k, k);
    k += 3;
  }
  seam.closing_line_length_mm = ev.closing_line_length_mm;
  seam.closing_line_length_sigma_mm = inside_line ? std::sqrt(std::max(0.0, cov(k, k))) : 0.0;
  seam.primitives = std::move(ev.primitives);
  seam.corners = std::move(ev.corners);
  return seam;
}

}  // namespace hpt::seam
