#include "hpt/calib/hand_eye.h"

#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace hpt::calib {
namespace {

// A pose block: angle-axis (3) then translation (3).
using Block = std::array<double, 6>;

Block ToBlock(const Pose& X) {
  const Eigen::Vector3d w = RotationLog(X.linear());
  const Eigen::Vector3d t = X.translation();
  return {w(0), w(1), w(2), t(0), t(1), t(2)};
}

Pose FromBlock(const Block& b) {
  return MakePose(RotationExp(Eigen::Vector3d(b[0], b[1], b[2])), Eigen::Vector3d(b[3], b[4], b[5]));
}

// Templated rigid transform (R row-major 3x3, t).
template <typename T>
struct Rt {
  T R[9];
  T t[3];
};

template <typename T>
Rt<T> FromAngleAxis(const T* b) {
  Rt<T> X;
  ceres::AngleAxisToRotationMatrix(b, ceres::RowMajorAdapter3x3(X.R));
  for (int i = 0; i < 3; ++i) X.t[i] = b[3 + i];
  return X;
}

template <typename T>
Rt<T> Compose(const Rt<T>& a, const Rt<T>& b) {
  Rt<T> c;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      c.R[3 * r + k] = a.R[3 * r] * b.R[k] + a.R[3 * r + 1] * b.R[3 + k] + a.R[3 * r + 2] * b.R[6 + k];
    }
    c.t[r] = a.R[3 * r] * b.t[0] + a.R[3 * r + 1] * b.t[1] + a.R[3 * r + 2] * b.t[2] + a.t[r];
  }
  return c;
}

template <typename T>
Rt<T> Inverse(const Rt<T>& a) {
  Rt<T> c;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.R[3 * r + k] = a.R[3 * k + r];
  for (int r = 0; r < 3; ++r) c.t[r] = -(c.R[3 * r] * a.t[0] + c.R[3 * r + 1] * a.t[1] + c.R[3 * r + 2] * a.t[2]);
  return c;
}

// Right Jacobian of SO(3) at rotation vector w: Exp(w + d) ~= Exp(w) Exp(J_r(w) d).
Eigen::Matrix3d RightJacobian(const Eigen::Vector3d& w) {
  const double th = w.norm();
  const Eigen::Matrix3d W = Skew(w);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 6.0;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(th)) / (th * th) * W +
         (th - std::sin(th)) / (th * th * th) * W * W;
}

// Whitening of the rotation residual. For noise added to the measured rotation vector
// (R_meas = Exp(w + n)), vee(R_meas^T R) ~= -J_r(w) n, so J_r(w_meas)^-1 vee(.) / s is unit
// normal; for isotropic tangent noise the matrix is I / s.
Eigen::Matrix3d RotationWhitening(const Pose& meas, double s_rot, RotationNoiseModel model) {
  if (model == RotationNoiseModel::kTangent) return Eigen::Matrix3d::Identity() / s_rot;
  return RightJacobian(RotationLog(meas.linear())).inverse() / s_rot;
}

// Writes W vee(Rm^T R) and (t - tm) / s_trans into r[0..5].
template <typename T>
void PoseResidual(const Pose& meas, const Eigen::Matrix3d& W, const Rt<T>& X, double s_trans, T* r) {
  const Eigen::Matrix3d Rm = meas.linear();
  T E[9];  // Rm^T R
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      E[3 * a + b] = Rm(0, a) * X.R[b] + Rm(1, a) * X.R[3 + b] + Rm(2, a) * X.R[6 + b];
  const T v[3] = {T(0.5) * (E[7] - E[5]), T(0.5) * (E[2] - E[6]), T(0.5) * (E[3] - E[1])};
  for (int i = 0; i < 3; ++i) r[i] = W(i, 0) * v[0] + W(i, 1) * v[1] + W(i, 2) * v[2];
  for (int i = 0; i < 3; ++i) r[3 + i] = (X.t[i] - T(meas.translation()(i))) / T(s_trans);
}

struct RobotPrior {
  Pose meas;
  Eigen::Matrix3d W;
  double s_trans;
  template <typename T>
  bool operator()(const T* wf, T* r) const {
    PoseResidual(meas, W, FromAngleAxis(wf), s_trans, r);
    return true;
  }
};

// X_C_B_pred = X_F_C^-1 * X_W_F^-1 * X_W_B.
template <typename T>
Rt<T> PredictBoardInCamera(const T* fc, const T* wf, const T* wb) {
  return Compose(Inverse(FromAngleAxis(fc)), Compose(Inverse(FromAngleAxis(wf)), FromAngleAxis(wb)));
}

struct CameraPoseTerm {
  Pose meas;
  Eigen::Matrix3d W;
  double s_trans;
  template <typename T>
  bool operator()(const T* fc, const T* wf, const T* wb, T* r) const {
    PoseResidual(meas, W, PredictBoardInCamera(fc, wf, wb), s_trans, r);
    return true;
  }
};

struct CornerTerm {
  std::array<double, 5> k, dist;
  Eigen::Vector3d p_B;
  Eigen::Vector2d uv;
  double s_px;
  template <typename T>
  bool operator()(const T* fc, const T* wf, const T* wb, T* r) const {
    const Rt<T> X = PredictBoardInCamera(fc, wf, wb);
    T p_C[3];
    for (int i = 0; i < 3; ++i)
      p_C[i] = X.R[3 * i] * p_B.x() + X.R[3 * i + 1] * p_B.y() + X.R[3 * i + 2] * p_B.z() + X.t[i];
    T kk[5], dd[5];
    for (int i = 0; i < 5; ++i) {
      kk[i] = T(k[static_cast<size_t>(i)]);
      dd[i] = T(dist[static_cast<size_t>(i)]);
    }
    T px[2];
    ProjectPoint(kk, dd, p_C, px);
    r[0] = (px[0] - T(uv.x())) / T(s_px);
    r[1] = (px[1] - T(uv.y())) / T(s_px);
    return true;
  }
};

std::vector<cv::Mat> Rotations(const std::vector<Pose>& X) {
  std::vector<cv::Mat> out;
  for (const auto& x : X) {
    cv::Mat m;
    cv::eigen2cv(Eigen::Matrix3d(x.linear()), m);
    out.push_back(m);
  }
  return out;
}

std::vector<cv::Mat> Translations(const std::vector<Pose>& X) {
  std::vector<cv::Mat> out;
  for (const auto& x : X) {
    cv::Mat m;
    cv::eigen2cv(Eigen::Vector3d(x.translation()), m);
    out.push_back(m);
  }
  return out;
}

Pose FromCv(const cv::Mat& R, const cv::Mat& t) {
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(t, te);
  return MakePose(NearestRotation(Re), te);
}

// Mean of the closed loops X_W_F[i] * X_F_C * X_C_B[i] (chordal rotation mean).
Pose MeanBoardPose(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B, const Pose& X_F_C) {
  Eigen::Matrix3d Rsum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d tsum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < X_W_F.size(); ++i) {
    const Pose X = X_W_F[i] * X_F_C * X_C_B[i];
    Rsum += X.linear();
    tsum += X.translation();
  }
  return MakePose(NearestRotation(Rsum), tsum / static_cast<double>(X_W_F.size()));
}

Status ValidateNoise(const HandEyeNoise& n) {
  if (!(n.camera_rotation_rad > 0 && n.camera_translation > 0 && n.robot_rotation_rad > 0 &&
        n.robot_translation > 0 && n.pixel_px > 0)) {
    return MakeError(ErrorCode::kInvalidConfig, "HandEyeNoise: every sigma must be > 0");
  }
  return Ok();
}

Expected<HandEyeResult> Refine(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                               const Pose& X_F_C0, const Pose& X_W_B0, const HandEyeOptions& options,
                               const CornerObservations* corners) {
  HandEyeResult result;
  result.X_F_C_start = X_F_C0;
  result.X_W_B_start = X_W_B0;
  Block fc = ToBlock(X_F_C0), wb = ToBlock(X_W_B0);
  std::vector<Block> wf;
  for (const auto& X : X_W_F) wf.push_back(ToBlock(X));
  const HandEyeNoise& n = options.noise;
  ceres::Problem problem;
  int num_residuals = 0;
  for (size_t i = 0; i < X_W_F.size(); ++i) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RobotPrior, 6, 6>(
                                 new RobotPrior{X_W_F[i], RotationWhitening(X_W_F[i], n.robot_rotation_rad, n.rotation_model), n.robot_translation}),
                             nullptr, wf[i].data());
    num_residuals += 6;
    if (!options.refine_robot_poses) problem.SetParameterBlockConstant(wf[i].data());
    if (corners != nullptr) {
      const BoardView& v = corners->views[i];
      for (size_t k = 0; k < v.board_points.size(); ++k) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<CornerTerm, 2, 6, 6, 6>(new CornerTerm{
                corners->camera.IntrinsicsBlock(), corners->camera.distortion, v.board_points[k], v.image_points[k], n.pixel_px}),
            nullptr, fc.data(), wf[i].data(), wb.data());
        num_residuals += 2;
      }
    } else {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CameraPoseTerm, 6, 6, 6, 6>(
                                   new CameraPoseTerm{X_C_B[i], RotationWhitening(X_C_B[i], n.camera_rotation_rad, n.rotation_model), n.camera_translation}),
                               nullptr, fc.data(), wf[i].data(), wb.data());
      num_residuals += 6;
    }
  }
  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::DENSE_SCHUR;
  sopt.max_num_iterations = options.max_iterations;
  sopt.function_tolerance = 1e-16;
  sopt.gradient_tolerance = 1e-16;
  sopt.parameter_tolerance = 1e-16;
  sopt.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    return MakeError(ErrorCode::kNotConverged, "hand-eye refinement failed: " + summary.BriefReport());
  }
  result.solver_summary = summary.BriefReport();
  result.X_F_C = FromBlock(fc);
  result.X_W_B = FromBlock(wb);
  const int num_params = 12 + (options.refine_robot_poses ? 6 * static_cast<int>(X_W_F.size()) : 0);
  const int dof = num_residuals - num_params;
  result.reduced_chi2 = dof > 0 ? 2.0 * summary.final_cost / dof : 0.0;
  for (size_t i = 0; i < X_W_F.size(); ++i) {
    const Pose pred = result.X_F_C.inverse() * FromBlock(wf[i]).inverse() * result.X_W_B;
    result.rotation_residual_rad.push_back(RotationAngleBetween(pred.linear(), X_C_B[i].linear()));
    result.translation_residual.push_back((pred.translation() - X_C_B[i].translation()).norm());
    if (corners != nullptr) {
      const BoardView& v = corners->views[i];
      double ssr = 0.0;
      for (size_t k = 0; k < v.board_points.size(); ++k)
        ssr += (Project(corners->camera, pred * v.board_points[k]) - v.image_points[k]).squaredNorm();
      result.reprojection_rms_px.push_back(std::sqrt(ssr / static_cast<double>(std::max<size_t>(1, v.board_points.size()))));
    }
  }
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(copt);
  std::vector<std::pair<const double*, const double*>> blocks = {{fc.data(), fc.data()}};
  if (dof > 0 && cov.Compute(blocks, &problem)) {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
    cov.GetCovarianceBlock(fc.data(), fc.data(), C.data());
    const double scale = std::max(result.reduced_chi2, 1e-300);
    for (int i = 0; i < 6; ++i) result.X_F_C_std[static_cast<size_t>(i)] = std::sqrt(std::max(0.0, C(i, i) * scale));
    result.covariance_valid = true;
  }
  return result;
}

}  // namespace

Status CheckHandEyeData(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                        const HandEyeOptions& options) {
  if (X_W_F.size() != X_C_B.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "hand-eye: " + std::to_string(X_W_F.size()) +
                                                      " robot poses but " + std::to_string(X_C_B.size()) +
                                                      " board poses");
  }
  if (X_W_F.size() < 3) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "hand-eye: " + std::to_string(X_W_F.size()) + " poses given, at least 3 needed");
  }
  // Relative flange motions; collect the rotation axes of those large enough.
  double largest_deg = 0.0, best_separation_deg = 0.0;
  std::vector<Eigen::Vector3d> axes;
  for (size_t i = 0; i < X_W_F.size(); ++i) {
    for (size_t j = i + 1; j < X_W_F.size(); ++j) {
      const Eigen::Vector3d w = RotationLog((X_W_F[i].linear().transpose() * X_W_F[j].linear()));
      const double deg = RadToDeg(w.norm());
      largest_deg = std::max(largest_deg, deg);
      if (deg >= options.min_rotation_deg) axes.push_back(w.normalized());
    }
  }
  for (size_t a = 0; a < axes.size(); ++a)
    for (size_t b = a + 1; b < axes.size(); ++b)
      best_separation_deg = std::max(best_separation_deg,
                                     RadToDeg(std::acos(std::min(1.0, std::abs(axes[a].dot(axes[b]))))));
  if (largest_deg < options.min_rotation_deg) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "hand-eye: degenerate pose set, largest relative rotation " + std::to_string(largest_deg) +
                         " deg < min_rotation_deg " + std::to_string(options.min_rotation_deg));
  }
  if (best_separation_deg < options.min_axis_separation_deg) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "hand-eye: degenerate pose set, rotation axes span only " + std::to_string(best_separation_deg) +
                         " deg < min_axis_separation_deg " + std::to_string(options.min_axis_separation_deg) +
                         " (rotate about at least two different axes)");
  }
  return Ok();
}

Expected<Pose> HandEyeClosedForm(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                                 HandEyeMethod method) {
  static constexpr cv::HandEyeCalibrationMethod kCv[] = {cv::CALIB_HAND_EYE_TSAI, cv::CALIB_HAND_EYE_PARK,
                                                        cv::CALIB_HAND_EYE_HORAUD, cv::CALIB_HAND_EYE_ANDREFF,
                                                        cv::CALIB_HAND_EYE_DANIILIDIS};
  try {
    cv::Mat R, t;
    cv::calibrateHandEye(Rotations(X_W_F), Translations(X_W_F), Rotations(X_C_B), Translations(X_C_B), R, t,
                         kCv[static_cast<int>(method)]);
    return FromCv(R, t);
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, std::string("cv::calibrateHandEye failed: ") + e.what());
  }
}

Expected<std::pair<Pose, Pose>> RobotWorldClosedForm(const std::vector<Pose>& X_W_F,
                                                     const std::vector<Pose>& X_C_B,
                                                     RobotWorldMethod method) {
  std::vector<Pose> X_F_W;
  for (const auto& X : X_W_F) X_F_W.push_back(X.inverse());
  try {
    cv::Mat R_bw, t_bw, R_gc, t_gc;
    cv::calibrateRobotWorldHandEye(Rotations(X_C_B), Translations(X_C_B), Rotations(X_F_W), Translations(X_F_W),
                                   R_bw, t_bw, R_gc, t_gc,
                                   method == RobotWorldMethod::kShah ? cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH
                                                                     : cv::CALIB_ROBOT_WORLD_HAND_EYE_LI);
    // OpenCV: base2world = X_B_W, gripper2cam = X_C_F.
    return std::make_pair(FromCv(R_gc, t_gc).inverse(), FromCv(R_bw, t_bw).inverse());
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, std::string("cv::calibrateRobotWorldHandEye failed: ") + e.what());
  }
}

Expected<HandEyeResult> CalibrateHandEye(const std::vector<Pose>& X_W_F, const std::vector<Pose>& X_C_B,
                                         const HandEyeOptions& options) {
  HPT_TRY(ValidateNoise(options.noise));
  HPT_TRY(CheckHandEyeData(X_W_F, X_C_B, options));
  HPT_ASSIGN_OR_RETURN(const Pose X_F_C0, HandEyeClosedForm(X_W_F, X_C_B, options.start));
  const Pose X_W_B0 = MeanBoardPose(X_W_F, X_C_B, X_F_C0);
  if (!options.refine) {
    HandEyeResult r;
    r.X_F_C = r.X_F_C_start = X_F_C0;
    r.X_W_B = r.X_W_B_start = X_W_B0;
    return r;
  }
  return Refine(X_W_F, X_C_B, X_F_C0, X_W_B0, options, nullptr);
}

Expected<HandEyeResult> CalibrateRobotWorldHandEye(const std::vector<Pose>& X_W_F,
                                                   const std::vector<Pose>& X_C_B,
                                                   const HandEyeOptions& options,
                                                   const CornerObservations* corners) {
  HPT_TRY(ValidateNoise(options.noise));
  HPT_TRY(CheckHandEyeData(X_W_F, X_C_B, options));
  if (corners != nullptr && corners->views.size() != X_W_F.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "hand-eye: " + std::to_string(corners->views.size()) +
                                                      " corner views for " + std::to_string(X_W_F.size()) +
                                                      " robot poses");
  }
  HPT_ASSIGN_OR_RETURN(const auto start, RobotWorldClosedForm(X_W_F, X_C_B, options.robot_world_start));
  if (!options.refine) {
    HandEyeResult r;
    r.X_F_C = r.X_F_C_start = start.first;
    r.X_W_B = r.X_W_B_start = start.second;
    return r;
  }
  return Refine(X_W_F, X_C_B, start.first, start.second, options, corners);
}

}  // namespace hpt::calib
