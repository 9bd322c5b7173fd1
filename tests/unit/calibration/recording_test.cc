// Calibration input from a recorded session written by the recorder's own SessionRecorder and
// read back through its typed reading API (McapReader + CDR decoding).
#include "hpt/calib/recording_input.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "hpt/calib/camera_tool.h"
#include "hpt/calib/hand_eye_tool.h"
#include "hpt/testing/env.h"

namespace hpt::calib {
namespace {

namespace fs = std::filesystem;

Pose ReadPose(const fs::path& yaml, const char* key) {
  cv::FileStorage f(yaml.string(), cv::FileStorage::READ);
  cv::Mat M;
  f[key] >> M;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = M.at<double>(r, c);
    t(r) = M.at<double>(r, 3);
  }
  return MakePose(R, t);
}

TEST(RecordingInputTest, RobotPosesAreInterpolatedAtTheImageInstantAndFarImagesGetNone) {
  const fs::path path = hpt::testing::MakeTempDir() / "interp.mcap";
  const Pose A = MakePose(RotationExp(Eigen::Vector3d(0.1, 0.2, -0.3)), Eigen::Vector3d(500, -100, 300));
  const Pose B = MakePose(RotationExp(Eigen::Vector3d(0.1, 0.2, -0.3)) * RotationExp(Eigen::Vector3d(0, 0, 0.2)),
                          Eigen::Vector3d(510, -100, 290));
  {
    auto w = RecordingWriter::Create(path, {});
    ASSERT_TRUE(w.has_value()) << w.error().ToString();
    cv::Mat img(480, 640, CV_8UC1);
    cv::randu(img, 0, 255);
    ASSERT_TRUE((*w)->AddRobotState(1'000'000'000, 0, A, 1'000'000'000));
    ASSERT_TRUE((*w)->AddRobotState(1'010'000'000, 1, B, 1'010'000'000));
    ASSERT_TRUE((*w)->AddImage(1'002'500'000, 7, img, 1'002'600'000));   // a quarter of the way
    ASSERT_TRUE((*w)->AddImage(1'045'000'000, 8, img, 1'045'100'000));   // 35 ms after the last state
    ASSERT_TRUE((*w)->Close());
  }
  std::vector<RecordedImage> got;
  RecordingScan scan;
  ASSERT_TRUE(ForEachRecordedImage(path, {}, [&](const RecordedImage& r) {
    got.push_back(r);
    return Ok();
  }, &scan));
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(scan.robot_states, 2);
  EXPECT_EQ(scan.images_without_pose, 1);
  EXPECT_EQ(got[0].name, "hpt/vision/complex_image_vga#7");
  ASSERT_TRUE(got[0].X_W_F.has_value());
  const Pose& X = *got[0].X_W_F;
  EXPECT_LT((X.translation() - Eigen::Vector3d(502.5, -100, 297.5)).norm(), 1e-9);
  const Eigen::Matrix3d expected = A.linear() * RotationExp(Eigen::Vector3d(0, 0, 0.05));
  EXPECT_LT(RotationAngleBetween(X.linear(), expected), 1e-9);
  EXPECT_FALSE(got[1].X_W_F.has_value());
  EXPECT_EQ(got[0].image.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(got[0].image, got[1].image, cv::NORM_INF), 0.0);
  // A wider gap accepts the second image (nearest state 35 ms before, none after: still none).
  RecordingInputOptions wide;
  wide.max_robot_gap_ns = 50'000'000;
  int with_pose = 0;
  ASSERT_TRUE(ForEachRecordedImage(path, wide, [&](const RecordedImage& r) {
    with_pose += r.X_W_F.has_value() ? 1 : 0;
    return Ok();
  }));
  EXPECT_EQ(with_pose, 1);
}

TEST(RecordingInputTest, HandEyeAndCameraCalibrationRunOnARecordedSession) {
  const fs::path dir = hpt::testing::MakeTempDir();
  const fs::path mcap = dir / "session.mcap";
  const auto info = SynthesizeHandEyeRecording(mcap, 12, 3);
  ASSERT_TRUE(info.has_value()) << info.error().ToString();
  EXPECT_EQ(info->stations, 12);
  EXPECT_EQ(info->images, 14);

  HandEyeToolOptions he;
  he.recording = mcap;
  he.camera_yaml = dir / "camera.yaml";
  he.solver.noise.robot_rotation_rad = 0.0005;
  he.solver.noise.robot_translation = 0.1;
  he.solver.noise.pixel_px = 0.03;
  he.out_yaml = dir / "hand_eye.yaml";
  he.out_plot = dir / "hand_eye.png";
  const auto r = RunHandEyeCalibration(he);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  std::fputs(r->text.c_str(), stdout);
  EXPECT_EQ(r->used.size(), 12u);
  EXPECT_EQ(r->skipped.size(), 1u);       // the frame without a board
  EXPECT_EQ(r->without_pose.size(), 1u);  // the frame before the first robot state
  const Pose X_F_C = ReadPose(dir / "truth.yaml", "X_F_C");
  EXPECT_LT(RadToDeg(RotationAngleBetween(r->result.X_F_C.linear(), X_F_C.linear())), 0.05);
  EXPECT_LT((r->result.X_F_C.translation() - X_F_C.translation()).norm(), 0.5);
  EXPECT_TRUE(fs::exists(he.out_yaml));
  EXPECT_EQ(ReadPose(he.out_yaml, "X_F_C").translation().size(), 3);

  CameraToolOptions cam;
  cam.recording = mcap;
  cam.out_yaml = dir / "camera_out.yaml";
  const auto c = RunCameraCalibration(cam);
  ASSERT_TRUE(c.has_value()) << c.error().ToString();
  EXPECT_EQ(c->used.size(), 13u);  // every board frame, with or without a robot state
  EXPECT_EQ(c->skipped.size(), 1u);
  EXPECT_NEAR(c->result.camera.fx_px, 812.0, 2.0);
  EXPECT_NEAR(c->result.camera.cy_px, 236.0, 2.0);
}

TEST(RecordingInputTest, AMissingFileAndAMissingTopicAreClearErrorsAndWriteNothing) {
  const fs::path dir = hpt::testing::MakeTempDir();
  HandEyeToolOptions he;
  he.recording = dir / "absent.mcap";
  he.camera_yaml = dir / "camera.yaml";
  he.out_yaml = dir / "hand_eye.yaml";
  ASSERT_TRUE(WriteCameraYaml(he.camera_yaml, PinholeCamera{}));
  const auto r = RunHandEyeCalibration(he);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("absent.mcap"), std::string::npos) << r.error().message;

  const fs::path mcap = dir / "robot_only.mcap";
  {
    auto w = RecordingWriter::Create(mcap, {});
    ASSERT_TRUE(w.has_value());
    ASSERT_TRUE((*w)->AddRobotState(1, 0, Pose::Identity(), 1));
    ASSERT_TRUE((*w)->Close());
  }
  CameraToolOptions cam;
  cam.recording = mcap;
  cam.recording_input.image_topic = "hpt/vision/complex_image_sxga";
  cam.out_yaml = dir / "camera_out.yaml";
  const auto c = RunCameraCalibration(cam);
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().code, ErrorCode::kNotFound);
  EXPECT_NE(c.error().message.find("hpt/vision/complex_image_sxga"), std::string::npos) << c.error().message;
  EXPECT_NE(c.error().message.find("hpt/robot/state"), std::string::npos) << c.error().message;
  EXPECT_FALSE(fs::exists(cam.out_yaml));
  EXPECT_FALSE(fs::exists(he.out_yaml));

  RecordingInputOptions bad;
  bad.stride = 0;
  const auto v = bad.Validate();
  ASSERT_FALSE(v.has_value());
  EXPECT_NE(v.error().message.find("stride"), std::string::npos);
}

}  // namespace
}  // namespace hpt::calib
