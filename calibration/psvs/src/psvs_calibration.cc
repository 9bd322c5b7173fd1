#include "hpt/calib/psvs_calibration.h"

#include <cmath>
#include <cstdio>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

namespace hpt::calib {
namespace {

// Parameter blocks: real [a_u, a_v, u0, v0, skew]; dist [k1, k2, p1, p2, k3];
// views [u0R, v0R, u0L, v0L]; geom [b, m, l]; pose [angle-axis, t].
struct PsvsCornerCost {
  Eigen::Vector3d p_B;
  Eigen::Vector2d meas;
  bool left;
  template <typename T>
  bool operator()(const T* real, const T* dist, const T* views, const T* geom, const T* pose, T* r) const {
    const T pb[3] = {T(p_B.x()), T(p_B.y()), T(p_B.z())};
    T p[3];
    ceres::AngleAxisRotatePoint(pose, pb, p);
    for (int k = 0; k < 3; ++k) p[k] += pose[3 + k];
    const T& b = geom[0];
    const T& m = geom[1];
    const T& l = geom[2];
    // Eq. (3): view centres in C.
    const T x0 = left ? -b / T(2) - m : b / T(2);
    const T z0 = left ? -b / T(2) + l : -b / T(2);
    const T xn = (p[0] - x0) / (p[2] - z0);
    const T yn = p[1] / (p[2] - z0);
    const T u0v = left ? views[2] : views[0];
    const T v0v = left ? views[3] : views[1];
    const T u = u0v + real[0] * xn + real[4] * yn;
    const T v = v0v + real[1] * yn;
    // The real camera's distortion about (u0, v0) (psvs_camera.h).
    const T yr = (v - real[3]) / real[1];
    const T xr = (u - real[2] - real[4] * yr) / real[0];
    T xd, yd;
    DistortNormalized(dist, xr, yr, &xd, &yd);
    r[0] = real[2] + real[0] * xd + real[4] * yd - T(meas.x());
    r[1] = real[3] + real[1] * yd - T(meas.y());
    return true;
  }
};

std::array<double, 6> ToBlock(const Pose& X) {
  const Eigen::Vector3d w = RotationLog(X.linear()), t = X.translation();
  return {w(0), w(1), w(2), t(0), t(1), t(2)};
}

Pose FromBlock(const std::array<double, 6>& b) {
  return MakePose(RotationExp(Eigen::Vector3d(b[0], b[1], b[2])), Eigen::Vector3d(b[3], b[4], b[5]));
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

}  // namespace

Expected<PsvsCalibrationResult> CalibratePsvs(const std::vector<PsvsBoardView>& views,
                                              const PsvsCalibrationOptions& options) {
  HPT_TRY(options.nominal.Validate());
  if (views.size() < 3) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "PSVS calibration: " + std::to_string(views.size()) + " views given, at least 3 needed");
  }
  for (size_t v = 0; v < views.size(); ++v) {
    if (views[v].right_px.size() != views[v].board_points.size() || views[v].left_px.size() != views[v].board_points.size()) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "PSVS calibration: views[" + std::to_string(v) + "] has " +
                           std::to_string(views[v].board_points.size()) + " board points, " +
                           std::to_string(views[v].right_px.size()) + " right and " +
                           std::to_string(views[v].left_px.size()) + " left pixels");
    }
  }
  const int W = options.nominal.image_width_px, H = options.nominal.image_height_px;
  HPT_ASSIGN_OR_RETURN(const models::PsvsCamera nominal, models::PsvsCamera::Create(options.nominal));
  const double m_fixed = nominal.m_mm(), l_eq6 = nominal.l_mm();

  // Each view on its own.
  std::vector<BoardView> rv, lv;
  for (const auto& v : views) {
    rv.push_back({v.board_points, v.right_px});
    lv.push_back({v.board_points, v.left_px});
  }
  ZhangOptions zo;
  zo.compute_covariance = false;
  zo.fix_distortion[kK3] = !options.estimate_k3;
  zo.initial_distortion[kK3] = options.nominal.k3;
  HPT_ASSIGN_OR_RETURN(const ZhangResult zr, CalibrateZhang(rv, W, H, zo));
  HPT_ASSIGN_OR_RETURN(const ZhangResult zl, CalibrateZhang(lv, W, H, zo));
  Eigen::Vector3d delta = Eigen::Vector3d::Zero();  // O_L - O_R
  for (size_t v = 0; v < views.size(); ++v) delta += zr.X_C_B[v].translation() - zl.X_C_B[v].translation();
  delta /= static_cast<double>(views.size());
  PsvsCalibrationResult result;
  result.separate_b_mm = -delta.x() - m_fixed;
  result.separate_l_mm = delta.z();
  result.separate_u0R_px = zr.camera.cx_px;
  result.separate_v0R_px = zr.camera.cy_px;
  result.separate_u0L_px = zl.camera.cx_px;
  result.separate_v0L_px = zl.camera.cy_px;

  // Joint start.
  double real[5] = {0.5 * (zr.camera.fx_px + zl.camera.fx_px), 0.5 * (zr.camera.fy_px + zl.camera.fy_px),
                    0.5 * (zr.camera.cx_px + zl.camera.cx_px), 0.5 * (zr.camera.cy_px + zl.camera.cy_px), 0.0};
  double dist[5];
  for (int i = 0; i < 5; ++i) dist[i] = zr.camera.distortion[static_cast<size_t>(i)];
  double vc[4] = {zr.camera.cx_px, zr.camera.cy_px, zl.camera.cx_px, zl.camera.cy_px};
  double geom[3] = {result.separate_b_mm, m_fixed, options.estimate_l ? result.separate_l_mm : l_eq6};
  std::vector<std::array<double, 6>> poses;
  for (size_t v = 0; v < views.size(); ++v) {
    Pose X = zr.X_C_B[v];
    X.translation() += Eigen::Vector3d(geom[0] / 2.0, 0.0, -geom[0] / 2.0);  // p_C = p_R + O_R
    poses.push_back(ToBlock(X));
  }
  ceres::Problem problem;
  int M = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < views[v].board_points.size(); ++i) {
      for (bool left : {false, true}) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<PsvsCornerCost, 2, 5, 5, 4, 3, 6>(
                new PsvsCornerCost{views[v].board_points[i], left ? views[v].left_px[i] : views[v].right_px[i], left}),
            nullptr, real, dist, vc, geom, poses[v].data());
        M += 2;
      }
    }
  }
  if (!options.estimate_skew) problem.SetManifold(real, new ceres::SubsetManifold(5, {4}));
  if (!options.estimate_k3) {
    dist[4] = options.nominal.k3;
    problem.SetManifold(dist, new ceres::SubsetManifold(5, {4}));
  }
  std::vector<int> fixed_geom = {1};
  if (!options.estimate_l) fixed_geom.push_back(2);
  problem.SetManifold(geom, new ceres::SubsetManifold(3, fixed_geom));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-15;
  so.gradient_tolerance = 1e-15;
  so.parameter_tolerance = 1e-14;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return MakeError(ErrorCode::kNotConverged, "PSVS calibration: " + summary.BriefReport());
  result.solver_summary = summary.BriefReport();
  const int P = (options.estimate_skew ? 5 : 4) + (options.estimate_k3 ? 5 : 4) + 4 + (options.estimate_l ? 2 : 1) + 6 * static_cast<int>(views.size());
  result.num_residuals = M;
  result.num_parameters = P;
  const double ssr = 2.0 * summary.final_cost;
  result.rms_px = std::sqrt(ssr / (M / 2));
  result.sigma_px = std::sqrt(ssr / (M - P));

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  // Pixel-scale and unitless parameters side by side: the Jacobian's condition number is large
  // but its rank is full (the gauge is removed by holding m).
  co.min_reciprocal_condition_number = 1e-20;
  ceres::Covariance cov(co);
  if (cov.Compute({{real, real}, {vc, vc}, {geom, geom}}, &problem)) {
    const double s2 = ssr / (M - P);
    Eigen::Matrix<double, 5, 5, Eigen::RowMajor> Cr;
    Eigen::Matrix<double, 4, 4, Eigen::RowMajor> Cv;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Cg;
    cov.GetCovarianceBlock(real, real, Cr.data());
    cov.GetCovarianceBlock(vc, vc, Cv.data());
    cov.GetCovarianceBlock(geom, geom, Cg.data());
    result.a_u_std_px = std::sqrt(std::max(0.0, Cr(0, 0) * s2));
    result.a_v_std_px = std::sqrt(std::max(0.0, Cr(1, 1) * s2));
    result.u0R_std_px = std::sqrt(std::max(0.0, Cv(0, 0) * s2));
    result.v0R_std_px = std::sqrt(std::max(0.0, Cv(1, 1) * s2));
    result.u0L_std_px = std::sqrt(std::max(0.0, Cv(2, 2) * s2));
    result.v0L_std_px = std::sqrt(std::max(0.0, Cv(3, 3) * s2));
    result.b_std_mm = std::sqrt(std::max(0.0, Cg(0, 0) * s2));
    result.l_std_mm = std::sqrt(std::max(0.0, Cg(2, 2) * s2));
    result.covariance_valid = true;
  }
  models::PsvsCameraConfig& c = result.config;
  c = options.nominal;
  c.a_u_px = real[0];
  c.a_v_px = real[1];
  c.u0_px = real[2];
  c.v0_px = real[3];
  c.skew_px = real[4];
  c.k1 = dist[0];
  c.k2 = dist[1];
  c.p1 = dist[2];
  c.p2 = dist[3];
  c.k3 = dist[4];
  c.u0_right_px = vc[0];
  c.v0_right_px = vc[1];
  c.u0_left_px = vc[2];
  c.v0_left_px = vc[3];
  c.baseline_mm = geom[0];
  c.m_mm = geom[1];
  c.l_mm = geom[2];
  for (const auto& p : poses) result.X_C_B.push_back(FromBlock(p));

  // Mirrors alignment check.
  std::vector<double> ru, rvv, lu, lvv;
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < views[v].board_points.size(); ++i) {
      for (bool left : {false, true}) {
        double r[2];
        PsvsCornerCost{views[v].board_points[i], left ? views[v].left_px[i] : views[v].right_px[i], left}(
            real, dist, vc, geom, poses[v].data(), r);
        (left ? lu : ru).push_back(r[0]);
        (left ? lvv : rvv).push_back(r[1]);
      }
    }
  }
  MirrorAlignmentReport& a = result.alignment;
  a.v_centre_offset_px = vc[3] - vc[1];
  a.u_centre_offset_px = vc[2] - vc[0];
  a.right_rms_u_px = Rms(ru);
  a.right_rms_v_px = Rms(rvv);
  a.left_rms_u_px = Rms(lu);
  a.left_rms_v_px = Rms(lvv);
  a.l_minus_eq6_mm = geom[2] - l_eq6;
  a.l_sigma_mm = result.l_std_mm;
  a.aligned = a.right_rms_v_px < 1.5 * a.right_rms_u_px && a.left_rms_v_px < 1.5 * a.left_rms_u_px &&
              (!options.estimate_l || std::abs(a.l_minus_eq6_mm) <= 3.0 * std::max(a.l_sigma_mm, 1e-9));
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "mirrors alignment check: %s\n"
                "  view centres: u0L - u0R %.3f px, v0L - v0R %.3f px\n"
                "  residual RMS right u %.3f v %.3f px, left u %.3f v %.3f px\n"
                "  b %.3f +- %.3f mm (m held at %.4f mm), l %.4f +- %.4f mm (eq. 6: %.4f mm)\n",
                a.aligned ? "ALIGNED" : "CHECK MIRRORS", a.u_centre_offset_px, a.v_centre_offset_px, a.right_rms_u_px,
                a.right_rms_v_px, a.left_rms_u_px, a.left_rms_v_px, geom[0], result.b_std_mm, geom[1], geom[2],
                result.l_std_mm, l_eq6);
  a.text = buf;
  return result;
}

}  // namespace hpt::calib
