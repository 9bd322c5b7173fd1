#include "hpt/models/psvs_camera.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"
#include "vision_fixtures.h"

namespace hpt::models {
namespace {

constexpr double kRoundTripTolMm = 1e-9;
constexpr double kPaperM = 0.329;
constexpr double kPaperL = 0.378;
constexpr double kPaperDigitsTol = 0.0005;  // the paper gives three decimals

PsvsCamera DefaultCamera() { return *PsvsCamera::Create(PsvsCameraConfig{}); }

/// The fixtures' rig: the default config with m and l as rig.json rounds them (0.329, 0.378).
PsvsCamera FixtureCamera() {
  const std::string json = testing::ReadAll(testing::FixtureDir() / "psvs_frames" / "rig.json");
  PsvsCameraConfig cfg;
  cfg.m_mm = testing::JsonNumber(json, "m");
  cfg.l_mm = testing::JsonNumber(json, "l");
  return *PsvsCamera::Create(cfg);
}

Eigen::Vector3d RandomPointInView(std::mt19937& rng) {
  std::uniform_real_distribution<double> z(300.0, 1200.0), f(-0.25, 0.25);
  const double zz = z(rng);
  return {f(rng) * zz, f(rng) * zz * 0.75, zz};
}

TEST(RefractionTest, PaperBeamSplitterGivesItsMAndL) {
  const RefractionOffsets o = ComputeRefractionOffsets(1.0, 1.5, 1.0, 45.0);
  EXPECT_NEAR(o.m_mm, kPaperM, kPaperDigitsTol);
  EXPECT_NEAR(o.l_mm, kPaperL, kPaperDigitsTol);
}

TEST(RefractionTest, OffsetsScaleWithThicknessAndVanishWithoutGlass) {
  const RefractionOffsets one = ComputeRefractionOffsets(1.0, 1.5, 1.0, 45.0);
  const RefractionOffsets two = ComputeRefractionOffsets(2.0, 1.5, 1.0, 45.0);
  EXPECT_NEAR(two.m_mm, 2.0 * one.m_mm, 1e-12);
  EXPECT_NEAR(two.l_mm, 2.0 * one.l_mm, 1e-12);
  const RefractionOffsets same_index = ComputeRefractionOffsets(1.0, 1.0, 1.0, 45.0);
  // Without refraction the ray crosses the plate undeviated: no lateral shift of the axis.
  EXPECT_NEAR(same_index.m_mm, 0.0, 1e-12);
}

TEST(PsvsCameraTest, RefractionSwitchOffSetsMAndLToZero) {
  PsvsCameraConfig cfg;
  cfg.refraction = false;
  const PsvsCamera cam = *PsvsCamera::Create(cfg);
  EXPECT_EQ(cam.m_mm(), 0.0);
  EXPECT_EQ(cam.l_mm(), 0.0);
  EXPECT_EIGEN_NEAR(cam.left().centre_mm, Eigen::Vector3d(-50.0, 0.0, -50.0), 0.0);
  const PsvsCamera on = DefaultCamera();
  EXPECT_NEAR(on.m_mm(), kPaperM, kPaperDigitsTol);
  EXPECT_EIGEN_NEAR(on.left().centre_mm, Eigen::Vector3d(-50.0 - on.m_mm(), 0.0, -50.0 + on.l_mm()), 1e-15);
  EXPECT_EIGEN_NEAR(on.right().centre_mm, Eigen::Vector3d(50.0, 0.0, -50.0), 0.0);
}

TEST(PsvsCameraTest, CalibratedMAndLOverrideEquationsFiveAndSix) {
  PsvsCameraConfig cfg;
  cfg.m_mm = 0.5;
  cfg.l_mm = 0.25;
  const PsvsCamera cam = *PsvsCamera::Create(cfg);
  EXPECT_EQ(cam.m_mm(), 0.5);
  EXPECT_EQ(cam.l_mm(), 0.25);
}

TEST(PsvsCameraTest, ProjectThenTriangulateRecoversPointsToANanometre) {
  std::mt19937 rng(20261213);
  PsvsCameraConfig cfg;
  cfg.skew_px = 0.7;
  cfg.u0_left_px = 322.25;
  cfg.v0_left_px = 238.0;
  cfg.u0_right_px = 317.0;
  cfg.v0_right_px = 241.5;
  for (const PsvsCamera& cam : {DefaultCamera(), *PsvsCamera::Create(cfg)}) {
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = RandomPointInView(rng);
      const auto px = cam.ProjectIdeal(p);
      ASSERT_TRUE(px);
      const auto back = cam.Triangulate(*px);
      ASSERT_TRUE(back);
      ASSERT_EIGEN_NEAR(*back, p, kRoundTripTolMm);
    }
  }
}

TEST(PsvsCameraTest, LeftViewImageLiesAtLargerU) {
  const PsvsCamera cam = DefaultCamera();
  const auto px = cam.ProjectIdeal({10.0, -5.0, 600.0});
  ASSERT_TRUE(px);
  EXPECT_GT(px->left_px.x(), px->right_px.x());
  EXPECT_NEAR(px->left_px.y(), px->right_px.y(), 0.01);
}

TEST(PsvsCameraTest, NonPositiveDisparityIsNoPoint) {
  const PsvsCamera cam = DefaultCamera();
  EXPECT_FALSE(cam.Triangulate(StereoPixels{{300.0, 240.0}, {300.0, 240.0}}));
  EXPECT_FALSE(cam.Triangulate(StereoPixels{{400.0, 240.0}, {300.0, 240.0}}));
  EXPECT_FALSE(cam.ProjectIdeal({0.0, 0.0, -60.0}));
}

TEST(PsvsCameraTest, GeneralParallelFormTwoAgreesWithPsvsFormFour) {
  const PsvsCamera cam = DefaultCamera();
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p = RandomPointInView(rng);
    const auto px = cam.ProjectIdeal(p);
    ASSERT_TRUE(px);
    const auto eq2 = TriangulateParallel(cam.right(), cam.left(), px->right_px, px->left_px);
    const auto eq4 = cam.Triangulate(*px);
    ASSERT_TRUE(eq2 && eq4);
    EXPECT_EIGEN_NEAR(*eq2, *eq4, 1e-9);
  }
}

TEST(PsvsCameraTest, ParallelCamerasWithDifferentFocalLengthsRoundTrip) {
  ParallelCamera right{1200.0, 1190.0, 0.0, 640.0, 512.0, {60.0, 0.0, 0.0}};
  ParallelCamera left{1180.0, 1170.0, 0.0, 630.0, 500.0, {-60.0, 0.0, 5.0}};
  const Eigen::Vector3d p(25.0, -40.0, 800.0);
  const auto r = right.Project(p);
  const auto l = left.Project(p);
  ASSERT_TRUE(r && l);
  const auto back = TriangulateParallel(right, left, *r, *l);
  ASSERT_TRUE(back);
  // y is the mean of the two views' y; with unequal a_v both are still exact.
  EXPECT_EIGEN_NEAR(*back, p, 1e-9);
}

TEST(PsvsCameraTest, SharedProjectionVectorsMatchIdealAndDistortedPixels) {
  const auto rows = testing::ReadCsv(testing::FixtureDir() / "psvs_projection_vectors.csv");
  ASSERT_GE(rows.size(), 10u);
  const PsvsCamera cam = FixtureCamera();
  for (const auto& r : rows) {
    const Eigen::Vector3d p(testing::Num(r, "x_mm"), testing::Num(r, "y_mm"), testing::Num(r, "z_mm"));
    const auto ideal = cam.ProjectIdeal(p);
    const auto dist = cam.ProjectDistorted(p);
    ASSERT_TRUE(ideal && dist);
    // The fixture prints 10 decimals.
    EXPECT_EIGEN_NEAR(ideal->right_px, Eigen::Vector2d(testing::Num(r, "ideal_uR"), testing::Num(r, "ideal_vR")), 1e-8);
    EXPECT_EIGEN_NEAR(ideal->left_px, Eigen::Vector2d(testing::Num(r, "ideal_uL"), testing::Num(r, "ideal_vL")), 1e-8);
    EXPECT_EIGEN_NEAR(dist->right_px, Eigen::Vector2d(testing::Num(r, "dist_uR"), testing::Num(r, "dist_vR")), 1e-8);
    EXPECT_EIGEN_NEAR(dist->left_px, Eigen::Vector2d(testing::Num(r, "dist_uL"), testing::Num(r, "dist_vL")), 1e-8);
    const StereoPixels fixture_ideal{{testing::Num(r, "ideal_uR"), testing::Num(r, "ideal_vR")},
                                     {testing::Num(r, "ideal_uL"), testing::Num(r, "ideal_vL")}};
    const auto back = cam.Triangulate(fixture_ideal);
    ASSERT_TRUE(back);
    EXPECT_EIGEN_NEAR(*back, p, 1e-8);
    // From the distorted pixels through the exact undistortion.
    const auto ur = cam.Undistort(dist->right_px);
    const auto ul = cam.Undistort(dist->left_px);
    ASSERT_TRUE(ur && ul);
    const auto back2 = cam.Triangulate(StereoPixels{*ur, *ul});
    ASSERT_TRUE(back2);
    EXPECT_EIGEN_NEAR(*back2, p, kRoundTripTolMm);
  }
}

TEST(PsvsCameraTest, DefaultConfigIsTheSharedRig) {
  const std::string json = testing::ReadAll(testing::FixtureDir() / "psvs_frames" / "rig.json");
  const PsvsCameraConfig c;
  EXPECT_EQ(c.a_u_px, testing::JsonNumber(json, "au"));
  EXPECT_EQ(c.a_v_px, testing::JsonNumber(json, "av"));
  EXPECT_EQ(c.u0_px, testing::JsonNumber(json, "u0"));
  EXPECT_EQ(c.v0_px, testing::JsonNumber(json, "v0"));
  EXPECT_EQ(c.baseline_mm, testing::JsonNumber(json, "b"));
  EXPECT_EQ(c.u0_left_px, testing::JsonNumber(json, "u0L"));
  EXPECT_EQ(c.image_width_px, static_cast<int>(testing::JsonNumber(json, "width")));
  EXPECT_NEAR(DefaultCamera().m_mm(), testing::JsonNumber(json, "m"), kPaperDigitsTol);
  EXPECT_NEAR(DefaultCamera().l_mm(), testing::JsonNumber(json, "l"), kPaperDigitsTol);
}

TEST(PsvsCameraTest, UndistortInvertsDistortAcrossTheImage) {
  PsvsCameraConfig cfg;
  cfg.skew_px = 0.4;
  cfg.k3 = 0.01;
  for (const PsvsCamera& cam : {DefaultCamera(), *PsvsCamera::Create(cfg)}) {
    for (double u = -40.0; u <= 680.0; u += 16.0) {
      for (double v = -40.0; v <= 520.0; v += 16.0) {
        const Eigen::Vector2d ideal(u, v);
        const auto back = cam.Undistort(cam.Distort(ideal));
        ASSERT_TRUE(back) << u << " " << v;
        ASSERT_EIGEN_NEAR(*back, ideal, 1e-9);
      }
    }
  }
}

TEST(PsvsCameraTest, DistortionMovesCornersByPixels) {
  const PsvsCamera cam = DefaultCamera();
  const Eigen::Vector2d corner(0.0, 0.0);
  EXPECT_GT((cam.Distort(corner) - corner).norm(), 5.0);
  EXPECT_EIGEN_NEAR(cam.Distort({319.5, 239.5}), Eigen::Vector2d(319.5, 239.5), 1e-12);
}

TEST(PsvsCameraTest, UndistortionSwitchOffLeavesPixelsAlone) {
  PsvsCameraConfig cfg;
  cfg.undistortion = false;
  const PsvsCamera cam = *PsvsCamera::Create(cfg);
  const Eigen::Vector2d px(12.0, 30.0);
  EXPECT_EIGEN_NEAR(*cam.Rectify(px), px, 0.0);
  EXPECT_GT((*DefaultCamera().Rectify(px) - px).norm(), 1.0);
}

TEST(PsvsCameraTest, DistortJacobianMatchesNumericDerivative) {
  PsvsCameraConfig cfg;
  cfg.skew_px = 0.9;
  const PsvsCamera cam = *PsvsCamera::Create(cfg);
  const Eigen::Vector2d p(80.0, 400.0);
  const double h = 1e-4;
  Eigen::Matrix2d num;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d(k) = h;
    num.col(k) = (cam.Distort(p + d) - cam.Distort(p - d)) / (2 * h);
  }
  EXPECT_EIGEN_NEAR(cam.DistortJacobian(p), num, 1e-7);
}

TEST(PsvsCameraTest, TriangulationJacobianMatchesNumericDerivative) {
  PsvsCameraConfig cfg;
  cfg.skew_px = 1.1;
  const PsvsCamera cam = *PsvsCamera::Create(cfg);
  const auto px = cam.ProjectIdeal({-40.0, 30.0, 550.0});
  ASSERT_TRUE(px);
  Eigen::Matrix<double, 3, 4> J;
  ASSERT_TRUE(cam.Triangulate(*px, &J));
  const double h = 1e-5;
  Eigen::Matrix<double, 3, 4> num;
  for (int k = 0; k < 4; ++k) {
    StereoPixels a = *px, b = *px;
    (k < 2 ? a.right_px : a.left_px)(k % 2) += h;
    (k < 2 ? b.right_px : b.left_px)(k % 2) -= h;
    num.col(k) = (*cam.Triangulate(a) - *cam.Triangulate(b)) / (2 * h);
  }
  EXPECT_EIGEN_NEAR(J, num, 1e-6);
}

// --- config and calibration file --------------------------------------------------------------

TEST(PsvsCameraConfigTest, DefaultsAreValid) { EXPECT_TRUE(PsvsCameraConfig{}.Validate()); }

TEST(PsvsCameraConfigTest, EveryInvalidValueIsNamedAtOnce) {
  PsvsCameraConfig c;
  c.a_u_px = 0.0;
  c.a_v_px = -5.0;
  c.baseline_mm = -1.0;
  c.mirror_angle_deg = 95.0;
  c.n_glass = 0.5;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  for (const char* field : {"a_u_px: 0", "a_v_px: -5", "baseline_mm: -1", "mirror_angle_deg: 95", "n_glass: 0.5"}) {
    EXPECT_NE(s.error().message.find(field), std::string::npos) << field << " in " << s.error().message;
  }
  EXPECT_FALSE(PsvsCamera::Create(c));
}

TEST(PsvsCameraConfigTest, YamlConfigSaveThenLoadRoundTrips) {
  PsvsCameraConfig c;
  c.a_u_px = 1234.5678901234567;
  c.k1 = -0.1 - 0.2;
  c.m_mm = 0.31;
  c.refraction = false;
  const auto path = testing::MakeTempDir() / "psvs.yaml";
  ASSERT_TRUE(SaveConfig(path, c));
  const auto back = LoadConfig<PsvsCameraConfig>(path);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->a_u_px, c.a_u_px);
  EXPECT_EQ(back->k1, c.k1);
  EXPECT_EQ(back->m_mm, c.m_mm);
  EXPECT_FALSE(back->l_mm);
  EXPECT_EQ(back->refraction, false);
}

TEST(PsvsCalibrationFileTest, SaveThenLoadRoundTripsEveryKey) {
  PsvsCameraConfig c;
  c.image_width_px = 1280;
  c.image_height_px = 1024;
  c.a_u_px = 2000.0 / 3.0;
  c.a_v_px = 2001.0 / 3.0;
  c.skew_px = 0.1;
  c.u0_px = 639.25;
  c.v0_px = 511.75;
  c.k1 = -0.123456789012345;
  c.k2 = 0.0567;
  c.p1 = 1e-4;
  c.p2 = -2e-4;
  c.k3 = 0.003;
  c.baseline_mm = 99.5;
  c.u0_right_px = 640.5;
  c.v0_right_px = 512.5;
  c.u0_left_px = 641.5;
  c.v0_left_px = 510.5;
  c.mirror_thickness_mm = 1.1;
  c.l_mm = 0.4;
  c.undistortion = false;
  const auto path = testing::MakeTempDir() / "psvs_calibration.yaml";
  ASSERT_TRUE(SavePsvsCalibration(path, c));
  EXPECT_NE(testing::ReadAll(path).find("%YAML:1.0"), std::string::npos);
  const auto back = LoadPsvsCalibration(path);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(ConfigToString(*back), ConfigToString(c));
}

TEST(PsvsCalibrationFileTest, ShippedDefaultRigFileLoads) {
  const auto path = testing::SourceDir() / "components/models/vision/data/psvs_default_rig.yaml";
  const auto cfg = LoadPsvsCalibration(path);
  ASSERT_TRUE(cfg) << cfg.error().ToString();
  EXPECT_EQ(ConfigToString(*cfg), ConfigToString(PsvsCameraConfig{}));
}

std::filesystem::path WriteText(const std::string& name, const std::string& text) {
  const auto path = testing::MakeTempDir() / name;
  std::ofstream(path) << text;
  return path;
}

std::string DefaultFileWithout(const std::string& key) {
  const auto path = testing::MakeTempDir() / "full.yaml";
  EXPECT_TRUE(SavePsvsCalibration(path, PsvsCameraConfig{}));
  std::string text = testing::ReadAll(path);
  const auto pos = text.find("\n" + key + ":");
  EXPECT_NE(pos, std::string::npos);
  const auto end = text.find('\n', pos + 1);
  return text.erase(pos, end - pos);
}

TEST(PsvsCalibrationFileTest, MissingKeyIsNamedWithTheFile) {
  const auto path = WriteText("no_au.yaml", DefaultFileWithout("a_u_px"));
  const auto cfg = LoadPsvsCalibration(path);
  ASSERT_FALSE(cfg);
  EXPECT_EQ(cfg.error().code, ErrorCode::kInvalidConfig);
  EXPECT_NE(cfg.error().message.find("missing key 'a_u_px'"), std::string::npos) << cfg.error().message;
  EXPECT_NE(cfg.error().message.find(path.string()), std::string::npos) << cfg.error().message;
}

TEST(PsvsCalibrationFileTest, NonPositiveFocalLengthIsNamedWithTheFile) {
  std::string text = DefaultFileWithout("a_v_px");
  text += "a_v_px: -1000.\n";
  const auto path = WriteText("neg_av.yaml", text);
  const auto cfg = LoadPsvsCalibration(path);
  ASSERT_FALSE(cfg);
  EXPECT_NE(cfg.error().message.find("a_v_px: -1000"), std::string::npos) << cfg.error().message;
  EXPECT_NE(cfg.error().message.find(path.string()), std::string::npos) << cfg.error().message;
}

TEST(PsvsCalibrationFileTest, NonNumericValueIsNamed) {
  std::string text = DefaultFileWithout("baseline_mm");
  text += "baseline_mm: wide\n";
  const auto cfg = LoadPsvsCalibration(WriteText("text_b.yaml", text));
  ASSERT_FALSE(cfg);
  EXPECT_NE(cfg.error().message.find("'baseline_mm' must be a number"), std::string::npos) << cfg.error().message;
}

TEST(PsvsCalibrationFileTest, GarbageAndMissingFilesAreClearErrors) {
  const auto garbage = LoadPsvsCalibration(WriteText("garbage.yaml", "%YAML:1.0\n---\n[unclosed: {\n"));
  ASSERT_FALSE(garbage);
  EXPECT_NE(garbage.error().message.find("garbage.yaml"), std::string::npos) << garbage.error().message;
  const auto missing = LoadPsvsCalibration("/nonexistent/psvs.yaml");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("/nonexistent/psvs.yaml"), std::string::npos);
}

}  // namespace
}  // namespace hpt::models
