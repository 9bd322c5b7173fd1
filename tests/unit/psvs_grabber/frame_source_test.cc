#include "hpt/psvs_grabber/frame_source.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "hpt/testing/env.h"

namespace hpt::psvs_grabber {
namespace {

using ::testing::HasSubstr;

constexpr std::uint32_t kMono8 = 1;  // kMono8 of idl/vision.idl

TEST(ImageFolderSourceTest, SharedFramesAreReadInNameOrderWithStamps) {
  auto src = OpenImageFolder(testing::FixtureDir() / "psvs_frames", 36.0);
  ASSERT_TRUE(src) << src.error().ToString();
  int n = 0;
  std::string last;
  while (true) {
    auto f = (*src)->Next();
    ASSERT_TRUE(f) << f.error().ToString();
    if (!*f) break;
    EXPECT_TRUE(CheckComplexImage((*f)->image, 640, 480, (*f)->origin));
    EXPECT_EQ((*f)->index, n);
    EXPECT_EQ((*f)->stamp_ns, SecondsToNs(n / 36.0));
    EXPECT_GT((*f)->origin, last);
    last = (*f)->origin;
    ++n;
  }
  EXPECT_EQ(n, 24);
}

TEST(ImageFolderSourceTest, MissingOrEmptyFolderIsAClearError) {
  auto missing = OpenImageFolder("/nonexistent/frames", 30.0);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(missing.error().message, HasSubstr("/nonexistent/frames"));
  const auto dir = testing::MakeTempDir();
  auto empty = OpenImageFolder(dir, 30.0);
  ASSERT_FALSE(empty);
  EXPECT_THAT(empty.error().message, HasSubstr(dir.string()));
}

TEST(ImageFolderSourceTest, UndecodableAndSixteenBitFilesNameTheFile) {
  const auto dir = testing::MakeTempDir();
  std::ofstream(dir / "a_broken.png") << "not a png";
  cv::imwrite((dir / "b_deep.png").string(), cv::Mat(4, 4, CV_16UC1, cv::Scalar(1000)));
  auto src = OpenImageFolder(dir, 30.0);
  ASSERT_TRUE(src);
  auto f1 = (*src)->Next();
  ASSERT_FALSE(f1);
  EXPECT_THAT(f1.error().message, HasSubstr("a_broken.png")) << f1.error().message;
  auto f2 = (*src)->Next();
  ASSERT_FALSE(f2);
  EXPECT_THAT(f2.error().message, HasSubstr("b_deep.png")) << f2.error().message;
  EXPECT_THAT(f2.error().message, HasSubstr("16-bit")) << f2.error().message;
}

TEST(VideoFileSourceTest, WrittenVideoIsReadBackAsGreyFrames) {
  const auto path = testing::MakeTempDir() / "clip.avi";
  {
    cv::VideoWriter w(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(640, 480), false);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 5; ++i) w.write(cv::Mat(480, 640, CV_8UC1, cv::Scalar(40 * i)));
  }
  auto src = OpenVideoFile(path);
  ASSERT_TRUE(src) << src.error().ToString();
  int n = 0;
  while (true) {
    auto f = (*src)->Next();
    ASSERT_TRUE(f) << f.error().ToString();
    if (!*f) break;
    EXPECT_TRUE(CheckComplexImage((*f)->image, 640, 480, "clip"));
    EXPECT_NEAR(cv::mean((*f)->image)[0], 40.0 * n, 3.0);
    ++n;
  }
  EXPECT_EQ(n, 5);
}

TEST(VideoFileSourceTest, MissingOrInvalidVideoNamesTheFile) {
  auto missing = OpenVideoFile("/nonexistent/clip.avi");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(missing.error().message, HasSubstr("/nonexistent/clip.avi"));
  const auto path = testing::MakeTempDir() / "junk.avi";
  std::ofstream(path) << "junk junk junk";
  auto junk = OpenVideoFile(path);
  ASSERT_FALSE(junk);
  EXPECT_THAT(junk.error().message, HasSubstr(path.string()));
}

TEST(V4l2CameraSourceTest, MissingDeviceIsNotFoundNamingThePath) {
  auto cam = OpenV4l2Camera("/dev/video_hpt_missing", 640, 480);
  ASSERT_FALSE(cam);
  EXPECT_EQ(cam.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(cam.error().message, HasSubstr("/dev/video_hpt_missing"));
}

TEST(V4l2CameraSourceTest, NonCaptureDevicesAreRefusedNamingThePath) {
  auto null_dev = OpenV4l2Camera("/dev/null", 640, 480);
  ASSERT_FALSE(null_dev);
  EXPECT_EQ(null_dev.error().code, ErrorCode::kInvalidArgument);
  EXPECT_THAT(null_dev.error().message, HasSubstr("/dev/null is not a V4L2 device")) << null_dev.error().message;
  auto folder = OpenV4l2Camera("/tmp", 640, 480);
  ASSERT_FALSE(folder);
  EXPECT_THAT(folder.error().message, HasSubstr("/tmp is not a character device")) << folder.error().message;
}

TEST(ComplexImageCheckTest, WrongSizeEncodingOrEmptyFrameIsNamed) {
  EXPECT_TRUE(CheckComplexImage(cv::Mat(480, 640, CV_8UC1), 640, 480, "cam"));
  const Status empty = CheckComplexImage(cv::Mat(), 640, 480, "cam0");
  ASSERT_FALSE(empty);
  EXPECT_THAT(empty.error().message, HasSubstr("cam0: empty frame"));
  const Status size = CheckComplexImage(cv::Mat(1024, 1280, CV_8UC1), 640, 480, "cam0");
  ASSERT_FALSE(size);
  EXPECT_THAT(size.error().message, HasSubstr("1280x1024 px, expected 640x480")) << size.error().message;
  const Status colour = CheckComplexImage(cv::Mat(480, 640, CV_8UC3), 640, 480, "cam0");
  ASSERT_FALSE(colour);
  EXPECT_THAT(colour.error().message, HasSubstr("3 channel(s)")) << colour.error().message;
}

TEST(ComplexImageCheckTest, MessageFieldsAreChecked) {
  EXPECT_TRUE(CheckImageFields(640, 480, kMono8, 640 * 480, 640, 480, kMono8, "img"));
  const Status enc = CheckImageFields(640, 480, 7, 640 * 480, 640, 480, kMono8, "img");
  ASSERT_FALSE(enc);
  EXPECT_THAT(enc.error().message, HasSubstr("encoding 7")) << enc.error().message;
  const Status sz = CheckImageFields(320, 240, kMono8, 640 * 480, 640, 480, kMono8, "img");
  ASSERT_FALSE(sz);
  EXPECT_THAT(sz.error().message, HasSubstr("320x240")) << sz.error().message;
}

}  // namespace
}  // namespace hpt::psvs_grabber
