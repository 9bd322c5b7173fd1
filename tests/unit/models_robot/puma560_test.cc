#include "hpt/models/puma560.h"

#include <gtest/gtest.h>

#include "hpt/testing/eigen.h"

namespace hpt::models {
namespace {

// Expected poses, derived by hand from the standard DH table (not from the code under test).
// With theta1 = theta4 = theta6 = 0 the arm moves in the x-z plane of the base:
//  - A1 = TransZ(d1) RotX(90) makes z1 = -y0 and y1 = +z0, so a rotation theta about z1 maps x1 to
//    (cos theta, 0, sin theta) in the base: the upper arm direction is (c2, 0, s2);
//  - the offset d3 runs along z2 = z1 = -y0, and after RotX(-90) of A3 the forearm axis z3 is
//    (-s23, 0, c23);
//  - wrist centre = (0, 0, d1) + a2 (c2, 0, s2) + (0, -d3, 0) + a3 (c23, 0, s23) + d4 (-s23, 0, c23),
//  - orientation: RotX(90) Rz(t23) RotX(-90) . RotX(90) Rz(t5) RotX(-90) = Ry(-(t23 + t5)),
//    because RotX(90) Rz(t) RotX(-90) is a rotation by t about RotX(90) z = -y.
// Corke's joint sets (Robotics Toolbox mdl_puma560): qz = 0, qr = (0, 90, -90, 0, 0, 0) deg
// ("ready", straight up), qs = (0, 0, -90, 0, 0, 0) deg ("stretch"), qn = (0, 45, 180, 0, 45, 0)
// deg ("nominal").
constexpr double d1 = 671.8, a2 = 431.8, d3 = 150.05, a3 = 20.3, d4 = 431.8;

Eigen::Matrix<double, 6, 1> Deg(double t1, double t2, double t3, double t4, double t5, double t6) {
  Eigen::Matrix<double, 6, 1> q;
  q << DegToRad(t1), DegToRad(t2), DegToRad(t3), DegToRad(t4), DegToRad(t5), DegToRad(t6);
  return q;
}

Eigen::Vector3d PlanarWrist(double t2_deg, double t3_deg) {
  const double t2 = DegToRad(t2_deg), t23 = DegToRad(t2_deg + t3_deg);
  return Eigen::Vector3d(0, 0, d1) + a2 * Eigen::Vector3d(std::cos(t2), 0, std::sin(t2)) + Eigen::Vector3d(0, -d3, 0) +
         a3 * Eigen::Vector3d(std::cos(t23), 0, std::sin(t23)) + d4 * Eigen::Vector3d(-std::sin(t23), 0, std::cos(t23));
}

Eigen::Matrix3d Ry(double deg) { return Eigen::AngleAxisd(DegToRad(deg), Eigen::Vector3d::UnitY()).toRotationMatrix(); }

TEST(Puma560Test, ZeroJointsGiveIdentityRotationAndTheSumOfTheLinks) {
  const Pose X = Puma560::ForwardKinematics(Deg(0, 0, 0, 0, 0, 0));
  // qz: (a2 + a3, -d3, d1 + d4) = (452.1, -150.05, 1103.6) mm, R = I.
  EXPECT_EIGEN_NEAR(X.translation(), Eigen::Vector3d(452.1, -150.05, 1103.6), 1e-9);
  EXPECT_EIGEN_NEAR(X.linear(), Eigen::Matrix3d::Identity(), 1e-12);
}

TEST(Puma560Test, ReadyPoseStandsStraightUp) {
  const Pose X = Puma560::ForwardKinematics(Deg(0, 90, -90, 0, 0, 0));
  // qr: theta23 = 0: (a3, -d3, d1 + a2 + d4) = (20.3, -150.05, 1535.4) mm, R = I.
  EXPECT_EIGEN_NEAR(X.translation(), Eigen::Vector3d(20.3, -150.05, 1535.4), 1e-9);
  EXPECT_EIGEN_NEAR(X.linear(), Eigen::Matrix3d::Identity(), 1e-12);
}

TEST(Puma560Test, StretchPoseReachesOutHorizontally) {
  const Pose X = Puma560::ForwardKinematics(Deg(0, 0, -90, 0, 0, 0));
  // qs: theta23 = -90: (a2 + d4, -d3, d1 - a3) = (863.6, -150.05, 651.5) mm, R = Ry(90).
  EXPECT_EIGEN_NEAR(X.translation(), Eigen::Vector3d(863.6, -150.05, 651.5), 1e-9);
  EXPECT_EIGEN_NEAR(X.linear(), Ry(90), 1e-12);
  EXPECT_EIGEN_NEAR(X.translation(), PlanarWrist(0, -90), 1e-9);
}

TEST(Puma560Test, NominalPoseMatchesThePlanarDerivationAndCorkesPrintedValues) {
  const Pose X = Puma560::ForwardKinematics(Deg(0, 45, 180, 0, 45, 0));
  EXPECT_EIGEN_NEAR(X.translation(), PlanarWrist(45, 180), 1e-9);
  // Ry(-(225 + 45)) = Ry(90).
  EXPECT_EIGEN_NEAR(X.linear(), Ry(90), 1e-12);
  // Corke prints fkine(qn) for a base at height 0 as t = (0.5963, -0.1501, -0.0144) m with
  // R = [0 0 1; 0 1 0; -1 0 0]; the reference's table adds d1 = 0.6718 m to z.
  EXPECT_EIGEN_NEAR(X.translation(), Eigen::Vector3d(596.3, -150.1, -14.4 + 671.8), 0.06);
}

}  // namespace
}  // namespace hpt::models
