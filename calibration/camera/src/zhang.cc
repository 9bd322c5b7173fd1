#include "hpt/calib/zhang.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/SVD>

namespace hpt::calib {
namespace {

// Similarity T (3x3) moving the points' centroid to the origin and their mean distance to sqrt(2)
// (Hartley's normalisation for the DLT).
Eigen::Matrix3d NormalizingTransform(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  double dist = 0.0;
  for (const auto& p : pts) dist += (p - mean).norm();
  dist /= static_cast<double>(pts.size());
  const double s = dist > 0.0 ? std::sqrt(2.0) / dist : 1.0;
  Eigen::Matrix3d T;
  T << s, 0.0, -s * mean.x(), 0.0, s, -s * mean.y(), 0.0, 0.0, 1.0;
  return T;
}

// Zhang 2000, eq. (8): v_ij built from columns i and j of H.
Eigen::Matrix<double, 6, 1> Vij(const Eigen::Matrix3d& H, int i, int j) {
  const Eigen::Vector3d hi = H.col(i), hj = H.col(j);
  Eigen::Matrix<double, 6, 1> v;
  v << hi(0) * hj(0), hi(0) * hj(1) + hi(1) * hj(0), hi(1) * hj(1), hi(2) * hj(0) + hi(0) * hj(2),
      hi(2) * hj(1) + hi(1) * hj(2), hi(2) * hj(2);
  return v;
}

// Reprojection residual of one board point: projected - observed (px).
struct ReprojectionCost {
  ReprojectionCost(const Eigen::Vector3d& p_B, const Eigen::Vector2d& uv) : p_B_(p_B), uv_(uv) {}
  template <typename T>
  bool operator()(const T* k, const T* dist, const T* pose, T* r) const {
    const T p[3] = {T(p_B_.x()), T(p_B_.y()), T(p_B_.z())};
    T p_C[3];
    ceres::AngleAxisRotatePoint(pose, p, p_C);
    p_C[0] += pose[3];
    p_C[1] += pose[4];
    p_C[2] += pose[5];
    T uv[2];
    ProjectPoint(k, dist, p_C, uv);
    r[0] = uv[0] - T(uv_.x());
    r[1] = uv[1] - T(uv_.y());
    return true;
  }
  Eigen::Vector3d p_B_;
  Eigen::Vector2d uv_;
};

std::array<double, 6> PoseToBlock(const Pose& X) {
  std::array<double, 6> b{};
  const Eigen::Vector3d w = RotationLog(X.linear());
  const Eigen::Vector3d t = X.translation();
  for (int i = 0; i < 3; ++i) {
    b[static_cast<size_t>(i)] = w(i);
    b[static_cast<size_t>(i + 3)] = t(i);
  }
  return b;
}

Pose BlockToPose(const std::array<double, 6>& b) {
  return MakePose(RotationExp(Eigen::Vector3d(b[0], b[1], b[2])), Eigen::Vector3d(b[3], b[4], b[5]));
}

Status ValidateViews(const std::vector<BoardView>& views, size_t min_views) {
  if (views.size() < min_views) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "views: " + std::to_string(views.size()) + " given, at least " +
                         std::to_string(min_views) + " needed");
  }
  for (size_t v = 0; v < views.size(); ++v) {
    if (views[v].board_points.size() != views[v].image_points.size()) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "views[" + std::to_string(v) + "]: " + std::to_string(views[v].board_points.size()) +
                           " board points but " + std::to_string(views[v].image_points.size()) +
                           " image points");
    }
    if (views[v].board_points.size() < 4) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "views[" + std::to_string(v) + "]: " + std::to_string(views[v].board_points.size()) +
                           " points, at least 4 needed");
    }
    for (const auto& p : views[v].board_points) {
      if (std::abs(p.z()) > 1e-9) {
        return MakeError(ErrorCode::kInvalidArgument,
                         "views[" + std::to_string(v) + "]: board point z = " + std::to_string(p.z()) +
                             " but the board must lie on z = 0");
      }
    }
  }
  return Ok();
}

double Median(std::vector<double> x) {
  const auto mid = x.begin() + static_cast<long>(x.size() / 2);
  std::nth_element(x.begin(), mid, x.end());
  return *mid;
}

// Below this a residual scale is numerical noise of an exact fit, not a pixel error (px^2).
constexpr double kScaleFloorPx2 = 1e-12;

}  // namespace

int FlagOutliers(const std::vector<std::vector<double>>& q_px2, double probability,
                 std::vector<std::vector<bool>>* outlier, std::vector<double>* view_sigma_px) {
  // Under the noise model (each view v isotropic Gaussian, per-coordinate sigma_v), |r|^2 /
  // sigma_v^2 is chi-square with 2 degrees of freedom: P(|r|^2 > t^2 sigma_v^2) = exp(-t^2 / 2),
  // so t^2 = -2 ln(probability) (chi2_2 quantile).
  const double t2 = -2.0 * std::log(probability);
  // Median of chi2_2 is 2 ln 2; mean of chi2_2 truncated at t^2 (for the re-estimate from the
  // points kept): 2 (1 - (1 + t^2/2) e^(-t^2/2)) / (1 - e^(-t^2/2)).
  const double median_chi2 = 2.0 * std::log(2.0);
  const double e = std::exp(-0.5 * t2);
  const double truncated_mean_chi2 = 2.0 * (1.0 - (1.0 + 0.5 * t2) * e) / (1.0 - e);
  std::vector<double> all;
  for (const auto& v : q_px2) all.insert(all.end(), v.begin(), v.end());
  outlier->assign(q_px2.size(), {});
  if (view_sigma_px != nullptr) view_sigma_px->assign(q_px2.size(), std::sqrt(kScaleFloorPx2));
  if (all.empty()) return 0;
  // Start: robust scales from medians, global and per view. A view's scale is never below the
  // global one: corner errors differ between views (square size, blur, tilt), and a point is
  // judged against the noise of its own view; a view cleaner than the rest keeps the global scale,
  // so that a view with few points cannot shrink its own threshold.
  double global2 = std::max(Median(all) / median_chi2, kScaleFloorPx2);
  std::vector<double> scale2(q_px2.size());
  // Each view's own scale (px^2), before the max with the global one.
  std::vector<double> view2(q_px2.size(), 0.0);
  for (size_t v = 0; v < q_px2.size(); ++v) {
    view2[v] = q_px2[v].empty() ? 0.0 : Median(q_px2[v]) / median_chi2;
    scale2[v] = std::max(global2, view2[v]);
  }
  int count = -1;
  for (int iteration = 0; iteration < 20; ++iteration) {
    int n = 0;
    for (size_t v = 0; v < q_px2.size(); ++v) {
      (*outlier)[v].assign(q_px2[v].size(), false);
      for (size_t i = 0; i < q_px2[v].size(); ++i) {
        (*outlier)[v][i] = q_px2[v][i] > t2 * scale2[v];
        n += (*outlier)[v][i] ? 1 : 0;
      }
    }
    if (n == count) break;
    count = n;
    // Re-estimate the scales from the points kept (more efficient than the median; consistent
    // for the truncated chi-square), with the same per-view rule.
    double sum_all = 0.0;
    int n_all = 0;
    std::vector<double> kept2(q_px2.size(), 0.0);
    for (size_t v = 0; v < q_px2.size(); ++v) {
      double sum = 0.0;
      int m = 0;
      for (size_t i = 0; i < q_px2[v].size(); ++i) {
        if ((*outlier)[v][i]) continue;
        sum += q_px2[v][i];
        ++m;
      }
      sum_all += sum;
      n_all += m;
      kept2[v] = m > 0 ? sum / m / truncated_mean_chi2 : 0.0;
    }
    if (n_all == 0) break;
    view2 = kept2;
    global2 = std::max(sum_all / n_all / truncated_mean_chi2, kScaleFloorPx2);
    for (size_t v = 0; v < q_px2.size(); ++v) scale2[v] = std::max(global2, view2[v]);
  }
  if (view_sigma_px != nullptr) {
    for (size_t v = 0; v < q_px2.size(); ++v) (*view_sigma_px)[v] = std::sqrt(std::max(view2[v], kScaleFloorPx2));
  }
  return count;
}

std::vector<bool> FlagNoisyViews(const std::vector<double>& view_sigma_px, double max_z, double min_ratio) {
  std::vector<bool> noisy(view_sigma_px.size(), false);
  if (view_sigma_px.empty()) return noisy;
  const double floor_px = std::sqrt(kScaleFloorPx2);
  std::vector<double> log_sigma;
  for (const double s : view_sigma_px) {
    log_sigma.push_back(std::log(std::isfinite(s) && s > floor_px ? s : floor_px));
  }
  const double m = Median(log_sigma);
  std::vector<double> dev;
  for (const double l : log_sigma) dev.push_back(std::abs(l - m));
  // 1.4826 MAD: the standard deviation of normal log scales; floored so that a view within
  // min_ratio of the median is never flagged (honest views differ by that much, and the MAD of
  // 15 views can be small by chance).
  const double spread = std::max(1.4826 * Median(dev), std::log(min_ratio) / max_z);
  for (size_t v = 0; v < log_sigma.size(); ++v) noisy[v] = (log_sigma[v] - m) / spread > max_z;
  return noisy;
}

Expected<Eigen::Matrix3d> EstimateHomography(const BoardView& view) {
  const size_t n = view.board_points.size();
  if (n < 4 || view.image_points.size() != n) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "homography needs >= 4 matched points, got " + std::to_string(n) + " board and " +
                         std::to_string(view.image_points.size()) + " image points");
  }
  std::vector<Eigen::Vector2d> src(n), dst(n);
  for (size_t i = 0; i < n; ++i) {
    src[i] = view.board_points[i].head<2>();
    dst[i] = view.image_points[i];
  }
  const Eigen::Matrix3d Ts = NormalizingTransform(src), Td = NormalizingTransform(dst);
  Eigen::MatrixXd A(2 * n, 9);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d s = Ts * src[i].homogeneous();
    const Eigen::Vector3d d = Td * dst[i].homogeneous();
    const auto r = static_cast<Eigen::Index>(2 * i);
    A.row(r) << s.x(), s.y(), 1.0, 0.0, 0.0, 0.0, -d.x() * s.x(), -d.x() * s.y(), -d.x();
    A.row(r + 1) << 0.0, 0.0, 0.0, s.x(), s.y(), 1.0, -d.y() * s.x(), -d.y() * s.y(), -d.y();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d H = Td.inverse() * Hn * Ts;
  H /= H(2, 2);
  return H;
}

Expected<ZhangResult> ClosedFormZhang(const std::vector<BoardView>& views, int width_px,
                                      int height_px, bool estimate_skew) {
  HPT_TRY(ValidateViews(views, estimate_skew ? 3 : 2));
  // Pre-scale pixels so that B's entries have comparable magnitudes (Zhang's closed form is
  // badly conditioned in raw pixels): u' = (u - w/2) / s, s = (w + h) / 2.
  const double s = 0.5 * (width_px + height_px);
  Eigen::Matrix3d N;
  N << 1.0 / s, 0.0, -0.5 * width_px / s, 0.0, 1.0 / s, -0.5 * height_px / s, 0.0, 0.0, 1.0;
  std::vector<Eigen::Matrix3d> Hs;
  const auto rows = static_cast<Eigen::Index>(2 * views.size() + (estimate_skew ? 0 : 1));
  Eigen::MatrixXd V(rows, 6);
  for (size_t v = 0; v < views.size(); ++v) {
    HPT_ASSIGN_OR_RETURN(const Eigen::Matrix3d H, EstimateHomography(views[v]));
    Eigen::Matrix3d Hn = N * H;
    Hn /= Hn.col(0).norm();
    Hs.push_back(Hn);
    // Zhang 2000, eq. (9): v12^T b = 0, (v11 - v22)^T b = 0.
    V.row(static_cast<Eigen::Index>(2 * v)) = Vij(Hn, 0, 1).transpose();
    V.row(static_cast<Eigen::Index>(2 * v + 1)) = (Vij(Hn, 0, 0) - Vij(Hn, 1, 1)).transpose();
  }
  if (!estimate_skew) {
    // gamma = 0 <=> B12 = 0 (Zhang 2000, sec. 3.1, remark on zero skew); weighted to hold exactly.
    V.row(rows - 1) << 0.0, 1e3, 0.0, 0.0, 0.0, 0.0;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(V, Eigen::ComputeFullV);
  Eigen::Matrix<double, 6, 1> b = svd.matrixV().col(5);
  if (b(0) < 0.0) b = -b;
  const double B11 = b(0), B12 = b(1), B22 = b(2), B13 = b(3), B23 = b(4), B33 = b(5);
  // Zhang 2000, appendix B: intrinsics from B = lambda K^-T K^-1.
  const double den = B11 * B22 - B12 * B12;
  if (den <= 0.0 || B11 <= 0.0) {
    return MakeError(ErrorCode::kNotConverged,
                     "closed-form Zhang: B is not positive definite (degenerate views: the board "
                     "orientations do not constrain the intrinsics)");
  }
  const double v0 = (B12 * B13 - B11 * B23) / den;
  const double lambda = B33 - (B13 * B13 + v0 * (B12 * B13 - B11 * B23)) / B11;
  if (lambda / B11 <= 0.0) {
    return MakeError(ErrorCode::kNotConverged,
                     "closed-form Zhang: negative scale (degenerate views, e.g. all boards parallel)");
  }
  const double alpha = std::sqrt(lambda / B11);
  const double beta = std::sqrt(lambda * B11 / den);
  const double gamma = estimate_skew ? -B12 * alpha * alpha * beta / lambda : 0.0;
  const double u0 = gamma * v0 / beta - B13 * alpha * alpha / lambda;
  Eigen::Matrix3d Kn;
  Kn << alpha, gamma, u0, 0.0, beta, v0, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d K = N.inverse() * Kn;

  ZhangResult result;
  result.camera.fx_px = K(0, 0);
  result.camera.fy_px = K(1, 1);
  result.camera.cx_px = K(0, 2);
  result.camera.cy_px = K(1, 2);
  result.camera.skew_px = K(0, 1);
  result.camera.width_px = width_px;
  result.camera.height_px = height_px;
  // Extrinsics, Zhang 2000, sec. 3.1: r1 = l Kn^-1 h1, r2 = l Kn^-1 h2, t = l Kn^-1 h3.
  const Eigen::Matrix3d Kinv = Kn.inverse();
  for (const auto& Hn : Hs) {
    const Eigen::Matrix3d M = Kinv * Hn;
    double l = 1.0 / M.col(0).norm();
    if (M(2, 2) * l < 0.0) l = -l;  // board in front of the camera
    Eigen::Matrix3d R;
    R.col(0) = l * M.col(0);
    R.col(1) = l * M.col(1);
    R.col(2) = R.col(0).cross(R.col(1));
    result.X_C_B.push_back(MakePose(NearestRotation(R), l * M.col(2)));
  }
  return result;
}

Expected<ZhangResult> CalibrateZhang(const std::vector<BoardView>& views, int width_px,
                                     int height_px, const ZhangOptions& options) {
  if (options.loss_scale_px <= 0.0 || !(options.outlier_probability > 0.0 && options.outlier_probability < 1.0) ||
      options.max_iterations <= 0 || options.num_threads <= 0 || !(options.noisy_view_z > 0.0) ||
      !(options.noisy_view_min_ratio > 1.0)) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "ZhangOptions: loss_scale_px " + std::to_string(options.loss_scale_px) +
                         ", max_iterations " + std::to_string(options.max_iterations) +
                         ", num_threads " + std::to_string(options.num_threads) +
                         ", noisy_view_z " + std::to_string(options.noisy_view_z) +
                         " must all be > 0, noisy_view_min_ratio " + std::to_string(options.noisy_view_min_ratio) +
                         " > 1 and outlier_probability " +
                         std::to_string(options.outlier_probability) + " in (0, 1)");
  }
  HPT_ASSIGN_OR_RETURN(ZhangResult result,
                       ClosedFormZhang(views, width_px, height_px, options.estimate_skew));
  result.camera.distortion = options.initial_distortion;

  std::array<double, 5> k = result.camera.IntrinsicsBlock();
  std::array<double, 5> dist = options.initial_distortion;
  std::vector<std::array<double, 6>> poses;
  for (const auto& X : result.X_C_B) poses.push_back(PoseToBlock(X));
  std::vector<std::vector<bool>> outlier(views.size());
  for (size_t v = 0; v < views.size(); ++v) outlier[v].assign(views[v].board_points.size(), false);

  std::vector<int> fixed_dist;
  for (int i = 0; i < 5; ++i) {
    if (options.fix_distortion[static_cast<size_t>(i)]) fixed_dist.push_back(i);
  }
  const int free_intr = options.estimate_skew ? 5 : 4;
  const int free_dist = 5 - static_cast<int>(fixed_dist.size());

  ceres::Solver::Summary summary;
  int total_iterations = 0;
  auto solve = [&](bool robust, std::unique_ptr<ceres::Problem>* out_problem) {
    ceres::Problem::Options popt;
    auto problem = std::make_unique<ceres::Problem>(popt);
    for (size_t v = 0; v < views.size(); ++v) {
      for (size_t i = 0; i < views[v].board_points.size(); ++i) {
        if (outlier[v][i]) continue;
        auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 5, 5, 6>(
            new ReprojectionCost(views[v].board_points[i], views[v].image_points[i]));
        ceres::LossFunction* loss = nullptr;
        if (robust && options.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(options.loss_scale_px);
        if (robust && options.loss == RobustLoss::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale_px);
        problem->AddResidualBlock(cost, loss, k.data(), dist.data(), poses[v].data());
      }
    }
    if (!options.estimate_skew) {
      k[kSkew] = 0.0;
      problem->SetManifold(k.data(), new ceres::SubsetManifold(5, {kSkew}));
    }
    if (fixed_dist.size() == 5) {
      problem->SetParameterBlockConstant(dist.data());
    } else if (!fixed_dist.empty()) {
      problem->SetManifold(dist.data(), new ceres::SubsetManifold(5, fixed_dist));
    }
    ceres::Solver::Options sopt;
    sopt.linear_solver_type = ceres::DENSE_SCHUR;
    sopt.max_num_iterations = options.max_iterations;
    sopt.function_tolerance = 1e-16;
    sopt.gradient_tolerance = 1e-16;
    sopt.parameter_tolerance = 1e-14;
    sopt.num_threads = options.num_threads;
    sopt.logging_type = ceres::SILENT;
    ceres::Solve(sopt, problem.get(), &summary);
    total_iterations += static_cast<int>(summary.iterations.size());
    *out_problem = std::move(problem);
  };

  auto residual_of = [&](size_t v, size_t i) {
    const Pose X = BlockToPose(poses[v]);
    Eigen::Vector2d uv;
    const Eigen::Vector3d p_C = X * views[v].board_points[i];
    ProjectPoint(k.data(), dist.data(), p_C.data(), uv.data());
    return Eigen::Vector2d(uv - views[v].image_points[i]);
  };

  std::unique_ptr<ceres::Problem> problem;
  solve(options.loss != RobustLoss::kNone, &problem);
  {
    std::vector<std::vector<double>> q(views.size());
    for (size_t v = 0; v < views.size(); ++v)
      for (size_t i = 0; i < views[v].board_points.size(); ++i) q[v].push_back(residual_of(v, i).squaredNorm());
    result.num_outliers = FlagOutliers(q, options.outlier_probability, &outlier, &result.view_sigma_px);
  }
  result.noisy_view = FlagNoisyViews(result.view_sigma_px, options.noisy_view_z, options.noisy_view_min_ratio);
  result.num_noisy_views = static_cast<int>(std::count(result.noisy_view.begin(), result.noisy_view.end(), true));
  // Flagged points are dropped only when asked; the final solve is then plain least squares.
  // Noisy views are dropped whole when asked (the final solve keeps the first solve's loss unless
  // points are rejected too).
  std::vector<std::vector<bool>> flagged = outlier;
  const bool reject_points = options.reject_outliers && result.num_outliers > 0;
  if (!reject_points) {
    for (auto& o : outlier) std::fill(o.begin(), o.end(), false);
  }
  std::vector<std::vector<bool>> rejected_points = outlier;  // for the per-view RMS
  std::vector<bool> excluded(views.size(), false);
  if (options.exclude_noisy_views) {
    for (size_t v = 0; v < views.size(); ++v) {
      if (!result.noisy_view[v]) continue;
      excluded[v] = true;
      std::fill(outlier[v].begin(), outlier[v].end(), true);
      ++result.num_excluded_views;
    }
  }
  if (reject_points || result.num_excluded_views > 0) {
    solve(!options.reject_outliers && options.loss != RobustLoss::kNone, &problem);
  }
  if (!summary.IsSolutionUsable()) {
    return MakeError(ErrorCode::kNotConverged, "Zhang refinement failed: " + summary.BriefReport());
  }

  result.camera.SetIntrinsicsBlock(k.data());
  result.camera.distortion = dist;
  result.X_C_B.clear();
  for (const auto& b : poses) result.X_C_B.push_back(BlockToPose(b));
  result.residuals_px.assign(views.size(), {});
  result.view_rms_px.assign(views.size(), 0.0);
  result.outlier = flagged;
  double ssr = 0.0;
  int n_in = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    double view_ssr = 0.0;
    int view_n = 0;
    for (size_t i = 0; i < views[v].board_points.size(); ++i) {
      const Eigen::Vector2d r = residual_of(v, i);
      result.residuals_px[v].push_back(r);
      if (rejected_points[v][i]) continue;
      view_ssr += r.squaredNorm();
      ++view_n;
    }
    // An excluded view's RMS is over its own points (against the first solve's pose), so that
    // its noise shows in the report; it does not enter the totals.
    result.view_rms_px[v] = view_n > 0 ? std::sqrt(view_ssr / view_n) : 0.0;
    if (excluded[v]) continue;
    ssr += view_ssr;
    n_in += view_n;
  }
  result.rms_px = std::sqrt(ssr / std::max(n_in, 1));
  result.num_residuals = 2 * n_in;
  result.num_parameters = free_intr + free_dist + 6 * (static_cast<int>(views.size()) - result.num_excluded_views);
  const int dof = result.num_residuals - result.num_parameters;
  if (dof <= 0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "Zhang: " + std::to_string(result.num_residuals) + " residuals for " +
                         std::to_string(result.num_parameters) + " parameters; add views or points");
  }
  const double sigma2 = ssr / dof;
  result.sigma_px = std::sqrt(sigma2);
  result.iterations = total_iterations;
  result.solver_summary = summary.BriefReport();

  if (options.compute_covariance) {
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::SPARSE_QR;
    copt.num_threads = options.num_threads;
    ceres::Covariance covariance(copt);
    std::vector<std::pair<const double*, const double*>> blocks = {
        {k.data(), k.data()}, {k.data(), dist.data()}, {dist.data(), dist.data()}};
    if (fixed_dist.size() == 5) blocks.resize(1);
    if (covariance.Compute(blocks, problem.get())) {
      Eigen::Matrix<double, 5, 5, Eigen::RowMajor> ckk, ckd, cdd;
      ckd.setZero();
      cdd.setZero();
      covariance.GetCovarianceBlock(k.data(), k.data(), ckk.data());
      if (fixed_dist.size() < 5) {
        covariance.GetCovarianceBlock(k.data(), dist.data(), ckd.data());
        covariance.GetCovarianceBlock(dist.data(), dist.data(), cdd.data());
      }
      result.covariance.block<5, 5>(0, 0) = ckk * sigma2;
      result.covariance.block<5, 5>(0, 5) = ckd * sigma2;
      result.covariance.block<5, 5>(5, 0) = ckd.transpose() * sigma2;
      result.covariance.block<5, 5>(5, 5) = cdd * sigma2;
      for (int i = 0; i < 5; ++i) {
        result.intrinsics_std[static_cast<size_t>(i)] = std::sqrt(std::max(0.0, result.covariance(i, i)));
        result.distortion_std[static_cast<size_t>(i)] =
            std::sqrt(std::max(0.0, result.covariance(i + 5, i + 5)));
      }
      result.covariance_valid = true;
    }
  }
  return result;
}

}  // namespace hpt::calib
