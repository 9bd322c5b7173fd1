#include "hpt/core/state_vector.h"

#include <gtest/gtest.h>

#include <random>

#include "hpt/testing/eigen.h"

namespace hpt {
namespace {

constexpr double kRotationTol = 1e-12;
constexpr int kSamples = 10000;

Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

TEST(StateVectorTest, RotationRoundTripsOverSeededRandomRotations) {
  std::mt19937_64 rng(20261213);
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Matrix3d R = RandomRotation(rng);
    const Eigen::Vector3d ypr = EulerZYXFromRotation(R);
    ASSERT_EIGEN_NEAR(RotationFromEulerZYX(ypr[0], ypr[1], ypr[2]), R, kRotationTol);
    ASSERT_LE(std::abs(ypr[1]), kPi / 2 + 1e-12);
  }
}

TEST(StateVectorTest, AnglesRoundTripInsideTheirRanges) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> yaw(-179.0, 179.0), pitch(-89.0, 89.0);
  for (int i = 0; i < kSamples; ++i) {
    const StateVector s{1.0, -2.0, 3.0, yaw(rng), pitch(rng), yaw(rng)};
    const StateVector back = ToStateVector(ToPose(s));
    ASSERT_NEAR(back.yaw_deg, s.yaw_deg, 1e-9);
    ASSERT_NEAR(back.pitch_deg, s.pitch_deg, 1e-9);
    ASSERT_NEAR(back.roll_deg, s.roll_deg, 1e-9);
    ASSERT_DOUBLE_EQ(back.z_mm, 3.0);
  }
}

TEST(StateVectorTest, GimbalLockPosesReproduceTheirRotation) {
  for (double pitch_deg : {90.0, -90.0}) {
    for (double yaw_deg : {-170.0, -30.0, 0.0, 45.0, 120.0}) {
      for (double roll_deg : {-60.0, 0.0, 33.0}) {
        const Eigen::Matrix3d R =
            RotationFromEulerZYX(DegToRad(yaw_deg), DegToRad(pitch_deg), DegToRad(roll_deg));
        const Eigen::Vector3d ypr = EulerZYXFromRotation(R);
        EXPECT_DOUBLE_EQ(ypr[2], 0.0) << "roll is set to zero at gimbal lock";
        EXPECT_NEAR(RadToDeg(ypr[1]), pitch_deg, 1e-6);
        EXPECT_EIGEN_NEAR(RotationFromEulerZYX(ypr[0], ypr[1], ypr[2]), R, 1e-12);
      }
    }
  }
}

TEST(StateVectorTest, YawPitchRollComposeAsRzRyRx) {
  const Eigen::Matrix3d R = RotationFromEulerZYX(DegToRad(90.0), 0.0, 0.0);
  EXPECT_EIGEN_NEAR(R * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 1e-15);
  const Eigen::Matrix3d R2 = RotationFromEulerZYX(DegToRad(30.0), DegToRad(20.0), DegToRad(10.0));
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(DegToRad(30.0), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                   Eigen::AngleAxisd(DegToRad(20.0), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                   Eigen::AngleAxisd(DegToRad(10.0), Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_EIGEN_NEAR(R2, expected, 1e-15);
}

TEST(PoseTest, LogInvertsExpIncludingNearPi) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d axis(n(rng), n(rng), n(rng));
    axis.normalize();
    for (double angle : {1e-9, 1e-4, 0.3, 2.0, kPi - 1e-4, kPi - 1e-7}) {
      const Eigen::Vector3d w = angle * axis;
      ASSERT_EIGEN_NEAR(RotationLog(RotationExp(w)), w, 1e-6 * std::max(1.0, angle) + 1e-12);
      ASSERT_EIGEN_NEAR(RotationExp(RotationLog(RotationExp(w))), RotationExp(w), 1e-9);
    }
  }
}

TEST(PoseTest, InverseComposesToIdentity) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Pose X_a_b = MakePose(RandomRotation(rng), Eigen::Vector3d(10.0 * i, -3.0, 7.5));
    EXPECT_EIGEN_NEAR((X_a_b * X_a_b.inverse()).matrix(), Eigen::Matrix4d::Identity(), 1e-12);
  }
}

TEST(PoseTest, InterpolationHitsEndsAndMidpoint) {
  const Pose a = MakeTranslation(0, 0, 0);
  Pose b = MakeTranslation(10, 20, 30);
  b.linear() = RotationExp(Eigen::Vector3d(0, 0, 1.0));
  EXPECT_EIGEN_NEAR(InterpolatePose(a, b, 0.0).matrix(), a.matrix(), 1e-12);
  EXPECT_EIGEN_NEAR(InterpolatePose(a, b, 1.0).matrix(), b.matrix(), 1e-12);
  const Pose mid = InterpolatePose(a, b, 0.5);
  EXPECT_EIGEN_NEAR(mid.translation(), Eigen::Vector3d(5, 10, 15), 1e-12);
  EXPECT_NEAR(RotationLog(mid.linear()).z(), 0.5, 1e-12);
}

}  // namespace
}  // namespace hpt
