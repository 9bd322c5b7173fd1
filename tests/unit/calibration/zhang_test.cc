#include "hpt/calib/zhang.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "hpt/calib/synthetic_board.h"

namespace hpt::calib {
namespace {

PinholeCamera TrueCamera() {
  PinholeCamera c;
  c.fx_px = 812.0;
  c.fy_px = 798.0;
  c.cx_px = 324.5;
  c.cy_px = 236.0;
  c.distortion = {-0.21, 0.09, 0.0012, -0.0007, 0.0};
  c.width_px = 640;
  c.height_px = 480;
  return c;
}

const ChessboardSpec kBoard{9, 6, 25.0};

std::vector<BoardView> MakeViews(int n_views, double noise_px, std::mt19937_64* rng) {
  const auto poses = RandomBoardPoses(TrueCamera(), kBoard, n_views, {}, rng);
  auto views = ProjectViews(TrueCamera(), kBoard, poses);
  if (noise_px > 0.0) AddPixelNoise(noise_px, rng, &views);
  return views;
}

struct CvResult {
  double rms;
  cv::Mat K, dist;
};

CvResult RunOpenCv(const std::vector<BoardView>& views) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& v : views) {
    obj.emplace_back();
    img.emplace_back();
    for (size_t i = 0; i < v.board_points.size(); ++i) {
      obj.back().emplace_back(static_cast<float>(v.board_points[i].x()), static_cast<float>(v.board_points[i].y()), 0.f);
      img.back().emplace_back(static_cast<float>(v.image_points[i].x()), static_cast<float>(v.image_points[i].y()));
    }
  }
  CvResult r;
  std::vector<cv::Mat> rv, tv;
  r.rms = cv::calibrateCamera(obj, img, cv::Size(640, 480), r.K, r.dist, rv, tv, 0,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 500, 1e-15));
  return r;
}

// OpenCV takes float32 correspondences; give both solvers the same rounded values.
void RoundToFloat(std::vector<BoardView>* views) {
  for (auto& v : *views)
    for (auto& p : v.image_points) p = Eigen::Vector2d(static_cast<float>(p.x()), static_cast<float>(p.y()));
}

TEST(ZhangTest, MatchesOpenCvCalibrateCameraOnTheSameCorrespondences) {
  constexpr double kRmsTol = 1e-6, kIntrinsicsTolPx = 1e-3;
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    auto views = MakeViews(15, 0.3, &rng);
    RoundToFloat(&views);
    const auto ours = CalibrateZhang(views, 640, 480);
    ASSERT_TRUE(ours.has_value()) << ours.error().ToString();
    const CvResult cv_r = RunOpenCv(views);
    EXPECT_NEAR(ours->rms_px, cv_r.rms, kRmsTol);
    EXPECT_NEAR(ours->camera.fx_px, cv_r.K.at<double>(0, 0), kIntrinsicsTolPx);
    EXPECT_NEAR(ours->camera.fy_px, cv_r.K.at<double>(1, 1), kIntrinsicsTolPx);
    EXPECT_NEAR(ours->camera.cx_px, cv_r.K.at<double>(0, 2), kIntrinsicsTolPx);
    EXPECT_NEAR(ours->camera.cy_px, cv_r.K.at<double>(1, 2), kIntrinsicsTolPx);
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(ours->camera.distortion[static_cast<size_t>(i)], cv_r.dist.at<double>(i), 1e-5);
  }
}

TEST(ZhangTest, NoiseFreeInputRecoversTheTruthToNumericalPrecision) {
  constexpr double kRmsTol = 1e-9;
  std::mt19937_64 rng(12);
  const auto views = MakeViews(12, 0.0, &rng);
  const auto r = CalibrateZhang(views, 640, 480);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  const PinholeCamera t = TrueCamera();
  EXPECT_LE(r->rms_px, kRmsTol);
  EXPECT_NEAR(r->camera.fx_px, t.fx_px, 1e-6);
  EXPECT_NEAR(r->camera.fy_px, t.fy_px, 1e-6);
  EXPECT_NEAR(r->camera.cx_px, t.cx_px, 1e-6);
  EXPECT_NEAR(r->camera.cy_px, t.cy_px, 1e-6);
  for (size_t i = 0; i < 5; ++i) EXPECT_NEAR(r->camera.distortion[i], t.distortion[i], 1e-8);
}

TEST(ZhangTest, ClosedFormIsExactWithoutDistortionAndNoise) {
  PinholeCamera cam = TrueCamera();
  cam.distortion = {};
  std::mt19937_64 rng(13);
  const auto poses = RandomBoardPoses(cam, kBoard, 6, {}, &rng);
  const auto views = ProjectViews(cam, kBoard, poses);
  const auto r = ClosedFormZhang(views, 640, 480, false);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_NEAR(r->camera.fx_px, cam.fx_px, 1e-6);
  EXPECT_NEAR(r->camera.fy_px, cam.fy_px, 1e-6);
  EXPECT_NEAR(r->camera.cx_px, cam.cx_px, 1e-6);
  EXPECT_NEAR(r->camera.cy_px, cam.cy_px, 1e-6);
  for (size_t v = 0; v < poses.size(); ++v) {
    EXPECT_LT((r->X_C_B[v].translation() - poses[v].translation()).norm(), 1e-6);
    EXPECT_LT(RotationAngleBetween(r->X_C_B[v].linear(), poses[v].linear()), 1e-9);
  }
}

TEST(ZhangTest, MonteCarloRmsAndReportedSigmasMatchTheNoise) {
  constexpr double kNoisePx = 0.5;
  constexpr int kTrials = 120;
  std::mt19937_64 rng(14);
  std::vector<std::array<double, 5>> estimates, reported;
  double mean_rms = 0.0, expected_rms = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    const auto views = MakeViews(15, kNoisePx, &rng);
    const auto r = CalibrateZhang(views, 640, 480);
    ASSERT_TRUE(r.has_value()) << r.error().ToString();
    ASSERT_TRUE(r->covariance_valid);
    const double M = r->num_residuals, P = r->num_parameters;
    expected_rms += kNoisePx * std::sqrt(2.0) * std::sqrt((M - P) / M) / kTrials;
    mean_rms += r->rms_px / kTrials;
    estimates.push_back({r->camera.fx_px, r->camera.fy_px, r->camera.cx_px, r->camera.cy_px, r->camera.distortion[0]});
    reported.push_back({r->intrinsics_std[0], r->intrinsics_std[1], r->intrinsics_std[2], r->intrinsics_std[3],
                        r->distortion_std[0]});
  }
  EXPECT_NEAR(mean_rms, expected_rms, 0.02 * expected_rms);
  const char* names[5] = {"fx", "fy", "cx", "cy", "k1"};
  for (size_t i = 0; i < 5; ++i) {
    double mean = 0.0, mean_reported = 0.0;
    for (int t = 0; t < kTrials; ++t) {
      mean += estimates[static_cast<size_t>(t)][i] / kTrials;
      mean_reported += reported[static_cast<size_t>(t)][i] / kTrials;
    }
    double var = 0.0;
    for (int t = 0; t < kTrials; ++t) var += std::pow(estimates[static_cast<size_t>(t)][i] - mean, 2) / (kTrials - 1);
    const double spread = std::sqrt(var);
    EXPECT_NEAR(mean_reported / spread, 1.0, 0.25) << names[i] << ": reported " << mean_reported << " vs MC " << spread;
  }
}

TEST(ZhangTest, RobustLossWithRejectionKeepsIntrinsicsNearTheCleanErrorUnderGrossOutliers) {
  constexpr double kNoisePx = 0.5, kOutlierFraction = 0.02;
  constexpr int kTrials = 20;
  std::mt19937_64 rng(15);
  const PinholeCamera truth = TrueCamera();
  auto err = [&](const PinholeCamera& c) {
    return std::sqrt(std::pow(c.fx_px - truth.fx_px, 2) + std::pow(c.fy_px - truth.fy_px, 2) +
                     std::pow(c.cx_px - truth.cx_px, 2) + std::pow(c.cy_px - truth.cy_px, 2));
  };
  double clean_err = 0.0, dirty_err = 0.0;
  int flagged = 0, planted = 0;
  for (int t = 0; t < kTrials; ++t) {
    const auto clean = MakeViews(15, kNoisePx, &rng);
    auto dirty = clean;
    std::uniform_real_distribution<double> u01(0.0, 1.0), shift(5.0, 30.0), ang(0.0, 2.0 * kPi);
    for (auto& v : dirty) {
      for (auto& p : v.image_points) {
        if (u01(rng) < kOutlierFraction) {
          const double a = ang(rng), s = shift(rng);
          p += Eigen::Vector2d(s * std::cos(a), s * std::sin(a));
          ++planted;
        }
      }
    }
    const auto rc = CalibrateZhang(clean, 640, 480);
    ZhangOptions robust;
    robust.loss = RobustLoss::kCauchy;
    robust.loss_scale_px = 1.0;
    robust.reject_outliers = true;
    robust.compute_covariance = false;
    const auto rd = CalibrateZhang(dirty, 640, 480, robust);
    ASSERT_TRUE(rc.has_value() && rd.has_value());
    clean_err += err(rc->camera) / kTrials;
    dirty_err += err(rd->camera) / kTrials;
    flagged += rd->num_outliers;
  }
  EXPECT_LE(dirty_err, 1.5 * clean_err) << "clean " << clean_err << " px, with outliers " << dirty_err << " px";
  EXPECT_GE(flagged, planted * 9 / 10);
}

TEST(ZhangTest, TooFewViewsIsRefusedWithACount) {
  std::mt19937_64 rng(16);
  const auto views = MakeViews(1, 0.0, &rng);
  const auto r = CalibrateZhang(views, 640, 480);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("1 given"), std::string::npos) << r.error().message;
}

TEST(ZhangTest, MismatchedPointCountsNameTheView) {
  std::mt19937_64 rng(17);
  auto views = MakeViews(4, 0.0, &rng);
  views[2].image_points.pop_back();
  const auto r = CalibrateZhang(views, 640, 480);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("views[2]"), std::string::npos) << r.error().message;
}

TEST(ZhangTest, FixedDistortionCoefficientsStayAtTheirInitialValues) {
  std::mt19937_64 rng(18);
  const auto views = MakeViews(10, 0.2, &rng);
  ZhangOptions opt;
  opt.fix_distortion = {false, false, true, true, true};
  const auto r = CalibrateZhang(views, 640, 480, opt);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->camera.distortion[2], 0.0);
  EXPECT_EQ(r->camera.distortion[4], 0.0);
  EXPECT_EQ(r->distortion_std[4], 0.0);
  EXPECT_GT(r->distortion_std[0], 0.0);
}

}  // namespace
}  // namespace hpt::calib
