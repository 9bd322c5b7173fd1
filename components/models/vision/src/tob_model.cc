#include "hpt/models/tob_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace hpt::models {

namespace {
std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os << '[' << v.x() << ", " << v.y() << ", " << v.z() << ']';
  return os.str();
}
}  // namespace

std::optional<Pose> TobFrameFromSources(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Eq. (7): G = mean(A, B, C), Ra = GA, Rb = GB, U = -Ra, W = Rb x Ra, V = W x U.
  const Eigen::Vector3d g = (a + b + c) / 3.0;
  const Eigen::Vector3d ra = a - g;
  const Eigen::Vector3d rb = b - g;
  const Eigen::Vector3d W = rb.cross(ra);
  const double wn = W.norm();
  const double un = ra.norm();
  if (!(wn > 1e-9) || !(un > 1e-9)) return std::nullopt;
  const Eigen::Vector3d u = -ra / un;
  const Eigen::Vector3d w = W / wn;
  const Eigen::Vector3d v = w.cross(u);  // unit: w is orthogonal to u by construction
  Eigen::Matrix3d R;
  R.col(0) = u;
  R.col(1) = v;
  R.col(2) = w;
  return MakePose(R, g);  // eq. (8)
}

Status TobModelConfig::Validate() const {
  ConfigProblems p;
  p.Check(std::isfinite(disc_diameter_mm) && disc_diameter_mm > 0.0, "disc_diameter_mm",
          ValueToString(disc_diameter_mm) + " must be > 0");
  p.Check(tip_mm.allFinite(), "tip_mm", Vec(tip_mm) + " must be finite");
  p.Check(std::isfinite(min_side_difference_mm) && min_side_difference_mm >= 0.0, "min_side_difference_mm",
          ValueToString(min_side_difference_mm) + " must be >= 0");
  const std::array<Eigen::Vector3d, 3> s{source_a_mm, source_b_mm, source_c_mm};
  const std::array<double, 3> sides{(s[1] - s[2]).norm(), (s[2] - s[0]).norm(), (s[0] - s[1]).norm()};
  const auto frame = TobFrameFromSources(s[0], s[1], s[2]);
  if (!frame) {
    p.Add("source_a_mm", "sources " + Vec(s[0]) + ", " + Vec(s[1]) + ", " + Vec(s[2]) + " are collinear");
    return p.ToStatus("TOB model config");
  }
  const double min_side = *std::min_element(sides.begin(), sides.end());
  p.Check(min_side > disc_diameter_mm, "disc_diameter_mm",
          ValueToString(disc_diameter_mm) + " mm discs overlap (shortest side " + ValueToString(min_side) + " mm)");
  std::array<double, 3> sorted = sides;
  std::sort(sorted.begin(), sorted.end());
  p.Check(sorted[2] - sorted[0] >= min_side_difference_mm, "source_a_mm",
          "side lengths " + ValueToString(sides[0]) + ", " + ValueToString(sides[1]) + ", " + ValueToString(sides[2]) +
              " mm are too close to equilateral to tell A, B, C apart (min_side_difference_mm " +
              ValueToString(min_side_difference_mm) + ")");
  // The sources must be given in their own eq. (7) frame.
  const Pose X_G_body = frame->inverse();
  const char* names[] = {"source_a_mm", "source_b_mm", "source_c_mm"};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d in_g = X_G_body * s[static_cast<std::size_t>(i)];
    p.Check((in_g - s[static_cast<std::size_t>(i)]).norm() < 1e-6, names[i],
            Vec(s[static_cast<std::size_t>(i)]) + " is not in the eq. (7) frame of the three sources; there it is " +
                Vec(in_g));
  }
  return p.ToStatus("TOB model config");
}

Expected<TobModel> TobModel::Create(const TobModelConfig& config) {
  HPT_TRY(config.Validate());
  TobModel m;
  m.config_ = config;
  m.sources_ = {config.source_a_mm, config.source_b_mm, config.source_c_mm};
  m.sides_ = {(m.sources_[1] - m.sources_[2]).norm(), (m.sources_[2] - m.sources_[0]).norm(),
              (m.sources_[0] - m.sources_[1]).norm()};
  return m;
}

std::optional<SourceIdentification> TobModel::Identify(const std::array<Eigen::Vector3d, 3>& p) const {
  static constexpr std::array<std::array<int, 3>, 6> kPerms{
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  const Eigen::Vector3d g = (p[0] + p[1] + p[2]) / 3.0;
  double best = std::numeric_limits<double>::infinity();
  double second = std::numeric_limits<double>::infinity();
  std::optional<SourceIdentification> out;
  for (const auto& perm : kPerms) {
    const Eigen::Vector3d& a = p[static_cast<std::size_t>(perm[0])];
    const Eigen::Vector3d& b = p[static_cast<std::size_t>(perm[1])];
    const Eigen::Vector3d& c = p[static_cast<std::size_t>(perm[2])];
    const Eigen::Vector3d W = (b - g).cross(a - g);
    if (!(W.norm() > 1e-9)) return std::nullopt;
    if (W.dot(g) >= 0.0) continue;  // normal away from the camera: the sources face it
    const double e0 = (b - c).norm() - sides_[0];
    const double e1 = (c - a).norm() - sides_[1];
    const double e2 = (a - b).norm() - sides_[2];
    const double rms = std::sqrt((e0 * e0 + e1 * e1 + e2 * e2) / 3.0);
    if (rms < best) {
      second = best;
      best = rms;
      out = SourceIdentification{perm, rms, 0.0};
    } else if (rms < second) {
      second = rms;
    }
  }
  if (out) out->margin_mm = second - best;
  return out;
}

double TobModel::PairDistanceError(double distance_mm) const {
  double best = std::numeric_limits<double>::infinity();
  for (double s : sides_) best = std::min(best, std::abs(distance_mm - s));
  return best;
}

}  // namespace hpt::models
