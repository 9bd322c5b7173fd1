#include "hpt/models/tob_model.h"

#include <gtest/gtest.h>

#include <random>

#include "hpt/core/state_vector.h"
#include "hpt/models/psvs_camera.h"
#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"
#include "vision_fixtures.h"

namespace hpt::models {
namespace {

TobModel DefaultTob() { return *TobModel::Create(TobModelConfig{}); }

Eigen::Matrix3d TruthRotation(const testing::CsvRow& r) {
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const char key[4] = {'r', static_cast<char>('0' + i), static_cast<char>('0' + j), '\0'};
      R(i, j) = testing::Num(r, key);
    }
  return R;
}

TEST(TobModelTest, DefaultSourcesAreTheirOwnEquationSevenFrame) {
  const TobModel tob = DefaultTob();
  const auto& s = tob.sources_G();
  const auto X = TobFrameFromSources(s[0], s[1], s[2]);
  ASSERT_TRUE(X);
  EXPECT_EIGEN_NEAR(X->matrix(), Eigen::Matrix4d::Identity(), 1e-15);
  EXPECT_NEAR(tob.sides_mm()[0], 30.0, 1e-12);
  EXPECT_NEAR(tob.sides_mm()[1], std::sqrt(45.0 * 45.0 + 15.0 * 15.0), 1e-12);
  EXPECT_EIGEN_NEAR(tob.X_G_P().translation(), Eigen::Vector3d(0, 0, -120), 0.0);
  EXPECT_EIGEN_NEAR(tob.X_G_P().linear(), Eigen::Matrix3d::Identity(), 0.0);
}

TEST(TobModelTest, FrameOfEquationSevenIsRecoveredFromAnyPose) {
  const TobModel tob = DefaultTob();
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const Pose X_C_G = MakePose(RotationExp({n(rng), n(rng), n(rng)}), {n(rng) * 50, n(rng) * 50, 600.0});
    const auto& s = tob.sources_G();
    const auto X = TobFrameFromSources(X_C_G * s[0], X_C_G * s[1], X_C_G * s[2]);
    ASSERT_TRUE(X);
    EXPECT_EIGEN_NEAR(X->matrix(), X_C_G.matrix(), 1e-12);
  }
}

TEST(TobModelTest, CollinearSourcesHaveNoFrame) {
  EXPECT_FALSE(TobFrameFromSources({0, 0, 0}, {1, 1, 1}, {2, 2, 2}));
}

TEST(TobModelTest, SharedFixtureFramesAgreeWithTheModelAndFaceTheCamera) {
  // The fixture's X_C_G applied to the model sources must reproduce its projected centres, and
  // eq. (7) on those 3D points must give back its X_C_G: same A/B/C, same u, v, w.
  const auto rows = testing::ReadCsv(testing::FixtureDir() / "psvs_frames" / "truth.csv");
  ASSERT_EQ(rows.size(), 24u);
  const TobModel tob = DefaultTob();
  PsvsCameraConfig cam_cfg;
  cam_cfg.m_mm = 0.329;  // rig.json's rounded values
  cam_cfg.l_mm = 0.378;
  const PsvsCamera cam = *PsvsCamera::Create(cam_cfg);
  for (const auto& r : rows) {
    const Eigen::Matrix3d R = TruthRotation(r);
    const Eigen::Vector3d t(testing::Num(r, "x"), testing::Num(r, "y"), testing::Num(r, "z"));
    const Pose X_C_G = MakePose(R, t);
    EXPECT_LT(R.col(2).dot(t), 0.0) << "w must point toward the camera, frame " << r.at("frame");
    std::array<Eigen::Vector3d, 3> p;
    for (int k = 0; k < 3; ++k) {
      p[static_cast<std::size_t>(k)] = X_C_G * tob.sources_G()[static_cast<std::size_t>(k)];
      const auto px = cam.ProjectDistorted(p[static_cast<std::size_t>(k)]);
      ASSERT_TRUE(px);
      const std::string i = std::to_string(k);
      EXPECT_EIGEN_NEAR(px->right_px, Eigen::Vector2d(testing::Num(r, "uR" + i), testing::Num(r, "vR" + i)), 1e-6);
      EXPECT_EIGEN_NEAR(px->left_px, Eigen::Vector2d(testing::Num(r, "uL" + i), testing::Num(r, "vL" + i)), 1e-6);
    }
    const auto X = TobFrameFromSources(p[0], p[1], p[2]);
    ASSERT_TRUE(X);
    EXPECT_EIGEN_NEAR(X->matrix(), X_C_G.matrix(), 1e-9);
    // The fixture's yaw, pitch, roll follow the project's Z-Y-X convention.
    const StateVector sv = ToStateVector(X_C_G);
    EXPECT_NEAR(sv.yaw_deg, testing::Num(r, "yaw"), 1e-6);
    EXPECT_NEAR(sv.pitch_deg, testing::Num(r, "pitch"), 1e-6);
    EXPECT_NEAR(sv.roll_deg, testing::Num(r, "roll"), 1e-6);
  }
}

TEST(TobModelTest, IdentificationIsCorrectOnTenThousandRandomPoses) {
  // Poses that face the camera (tilt up to 60 deg), any spin, 450-750 mm, measurement noise
  // of 0.3 mm per coordinate; the points are shuffled before identification.
  const TobModel tob = DefaultTob();
  std::mt19937 rng(424242);
  std::uniform_real_distribution<double> spin(-kPi, kPi), tilt(0.0, DegToRad(60.0)), az(-kPi, kPi);
  std::uniform_real_distribution<double> z(450.0, 750.0), xy(-60.0, 60.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  int wrong = 0;
  for (int i = 0; i < 10000; ++i) {
    // w toward the camera: start from R0 = diag(1, -1, -1) (w = -z_C), tilt about a random
    // in-plane axis, spin about w.
    const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
    const double a = az(rng);
    const Eigen::Matrix3d R = RotationExp(tilt(rng) * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)) * R0 *
                              RotationExp({0.0, 0.0, spin(rng)});
    const Pose X_C_G = MakePose(R, {xy(rng), xy(rng), z(rng)});
    std::array<int, 3> order{0, 1, 2};
    std::shuffle(order.begin(), order.end(), rng);
    std::array<Eigen::Vector3d, 3> pts;
    for (int k = 0; k < 3; ++k) {
      pts[static_cast<std::size_t>(k)] = X_C_G * tob.sources_G()[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])] +
                                         Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    }
    const auto id = tob.Identify(pts);
    ASSERT_TRUE(id);
    for (int k = 0; k < 3; ++k) {
      if (order[static_cast<std::size_t>(id->index[static_cast<std::size_t>(k)])] != k) {
        ++wrong;
        break;
      }
    }
  }
  EXPECT_EQ(wrong, 0);
}

TEST(TobModelTest, MirroredTriangleIsRejectedByTheNormal) {
  // B and C swapped in a TOB that faces the camera: only the correct labelling faces it.
  const TobModel tob = DefaultTob();
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal(), {0, 0, 600});
  std::array<Eigen::Vector3d, 3> pts{X_C_G * tob.sources_G()[0], X_C_G * tob.sources_G()[2], X_C_G * tob.sources_G()[1]};
  const auto id = tob.Identify(pts);
  ASSERT_TRUE(id);
  EXPECT_EQ(id->index, (std::array<int, 3>{0, 2, 1}));
  EXPECT_NEAR(id->rms_side_error_mm, 0.0, 1e-12);
}

TEST(TobModelConfigTest, DefaultsAreValid) { EXPECT_TRUE(TobModelConfig{}.Validate()); }

TEST(TobModelConfigTest, EquilateralTriangleIsRejected) {
  TobModelConfig c;
  const double r = 20.0;
  c.source_a_mm = {-r, 0, 0};
  c.source_b_mm = {r / 2, r * std::sqrt(3.0) / 2, 0};
  c.source_c_mm = {r / 2, -r * std::sqrt(3.0) / 2, 0};
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("equilateral"), std::string::npos) << s.error().message;
}

TEST(TobModelConfigTest, SourcesOutsideTheirOwnFrameAreNamedWithTheirFrameCoordinates) {
  TobModelConfig c;
  c.source_a_mm = {-30, 0, 5};
  c.source_b_mm = {15, 15, 5};
  c.source_c_mm = {15, -15, 5};
  c.disc_diameter_mm = -1;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("source_a_mm: [-30, 0, 5] is not in the eq. (7) frame"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("disc_diameter_mm: -1"), std::string::npos) << s.error().message;
}

TEST(TobModelConfigTest, SaveThenLoadRoundTrips) {
  TobModelConfig c;
  c.tip_mm = {1.5, -2.0, -131.25};
  c.disc_diameter_mm = 6.5;
  const auto path = testing::MakeTempDir() / "tob.yaml";
  ASSERT_TRUE(SaveConfig(path, c));
  const auto back = LoadConfig<TobModelConfig>(path);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->tip_mm, c.tip_mm);
  EXPECT_EQ(back->disc_diameter_mm, c.disc_diameter_mm);
}

}  // namespace
}  // namespace hpt::models
