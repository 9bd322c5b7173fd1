#include "hpt/calib/zhang.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "hpt/calib/synthetic_board.h"
#include "hpt/testing/env.h"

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
  // 60 seeded trials by default (the spread's relative standard error is about 9 %, against the
  // 25 % bound), 120 with HPT_FULL_MONTE_CARLO=1.
  const int kTrials = hpt::testing::MonteCarloCount(60, 120);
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
  int planted = 0, caught = 0, false_flags = 0, clean_points = 0;
  for (int t = 0; t < kTrials; ++t) {
    const auto clean = MakeViews(15, kNoisePx, &rng);
    auto dirty = clean;
    std::vector<std::vector<bool>> is_planted;
    std::uniform_real_distribution<double> u01(0.0, 1.0), shift(5.0, 30.0), ang(0.0, 2.0 * kPi);
    for (auto& v : dirty) {
      is_planted.emplace_back();
      for (auto& p : v.image_points) {
        is_planted.back().push_back(u01(rng) < kOutlierFraction);
        if (is_planted.back().back()) {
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
    for (size_t v = 0; v < dirty.size(); ++v) {
      for (size_t i = 0; i < is_planted[v].size(); ++i) {
        if (is_planted[v][i]) {
          caught += rd->outlier[v][i] ? 1 : 0;
        } else {
          false_flags += rd->outlier[v][i] ? 1 : 0;
          ++clean_points;
        }
      }
    }
  }
  EXPECT_LE(dirty_err, 1.5 * clean_err) << "clean " << clean_err << " px, with outliers " << dirty_err << " px";
  EXPECT_EQ(caught, planted) << "of " << planted << " planted outliers (5-30 px)";
  EXPECT_LE(false_flags, clean_points / 100) << "of " << clean_points << " clean points";
}

// Per-view Gaussian noise with a per-view sigma (the corner error of a view depends on its square
// size in pixels, blur and tilt: on rendered boards it varies 0.02-0.2 px between views).
std::vector<BoardView> MakeViewsWithViewNoise(int n_views, double min_px, double max_px, std::mt19937_64* rng) {
  auto views = MakeViews(n_views, 0.0, rng);
  std::uniform_real_distribution<double> log_sigma(std::log(min_px), std::log(max_px));
  for (auto& v : views) {
    std::vector<BoardView> one = {v};
    AddPixelNoise(std::exp(log_sigma(*rng)), rng, &one);
    v = one[0];
  }
  return views;
}

// The false-flag rate on data without outliers, seeded Monte Carlo over 12 data sets of 15 views
// (9720 corners) in three regimes: equal noise in every view; a sigma per view drawn
// log-uniformly in 0.05-0.5 px; and noise-free corners under the robust loss (the residuals are
// the solver's numerical noise). Each must stay at or below 1 %; a single global scale with a
// 4 sigma cut flagged 0 %, 7.8 % and 2.3 % of these corners (now 0 %, 0 %, 0 %).
TEST(ZhangTest, CleanDataHasAtMostOneFalseOutlierFlagInAHundredCorners) {
  std::mt19937_64 rng(19);
  struct Regime {
    const char* name;
    int trials;
    std::function<std::vector<BoardView>()> make;
    RobustLoss loss;
  };
  const std::vector<Regime> regimes = {
      {"equal noise 0.3 px", 4, [&] { return MakeViews(15, 0.3, &rng); }, RobustLoss::kNone},
      {"per-view noise 0.05-0.5 px", 6, [&] { return MakeViewsWithViewNoise(15, 0.05, 0.5, &rng); }, RobustLoss::kNone},
      {"noise-free, Cauchy loss", 2, [&] { return MakeViews(15, 0.0, &rng); }, RobustLoss::kCauchy},
  };
  for (const auto& regime : regimes) {
    int flagged = 0, points = 0, noisy_views = 0;
    for (int t = 0; t < regime.trials; ++t) {
      const auto views = regime.make();
      ZhangOptions opt;
      opt.loss = regime.loss;
      opt.compute_covariance = false;
      const auto r = CalibrateZhang(views, 640, 480, opt);
      ASSERT_TRUE(r.has_value()) << r.error().ToString();
      flagged += r->num_outliers;
      noisy_views += r->num_noisy_views;
      for (const auto& v : views) points += static_cast<int>(v.image_points.size());
    }
    std::printf("%-28s %d of %d corners flagged (%.2f %%), %d of %d views noisy\n", regime.name, flagged, points,
                100.0 * flagged / points, noisy_views, 15 * regime.trials);
    EXPECT_LE(flagged, points / 100) << regime.name;
    // Honest views, however different their noise, are not thrown away.
    EXPECT_EQ(noisy_views, 0) << regime.name;
  }
}

TEST(ZhangTest, FlagOutliersJudgesEachPointAgainstTheNoiseOfItsView) {
  // Three views at sigma 0.1 px and one at 1 px (Gaussian squared norms); a 2.5 px point is an
  // outlier in a 0.1 px view and within the noise (2.5 sigma) of the 1 px view.
  std::mt19937_64 rng(20);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sigma_px[4] = {0.1, 0.1, 0.1, 1.0};
  std::vector<std::vector<double>> q(4);
  for (size_t v = 0; v < 4; ++v) {
    for (int i = 0; i < 200; ++i) q[v].push_back(std::pow(sigma_px[v], 2) * (std::pow(n01(rng), 2) + std::pow(n01(rng), 2)));
  }
  q[0].push_back(2.5 * 2.5);
  q[3].push_back(2.5 * 2.5);
  std::vector<std::vector<bool>> flags;
  const int n = FlagOutliers(q, 1e-4, &flags);
  EXPECT_TRUE(flags[0].back());
  EXPECT_FALSE(flags[3].back());
  EXPECT_EQ(n, 1);
}

// A whole bad view (a board that moved during the exposure: every corner off by 1.5 px RMS while
// the other views carry 0.06 px) is invisible to the per-point test, which judges each point
// against its own view's scale. The per-view test flags it, and by default it is left out of
// the final solve, which then equals the calibration without that view.
TEST(ZhangTest, AViewWhoseCornersAreAllNoisyIsFlaggedAndExcluded) {
  constexpr double kGoodPx = 0.06, kBadPx = 1.5;
  constexpr size_t kBad = 4;
  std::mt19937_64 rng(21);
  auto views = MakeViews(15, 0.0, &rng);
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<BoardView> one = {views[v]};
    AddPixelNoise(v == kBad ? kBadPx : kGoodPx, &rng, &one);
    views[v] = one[0];
  }
  std::vector<BoardView> good = views;
  good.erase(good.begin() + static_cast<long>(kBad));
  const auto r = CalibrateZhang(views, 640, 480);
  const auto r_good = CalibrateZhang(good, 640, 480);
  ZhangOptions keep;
  keep.exclude_noisy_views = false;
  const auto r_kept = CalibrateZhang(views, 640, 480, keep);
  ASSERT_TRUE(r.has_value() && r_good.has_value() && r_kept.has_value());
  ASSERT_EQ(r->noisy_view.size(), views.size());
  for (size_t v = 0; v < views.size(); ++v) EXPECT_EQ(r->noisy_view[v], v == kBad) << "view " << v;
  EXPECT_EQ(r->num_noisy_views, 1);
  EXPECT_EQ(r->num_excluded_views, 1);
  EXPECT_GT(r->view_sigma_px[kBad], 10.0 * r->view_sigma_px[0]);
  EXPECT_GT(r->view_rms_px[kBad], 1.0);  // reported, not hidden
  EXPECT_EQ(r->num_residuals, r_good->num_residuals);
  EXPECT_EQ(r->num_parameters, r_good->num_parameters);
  // The estimate is that of the good views alone, and within 3 reported sigmas of the truth.
  const PinholeCamera t = TrueCamera();
  const double truth[4] = {t.fx_px, t.fy_px, t.cx_px, t.cy_px};
  const double est[4] = {r->camera.fx_px, r->camera.fy_px, r->camera.cx_px, r->camera.cy_px};
  const double est_good[4] = {r_good->camera.fx_px, r_good->camera.fy_px, r_good->camera.cx_px, r_good->camera.cy_px};
  const double est_kept[4] = {r_kept->camera.fx_px, r_kept->camera.fy_px, r_kept->camera.cx_px, r_kept->camera.cy_px};
  double z_kept = 0.0;
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(est[i], est_good[i], 1e-6) << i;
    EXPECT_NEAR(est[i], truth[i], 3.0 * r->intrinsics_std[i]) << i;
    z_kept = std::max(z_kept, std::abs(est_kept[i] - truth[i]) / r->intrinsics_std[i]);
  }
  EXPECT_NEAR(r->sigma_px, kGoodPx, 0.1 * kGoodPx);
  // Only flagged: the view stays in, and its noise dominates the fit.
  EXPECT_TRUE(r_kept->noisy_view[kBad]);
  EXPECT_EQ(r_kept->num_excluded_views, 0);
  EXPECT_GT(r_kept->sigma_px, 3.0 * kGoodPx);
  std::printf("bad view sigma %.3f px vs %.3f px; kept in, the intrinsics are off by up to %.1f sigmas\n",
              r->view_sigma_px[kBad], r->view_sigma_px[0], z_kept);
}

// The false-alarm rate of FlagNoisyViews at the defaults (max_z 3.5, min_ratio 8) on 15 views
// whose log noise scales are normal with standard deviation 1 (documented: 3.3e-3 per view), and
// no flag on log-uniform scales over a 10x range or on equal scales; a view 10x noisier than
// closely agreeing views is flagged, one 7x noisier is not (the min_ratio allowance).
TEST(ZhangTest, FlagNoisyViewsFalseAlarmRateMatchesItsDocumentation) {
  constexpr int kSets = 20000, kViews = 15;
  constexpr double kZ = 3.5, kRatio = 8.0;
  std::mt19937_64 rng(22);
  std::normal_distribution<double> log_sigma(std::log(0.1), 1.0);
  int flagged = 0;
  for (int s = 0; s < kSets; ++s) {
    std::vector<double> sigma_px;
    for (int v = 0; v < kViews; ++v) sigma_px.push_back(std::exp(log_sigma(rng)));
    for (const bool f : FlagNoisyViews(sigma_px, kZ, kRatio)) flagged += f ? 1 : 0;
  }
  const double rate = static_cast<double>(flagged) / (kSets * kViews);
  std::printf("FlagNoisyViews false alarms, normal log sigma (sd 1): %d of %d views (%.2e)\n", flagged,
              kSets * kViews, rate);
  EXPECT_GT(rate, 0.7 * 3.3e-3);
  EXPECT_LT(rate, 1.4 * 3.3e-3);
  int flagged_uniform = 0;
  std::uniform_real_distribution<double> log_uniform(std::log(0.05), std::log(0.5));
  for (int s = 0; s < kSets; ++s) {
    std::vector<double> sigma_px;
    for (int v = 0; v < kViews; ++v) sigma_px.push_back(std::exp(log_uniform(rng)));
    for (const bool f : FlagNoisyViews(sigma_px, kZ, kRatio)) flagged_uniform += f ? 1 : 0;
  }
  EXPECT_EQ(flagged_uniform, 0);
  for (const bool f : FlagNoisyViews(std::vector<double>(kViews, 0.1), kZ, kRatio)) EXPECT_FALSE(f);
  std::vector<double> close(kViews, 0.1);
  for (int v = 0; v < kViews; ++v) close[static_cast<size_t>(v)] *= 1.0 + 0.01 * v;
  close[3] = 1.1;
  close[7] = 0.75;
  const auto f = FlagNoisyViews(close, kZ, kRatio);
  EXPECT_TRUE(f[3]);
  EXPECT_FALSE(f[7]);
  EXPECT_FALSE(f[0]);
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
