// The camera's timing as configuration of the twin: sub-exposure instants, validation, and the
// motion blur of ComplexImageTwin::RenderExposure against the static render.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <numeric>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/psvs_grabber/camera_timing.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"

namespace hpt::psvs_grabber {
namespace {

// A TOB facing the camera at 600 mm, G on the optical axis shifted left for the disparity.
Pose FacingPose(double x_mm) {
  return MakePose(Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal()), {x_mm - 42.0, 0.0, 600.0});
}

// Grey-weighted centroid and second moment along u of (I - bg) in a window, float image.
struct Moments {
  double u = 0, v = 0, var_u = 0, sum = 0;
};
Moments WindowMoments(const cv::Mat& img, const Eigen::Vector4d& bbox, double bg, int margin) {
  const int u0 = static_cast<int>(std::floor(bbox[0])) - margin, u1 = static_cast<int>(std::ceil(bbox[2])) + margin;
  const int v0 = static_cast<int>(std::floor(bbox[1])) - margin, v1 = static_cast<int>(std::ceil(bbox[3])) + margin;
  Moments m;
  double su2 = 0;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      const double w = img.at<float>(v, u) - bg;
      m.sum += w;
      m.u += w * u;
      m.v += w * v;
      su2 += w * u * u;
    }
  m.u /= m.sum;
  m.v /= m.sum;
  m.var_u = su2 / m.sum - m.u * m.u;
  return m;
}

TEST(CameraTimingTest, SubExposureInstantsSplitTheExposureEvenlyAboutItsMiddle) {
  CameraTimingConfig c;
  c.exposure_ms = 2.0;
  c.blur_samples = 4;
  const std::vector<TimeNs> t = SubExposureOffsetsNs(c);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0], -750'000);
  EXPECT_EQ(t[3], 750'000);
  EXPECT_EQ(std::accumulate(t.begin(), t.end(), TimeNs{0}), 0);
  c.exposure_ms = 0.0;
  EXPECT_EQ(SubExposureOffsetsNs(c), std::vector<TimeNs>{0});
  c = CameraTimingConfig{};
  EXPECT_EQ(c.MidAfterTriggerNs(), 600'000);   // 0.1 ms delay + half of 1 ms
  EXPECT_EQ(c.ArrivalAfterMidNs(), 3'500'000);  // half of 1 ms + 3 ms transfer
}

TEST(CameraTimingTest, InvalidFieldsAreNamedAndTheConfigRoundTrips) {
  EXPECT_TRUE(CameraTimingConfig{}.Validate());
  CameraTimingConfig c;
  c.exposure_ms = -1.0;
  c.frame_rate_hz = 0.0;
  c.blur_samples = 0;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  for (const char* f : {"exposure_ms: -1", "frame_rate_hz: 0", "blur_samples: 0"})
    EXPECT_NE(s.error().message.find(f), std::string::npos) << f << " in " << s.error().message;
  CameraTimingConfig d;
  d.trigger = CameraTrigger::kFreeRun;
  d.frame_rate_hz = 42.0;
  const auto path = testing::MakeTempDir() / "timing.yaml";
  ASSERT_TRUE(SaveConfig(path, d));
  const auto back = LoadConfig<CameraTimingConfig>(path);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->trigger, CameraTrigger::kFreeRun);
  EXPECT_EQ(ConfigToString(*back), ConfigToString(d));
}

TEST(CameraTimingTest, AnExposureWithoutMotionIsTheStaticImageBitForBit) {
  TwinConfig cfg;
  cfg.seed = 5;
  auto a = *ComplexImageTwin::Create(cfg);
  auto b = *ComplexImageTwin::Create(cfg);
  const Pose X = FacingPose(0.0);
  const std::vector<Pose> same(4, X);
  cv::Mat ia, ib;
  for (int i = 0; i < 3; ++i) {
    a->Render(X, &ia);
    b->RenderExposure(same, X, &ib);
    EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0) << "frame " << i;
  }
}

TEST(CameraTimingTest, MotionDuringTheExposureSmearsTheDiscAboutItsMidExposureCentroid) {
  TwinConfig cfg;
  cfg.read_noise_dn = 0.0;
  cfg.quantise = false;
  auto twin = *ComplexImageTwin::Create(cfg);
  // 3 mm along x during the exposure at 600 mm: about 5 px of smear.
  constexpr int kSub = 16;
  std::vector<Pose> sub;
  for (int i = 0; i < kSub; ++i) sub.push_back(FacingPose(3.0 * ((i + 0.5) / kSub - 0.5)));
  cv::Mat still_f, moving_f, moving_u8;
  const TwinTruth still = twin->RenderFloat(FacingPose(0.0), &still_f);
  TwinConfig q = cfg;
  q.quantise = true;
  auto twin_q = *ComplexImageTwin::Create(q);
  const TwinTruth mid = twin_q->RenderExposure(sub, FacingPose(0.0), &moving_u8);
  moving_u8.convertTo(moving_f, CV_32F);
  for (int s = 0; s < 3; ++s) {
    const DiscTruth& d = mid.discs[static_cast<std::size_t>(s)][0];
    ASSERT_TRUE(d.rendered);
    // The truth is that of the mid-exposure pose.
    EXPECT_EIGEN_NEAR(d.area_centroid_px, still.discs[static_cast<std::size_t>(s)][0].area_centroid_px, 1e-12);
    Eigen::Vector4d box = d.bbox_px;
    box[0] -= 4.0;
    box[2] += 4.0;
    const Moments ms = WindowMoments(still_f, box, 20.0, 4);
    const Moments mm = WindowMoments(moving_f, box, 20.0, 4);
    // Symmetric motion: the centroid stays at the mid-exposure one (quantisation aside), the
    // disc is longer along the motion by the smear's variance (the image is the disc convolved
    // with the sub-exposure positions).
    EXPECT_NEAR(mm.u, ms.u, 0.02) << s;
    EXPECT_NEAR(mm.v, ms.v, 0.02) << s;
    // The smear: the spread of the sub-exposure discs' exact area centroids.
    double m1 = 0, m2 = 0;
    for (const Pose& X : sub) {
      const DiscTruth t = ComplexImageTwin::DiscGeometry(twin->camera(), 0, X * twin->tob().sources_G()[static_cast<std::size_t>(s)],
                                                         X.linear(), twin->tob().disc_radius_mm(), 640, 480);
      m1 += t.area_centroid_px.x() / kSub;
      m2 += t.area_centroid_px.x() * t.area_centroid_px.x() / kSub;
    }
    const double smear_var = m2 - m1 * m1;
    EXPECT_GT(smear_var, 1.0) << s;  // a smear of more than 3 px
    EXPECT_NEAR(mm.var_u - ms.var_u, smear_var, 0.05 * smear_var) << s;
    EXPECT_NEAR(mm.sum, ms.sum, 0.01 * ms.sum) << s;  // the exposure's energy is the same
  }
}

}  // namespace
}  // namespace hpt::psvs_grabber
