#include "hpt/psvs_grabber/complex_image_twin.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <random>

#include "hpt/core/state_vector.h"
#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"
#include "vision_fixtures.h"

namespace hpt::psvs_grabber {
namespace {

constexpr double kAreaCentroidTolPx = 0.005;  // the bound, noise off

/// A pose facing the camera: w toward C's origin, tilted up to `max_tilt_deg`, any spin.
Pose RandomFacingPose(std::mt19937& rng, double max_tilt_deg, double zmin = 450.0, double zmax = 750.0) {
  std::uniform_real_distribution<double> spin(-kPi, kPi), az(-kPi, kPi), tilt(0.0, DegToRad(max_tilt_deg));
  std::uniform_real_distribution<double> z(zmin, zmax), f(-0.08, 0.08);
  const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const double a = az(rng);
  const Eigen::Matrix3d R = RotationExp(tilt(rng) * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)) * R0 *
                            RotationExp({0.0, 0.0, spin(rng)});
  const double zz = z(rng);
  // x offset leaves room for the disparity (the left view sits ~150 px to the right).
  return MakePose(R, {f(rng) * zz - 0.07 * zz, f(rng) * zz, zz});
}

TwinConfig NoiseFreeConfig() {
  TwinConfig c;
  c.read_noise_dn = 0.0;
  c.quantise = false;
  return c;
}

/// Grey-weighted centroid of (I - background) in a square window; the sum of weights too.
Eigen::Vector3d WindowCentroid(const cv::Mat& img_f, const Eigen::Vector4d& bbox, double bg, int margin) {
  const int u0 = static_cast<int>(std::floor(bbox[0])) - margin, u1 = static_cast<int>(std::ceil(bbox[2])) + margin;
  const int v0 = static_cast<int>(std::floor(bbox[1])) - margin, v1 = static_cast<int>(std::ceil(bbox[3])) + margin;
  double s = 0, su = 0, sv = 0;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      const double w = img_f.at<float>(v, u) - bg;
      s += w;
      su += w * u;
      sv += w * v;
    }
  return {su / s, sv / s, s};
}

bool Overlaps(const Eigen::Vector4d& a, const Eigen::Vector4d& b, double margin) {
  return !(a[2] + margin < b[0] || b[2] + margin < a[0] || a[3] + margin < b[1] || b[3] + margin < a[1]);
}

/// True when disc (s, view) is at least `margin` px from every other rendered disc.
bool Isolated(const TwinTruth& t, int s, int view, double margin) {
  const auto& me = t.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(view)];
  for (int s2 = 0; s2 < 3; ++s2)
    for (int v2 = 0; v2 < 2; ++v2) {
      if (s2 == s && v2 == view) continue;
      const auto& o = t.discs[static_cast<std::size_t>(s2)][static_cast<std::size_t>(v2)];
      if (o.rendered && Overlaps(me.bbox_px, o.bbox_px, margin)) return false;
    }
  return true;
}

// Calls f(disc) for every disc of `t` rendered wholly inside the image, 8 px clear of the others.
template <typename F>
void ForEachIsolatedDisc(const TwinTruth& t, F&& f) {
  for (int s = 0; s < 3; ++s)
    for (int view = 0; view < 2; ++view) {
      const DiscTruth& d = t.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(view)];
      if (d.rendered && d.inside_image && Isolated(t, s, view, 8.0)) f(d);
    }
}

TEST(ComplexImageTwinTest, GreyCentroidOfTheRenderedDiscMatchesTheExactAreaCentroid) {
  auto twin = *ComplexImageTwin::Create(NoiseFreeConfig());
  std::mt19937 rng(31337);
  cv::Mat img;
  double max_err = 0.0, sum2 = 0.0, max_area_rel = 0.0, max_bias = 0.0;
  int n = 0;
  for (int i = 0; i < 60; ++i) {
    const TwinTruth t = twin->RenderFloat(RandomFacingPose(rng, 45.0), &img);
    ForEachIsolatedDisc(t, [&](const DiscTruth& d) {
      const Eigen::Vector3d c = WindowCentroid(img, d.bbox_px, 20.0, 5);
      const double err = (c.head<2>() - d.area_centroid_px).norm();
      max_err = std::max(max_err, err);
      sum2 += err * err;
      max_area_rel = std::max(max_area_rel, std::abs(c.z() / 230.0 - d.area_px2) / d.area_px2);
      max_bias = std::max(max_bias, (d.area_centroid_px - d.centre_px).norm());
      ++n;
    });
  }
  ASSERT_GT(n, 200);
  RecordProperty("max_centroid_error_px", std::to_string(max_err));
  std::printf("area centroid: %d discs, RMS %.5f px, max %.5f px; area rel err max %.2e; tilt bias max %.4f px\n", n,
              std::sqrt(sum2 / n), max_err, max_area_rel, max_bias);
  EXPECT_LE(max_err, kAreaCentroidTolPx);
  EXPECT_LE(max_area_rel, 2e-3);
  // The two truths differ: the projected centre is not the area centroid of a tilted disc.
  EXPECT_GT(max_bias, 0.005);
}

TEST(ComplexImageTwinTest, MomentPreservingBlurRemovesThePixelSamplingBias) {
  TwinConfig cfg = NoiseFreeConfig();
  cfg.moment_preserving_blur = true;
  auto twin = *ComplexImageTwin::Create(cfg);
  std::mt19937 rng(31337);
  cv::Mat img;
  double max_err = 0.0, area_sum = 0.0, truth_sum = 0.0;
  int n = 0;
  for (int i = 0; i < 30; ++i) {
    const TwinTruth t = twin->RenderFloat(RandomFacingPose(rng, 45.0), &img);
    ForEachIsolatedDisc(t, [&](const DiscTruth& d) {
      const Eigen::Vector3d c = WindowCentroid(img, d.bbox_px, 20.0, 5);
      max_err = std::max(max_err, (c.head<2>() - d.area_centroid_px).norm());
      area_sum += c.z() / 230.0;
      truth_sum += d.area_px2;
      ++n;
    });
  }
  ASSERT_GT(n, 100);
  std::printf("moment-preserving blur: max centroid error %.6f px over %d discs\n", max_err, n);
  EXPECT_LE(max_err, 2e-4);
  EXPECT_NEAR(area_sum / truth_sum, 1.0, 1e-3);
}

TEST(ComplexImageTwinTest, QuantisedNoiseFreeImageStaysCloseToTheAreaCentroid) {
  TwinConfig cfg = NoiseFreeConfig();
  cfg.quantise = true;
  auto twin = *ComplexImageTwin::Create(cfg);
  std::mt19937 rng(99);
  cv::Mat img8, img;
  double sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < 30; ++i) {
    const TwinTruth t = twin->Render(RandomFacingPose(rng, 45.0), &img8);
    img8.convertTo(img, CV_32F);
    ForEachIsolatedDisc(t, [&](const DiscTruth& d) {
      const Eigen::Vector3d c = WindowCentroid(img, d.bbox_px, 20.0, 4);
      sum2 += (c.head<2>() - d.area_centroid_px).squaredNorm();
      ++n;
    });
  }
  const double rms = std::sqrt(sum2 / n);
  std::printf("8-bit, noise off: grey centroid RMS %.5f px over %d discs\n", rms, n);
  EXPECT_LE(rms, kAreaCentroidTolPx);
}

TEST(ComplexImageTwinTest, ProjectedCentresAreThoseOfTheCameraModel) {
  auto twin = *ComplexImageTwin::Create(NoiseFreeConfig());
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {-40.0, 10.0, 600.0});
  cv::Mat img;
  const TwinTruth t = twin->Render(X_C_G, &img);
  for (int s = 0; s < 3; ++s) {
    const auto px = twin->camera().ProjectDistorted(X_C_G * twin->tob().sources_G()[static_cast<std::size_t>(s)]);
    ASSERT_TRUE(px);
    EXPECT_EIGEN_NEAR(t.discs[static_cast<std::size_t>(s)][0].centre_px, px->right_px, 1e-12);
    EXPECT_EIGEN_NEAR(t.discs[static_cast<std::size_t>(s)][1].centre_px, px->left_px, 1e-12);
    // A disc facing the camera squarely: the two truths agree closely.
    EXPECT_LT((t.discs[static_cast<std::size_t>(s)][0].area_centroid_px - px->right_px).norm(), 0.01);
  }
}

TEST(ComplexImageTwinTest, SharedFixtureFramesAreReproducedWithinTheirNoise) {
  // Same rig, same poses: our noise-free render and the independent renderer's noisy frame may
  // differ only by that frame's 2 DN read noise (and its quantisation).
  const auto dir = testing::FixtureDir() / "psvs_frames";
  const auto rows = testing::ReadCsv(dir / "truth.csv");
  TwinConfig cfg = NoiseFreeConfig();
  cfg.camera.m_mm = 0.329;
  cfg.camera.l_mm = 0.378;
  auto twin = *ComplexImageTwin::Create(cfg);
  for (std::size_t f = 0; f < rows.size(); f += 4) {
    const auto& r = rows[f];
    Eigen::Matrix3d R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const char key[4] = {'r', static_cast<char>('0' + i), static_cast<char>('0' + j), '\0'};
        R(i, j) = testing::Num(r, key);
      }
    const Pose X_C_G = MakePose(R, {testing::Num(r, "x"), testing::Num(r, "y"), testing::Num(r, "z")});
    cv::Mat mine;
    const TwinTruth t = twin->RenderFloat(X_C_G, &mine);
    cv::Mat theirs8 = cv::imread((dir / r.at("file")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(theirs8.type(), CV_8UC1);
    cv::Mat theirs;
    theirs8.convertTo(theirs, CV_32F);
    double sum2 = 0.0, max_abs = 0.0;
    int n = 0;
    for (int s = 0; s < 3; ++s)
      for (int view = 0; view < 2; ++view) {
        const DiscTruth& d = t.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(view)];
        ASSERT_TRUE(d.rendered);
        for (int v = static_cast<int>(d.bbox_px[1]) - 2; v <= static_cast<int>(d.bbox_px[3]) + 2; ++v)
          for (int u = static_cast<int>(d.bbox_px[0]) - 2; u <= static_cast<int>(d.bbox_px[2]) + 2; ++u) {
            const double e = theirs.at<float>(v, u) - mine.at<float>(v, u);
            sum2 += e * e;
            max_abs = std::max(max_abs, std::abs(e));
            ++n;
          }
      }
    const double rms = std::sqrt(sum2 / n);
    EXPECT_LT(rms, 2.6) << "frame " << r.at("frame");
    EXPECT_LT(max_abs, 12.0) << "frame " << r.at("frame");
  }
}

TEST(ComplexImageTwinTest, ReadNoiseHasTheConfiguredSigmaAndIsSeeded) {
  TwinConfig cfg;
  cfg.quantise = false;
  auto a = *ComplexImageTwin::Create(cfg);
  auto b = *ComplexImageTwin::Create(cfg);
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {-40.0, 10.0, 600.0});
  cv::Mat ia, ib;
  a->RenderFloat(X_C_G, &ia);
  b->RenderFloat(X_C_G, &ib);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  cv::Scalar mean, sd;
  cv::meanStdDev(ia(cv::Rect(0, 0, 100, 100)), mean, sd);
  EXPECT_NEAR(mean[0], 20.0, 0.1);
  EXPECT_NEAR(sd[0], 2.0, 0.1);
  a->RenderFloat(X_C_G, &ib);
  EXPECT_GT(cv::norm(ia, ib, cv::NORM_INF), 0.0);  // the next frame has fresh noise
}

TEST(ComplexImageTwinTest, OccludedSourcesAreNotRendered) {
  auto twin = *ComplexImageTwin::Create(NoiseFreeConfig());
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {-40.0, 10.0, 600.0});
  cv::Mat img;
  twin->SetOccluded({false, true, false});
  const TwinTruth t = twin->RenderFloat(X_C_G, &img);
  EXPECT_FALSE(t.discs[1][0].rendered);
  EXPECT_FALSE(t.discs[1][1].rendered);
  EXPECT_TRUE(t.discs[0][0].rendered);
  const auto px = twin->camera().ProjectDistorted(X_C_G * twin->tob().sources_G()[1]);
  EXPECT_NEAR(img.at<float>(static_cast<int>(std::round(px->right_px.y())), static_cast<int>(std::round(px->right_px.x()))),
              20.0, 1e-3);
  const auto pa = twin->camera().ProjectDistorted(X_C_G * twin->tob().sources_G()[0]);
  EXPECT_NEAR(img.at<float>(static_cast<int>(std::round(pa->right_px.y())), static_cast<int>(std::round(pa->right_px.x()))),
              250.0, 1.0);
}

TEST(ComplexImageTwinTest, DiscSeenFromBehindIsDark) {
  auto twin = *ComplexImageTwin::Create(NoiseFreeConfig());
  const Pose away = MakePose(Eigen::Matrix3d::Identity(), {-40.0, 10.0, 600.0});  // w along +z: away
  cv::Mat img;
  const TwinTruth t = twin->RenderFloat(away, &img);
  for (const auto& s : t.discs)
    for (const auto& d : s) EXPECT_FALSE(d.rendered);
  double maxv;
  cv::minMaxLoc(img, nullptr, &maxv);
  EXPECT_NEAR(maxv, 20.0, 1e-3);
}

TEST(ComplexImageTwinTest, RenderingFromTheWorldUsesTheHandEye) {
  TwinConfig cfg = NoiseFreeConfig();
  cfg.x_f_c_mm = {10.0, -20.0, 150.0};
  cfg.x_f_c_ypr_deg = {90.0, 0.0, 0.0};
  auto twin = *ComplexImageTwin::Create(cfg);
  const Pose X_W_F = MakePose(RotationExp({0.1, -0.2, 0.3}), {800.0, 200.0, 500.0});
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {-40.0, 10.0, 600.0});
  const Pose X_W_G = X_W_F * twin->X_F_C() * X_C_G;
  cv::Mat a, b;
  const TwinTruth ta = twin->RenderFromWorld(X_W_G, X_W_F, &a);
  twin->Render(X_C_G, &b);
  EXPECT_EIGEN_NEAR(ta.X_C_G.matrix(), X_C_G.matrix(), 1e-9);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(ComplexImageTwinTest, GlintsAndGradientAreAdded) {
  TwinConfig cfg = NoiseFreeConfig();
  cfg.glints.push_back(Glint{100.0, 400.0, 0.8, 150.0});
  cfg.gradient_u_dn_per_px = 0.01;
  auto twin = *ComplexImageTwin::Create(cfg);
  cv::Mat img;
  twin->RenderFloat(MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {-40.0, 10.0, 600.0}), &img);
  EXPECT_NEAR(img.at<float>(400, 100), 20.0 + 0.01 * (100 - 319.5) + 150.0, 1e-3);
  EXPECT_NEAR(img.at<float>(5, 600) - img.at<float>(5, 500), 1.0, 1e-3);
}

TEST(ComplexImageTwinTest, SxgaTwinRendersTheSameSceneAtTwiceTheScale) {
  auto vga = *ComplexImageTwin::Create(NoiseFreeConfig());
  TwinConfig sx = SxgaTwinConfig();
  sx.read_noise_dn = 0.0;
  auto sxga = *ComplexImageTwin::Create(sx);
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {-40.0, 10.0, 600.0});
  cv::Mat a, b;
  const TwinTruth ta = vga->Render(X_C_G, &a);
  const TwinTruth tb = sxga->Render(X_C_G, &b);
  EXPECT_EQ(b.cols, 1280);
  EXPECT_EQ(b.rows, 1024);
  EXPECT_NEAR(tb.discs[0][0].area_px2, 4.0 * ta.discs[0][0].area_px2, 0.01 * tb.discs[0][0].area_px2);
  EXPECT_EIGEN_NEAR(tb.discs[0][0].centre_ideal_px - Eigen::Vector2d(639.5, 511.5),
                    2.0 * (ta.discs[0][0].centre_ideal_px - Eigen::Vector2d(319.5, 239.5)), 1e-9);
}

TEST(TwinConfigTest, DefaultsAreValidAndInvalidValuesAreNamed) {
  EXPECT_TRUE(TwinConfig{}.Validate());
  TwinConfig c;
  c.camera.a_u_px = -1.0;
  c.supersampling = 0;
  c.glints.push_back(Glint{1.0, 1.0, -1.0, 10.0});
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  for (const char* f : {"camera.a_u_px: -1", "supersampling: 0", "glints[0].sigma_px: -1"})
    EXPECT_NE(s.error().message.find(f), std::string::npos) << f << " in " << s.error().message;
}

TEST(TwinConfigTest, SaveThenLoadRoundTrips) {
  TwinConfig c;
  c.glints.push_back(Glint{3.0, 4.0, 1.5, 99.0});
  c.occluded = {true, false, true};
  c.seed = 77;
  const auto path = testing::MakeTempDir() / "twin.yaml";
  ASSERT_TRUE(SaveConfig(path, c));
  const auto back = LoadConfig<TwinConfig>(path);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(ConfigToString(*back), ConfigToString(c));
}

}  // namespace
}  // namespace hpt::psvs_grabber
