#include "hpt/models/psvs_camera.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "hpt/core/pose.h"

namespace hpt::models {

RefractionOffsets ComputeRefractionOffsets(double thickness_mm, double n_glass, double n_air,
                                           double mirror_angle_deg) {
  // w1 is the angle between the optical axis and the mirror plane; the incidence angle is
  // th_i = 90 deg - w1 and Snell's law gives the refraction angle inside the glass.
  const double w1 = DegToRad(mirror_angle_deg);
  const double theta_i = kPi / 2.0 - w1;
  const double theta_r = std::asin(n_air * std::sin(theta_i) / n_glass);
  RefractionOffsets out;
  out.m_mm = thickness_mm * std::cos(w1 + theta_r) / std::cos(theta_r);                      // eq. (5)
  out.l_mm = thickness_mm / std::cos(theta_r) *
             (1.0 - std::sin(w1 + theta_r) + std::cos(w1 + theta_r) * std::tan(w1));         // eq. (6)
  return out;
}

std::optional<Eigen::Vector2d> ParallelCamera::Project(const Eigen::Vector3d& p_C_mm) const {
  const Eigen::Vector3d d = p_C_mm - centre_mm;
  if (!(d.z() > 1e-9)) return std::nullopt;
  const double xn = d.x() / d.z();
  const double yn = d.y() / d.z();
  return Eigen::Vector2d(u0_px + a_u_px * xn + skew_px * yn, v0_px + a_v_px * yn);
}

std::optional<Eigen::Vector3d> TriangulateParallel(const ParallelCamera& right, const ParallelCamera& left,
                                                   const Eigen::Vector2d& right_px, const Eigen::Vector2d& left_px) {
  // Eq. (2) with the skew removed from u first: u - u0 = a_u x_n after the correction.
  const double ur = right_px.x() - right.skew_px * (right_px.y() - right.v0_px) / right.a_v_px - right.u0_px;
  const double ul = left_px.x() - left.skew_px * (left_px.y() - left.v0_px) / left.a_v_px - left.u0_px;
  const double x0r = right.centre_mm.x(), z0r = right.centre_mm.z();
  const double x0l = left.centre_mm.x(), z0l = left.centre_mm.z();
  const double den = left.a_u_px * ur - right.a_u_px * ul;
  if (!(std::abs(den) > 1e-12)) return std::nullopt;
  const double z = (left.a_u_px * ur * z0r - right.a_u_px * ul * z0l) / den +
                   left.a_u_px * right.a_u_px * (x0l - x0r) / den;
  const double x = ur / right.a_u_px * (z - z0r) + x0r;
  const double yr = (right_px.y() - right.v0_px) / right.a_v_px * (z - z0r) + right.centre_mm.y();
  const double yl = (left_px.y() - left.v0_px) / left.a_v_px * (z - z0l) + left.centre_mm.y();
  return Eigen::Vector3d(x, 0.5 * (yr + yl), z);
}

namespace {
bool Finite(double v) { return std::isfinite(v); }
}  // namespace

Status PsvsCameraConfig::Validate() const {
  ConfigProblems p;
  p.Check(image_width_px > 0, "image_width_px", ValueToString(image_width_px) + " must be > 0");
  p.Check(image_height_px > 0, "image_height_px", ValueToString(image_height_px) + " must be > 0");
  p.Check(Finite(a_u_px) && a_u_px > 0.0, "a_u_px", ValueToString(a_u_px) + " must be a focal length > 0");
  p.Check(Finite(a_v_px) && a_v_px > 0.0, "a_v_px", ValueToString(a_v_px) + " must be a focal length > 0");
  const std::pair<const char*, double> finite_fields[] = {
      {"skew_px", skew_px}, {"u0_px", u0_px}, {"v0_px", v0_px}, {"k1", k1}, {"k2", k2}, {"p1", p1},
      {"p2", p2}, {"k3", k3}, {"u0_right_px", u0_right_px}, {"v0_right_px", v0_right_px},
      {"u0_left_px", u0_left_px}, {"v0_left_px", v0_left_px}};
  for (const auto& [name, v] : finite_fields) p.Check(Finite(v), name, ValueToString(v) + " must be finite");
  p.Check(Finite(baseline_mm) && baseline_mm > 0.0, "baseline_mm", ValueToString(baseline_mm) + " must be > 0");
  p.Check(Finite(mirror_thickness_mm) && mirror_thickness_mm >= 0.0, "mirror_thickness_mm",
          ValueToString(mirror_thickness_mm) + " must be >= 0");
  p.Check(Finite(n_air) && n_air > 0.0, "n_air", ValueToString(n_air) + " must be > 0");
  p.Check(Finite(n_glass) && n_glass >= n_air, "n_glass",
          ValueToString(n_glass) + " must be >= n_air (" + ValueToString(n_air) + ")");
  p.Check(Finite(mirror_angle_deg) && mirror_angle_deg > 0.0 && mirror_angle_deg < 90.0, "mirror_angle_deg",
          ValueToString(mirror_angle_deg) + " is outside (0, 90)");
  if (m_mm) p.Check(Finite(*m_mm) && std::abs(*m_mm) < baseline_mm, "m_mm", ValueToString(*m_mm) + " must be finite and below the baseline");
  if (l_mm) p.Check(Finite(*l_mm) && std::abs(*l_mm) < baseline_mm, "l_mm", ValueToString(*l_mm) + " must be finite and below the baseline");
  return p.ToStatus("PSVS camera config");
}

Expected<PsvsCamera> PsvsCamera::Create(const PsvsCameraConfig& config) {
  HPT_TRY(config.Validate());
  PsvsCamera cam;
  cam.config_ = config;
  if (config.refraction) {
    cam.offsets_ = ComputeRefractionOffsets(config.mirror_thickness_mm, config.n_glass, config.n_air,
                                            config.mirror_angle_deg);
    if (config.m_mm) cam.offsets_.m_mm = *config.m_mm;
    if (config.l_mm) cam.offsets_.l_mm = *config.l_mm;
  }
  const double b = config.baseline_mm;
  // Eq. (3): the optical centres of the two virtual cameras in C.
  cam.right_ = ParallelCamera{config.a_u_px, config.a_v_px, config.skew_px, config.u0_right_px,
                              config.v0_right_px, Eigen::Vector3d(b / 2.0, 0.0, -b / 2.0)};
  cam.left_ = ParallelCamera{config.a_u_px, config.a_v_px, config.skew_px, config.u0_left_px, config.v0_left_px,
                             Eigen::Vector3d(-b / 2.0 - cam.offsets_.m_mm, 0.0, -b / 2.0 + cam.offsets_.l_mm)};
  return cam;
}

Eigen::Vector2d PsvsCamera::ToNormalised(const Eigen::Vector2d& px) const {
  const double yn = (px.y() - config_.v0_px) / config_.a_v_px;
  const double xn = (px.x() - config_.u0_px - config_.skew_px * yn) / config_.a_u_px;
  return {xn, yn};
}

Eigen::Vector2d PsvsCamera::FromNormalised(const Eigen::Vector2d& xn) const {
  return {config_.u0_px + config_.a_u_px * xn.x() + config_.skew_px * xn.y(), config_.v0_px + config_.a_v_px * xn.y()};
}

namespace {
// OpenCV's distortion model in normalised coordinates, with its Jacobian.
Eigen::Vector2d DistortNormalised(const PsvsCameraConfig& c, const Eigen::Vector2d& p, Eigen::Matrix2d* J) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double xd = x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y;
  if (J) {
    const double g = c.k1 + r2 * (2.0 * c.k2 + 3.0 * c.k3 * r2);  // d(radial)/d(r2)
    (*J)(0, 0) = radial + 2.0 * g * x * x + 2.0 * c.p1 * y + 6.0 * c.p2 * x;
    (*J)(0, 1) = 2.0 * g * x * y + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
    (*J)(1, 0) = 2.0 * g * x * y + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
    (*J)(1, 1) = radial + 2.0 * g * y * y + 6.0 * c.p1 * y + 2.0 * c.p2 * x;
  }
  return {xd, yd};
}
}  // namespace

Eigen::Vector2d PsvsCamera::Distort(const Eigen::Vector2d& ideal_px) const {
  return FromNormalised(DistortNormalised(config_, ToNormalised(ideal_px), nullptr));
}

Eigen::Matrix2d PsvsCamera::DistortJacobian(const Eigen::Vector2d& ideal_px) const {
  Eigen::Matrix2d Jn;
  DistortNormalised(config_, ToNormalised(ideal_px), &Jn);
  Eigen::Matrix2d K;
  K << config_.a_u_px, config_.skew_px, 0.0, config_.a_v_px;
  return K * Jn * K.inverse();
}

std::optional<Eigen::Vector2d> PsvsCamera::Undistort(const Eigen::Vector2d& distorted_px) const {
  const Eigen::Vector2d target = ToNormalised(distorted_px);
  Eigen::Vector2d x = target;
  const double tol = 1e-11 / std::max(config_.a_u_px, config_.a_v_px);  // normalised units
  for (int it = 0; it < 40; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = DistortNormalised(config_, x, &J) - target;
    if (r.lpNorm<Eigen::Infinity>() < tol) return FromNormalised(x);
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    x -= J.inverse() * r;
    if (!x.allFinite()) return std::nullopt;
  }
  const Eigen::Vector2d r = DistortNormalised(config_, x, nullptr) - target;
  if (r.lpNorm<Eigen::Infinity>() < 100.0 * tol) return FromNormalised(x);
  return std::nullopt;
}

std::optional<Eigen::Vector2d> PsvsCamera::Rectify(const Eigen::Vector2d& measured_px) const {
  if (!config_.undistortion) return measured_px;
  return Undistort(measured_px);
}

std::optional<StereoPixels> PsvsCamera::ProjectIdeal(const Eigen::Vector3d& p_C_mm) const {
  const auto r = right_.Project(p_C_mm);
  const auto l = left_.Project(p_C_mm);
  if (!r || !l) return std::nullopt;
  return StereoPixels{*r, *l};
}

std::optional<StereoPixels> PsvsCamera::ProjectDistorted(const Eigen::Vector3d& p_C_mm) const {
  auto px = ProjectIdeal(p_C_mm);
  if (!px) return std::nullopt;
  return StereoPixels{Distort(px->right_px), Distort(px->left_px)};
}

std::optional<Eigen::Vector3d> PsvsCamera::Triangulate(const StereoPixels& ideal) const {
  return Triangulate(ideal, nullptr);
}

std::optional<Eigen::Vector3d> PsvsCamera::Triangulate(const StereoPixels& ideal, double centroid_sigma_px,
                                                       Eigen::Matrix3d* cov_mm2) const {
  Eigen::Matrix<double, 3, 4> J;
  const auto p = Triangulate(ideal, &J);
  if (!p) return std::nullopt;
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  const double var = centroid_sigma_px * centroid_sigma_px;
  for (int view = 0; view < 2; ++view) {
    Eigen::Matrix2d Jr = Eigen::Matrix2d::Identity();
    if (config_.undistortion) Jr = DistortJacobian(view == 0 ? ideal.right_px : ideal.left_px).inverse();
    S.block<2, 2>(2 * view, 2 * view) = var * Jr * Jr.transpose();
  }
  *cov_mm2 = J * S * J.transpose();
  return p;
}

std::optional<Eigen::Vector3d> PsvsCamera::Triangulate(const StereoPixels& ideal,
                                                       Eigen::Matrix<double, 3, 4>* jacobian) const {
  const double au = config_.a_u_px, av = config_.a_v_px, c = config_.skew_px;
  const double b = config_.baseline_mm, m = offsets_.m_mm, l = offsets_.l_mm;
  // Skew removed, centred coordinates of each view.
  const double vr = ideal.right_px.y() - right_.v0_px;
  const double vl = ideal.left_px.y() - left_.v0_px;
  const double ur = ideal.right_px.x() - c * vr / av - right_.u0_px;
  const double ul = ideal.left_px.x() - c * vl / av - left_.u0_px;
  const double disparity = ul - ur;
  if (!(disparity > 1e-9)) return std::nullopt;
  // Eq. (4): Z = z + b/2 = (a_u (b + m) + l (uL - u0L)) / disparity.
  const double num = au * (b + m) + l * ul;
  const double Z = num / disparity;
  const double z = Z - b / 2.0;
  const double x = Z * ur / au + b / 2.0;
  const double yr = Z * vr / av;
  const double yl = (Z - l) * vl / av;
  if (jacobian) {
    // Derivatives with respect to the centred, de-skewed coordinates (ur, vr, ul, vl).
    const double dZ_dur = num / (disparity * disparity);
    const double dZ_dul = l / disparity - num / (disparity * disparity);
    Eigen::Matrix<double, 3, 4> Jc;
    Jc(0, 0) = Z / au + ur / au * dZ_dur;
    Jc(0, 1) = 0.0;
    Jc(0, 2) = ur / au * dZ_dul;
    Jc(0, 3) = 0.0;
    Jc(1, 0) = 0.5 * (vr + vl) / av * dZ_dur;
    Jc(1, 1) = 0.5 * Z / av;
    Jc(1, 2) = 0.5 * (vr + vl) / av * dZ_dul;
    Jc(1, 3) = 0.5 * (Z - l) / av;
    Jc(2, 0) = dZ_dur;
    Jc(2, 1) = 0.0;
    Jc(2, 2) = dZ_dul;
    Jc(2, 3) = 0.0;
    // Chain through the de-skew: ur = uR - c (vR - v0R) / a_v - u0R, likewise ul.
    Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
    S(0, 1) = -c / av;
    S(2, 3) = -c / av;
    *jacobian = Jc * S;
  }
  return Eigen::Vector3d(x, 0.5 * (yr + yl), z);
}

// ---------------------------------------------------------------------------------------------
// Calibration file (OpenCV FileStorage YAML).

namespace {

struct KeyWriter {
  cv::FileStorage* fs;
  template <typename T>
  void Visit(const char* name, T* field) {
    using U = std::remove_cv_t<T>;
    if constexpr (std::is_same_v<U, std::optional<double>>) {
      if (field->has_value()) *fs << name << **field;
    } else if constexpr (std::is_same_v<U, bool>) {
      *fs << name << (*field ? 1 : 0);
    } else {
      *fs << name << *field;
    }
  }
};

struct KeyReader {
  const cv::FileStorage* fs;
  std::vector<std::string> problems;
  template <typename T>
  void Visit(const char* name, T* field) {
    using U = std::remove_cv_t<T>;
    const cv::FileNode node = (*fs)[name];
    const bool optional = std::is_same_v<U, std::optional<double>>;
    if (node.empty() || node.isNone()) {
      if (!optional) problems.push_back(std::string("missing key '") + name + "'");
      return;
    }
    if (!node.isInt() && !node.isReal()) {
      std::string problem = "key '";  // appended, not concatenated: GCC 12 -Warray-bounds false positive
      problem.append(name).append("' must be a number");
      problems.push_back(std::move(problem));
      return;
    }
    if constexpr (std::is_same_v<U, int>) {
      if (!node.isInt()) {
        problems.push_back(std::string("key '") + name + "' must be an integer, got " + ValueToString(node.real()));
        return;
      }
      *field = static_cast<int>(node);
    } else if constexpr (std::is_same_v<U, bool>) {
      const double v = node.real();
      if (!node.isInt() || (v != 0.0 && v != 1.0)) {
        problems.push_back(std::string("key '") + name + "' must be 0 or 1, got " + ValueToString(v));
        return;
      }
      *field = v != 0.0;
    } else if constexpr (std::is_same_v<U, std::optional<double>>) {
      *field = node.real();
    } else {
      *field = node.real();
    }
  }
};

constexpr const char* kCalibrationComment =
    "HumanPT PSVS calibration (OpenCV FileStorage). Real camera: a_u_px, a_v_px, skew_px, u0_px, v0_px "
    "(eq. 1), OpenCV distortion k1 k2 p1 p2 k3 about (u0, v0). PSVS: baseline_mm b, view centres "
    "u0_right_px v0_right_px u0_left_px v0_left_px (eq. 3), beam splitter mirror_thickness_mm, n_glass, "
    "n_air, mirror_angle_deg (eqs. 5-6; optional m_mm, l_mm override them), switches undistortion and "
    "refraction (0/1). Lengths mm, pixels with pixel (0,0) centred at (0,0).";

}  // namespace

Expected<PsvsCameraConfig> LoadPsvsCalibration(const std::filesystem::path& path) {
  HPT_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  PsvsCameraConfig config;
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      return MakeError(ErrorCode::kInvalidConfig, path.string() + ": not an OpenCV FileStorage YAML file");
    }
    KeyReader reader{&fs, {}};
    config.Serialize(&reader);
    if (!reader.problems.empty()) {
      std::string msg = path.string() + ":";
      for (const auto& p : reader.problems) msg += "\n  " + p;
      return MakeError(ErrorCode::kInvalidConfig, msg);
    }
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInvalidConfig, path.string() + ": cannot parse as OpenCV FileStorage YAML: " + e.msg);
  }
  if (Status s = config.Validate(); !s) {
    return MakeError(ErrorCode::kInvalidConfig, path.string() + ": " + s.error().message);
  }
  return config;
}

Status SavePsvsCalibration(const std::filesystem::path& path, const PsvsCameraConfig& config) {
  HPT_TRY(config.Validate());
  std::string text;
  try {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs.writeComment(kCalibrationComment);
    KeyWriter writer{&fs};
    const_cast<PsvsCameraConfig&>(config).Serialize(&writer);
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, path.string() + ": OpenCV FileStorage failed: " + e.msg);
  }
  return WriteFileAtomically(path, text);
}

}  // namespace hpt::models
