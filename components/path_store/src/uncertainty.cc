#include "hpt/path_store/uncertainty.h"

#include <algorithm>
#include <cmath>

#include "hpt/core/config.h"
#include "hpt/core/pose.h"

namespace hpt::path_store {

Status UncertaintyConfig::Validate() const {
  ConfigProblems p;
  p.Check(static_correlation >= 0.0 && static_correlation <= 1.0, "static_correlation",
          ValueToString(static_correlation) + " is outside [0, 1]");
  p.Check(correlation_length_mm > 0.0, "correlation_length_mm", ValueToString(correlation_length_mm) + " must be > 0");
  p.Check(tip_sigma_mm >= 0.0, "tip_sigma_mm", ValueToString(tip_sigma_mm) + " must be >= 0");
  p.Check(flange_sigma_mm >= 0.0, "flange_sigma_mm", ValueToString(flange_sigma_mm) + " must be >= 0");
  p.Check(flange_sigma_deg >= 0.0, "flange_sigma_deg", ValueToString(flange_sigma_deg) + " must be >= 0");
  p.Check(flange_resolution_mm >= 0.0, "flange_resolution_mm", ValueToString(flange_resolution_mm) + " must be >= 0");
  p.Check(flange_resolution_deg >= 0.0, "flange_resolution_deg", ValueToString(flange_resolution_deg) + " must be >= 0");
  p.Check(alignment_sigma_ms >= 0.0, "alignment_sigma_ms", ValueToString(alignment_sigma_ms) + " must be >= 0");
  return p.ToStatus("uncertainty");
}

Matrix6d MoveCovarianceTo(const Matrix6d& cov_at_origin, const Eigen::Vector3d& origin_W_mm, const Eigen::Vector3d& p_W_mm) {
  // dp = dp_o + d x (p - o) = dp_o - [p - o]x d; the rotation error is the same.
  Matrix6d J = Matrix6d::Identity();
  J.topRightCorner<3, 3>() = -Skew(p_W_mm - origin_W_mm);
  return J * cov_at_origin * J.transpose();
}

Matrix6d WindowMeanCovariance(std::span<const Matrix6d> covs, std::span<const Eigen::Vector3d> p_C_mm,
                              const UncertaintyConfig& config) {
  const std::size_t n = covs.size();
  Matrix6d sum = Matrix6d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    sum += covs[i];
    for (std::size_t j = i + 1; j < n; ++j) {
      const double rho = config.static_correlation * std::exp(-(p_C_mm[i] - p_C_mm[j]).norm() / config.correlation_length_mm);
      sum += rho * (covs[i] + covs[j]);  // the pairs (i, j) and (j, i), each rho (C_i + C_j) / 2
    }
  }
  return n == 0 ? sum : Matrix6d(sum / static_cast<double>(n * n));
}

Matrix6d SharedCovariance(const Eigen::Vector3d& p_W_mm, const Eigen::Vector3d& p_W_F_mm, bool of_tip,
                          const Eigen::Vector3d& v_mm_s, const Eigen::Vector3d& w_rad_s, const UncertaintyConfig& config) {
  Matrix6d c = Matrix6d::Zero();
  // The tip calibration: isotropic in G, so in W too.
  if (of_tip) c.topLeftCorner<3, 3>() += config.tip_sigma_mm * config.tip_sigma_mm * Eigen::Matrix3d::Identity();
  // The arm's repeatability moves the camera, and the TOB measured from it, with the flange; so
  // does the rounding of the flange pose the robot state reports (uniform within its
  // resolution q: variance q^2 / 12 per axis).
  Matrix6d flange = Matrix6d::Zero();
  const double q_mm = config.flange_resolution_mm, q_rad = DegToRad(config.flange_resolution_deg);
  const double s_rad = DegToRad(config.flange_sigma_deg);
  flange.topLeftCorner<3, 3>() =
      (config.flange_sigma_mm * config.flange_sigma_mm + q_mm * q_mm / 12.0) * Eigen::Matrix3d::Identity();
  flange.bottomRightCorner<3, 3>() = (s_rad * s_rad + q_rad * q_rad / 12.0) * Eigen::Matrix3d::Identity();
  c += MoveCovarianceTo(flange, p_W_F_mm, p_W_mm);
  // A capture stamp off by dt pairs the image with the flange pose of another instant: the
  // recorded pose moves by its velocity times dt.
  Eigen::Matrix<double, 6, 1> rate;
  rate << v_mm_s, w_rad_s;
  const double st = config.alignment_sigma_ms * 1e-3;
  c += st * st * rate * rate.transpose();
  return c;
}

Eigen::Matrix<double, 6, 1> SigmasMmDeg(const Matrix6d& cov) {
  Eigen::Matrix<double, 6, 1> s;
  for (int i = 0; i < 6; ++i) s[i] = std::sqrt(std::max(0.0, cov(i, i))) * (i < 3 ? 1.0 : RadToDeg(1.0));
  return s;
}

}  // namespace hpt::path_store
