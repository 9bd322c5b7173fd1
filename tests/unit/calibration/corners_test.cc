#include "hpt/calib/chessboard_corners.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "hpt/calib/synthetic_board.h"

namespace hpt::calib {
namespace {

PinholeCamera Camera() {
  PinholeCamera c;
  c.fx_px = 812.0;
  c.fy_px = 798.0;
  c.cx_px = 324.5;
  c.cy_px = 236.0;
  c.distortion = {-0.21, 0.09, 0.0012, -0.0007, 0.0};
  return c;
}

const ChessboardSpec kBoard{9, 6, 25.0};

double MinSquarePx(const std::vector<Eigen::Vector2d>& truth) {
  double m = 1e300;
  for (int j = 0; j < kBoard.rows; ++j)
    for (int i = 0; i + 1 < kBoard.cols; ++i)
      m = std::min(m, (truth[static_cast<size_t>(j * kBoard.cols + i + 1)] - truth[static_cast<size_t>(j * kBoard.cols + i)]).norm());
  return m;
}

// Errors of detected corners against the truth, allowing the board's 180 deg symmetric ordering.
std::vector<double> Errors(const std::vector<Eigen::Vector2d>& det, const std::vector<Eigen::Vector2d>& truth) {
  std::vector<double> direct, flipped;
  const size_t n = truth.size();
  for (size_t k = 0; k < n; ++k) {
    direct.push_back((det[k] - truth[k]).norm());
    flipped.push_back((det[k] - truth[n - 1 - k]).norm());
  }
  return *std::max_element(direct.begin(), direct.end()) < *std::max_element(flipped.begin(), flipped.end()) ? direct : flipped;
}

struct Score {
  double rms = 0, max = 0;
  int found = 0;
};

Score RunDetector(CornerDetector det, double blur_px, int views, std::uint64_t seed, bool subpixel = true) {
  std::mt19937_64 rng(seed);
  RandomViewOptions vo;
  vo.min_distance_mm = 300.0;
  vo.max_distance_mm = 420.0;
  vo.max_tilt_deg = 35.0;
  const auto poses = RandomBoardPoses(Camera(), kBoard, views, vo, &rng);
  const auto truth = ProjectViews(Camera(), kBoard, poses);
  Score s;
  double ssq = 0;
  int n = 0;
  for (size_t v = 0; v < poses.size(); ++v) {
    EXPECT_GE(MinSquarePx(truth[v].image_points), 40.0 * 0.8);
    RenderOptions ro;
    ro.blur_sigma_px = blur_px;
    ro.noise_dn = 2.0;
    ro.seed = seed * 100 + v;
    const cv::Mat img = RenderBoard(Camera(), kBoard, poses[v], ro);
    CornerOptions co;
    co.detector = det;
    co.refine_subpixel = subpixel;
    const auto r = DetectChessboard(img, co);
    EXPECT_TRUE(r.has_value());
    if (!r.has_value() || !r->has_value()) continue;
    ++s.found;
    for (double e : Errors(**r, truth[v].image_points)) {
      ssq += e * e;
      ++n;
      s.max = std::max(s.max, e);
    }
  }
  s.rms = n > 0 ? std::sqrt(ssq / n) : 1e9;
  return s;
}

// Squares >= 40 px (a 20% margin for foreshortening), blur 0.5 and 1 px, 2 DN noise.
TEST(CornersTest, TheTemplateAndTheClassicOpenCvDetectorLocateRenderedCornersToFiveHundredthsOfAPixel) {
  constexpr double kRmsPx = 0.05, kMaxPx = 0.15;
  constexpr int kViews = 8;
  const char* names[2] = {"template (paper) + cornerSubPix", "findChessboardCorners+cornerSubPix"};
  for (double blur : {0.5, 1.0}) {
    for (int d = 0; d < 2; ++d) {
      const Score s = RunDetector(static_cast<CornerDetector>(d), blur, kViews, 41);
      std::printf("blur %.1f px, %-36s found %d/%d, RMS %.4f px, max %.4f px\n", blur, names[d], s.found, kViews, s.rms, s.max);
      EXPECT_EQ(s.found, kViews) << names[d];
      EXPECT_LE(s.rms, kRmsPx) << names[d];
      EXPECT_LE(s.max, kMaxPx) << names[d];
    }
    const Score raw = RunDetector(CornerDetector::kTemplate, blur, kViews, 41, false);
    std::printf("blur %.1f px, %-36s found %d/%d, RMS %.4f px, max %.4f px\n", blur, "template cluster peaks (no subpixel)",
                raw.found, kViews, raw.rms, raw.max);
    EXPECT_EQ(raw.found, kViews);
    EXPECT_LE(raw.rms, 1.0);
  }
}

// findChessboardCornersSB (CALIB_CB_ACCURACY) on the same images measures 0.15-0.17 px RMS and
// up to 0.53 px: it does not meet the 0.05 px bound; this guards against regressions only.
TEST(CornersTest, TheSectorBasedOpenCvDetectorFindsEveryBoardToAFewTenthsOfAPixel) {
  constexpr int kViews = 8;
  for (double blur : {0.5, 1.0}) {
    const Score s = RunDetector(CornerDetector::kOpenCvSectorBased, blur, kViews, 41);
    std::printf("blur %.1f px, %-36s found %d/%d, RMS %.4f px, max %.4f px\n", blur, "findChessboardCornersSB", s.found,
                kViews, s.rms, s.max);
    EXPECT_EQ(s.found, kViews);
    EXPECT_LE(s.rms, 0.25);
    EXPECT_LE(s.max, 0.7);
  }
}

TEST(CornersTest, AnImageWithoutABoardYieldsNoCorners) {
  cv::Mat img(480, 640, CV_8U, cv::Scalar(120));
  for (int d = 0; d < 3; ++d) {
    CornerOptions co;
    co.detector = static_cast<CornerDetector>(d);
    const auto r = DetectChessboard(img, co);
    ASSERT_TRUE(r.has_value());
    EXPECT_FALSE(r->has_value());
  }
}

TEST(CornersTest, AnEmptyImageIsAnError) {
  const auto r = DetectChessboard(cv::Mat(), {});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace hpt::calib
