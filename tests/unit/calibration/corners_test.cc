#include "hpt/calib/chessboard_corners.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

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

// Error vectors (detected - truth) of detected corners, allowing the board's 180 deg symmetric
// ordering (the one with the smaller largest error).
std::vector<Eigen::Vector2d> ErrorVectors(const std::vector<Eigen::Vector2d>& det, const std::vector<Eigen::Vector2d>& truth) {
  std::vector<Eigen::Vector2d> direct, flipped;
  double max_direct = 0, max_flipped = 0;
  const size_t n = truth.size();
  for (size_t k = 0; k < n; ++k) {
    direct.push_back(det[k] - truth[k]);
    flipped.push_back(det[k] - truth[n - 1 - k]);
    max_direct = std::max(max_direct, direct.back().norm());
    max_flipped = std::max(max_flipped, flipped.back().norm());
  }
  return max_direct < max_flipped ? direct : flipped;
}

struct Score {
  double rms = 0, max = 0;
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();  ///< Mean error vector (detected - truth), px.
  double rms_unbiased = 0;                          ///< RMS after removing the bias, px.
  int found = 0;
};

// Rendered views of kBoard with their true corners, drawn once and shared by every detector run.
struct RenderedViews {
  std::vector<BoardView> truth;
  std::vector<cv::Mat> images;
};

RenderedViews RenderViews(double blur_px, int views, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  RandomViewOptions vo;
  vo.min_distance_mm = 300.0;
  vo.max_distance_mm = 420.0;
  vo.max_tilt_deg = 35.0;
  const auto poses = RandomBoardPoses(Camera(), kBoard, views, vo, &rng);
  RenderedViews out;
  out.truth = ProjectViews(Camera(), kBoard, poses);
  for (size_t v = 0; v < poses.size(); ++v) {
    EXPECT_GE(MinSquarePx(out.truth[v].image_points), 40.0 * 0.8);
    RenderOptions ro;
    ro.blur_sigma_px = blur_px;
    ro.noise_dn = 2.0;
    ro.seed = seed * 100 + v;
    out.images.push_back(RenderBoard(Camera(), kBoard, poses[v], ro));
  }
  return out;
}

Score RunDetector(CornerDetector det, const RenderedViews& views, bool subpixel) {
  Score s;
  std::vector<Eigen::Vector2d> err;
  for (size_t v = 0; v < views.images.size(); ++v) {
    CornerOptions co;
    co.detector = det;
    co.refine_subpixel = subpixel;
    const auto r = DetectChessboard(views.images[v], co);
    EXPECT_TRUE(r.has_value());
    if (!r.has_value() || !r->has_value()) continue;
    ++s.found;
    for (const auto& e : ErrorVectors(**r, views.truth[v].image_points)) err.push_back(e);
  }
  if (err.empty()) {
    s.rms = s.rms_unbiased = s.max = 1e9;
    return s;
  }
  double ssq = 0;
  for (const auto& e : err) {
    ssq += e.squaredNorm();
    s.max = std::max(s.max, e.norm());
    s.bias += e / static_cast<double>(err.size());
  }
  double ssq_unbiased = 0;
  for (const auto& e : err) ssq_unbiased += (e - s.bias).squaredNorm();
  s.rms = std::sqrt(ssq / static_cast<double>(err.size()));
  s.rms_unbiased = std::sqrt(ssq_unbiased / static_cast<double>(err.size()));
  return s;
}

void Print(double blur, const char* name, const Score& s, int views) {
  std::printf("blur %.1f px  %-44s found %d/%d  RMS %.4f  max %.4f  bias (%+.4f, %+.4f)  RMS-bias %.4f px\n", blur,
              name, s.found, views, s.rms, s.max, s.bias.x(), s.bias.y(), s.rms_unbiased);
}

constexpr const char* kNames[3] = {"template (paper)", "findChessboardCorners", "findChessboardCornersSB"};

// The bound on rendered boards (squares >= 40 px, a 20% margin for foreshortening; blur
// 0.5 and 1 px; 2 DN noise) for every selectable detector: the paper's template detector,
// findChessboardCorners and findChessboardCornersSB, each followed by the cornerSubPix
// refinement with the window from the square size (the detectors' default). The raw output of
// each detector is printed beside it. findChessboardCornersSB's own corners miss the bound
// (0.145-0.165 px RMS), and not by a constant offset (which a wrong pixel-centre convention in the
// truth would give): removing the mean error vector leaves their RMS almost unchanged.
void CheckEveryDetector(double blur) {
  constexpr double kRmsPx = 0.05, kMaxPx = 0.15;
  constexpr int kViews = 8;
  const RenderedViews views = RenderViews(blur, kViews, 41);
  for (int d = 0; d < 3; ++d) {
    const auto det = static_cast<CornerDetector>(d);
    const Score raw = RunDetector(det, views, false);
    Print(blur, (std::string(kNames[d]) + ", raw").c_str(), raw, kViews);
    const Score s = RunDetector(det, views, true);
    Print(blur, (std::string(kNames[d]) + " + cornerSubPix").c_str(), s, kViews);
    EXPECT_EQ(raw.found, kViews) << kNames[d];
    EXPECT_EQ(s.found, kViews) << kNames[d];
    EXPECT_LE(s.rms, kRmsPx) << kNames[d] << " blur " << blur;
    EXPECT_LE(s.max, kMaxPx) << kNames[d] << " blur " << blur;
    // The truth convention (pixel centres at integer coordinates, each pixel the mean over
    // [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5]) leaves no constant offset in the refined corners.
    EXPECT_LE(s.bias.norm(), 0.01) << kNames[d];
    if (det == CornerDetector::kOpenCvSectorBased) {
      EXPECT_LE(raw.bias.norm(), 0.03);
      EXPECT_GE(raw.rms_unbiased, 0.9 * raw.rms);
      EXPECT_LE(raw.rms, 0.3);
    }
  }
}

TEST(CornersTest, EverySelectableDetectorLocatesHalfPixelBlurredCornersToFiveHundredthsOfAPixel) {
  CheckEveryDetector(0.5);
}

TEST(CornersTest, EverySelectableDetectorLocatesOnePixelBlurredCornersToFiveHundredthsOfAPixel) {
  CheckEveryDetector(1.0);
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

// A 7x5 board printed without a light margin that fills the 640x480 image (every border pixel
// sees its squares): the paper's template detector needs the margin (its dark outer squares merge
// with the image border) and finds none of 15; the default, kAuto, finds all 15 through
// findChessboardCorners, says so, and locates the corners as accurately as on boards with a margin.
TEST(CornersTest, TheDefaultFindsMarginLessBoardsThatFillTheImageByFallingBack) {
  constexpr int kViews = 15;
  const ChessboardSpec board{7, 5, 25.0};
  std::mt19937_64 rng(43);
  RandomViewOptions vo;
  vo.fill_image = true;
  vo.min_distance_mm = 215.0;
  vo.max_distance_mm = 240.0;
  vo.max_tilt_deg = 10.0;
  vo.max_spin_deg = 3.0;
  vo.centre_spread = 0.03;
  vo.margin_px = 15.0;
  const auto poses = RandomBoardPoses(Camera(), board, kViews, vo, &rng);
  const auto truth = ProjectViews(Camera(), board, poses);
  int by_template = 0, by_auto = 0, by_auto_opencv = 0;
  double ssq = 0.0;
  int n = 0;
  for (size_t v = 0; v < poses.size(); ++v) {
    RenderOptions ro;
    ro.margin_squares = 0.0;
    ro.seed = 4300 + v;
    const cv::Mat img = RenderBoard(Camera(), board, poses[v], ro);
    CornerOptions co;
    co.cols = board.cols;
    co.rows = board.rows;
    EXPECT_EQ(co.detector, CornerDetector::kAuto);
    const auto found = FindChessboard(img, co);
    ASSERT_TRUE(found.has_value()) << found.error().ToString();
    co.detector = CornerDetector::kTemplate;
    const auto templ = DetectChessboard(img, co);
    ASSERT_TRUE(templ.has_value());
    by_template += templ->has_value() ? 1 : 0;
    if (!found->has_value()) continue;
    ++by_auto;
    by_auto_opencv += (*found)->detector == CornerDetector::kOpenCv ? 1 : 0;
    for (const auto& e : ErrorVectors((*found)->corners, truth[v].image_points)) {
      ssq += e.squaredNorm();
      ++n;
    }
  }
  const double rms = n > 0 ? std::sqrt(ssq / n) : 1e9;
  std::printf("margin-less boards filling the image: template %d/%d, auto %d/%d (%d by opencv), RMS %.4f px\n",
              by_template, kViews, by_auto, kViews, by_auto_opencv, rms);
  EXPECT_EQ(by_template, 0);
  EXPECT_EQ(by_auto, kViews);
  EXPECT_EQ(by_auto_opencv, kViews);
  EXPECT_LE(rms, 0.05);
}

TEST(CornersTest, DetectorNamesRoundTripAndAnUnknownNameIsRefusedNamingIt) {
  for (const auto d : {CornerDetector::kAuto, CornerDetector::kTemplate, CornerDetector::kOpenCv,
                       CornerDetector::kOpenCvSectorBased}) {
    const auto parsed = ParseCornerDetector(CornerDetectorName(d));
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, d);
  }
  const auto bad = ParseCornerDetector("harris");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("'harris'"), std::string::npos) << bad.error().message;
}

TEST(CornersTest, AnEmptyImageIsAnError) {
  const auto r = DetectChessboard(cv::Mat(), {});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace hpt::calib
