#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hpt/calib/camera_tool.h"
#include "hpt/calib/hand_eye_tool.h"
#include "hpt/calib/pivot_tool.h"
#include "hpt/calib/psvs_tool.h"
#include "hpt/calib/tool_io.h"
#include "hpt/core/config.h"
#include "hpt/testing/env.h"

namespace hpt::calib {
namespace {

namespace fs = std::filesystem;

PinholeCamera SynthCamera() {
  PinholeCamera c;
  c.fx_px = 812.0;
  c.fy_px = 798.0;
  c.cx_px = 324.5;
  c.cy_px = 236.0;
  c.distortion = {-0.21, 0.09, 0.0012, -0.0007, 0.0};
  return c;
}

CameraToolOptions CameraOptionsFor(const fs::path& dir) {
  CameraToolOptions o;
  o.images_dir = dir / "images";
  o.out_yaml = dir / "camera.yaml";
  o.out_plot = dir / "camera.png";
  return o;
}

fs::path MakeCameraSet(int views) {
  const fs::path dir = hpt::testing::MakeTempDir();
  EXPECT_TRUE(SynthesizeCameraDataset(dir / "images", SynthCamera(), {}, views, 5, {}).has_value());
  fs::remove(dir / "images" / "truth.yaml");
  return dir;
}

TEST(CameraToolTest, ARenderedFolderCalibratesAndTheWrittenFileLoadsBackNearTheTruth) {
  const fs::path dir = MakeCameraSet(8);
  const auto r = RunCameraCalibration(CameraOptionsFor(dir));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_TRUE(fs::exists(dir / "camera.png"));
  const auto cam = ReadCameraYaml(dir / "camera.yaml");
  ASSERT_TRUE(cam.has_value()) << cam.error().ToString();
  EXPECT_NEAR(cam->fx_px, 812.0, 0.5);
  EXPECT_NEAR(cam->cy_px, 236.0, 0.5);
  EXPECT_NEAR(cam->distortion[0], -0.21, 0.01);
  EXPECT_NE(r->text.find("8 views used"), std::string::npos) << r->text;
}

// Boards printed without a margin that fill the image (7x5 on 640x480): the default detector
// finds all of them by falling back to OpenCV's, the report and the file say so, the estimate is
// near the truth; the template detector alone finds none (the old default).
TEST(CameraToolTest, TheDefaultCalibratesFromMarginLessBoardsAndReportsTheFallback) {
  const fs::path dir = hpt::testing::MakeTempDir();
  const ChessboardSpec board{7, 5, 25.0};
  RenderOptions render;
  render.margin_squares = 0.0;
  ASSERT_TRUE(SynthesizeCameraDataset(dir / "images", SynthCamera(), board, 12, 6, render, true).has_value());
  fs::remove(dir / "images" / "truth.yaml");
  CameraToolOptions opt = CameraOptionsFor(dir);
  opt.board = board;
  EXPECT_EQ(opt.detector, CornerDetector::kAuto);
  const auto r = RunCameraCalibration(opt);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_EQ(r->used.size(), 12u);
  EXPECT_NE(r->text.find("(auto detector): 12 views used"), std::string::npos) << r->text;
  EXPECT_NE(r->text.find("boards found by template 0, opencv 12, opencv_sb 0; template found no board in 12"),
            std::string::npos)
      << r->text;
  EXPECT_NEAR(r->result.camera.fx_px, 812.0, 1.0);
  EXPECT_NEAR(r->result.camera.cx_px, 324.5, 1.0);
  cv::FileStorage fs((dir / "camera.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<std::string>(fs["detector"]), "auto");
  std::vector<std::string> view_detectors;
  fs["view_detectors"] >> view_detectors;
  EXPECT_EQ(view_detectors, std::vector<std::string>(12, "opencv"));
  fs.release();

  opt.detector = CornerDetector::kTemplate;
  const auto t = RunCameraCalibration(opt);
  ASSERT_FALSE(t.has_value());
  EXPECT_NE(t.error().message.find("board found in 0 of 12 images"), std::string::npos) << t.error().message;
}

// One image warped non-rigidly (a smooth 1.5 px displacement field, as from a board that moved
// or bent during the exposure): every corner of that view is off, the per-point test cannot see
// it, the per-view test flags it; the report and the YAML name it and it is left out.
TEST(CameraToolTest, AWarpedImageIsReportedAsANoisyViewAndExcluded) {
  const fs::path dir = MakeCameraSet(8);
  const fs::path warped = dir / "images" / "view_03.png";
  const cv::Mat img = cv::imread(warped.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  cv::Mat map_x(img.size(), CV_32F), map_y(img.size(), CV_32F);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      map_x.at<float>(y, x) = static_cast<float>(x + 1.5 * std::sin(2.0 * kPi * y / 37.0));
      map_y.at<float>(y, x) = static_cast<float>(y + 1.5 * std::cos(2.0 * kPi * x / 43.0));
    }
  }
  cv::Mat out;
  cv::remap(img, out, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  ASSERT_TRUE(cv::imwrite(warped.string(), out));
  const auto r = RunCameraCalibration(CameraOptionsFor(dir));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_EQ(r->used.size(), 8u);
  EXPECT_EQ(r->result.num_noisy_views, 1);
  EXPECT_EQ(r->result.num_excluded_views, 1);
  EXPECT_NE(r->text.find("1 noisy view(s) excluded"), std::string::npos) << r->text;
  EXPECT_NE(r->text.find("view_03.png (sigma"), std::string::npos) << r->text;
  EXPECT_NEAR(r->result.camera.fx_px, 812.0, 0.5);
  EXPECT_NEAR(r->result.camera.cy_px, 236.0, 0.5);
  cv::FileStorage fs((dir / "camera.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  std::vector<std::string> noisy;
  fs["noisy_views"] >> noisy;
  EXPECT_EQ(noisy, std::vector<std::string>{"view_03.png"});
  EXPECT_EQ(static_cast<int>(fs["num_excluded_views"]), 1);
  std::vector<double> view_sigma_px;
  fs["view_sigma_px"] >> view_sigma_px;
  EXPECT_EQ(view_sigma_px.size(), 8u);
  std::printf("%s", r->text.c_str());
}

TEST(CameraToolTest, ABoardThatCannotFillTheImageIsRefusedNamingItsSize) {
  const fs::path dir = hpt::testing::MakeTempDir();
  const auto r = SynthesizeCameraDataset(dir / "images", SynthCamera(), {}, 3, 6, {}, true);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("9x6 board cannot fill a 640x480 image"), std::string::npos) << r.error().message;
}

TEST(CameraToolTest, AViewWithoutABoardIsSkippedAndCounted) {
  const fs::path dir = MakeCameraSet(5);
  cv::imwrite((dir / "images" / "view_99.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  const auto r = RunCameraCalibration(CameraOptionsFor(dir));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_EQ(r->skipped.size(), 1u);
  EXPECT_EQ(r->skipped[0], "view_99.png");
}

TEST(CameraToolTest, AnUnreadableImageIsNamedAndNothingIsWritten) {
  const fs::path dir = MakeCameraSet(4);
  std::ofstream(dir / "images" / "broken.png") << "not a png";
  const auto r = RunCameraCalibration(CameraOptionsFor(dir));
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIoError);
  EXPECT_NE(r.error().message.find("broken.png"), std::string::npos) << r.error().message;
  EXPECT_FALSE(fs::exists(dir / "camera.yaml"));
  EXPECT_FALSE(fs::exists(dir / "camera.png"));
}

TEST(CameraToolTest, MismatchedImageSizesAreRefusedNamingBothImages) {
  const fs::path dir = MakeCameraSet(4);
  cv::imwrite((dir / "images" / "view_50.png").string(), cv::Mat(240, 320, CV_8U, cv::Scalar(128)));
  const auto r = RunCameraCalibration(CameraOptionsFor(dir));
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("view_50.png is 320x240"), std::string::npos) << r.error().message;
  EXPECT_FALSE(fs::exists(dir / "camera.yaml"));
}

TEST(CameraToolTest, TooFewViewsWithABoardAreRefusedWithTheCounts) {
  const fs::path dir = MakeCameraSet(2);
  cv::imwrite((dir / "images" / "view_98.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  const auto r = RunCameraCalibration(CameraOptionsFor(dir));
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("board found in 2 of 3 images (1 skipped), at least 3"), std::string::npos)
      << r.error().message;
  EXPECT_FALSE(fs::exists(dir / "camera.yaml"));
}

TEST(CameraToolTest, AMissingFolderIsNotFound) {
  CameraToolOptions o;
  o.images_dir = "/nonexistent/folder";
  const auto r = RunCameraCalibration(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
}

TEST(HandEyeToolTest, ARenderedStationSetRecoversTheHandEyeTransform) {
  const fs::path dir = hpt::testing::MakeTempDir();
  ASSERT_TRUE(SynthesizeHandEyeDataset(dir, 10, 3).has_value());
  HandEyeToolOptions o;
  o.poses_csv = dir / "poses.csv";
  o.images_dir = dir;
  o.camera_yaml = dir / "camera.yaml";
  o.solver.noise.robot_rotation_rad = 0.0005;
  o.solver.noise.robot_translation = 0.1;
  o.solver.noise.pixel_px = 0.03;
  o.out_yaml = dir / "hand_eye.yaml";
  o.out_plot = dir / "hand_eye.png";
  const auto r = RunHandEyeCalibration(o);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_LT((r->result.X_F_C.translation() - Eigen::Vector3d(80, -20, 40)).norm(), 0.5);
  EXPECT_TRUE(fs::exists(dir / "hand_eye.yaml"));
  EXPECT_TRUE(fs::exists(dir / "hand_eye.png"));
}

TEST(HandEyeToolTest, ADegeneratePoseSetIsRefusedAndNothingIsWritten) {
  const fs::path dir = hpt::testing::MakeTempDir();
  // Robot rotating about z only: the hand-eye transform is not determined.
  std::string csv;
  for (int i = 0; i < 5; ++i) {
    const Pose X_W_F = MakePose(RotationExp(Eigen::Vector3d(0, 0, 0.3 * i)), Eigen::Vector3d(100.0 * i, 0, 500));
    const Pose X_C_B = MakePose(RotationExp(Eigen::Vector3d(0, 0, -0.3 * i)), Eigen::Vector3d(0, 0, 400));
    csv += FormatPose(X_W_F) + "," + FormatPose(X_C_B) + "\n";
  }
  ASSERT_TRUE(WriteFileAtomically(dir / "poses.csv", csv).has_value());
  HandEyeToolOptions o;
  o.poses_csv = dir / "poses.csv";
  o.out_yaml = dir / "hand_eye.yaml";
  const auto r = RunHandEyeCalibration(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("degenerate"), std::string::npos) << r.error().message;
  EXPECT_FALSE(fs::exists(dir / "hand_eye.yaml"));
}

TEST(HandEyeToolTest, ABadCsvFieldNamesTheLineAndColumn) {
  const fs::path dir = hpt::testing::MakeTempDir();
  ASSERT_TRUE(WriteFileAtomically(dir / "poses.csv", "1,2,3,0,0,0,1,2,3,0,0,0\n1,2,x3,0,0,0,1,2,3,0,0,0\n").has_value());
  HandEyeToolOptions o;
  o.poses_csv = dir / "poses.csv";
  o.out_yaml = dir / "hand_eye.yaml";
  const auto r = RunHandEyeCalibration(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("poses.csv:2: column 3 'x3'"), std::string::npos) << r.error().message;
}

TEST(PivotToolTest, ASyntheticSetGivesTheTipAndThePapersAveragingBesideIt) {
  const fs::path dir = hpt::testing::MakeTempDir();
  ASSERT_TRUE(SynthesizePivotDataset(dir, 100, 4).has_value());
  PivotToolOptions o;
  o.poses_csv = dir / "poses.csv";
  o.pattern_csv = dir / "pattern.csv";
  o.out_yaml = dir / "pivot.yaml";
  o.out_plot = dir / "pivot.png";
  const auto r = RunPivotCalibration(o);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_LT((r->result.p_G_mm - Eigen::Vector3d(1.2, -0.8, -160.0)).norm(), 1.5);
  ASSERT_TRUE(r->paper.has_value());
  EXPECT_TRUE(fs::exists(dir / "pivot.yaml"));
  EXPECT_NE(r->text.find("paper's averaging"), std::string::npos);
}

TEST(PivotToolTest, TooFewFieldsNameTheLine) {
  const fs::path dir = hpt::testing::MakeTempDir();
  ASSERT_TRUE(WriteFileAtomically(dir / "poses.csv", "1,2,3,0,0\n").has_value());
  PivotToolOptions o;
  o.poses_csv = dir / "poses.csv";
  o.out_yaml = dir / "pivot.yaml";
  const auto r = RunPivotCalibration(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("poses.csv:1: 5 fields"), std::string::npos) << r.error().message;
  EXPECT_FALSE(fs::exists(dir / "pivot.yaml"));
}

}  // namespace
}  // namespace hpt::calib

namespace hpt::calib {
namespace {

// The vision chain's loader reads the written file, and triangulation with it beats the
// uncalibrated nominal file against the truth.
TEST(PsvsToolTest, TheWrittenFileLoadsIntoTheVisionModelAndTriangulatesBetterThanTheNominal) {
  const std::filesystem::path dir = hpt::testing::MakeTempDir();
  ASSERT_TRUE(SynthesizePsvsDataset(dir, 6).has_value());
  const auto r = RunPsvsCalibration({dir / "corners.csv", dir / "nominal.yaml", dir / "psvs.yaml", dir / "psvs.png"});
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  const auto calibrated = models::LoadPsvsCalibration(dir / "psvs.yaml");
  const auto nominal = models::LoadPsvsCalibration(dir / "nominal.yaml");
  const auto truth = models::LoadPsvsCalibration(dir / "truth.yaml");
  ASSERT_TRUE(calibrated.has_value() && nominal.has_value() && truth.has_value()) << calibrated.error().ToString();
  const auto cal = models::PsvsCamera::Create(*calibrated), nom = models::PsvsCamera::Create(*nominal),
             tru = models::PsvsCamera::Create(*truth);
  ASSERT_TRUE(cal.has_value() && nom.has_value() && tru.has_value());
  double err_cal = 0, err_nom = 0;
  int n = 0;
  for (double x = -40; x <= 40; x += 20) {
    for (double z = 450; z <= 650; z += 100) {
      const Eigen::Vector3d p(x, 10.0, z);
      const auto px = tru->ProjectDistorted(p);
      ASSERT_TRUE(px.has_value());
      for (const auto* cam : {&*cal, &*nom}) {
        const auto ir = cam->Undistort(px->right_px), il = cam->Undistort(px->left_px);
        ASSERT_TRUE(ir && il);
        const auto q = cam->Triangulate({*ir, *il});
        ASSERT_TRUE(q.has_value());
        (cam == &*cal ? err_cal : err_nom) += (*q - p).norm();
      }
      ++n;
    }
  }
  std::printf("mean 3-D error: calibrated %.3f mm, nominal %.3f mm\n", err_cal / n, err_nom / n);
  // At 0.3 px corner noise and boards that both views see (central field only) the focal length
  // is known to ~0.5%, which bounds the depth accuracy; the gain over the nominal file is ~8x.
  EXPECT_LT(err_cal, 0.2 * err_nom);
}

}  // namespace
}  // namespace hpt::calib
