#include "hpt/triangulator/triangulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace hpt::triangulator {
namespace {
constexpr double kPiValue = 3.14159265358979323846;
}  // namespace

Status TriangulatorConfig::Validate() const {
  ConfigProblems p;
  p.Merge("camera", camera.Validate());
  p.Merge("tob", tob.Validate());
  p.Check(y_disp_px > 0.0, "y_disp_px", ValueToString(y_disp_px) + " must be > 0");
  p.Check(min_z_mm > 0.0, "min_z_mm", ValueToString(min_z_mm) + " must be > 0");
  p.Check(max_z_mm > min_z_mm, "max_z_mm", ValueToString(max_z_mm) + " must be > min_z_mm (" + ValueToString(min_z_mm) + ")");
  p.Check(centroid_sigma_px > 0.0, "centroid_sigma_px", ValueToString(centroid_sigma_px) + " must be > 0");
  p.Check(max_blobs >= 2 && max_blobs <= 16, "max_blobs", ValueToString(max_blobs) + " is outside [2, 16]");
  p.Check(border_sigma_factor >= 1.0, "border_sigma_factor", ValueToString(border_sigma_factor) + " must be >= 1");
  p.Check(view_area_tolerance > 0.0 && view_area_tolerance <= 10.0, "view_area_tolerance",
          ValueToString(view_area_tolerance) + " is outside (0, 10]");
  p.Check(view_moment_tolerance > 0.0 && view_moment_tolerance <= 10.0, "view_moment_tolerance",
          ValueToString(view_moment_tolerance) + " is outside (0, 10]");
  p.Check(side_tolerance_mm > 0.0, "side_tolerance_mm", ValueToString(side_tolerance_mm) + " must be > 0");
  return p.ToStatus("triangulator config");
}

Expected<Triangulator> Triangulator::Create(const TriangulatorConfig& config) {
  HPT_TRY(config.Validate());
  HPT_ASSIGN_OR_RETURN(models::PsvsCamera cam, models::PsvsCamera::Create(config.camera));
  HPT_ASSIGN_OR_RETURN(models::TobModel tob, models::TobModel::Create(config.tob));
  return Triangulator(config, cam, tob);
}

std::optional<StereoPoint> Triangulator::TriangulatePair(const Eigen::Vector2d& right_px,
                                                         const Eigen::Vector2d& left_px, double sigma_scale) const {
  const auto r = camera_.Rectify(right_px);
  const auto l = camera_.Rectify(left_px);
  if (!r || !l) return std::nullopt;
  StereoPoint sp;
  sp.measured = models::StereoPixels{right_px, left_px};
  sp.rectified = models::StereoPixels{*r, *l};
  // Centroid noise sigma^2 I per view in sensor pixels, through the undistortion and eq. (4).
  const auto p = camera_.Triangulate(sp.rectified, config_.centroid_sigma_px * sigma_scale, &sp.cov_mm2);
  if (!p) return std::nullopt;
  sp.sigma_scale = sigma_scale;
  sp.p_C_mm = *p;
  // Scan-line residual of eq. (4): (vL - v0L) (z + b/2 - l) = (vR - v0R) (z + b/2).
  const double Z = p->z() + config_.camera.baseline_mm / 2.0;
  const double vr = r->y() - camera_.right().v0_px;
  const double vl = l->y() - camera_.left().v0_px;
  sp.scanline_residual_px = vl - vr * Z / (Z - camera_.l_mm());
  return sp;
}

namespace {

struct Candidate {
  int a = -1, b = -1;  // blob indices (a < b)
  StereoPoint point;
  bool suspect = false;  // a blob not a disc, or the two views' shapes disagree
};

struct Choice {
  std::vector<int> pairs;  // indices into the candidate list
  double side_rms = 0.0;
  bool side_ok = true;
  double area_misfit = 0.0;  // RMS log(area / disc model's area), three pairs with known areas
  double residual = 0.0;
};

// Eigenvalues (larger first) of the 2x2 moment matrix of a blob; zeros when unknown.
std::array<double, 2> MomentEigen(const BlobCentroid& b) {
  const double t = 0.5 * (b.mu20_px2 + b.mu02_px2);
  const double d = std::sqrt(0.25 * (b.mu20_px2 - b.mu02_px2) * (b.mu20_px2 - b.mu02_px2) + b.mu11_px2 * b.mu11_px2);
  return {t + d, t - d};
}

// The two views of one disc have nearly the same shape (the views are 100 mm apart at 250-1500
// mm): a glint merged with one of them changes its area and its moments.
bool ViewsDisagree(const BlobCentroid& r, const BlobCentroid& l, double area_tol, double moment_tol) {
  if (r.area_px > 0.0 && l.area_px > 0.0 && std::abs(r.area_px / l.area_px - 1.0) > area_tol &&
      std::abs(l.area_px / r.area_px - 1.0) > area_tol)
    return true;
  if (r.mu20_px2 + r.mu02_px2 <= 0.0 || l.mu20_px2 + l.mu02_px2 <= 0.0) return false;  // moments unknown
  const auto er = MomentEigen(r), el = MomentEigen(l);
  for (std::size_t k = 0; k < 2; ++k) {
    const double lo = std::min(er[k], el[k]), hi = std::max(er[k], el[k]);
    if (!(lo > 0.0) || hi / lo - 1.0 > moment_tol) return true;
  }
  return false;
}

}  // namespace

TriangulationResult Triangulator::Process(std::span<const BlobCentroid> blobs) const {
  TriangulationResult out;
  const int n = static_cast<int>(blobs.size());
  if (n > config_.max_blobs) {
    out.too_many_blobs = true;
    out.unpaired_blobs = n;
    return out;
  }
  const double b = config_.camera.baseline_mm;
  const double au = config_.camera.a_u_px;
  // Disparity range of eq. (4) for z in [min_z, max_z] (the l (uL - u0L) term is below 1 px).
  const double d_margin = 2.0 + camera_.l_mm() * config_.camera.image_width_px / (config_.min_z_mm + b / 2.0);
  const double d_min = au * (b + camera_.m_mm()) / (config_.max_z_mm + b / 2.0) - d_margin;
  const double d_max = au * (b + camera_.m_mm()) / (config_.min_z_mm + b / 2.0) + d_margin;

  std::vector<Candidate> cands;
  std::vector<Eigen::Vector2d> px(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const BlobCentroid& bl = blobs[static_cast<std::size_t>(i)];
    px[static_cast<std::size_t>(i)] = config_.use_grey_centroid ? Eigen::Vector2d(bl.u_grey_px, bl.v_grey_px)
                                                               : Eigen::Vector2d(bl.u_px, bl.v_px);
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Vector2d& pi = px[static_cast<std::size_t>(i)];
      const Eigen::Vector2d& pj = px[static_cast<std::size_t>(j)];
      if (!pi.allFinite() || !pj.allFinite()) continue;
      // Order: the left view lies at larger u (positive disparity).
      const bool i_right = (pi.x() - camera_.right().u0_px) < (pj.x() - camera_.left().u0_px);
      const Eigen::Vector2d& r = i_right ? pi : pj;
      const Eigen::Vector2d& l = i_right ? pj : pi;
      if (std::abs(r.y() - l.y()) > config_.y_disp_px + 5.0) continue;  // coarse scan-line gate
      const BlobCentroid& bi = blobs[static_cast<std::size_t>(i)];
      const BlobCentroid& bj = blobs[static_cast<std::size_t>(j)];
      const double scale = bi.touches_border || bj.touches_border ? config_.border_sigma_factor : 1.0;
      auto sp = TriangulatePair(r, l, scale);
      if (!sp) continue;
      const double disparity = (sp->rectified.left_px.x() - camera_.left().u0_px) -
                               (sp->rectified.right_px.x() - camera_.right().u0_px);
      if (disparity < d_min || disparity > d_max) continue;
      if (sp->p_C_mm.z() < config_.min_z_mm || sp->p_C_mm.z() > config_.max_z_mm) continue;
      if (std::abs(sp->scanline_residual_px) > config_.y_disp_px) continue;
      sp->right_blob = i_right ? i : j;
      sp->left_blob = i_right ? j : i;
      const bool suspect = bi.not_disc || bj.not_disc ||
                           ViewsDisagree(bi, bj, config_.view_area_tolerance, config_.view_moment_tolerance);
      cands.push_back(Candidate{i, j, *sp, suspect});
    }
  }
  out.candidate_pairs = static_cast<int>(cands.size());

  // Enumerate every set of disjoint candidate pairs (at most 8 blobs: a few hundred sets).
  const auto side_score = [&](const std::vector<int>& pairs, double* rms) {
    const std::size_t k = pairs.size();
    *rms = 0.0;
    if (k == 2) {
      *rms = tob_.PairDistanceError(
          (cands[static_cast<std::size_t>(pairs[0])].point.p_C_mm - cands[static_cast<std::size_t>(pairs[1])].point.p_C_mm).norm());
    } else if (k == 3) {
      std::array<double, 3> s{};
      for (std::size_t q = 0; q < 3; ++q) {
        s[q] = (cands[static_cast<std::size_t>(pairs[(q + 1) % 3])].point.p_C_mm -
                cands[static_cast<std::size_t>(pairs[(q + 2) % 3])].point.p_C_mm)
                   .norm();
      }
      std::array<double, 3> m = tob_.sides_mm();
      std::sort(s.begin(), s.end());
      std::sort(m.begin(), m.end());
      double e = 0.0;
      for (std::size_t q = 0; q < 3; ++q) e += (s[q] - m[q]) * (s[q] - m[q]);
      *rms = std::sqrt(e / 3.0);
    }
    return *rms <= config_.side_tolerance_mm;
  };
  // The disc model's imaged area of each source of a three-pair set: a disc of radius r at p
  // with normal nrm covers pi r^2 |nrm . p| / |p|^3 sr, a pixel cos^3(alpha) / (a_u a_v) sr.
  const double r_disc = tob_.disc_radius_mm();
  const double av = config_.camera.a_v_px;
  const auto area_misfit = [&](const std::vector<int>& pairs) {
    if (pairs.size() != 3) return 0.0;
    const Eigen::Vector3d& p0 = cands[static_cast<std::size_t>(pairs[0])].point.p_C_mm;
    const Eigen::Vector3d& p1 = cands[static_cast<std::size_t>(pairs[1])].point.p_C_mm;
    const Eigen::Vector3d& p2 = cands[static_cast<std::size_t>(pairs[2])].point.p_C_mm;
    const Eigen::Vector3d nrm = (p1 - p0).cross(p2 - p0).normalized();
    double e2 = 0.0;
    int k = 0;
    for (int q : pairs) {
      const Candidate& c = cands[static_cast<std::size_t>(q)];
      const Eigen::Vector3d& p = c.point.p_C_mm;
      const double d = p.norm();
      const double cos_a = p.z() / d;
      const double model = au * av * kPiValue * r_disc * r_disc * std::abs(nrm.dot(p)) / (d * d * d) /
                           (cos_a * cos_a * cos_a);
      for (int blob : {c.a, c.b}) {
        const double area = blobs[static_cast<std::size_t>(blob)].area_px;
        if (!(area > 0.0) || !(model > 0.0)) continue;
        e2 += std::log(area / model) * std::log(area / model);
        ++k;
      }
    }
    return k > 0 ? std::sqrt(e2 / k) : 0.0;
  };
  const auto better = [](const Choice& x, const Choice& y) {
    if (x.pairs.size() != y.pairs.size()) return x.pairs.size() > y.pairs.size();
    if (x.side_ok != y.side_ok) return x.side_ok;
    if (std::abs(x.area_misfit - y.area_misfit) > 0.05) return x.area_misfit < y.area_misfit;
    if (std::abs(x.side_rms - y.side_rms) > 1e-9) return x.side_rms < y.side_rms;
    return x.residual < y.residual;
  };
  Choice best;
  best.side_ok = false;
  bool have_best = false;
  std::vector<int> current;
  std::vector<char> used(static_cast<std::size_t>(n), 0);
  const auto consider = [&]() {
    Choice c;
    c.pairs = current;
    c.side_ok = side_score(current, &c.side_rms);
    if (c.side_ok) c.area_misfit = area_misfit(current);
    for (int q : current) c.residual += std::abs(cands[static_cast<std::size_t>(q)].point.scanline_residual_px);
    if (!have_best || better(c, best)) {
      best = c;
      have_best = true;
    }
  };
  // Depth-first over candidates in order; each candidate is taken or skipped.
  const auto recurse = [&](auto&& self, std::size_t next) -> void {
    if (next == cands.size()) {
      consider();
      return;
    }
    const Candidate& c = cands[next];
    // At most one pair per TOB source.
    if (current.size() < 3 && !used[static_cast<std::size_t>(c.a)] && !used[static_cast<std::size_t>(c.b)]) {
      used[static_cast<std::size_t>(c.a)] = used[static_cast<std::size_t>(c.b)] = 1;
      current.push_back(static_cast<int>(next));
      self(self, next + 1);
      current.pop_back();
      used[static_cast<std::size_t>(c.a)] = used[static_cast<std::size_t>(c.b)] = 0;
    }
    self(self, next + 1);
  };
  recurse(recurse, 0);
  int chosen = 0;
  for (int q : best.pairs) {
    const Candidate& c = cands[static_cast<std::size_t>(q)];
    ++chosen;
    if (c.suspect) {
      ++out.merged_pairs;  // its blobs are spent, its point is not used
      continue;
    }
    if (c.point.sigma_scale > 1.0) ++out.border_pairs;
    out.points.push_back(c.point);
  }
  out.side_rms_mm = best.side_rms;
  out.unpaired_blobs = n - 2 * chosen;
  return out;
}

}  // namespace hpt::triangulator
