#include "hpt/calib/pivot.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Dense>

namespace hpt::calib {
namespace {

// Station rotation as a right perturbation of the measurement: R_i = R_meas Exp(d_i).
template <typename T>
void StationRotate(const Eigen::Matrix3d& R_meas, const T* d, const T* v, T* out) {
  T tmp[3];
  ceres::AngleAxisRotatePoint(d, v, tmp);
  for (int r = 0; r < 3; ++r) out[r] = R_meas(r, 0) * tmp[0] + R_meas(r, 1) * tmp[1] + R_meas(r, 2) * tmp[2];
}

// Source residual r_ij = R_i (a_j - p_G) + p_W - m_ij (mm).
struct SourceTerm {
  Eigen::Matrix3d R_meas;
  Eigen::Vector3d a_G, m_W;
  template <typename T>
  bool operator()(const T* d, const T* p_G, const T* p_W, T* r) const {
    const T v[3] = {T(a_G.x()) - p_G[0], T(a_G.y()) - p_G[1], T(a_G.z()) - p_G[2]};
    T Rv[3];
    StationRotate(R_meas, d, v, Rv);
    for (int k = 0; k < 3; ++k) r[k] = Rv[k] + p_W[k] - T(m_W(k));
    return true;
  }
};

// Pose-only residual: d_i / s_rot (R_meas^T R_i = Exp(d_i)) and (p_W - R_i p_G - t_meas) / s_t.
struct PoseTerm {
  Eigen::Matrix3d R_meas;
  Eigen::Vector3d t_meas;
  double s_rot, s_t;
  template <typename T>
  bool operator()(const T* d, const T* p_G, const T* p_W, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = d[k] / T(s_rot);
    T Rp[3];
    StationRotate(R_meas, d, p_G, Rp);
    for (int k = 0; k < 3; ++k) r[3 + k] = (p_W[k] - Rp[k] - T(t_meas(k))) / T(s_t);
    return true;
  }
};

// Algebraic least squares: [R_i  -I] [p_G; p_W] = -t_i over the selected stations.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Algebraic(const std::vector<PivotStation>& st,
                                                      const std::vector<bool>& use) {
  Eigen::Matrix<double, 6, 6> AtA = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> Atb = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t i = 0; i < st.size(); ++i) {
    if (!use[i]) continue;
    Eigen::Matrix<double, 3, 6> A;
    A << st[i].X_W_G.linear(), -Eigen::Matrix3d::Identity();
    AtA += A.transpose() * A;
    Atb += A.transpose() * (-st[i].X_W_G.translation());
  }
  const Eigen::Matrix<double, 6, 1> x = AtA.ldlt().solve(Atb);
  return {x.head<3>(), x.tail<3>()};
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Median of the norm of a 3-D isotropic Gaussian (chi with 3 dof) in units of the per-axis sigma.
constexpr double kChi3Median = 1.5382;

}  // namespace

Expected<Pose> FitRigid(const std::vector<Eigen::Vector3d>& a_G, const std::vector<Eigen::Vector3d>& m_W) {
  if (a_G.size() != m_W.size() || a_G.size() < 3) {
    return MakeError(ErrorCode::kInvalidArgument, "FitRigid: needs >= 3 matched points, got " +
                                                      std::to_string(a_G.size()) + " and " + std::to_string(m_W.size()));
  }
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cm = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < a_G.size(); ++i) {
    ca += a_G[i];
    cm += m_W[i];
  }
  ca /= static_cast<double>(a_G.size());
  cm /= static_cast<double>(a_G.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < a_G.size(); ++i) S += (m_W[i] - cm) * (a_G[i] - ca).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(1) < 1e-9 * std::max(1.0, svd.singularValues()(0))) {
    return MakeError(ErrorCode::kInvalidArgument, "FitRigid: the points are collinear");
  }
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  return MakePose(R, cm - R * ca);
}

Expected<PaperAveragingResult> PaperAveraging(const std::vector<Eigen::Vector3d>& p_W_samples,
                                              const std::vector<Pose>& X_W_G) {
  if (p_W_samples.empty() || X_W_G.empty()) {
    return MakeError(ErrorCode::kInvalidArgument, "PaperAveraging: " + std::to_string(p_W_samples.size()) +
                                                      " pattern samples and " + std::to_string(X_W_G.size()) +
                                                      " TOB poses; both must be non-empty");
  }
  PaperAveragingResult r;
  r.p_W_mm = Eigen::Vector3d::Zero();
  for (const auto& p : p_W_samples) r.p_W_mm += p;  // eq. (11)
  r.p_W_mm /= static_cast<double>(p_W_samples.size());
  std::vector<Eigen::Vector3d> tips;
  r.p_G_mm = Eigen::Vector3d::Zero();
  for (const auto& X : X_W_G) {
    tips.push_back(X.inverse() * r.p_W_mm);  // eq. (12)
    r.p_G_mm += tips.back();
  }
  const double n = static_cast<double>(tips.size());
  r.p_G_mm /= n;  // eq. (13)
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const auto& t : tips) var += (t - r.p_G_mm).cwiseAbs2();
  r.p_G_scatter_mm = (var / std::max(1.0, n - 1.0)).cwiseSqrt();
  r.p_G_std_mm = r.p_G_scatter_mm / std::sqrt(n);
  return r;
}

Expected<PivotResult> CalibratePivot(const std::vector<PivotStation>& stations, const PivotOptions& options) {
  const size_t n = stations.size();
  if (n < 4) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "pivot: " + std::to_string(n) + " stations given, at least 4 needed");
  }
  const bool with_sources = !stations[0].sources_W.empty();
  for (size_t i = 0; i < n; ++i) {
    if (stations[i].sources_W.size() != (with_sources ? options.sources_G.size() : 0u) ||
        (with_sources && options.sources_G.size() < 3)) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "pivot: stations[" + std::to_string(i) + "] has " + std::to_string(stations[i].sources_W.size()) +
                           " source centres but sources_G has " + std::to_string(options.sources_G.size()) +
                           " (need the same count, >= 3, on every station, or none)");
    }
  }
  PivotResult result;
  // Gate 1: orientation spread about the chordal mean rotation.
  Eigen::Matrix3d Rsum = Eigen::Matrix3d::Zero();
  for (const auto& s : stations) Rsum += s.X_W_G.linear();
  const Eigen::Matrix3d Rmean = NearestRotation(Rsum);
  for (const auto& s : stations)
    result.orientation_spread_deg = std::max(result.orientation_spread_deg,
                                             RadToDeg(RotationAngleBetween(Rmean, s.X_W_G.linear())));
  if (result.orientation_spread_deg < options.min_orientation_spread_deg) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "pivot: orientation spread " + std::to_string(result.orientation_spread_deg) +
                         " deg < min_orientation_spread_deg " + std::to_string(options.min_orientation_spread_deg) +
                         " (tilt the TOB further about the tip)");
  }

  std::vector<bool> inlier(n, true);
  auto residuals = [&](const Eigen::Vector3d& p_G, const Eigen::Vector3d& p_W) {
    std::vector<double> d(n);
    for (size_t i = 0; i < n; ++i) d[i] = (stations[i].X_W_G * p_G - p_W).norm();
    return d;
  };
  // The outlier statistic of each station. With source centres: the pivot residual
  // r_i = X_W_G[i] p_G - p_W whitened by the covariance the rigid fit of the sources gives the
  // tip, C_i = I / J + R_i [p_G - a]x M^-1 [p_G - a]x^T R_i^T (a the sources' centroid,
  // M = sum_j [a_j - a]x^T [a_j - a]x; unit marker noise), so that every good station has the same
  // spread (chi with 3 dof times the marker sigma) whatever its orientation; without: |r_i|.
  Eigen::Vector3d a_mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d M_inv = Eigen::Matrix3d::Identity();
  if (with_sources) {
    for (const auto& a : options.sources_G) a_mean += a;
    a_mean /= static_cast<double>(options.sources_G.size());
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (const auto& a : options.sources_G) M += Skew(a - a_mean).transpose() * Skew(a - a_mean);
    M_inv = M.inverse();
  }
  auto statistic = [&](const Eigen::Vector3d& p_G, const Eigen::Vector3d& p_W) {
    std::vector<double> d(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d r = stations[i].X_W_G * p_G - p_W;
      if (!with_sources) {
        d[i] = r.norm();
        continue;
      }
      const Eigen::Matrix3d R = stations[i].X_W_G.linear();
      const Eigen::Matrix3d K = R * Skew(p_G - a_mean);
      const Eigen::Matrix3d C = Eigen::Matrix3d::Identity() / static_cast<double>(options.sources_G.size()) +
                                K * M_inv * K.transpose();
      d[i] = std::sqrt(std::max(0.0, r.dot(C.ldlt().solve(r))));
    }
    return d;
  };
  // Re-flags stations from the statistic at (p_G, p_W); returns true if the inlier set changed.
  // A station is an outlier when its statistic exceeds outlier_threshold robust sigmas and its
  // pivot residual exceeds min_outlier_residual_mm.
  auto reflag = [&](const Eigen::Vector3d& p_G, const Eigen::Vector3d& p_W) {
    if (!options.reject_outliers) return false;
    const std::vector<double> d = statistic(p_G, p_W), res = residuals(p_G, p_W);
    std::vector<double> din;
    for (size_t i = 0; i < n; ++i)
      if (inlier[i]) din.push_back(d[i]);
    const double thr = options.outlier_threshold * Median(din) / kChi3Median;
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      const bool in = d[i] <= thr || res[i] <= options.min_outlier_residual_mm;
      changed |= in != inlier[i];
      inlier[i] = in;
    }
    return changed;
  };

  auto [p_G, p_W] = Algebraic(stations, inlier);
  for (int it = 0; it < 10 && reflag(p_G, p_W); ++it) std::tie(p_G, p_W) = Algebraic(stations, inlier);
  auto count_in = [&] { return static_cast<size_t>(std::count(inlier.begin(), inlier.end(), true)); };
  if (count_in() < 4) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "pivot: only " + std::to_string(count_in()) + " of " + std::to_string(n) + " stations are inliers");
  }
  result.p_G_algebraic_mm = p_G;

  double pG[3] = {p_G.x(), p_G.y(), p_G.z()}, pW[3] = {p_W.x(), p_W.y(), p_W.z()};
  std::vector<std::array<double, 3>> delta(n, {0.0, 0.0, 0.0});
  int num_residuals = 0, num_params = 0;
  double ssr = 0.0;
  auto solve = [&](ceres::Problem* problem) {
    num_residuals = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!inlier[i]) continue;
      const Eigen::Matrix3d Rm = stations[i].X_W_G.linear();
      if (with_sources) {
        for (size_t j = 0; j < options.sources_G.size(); ++j) {
          problem->AddResidualBlock(new ceres::AutoDiffCostFunction<SourceTerm, 3, 3, 3, 3>(
                                        new SourceTerm{Rm, options.sources_G[j], stations[i].sources_W[j]}),
                                    nullptr, delta[i].data(), pG, pW);
          num_residuals += 3;
        }
      } else {
        problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<PoseTerm, 6, 3, 3, 3>(new PoseTerm{
                Rm, stations[i].X_W_G.translation(), options.pose_rotation_sigma_rad, options.pose_translation_sigma_mm}),
            nullptr, delta[i].data(), pG, pW);
        num_residuals += 6;
      }
    }
    num_params = 6 + 3 * static_cast<int>(count_in());
    ceres::Solver::Options sopt;
    sopt.linear_solver_type = ceres::DENSE_SCHUR;
    sopt.function_tolerance = 1e-14;
    sopt.gradient_tolerance = 1e-14;
    sopt.parameter_tolerance = 1e-12;
    sopt.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(sopt, problem, &summary);
    result.solver_summary = summary.BriefReport();
    ssr = 2.0 * summary.final_cost;
    return summary.IsSolutionUsable();
  };
  std::unique_ptr<ceres::Problem> problem;
  if (options.refine) {
    for (int round = 0; round < 3; ++round) {
      problem = std::make_unique<ceres::Problem>();
      if (!solve(problem.get())) {
        return MakeError(ErrorCode::kNotConverged, "pivot refinement failed: " + result.solver_summary);
      }
      if (!reflag(Eigen::Vector3d(pG), Eigen::Vector3d(pW)) || count_in() < 4) break;
    }
    if (count_in() < 4) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "pivot: only " + std::to_string(count_in()) + " of " + std::to_string(n) + " stations are inliers");
    }
  }
  result.p_G_mm = Eigen::Vector3d(pG[0], pG[1], pG[2]);
  result.p_W_mm = Eigen::Vector3d(pW[0], pW[1], pW[2]);
  result.inlier = inlier;
  result.num_outliers = static_cast<int>(n - count_in());
  result.station_residual_mm = residuals(result.p_G_mm, result.p_W_mm);
  double piv = 0.0, src = 0.0;
  int nsrc = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!inlier[i]) continue;
    piv += std::pow(result.station_residual_mm[i], 2);
    if (with_sources) {
      const Pose X = stations[i].X_W_G;
      const Eigen::Matrix3d R = X.linear() * RotationExp(Eigen::Vector3d(delta[i][0], delta[i][1], delta[i][2]));
      for (size_t j = 0; j < options.sources_G.size(); ++j) {
        src += (R * (options.sources_G[j] - result.p_G_mm) + result.p_W_mm - stations[i].sources_W[j]).squaredNorm();
        ++nsrc;
      }
    }
  }
  result.pivot_rms_mm = std::sqrt(piv / static_cast<double>(count_in()));
  result.source_rms_mm = nsrc > 0 ? std::sqrt(src / nsrc) : 0.0;
  if (result.pivot_rms_mm > options.max_tip_scatter_mm) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "pivot: tip scatter " + std::to_string(result.pivot_rms_mm) + " mm > max_tip_scatter_mm " +
                         std::to_string(options.max_tip_scatter_mm) + " (the tip slipped or the poses are wrong)");
  }
  if (options.refine && num_residuals > num_params) {
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::SPARSE_QR;
    ceres::Covariance cov(copt);
    std::vector<std::pair<const double*, const double*>> blocks = {{pG, pG}, {pW, pW}};
    if (cov.Compute(blocks, problem.get())) {
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> C, CW;
      cov.GetCovarianceBlock(pG, pG, C.data());
      cov.GetCovarianceBlock(pW, pW, CW.data());
      const double s2 = ssr / (num_residuals - num_params);
      result.p_G_covariance = C * s2;
      result.p_G_std_mm = result.p_G_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
      result.p_W_std_mm = (CW * s2).diagonal().cwiseMax(0.0).cwiseSqrt();
      result.covariance_valid = true;
    }
  }
  return result;
}

}  // namespace hpt::calib
