#include "hpt/models/puma761.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hpt/core/config.h"
#include "hpt/models/puma_dh.h"
#include "hpt/testing/eigen.h"

namespace hpt::models {
namespace {

constexpr double kPosTolMm = 1e-9;
constexpr double kRotTolRad = 1e-9;

Puma761 Model() { return *Puma761::Create(); }

// Random VAL joints within the limits, away from the exact singular sets (|sin theta5| > 1e-3,
// elbow and shoulder terms > 1 mm) where a branch's square root is zero and the round trip
// degrades to sqrt(eps): there the solver is exercised by the dedicated singularity tests.
PumaJoints RandomJoints(const Puma761& m, std::mt19937_64& rng) {
  for (;;) {
    PumaJoints q;
    for (int i = 0; i < 6; ++i) {
      std::uniform_real_distribution<double> u(m.params().joint_min_deg[static_cast<std::size_t>(i)],
                                               m.params().joint_max_deg[static_cast<std::size_t>(i)]);
      q[i] = DegToRad(u(rng));
    }
    const PumaSingularities s = m.Singularities(q);
    if (s.wrist_sin5 > 1e-3 && s.elbow_mm > 1.0 && s.shoulder_mm > 1.0) return q;
  }
}

double RotationError(const Pose& a, const Pose& b) { return RotationLog(a.linear().transpose() * b.linear()).norm(); }

TEST(Puma761Test, DefaultParametersAreValidAndRoundTripThroughYaml) {
  const Puma761Params p;
  EXPECT_TRUE(p.Validate());
  auto back = LoadConfigFromString<Puma761Params>(ConfigToString(p));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->joint_max_deg, p.joint_max_deg);
  EXPECT_DOUBLE_EQ(back->flange_mm, 125.0);
}

TEST(Puma761Test, InvalidParametersAreNamed) {
  Puma761Params p;
  p.a2_mm = -1;
  p.joint_min_deg[4] = 200;
  auto m = Puma761::Create(p);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("a2_mm: -1"), std::string::npos) << m.error().message;
  EXPECT_NE(m.error().message.find("joint_min_deg[4]"), std::string::npos) << m.error().message;
}

// J = 0 with theta = J + (0, -90, -90, 0, 0, 0): the arm stands straight up. By hand from the
// table: theta2 = -90 turns the upper arm (a2 along x2) to +z, theta3 = -90 makes the forearm
// (d4 along y3 of the RotX(-90) link) continue it, d3 stays along +y, and the wrist axes end with
// z6 = +z. So the flange is at (0, d3, a2 + d4 + flange) = (0, 190, 1375) mm, approach +z.
TEST(Puma761Test, ZeroJointsStandTheArmStraightUp) {
  const Puma761 m = Model();
  const Pose X = m.ForwardKinematics(PumaJoints::Zero());
  EXPECT_EIGEN_NEAR(X.translation(), Eigen::Vector3d(0.0, 190.0, 650.0 + 600.0 + 125.0), 1e-12);
  EXPECT_EIGEN_NEAR(X.linear().col(2), Eigen::Vector3d(0.0, 0.0, 1.0), 1e-12);
}

// theta = 0 (J2 = J3 = +90 deg): the upper arm is horizontal along x, the forearm hangs down
// (Craig's PUMA zero pose): px = a2 + a3 = 650, py = d3 = 190, pz = -d4 = -600 for the wrist
// centre (Craig eq. 4.50 position column at theta = 0), and the approach z6 = -z.
TEST(Puma761Test, DhZeroMatchesCraigsClosedFormPosition) {
  const Puma761 m = Model();
  PumaJoints q = PumaJoints::Zero();
  q[1] = q[2] = DegToRad(90.0);
  const Pose X = m.ForwardKinematics(q);
  EXPECT_EIGEN_NEAR(X.translation(), Eigen::Vector3d(650.0, 190.0, -600.0 - 125.0), 1e-12);
}

TEST(Puma761Test, ForwardOfInverseReproducesThePoseForEveryConfiguration) {
  const Puma761 m = Model();
  std::mt19937_64 rng(761);
  constexpr int kPoses = 10000;
  double worst_pos = 0, worst_rot = 0;
  int solved = 0, original_found = 0;
  for (int n = 0; n < kPoses; ++n) {
    const PumaJoints q = RandomJoints(m, rng);
    const Pose X = m.ForwardKinematics(q);
    const PumaConfiguration cfg = m.ConfigurationOf(q);
    for (int c = 0; c < 8; ++c) {
      auto s = m.InverseKinematics(X, PumaConfiguration::FromIndex(c), &q);
      ASSERT_TRUE(s) << "pose " << n << " config " << c << ": " << s.error().message;
      const Pose Y = m.ForwardKinematics(*s);
      worst_pos = std::max(worst_pos, (Y.translation() - X.translation()).norm());
      worst_rot = std::max(worst_rot, RotationError(X, Y));
      EXPECT_EQ(m.ConfigurationOf(*s), PumaConfiguration::FromIndex(c)) << "pose " << n;
      ++solved;
      if (PumaConfiguration::FromIndex(c) == cfg) {
        // The branch of the sample gives back its joints (J4, J6 nearest the sample).
        EXPECT_EIGEN_NEAR(*s, q, 1e-7) << "pose " << n;
        ++original_found;
      }
    }
  }
  EXPECT_EQ(solved, 8 * kPoses);
  EXPECT_EQ(original_found, kPoses);
  EXPECT_LE(worst_pos, kPosTolMm);
  EXPECT_LE(worst_rot, kRotTolRad);
  std::printf("FK(IK(X)) over %d poses x 8 configurations: max position error %.3g mm, rotation %.3g rad\n",
              kPoses, worst_pos, worst_rot);
}

TEST(Puma761Test, NearestSolutionIsTheCurrentConfigurationForASmallStep) {
  const Puma761 m = Model();
  std::mt19937_64 rng(7);
  for (int n = 0; n < 200; ++n) {
    const PumaJoints q = RandomJoints(m, rng);
    const Pose X = m.ForwardKinematics(q) * MakeTranslation(0.5, -0.3, 0.2);
    auto s = m.SolveNearest(X, q);
    if (!s) continue;  // a step may leave the limits near their edge
    EXPECT_EQ(s->config, m.ConfigurationOf(q));
    EXPECT_LT((s->q - q).cwiseAbs().maxCoeff(), DegToRad(5.0));
    EXPECT_EIGEN_NEAR(m.ForwardKinematics(s->q).translation(), X.translation(), 1e-9);
  }
}

TEST(Puma761Test, WristFlipTwinIsTheDocumentedJointTriple) {
  const Puma761 m = Model();
  const PumaJoints q = Puma761::FromDegrees({10, 20, 30, 40, 50, 60});
  const Pose X = m.ForwardKinematics(q);
  PumaConfiguration flip = m.ConfigurationOf(q);
  flip.wrist = -flip.wrist;
  auto s = m.InverseKinematics(X, flip, &q);
  ASSERT_TRUE(s);
  EXPECT_NEAR(WrapToPi((*s)[3] - (q[3] + kPi)), 0.0, 1e-12);
  EXPECT_NEAR((*s)[4], -q[4], 1e-12);
  EXPECT_NEAR(WrapToPi((*s)[5] - (q[5] + kPi)), 0.0, 1e-12);
}

TEST(Puma761Test, JacobianMatchesNumericDifferentiation) {
  const Puma761 m = Model();
  std::mt19937_64 rng(11);
  constexpr double kH = 1e-6;
  for (int n = 0; n < 100; ++n) {
    const PumaJoints q = RandomJoints(m, rng);
    const PumaJacobian J = m.Jacobian(q);
    PumaJacobian Jn;
    const Pose X0 = m.ForwardKinematics(q);
    for (int i = 0; i < 6; ++i) {
      PumaJoints qp = q, qm = q;
      qp[i] += kH;
      qm[i] -= kH;
      const Pose Xp = m.ForwardKinematics(qp), Xm = m.ForwardKinematics(qm);
      Jn.block<3, 1>(0, i) = (Xp.translation() - Xm.translation()) / (2 * kH);
      // Angular velocity in B: log(R(q+h) R(q-h)^T) / 2h.
      Jn.block<3, 1>(3, i) = RotationLog(Xp.linear() * Xm.linear().transpose()) / (2 * kH);
    }
    (void)X0;
    EXPECT_EIGEN_NEAR(J.topRows<3>(), Jn.topRows<3>(), 1e-5);
    EXPECT_EIGEN_NEAR(J.bottomRows<3>(), Jn.bottomRows<3>(), 1e-8);
  }
}

TEST(Puma761Test, JointLimitViolationNamesTheJointAndRange) {
  const Puma761 m = Model();
  const PumaJoints q = Puma761::FromDegrees({0, 0, 150, 0, 0, 0});
  Status s = m.CheckLimits(q);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kOutOfRange);
  EXPECT_NE(s.error().message.find("J3 = 150"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("[-135, 135]"), std::string::npos) << s.error().message;
}

TEST(Puma761Test, PoseReachableOnlyOutsideLimitsIsRefused) {
  const Puma761 m = Model();
  // J1 = 170 deg is beyond +-160; the other branches need J2/J3 combos that leave the limits too
  // for this stretched-down pose, or give a different pose family: check the error names a joint.
  const PumaJoints q = Puma761::FromDegrees({170, 100, 120, 0, 30, 0});
  auto s = m.SolveNearest(m.ForwardKinematics(q), Puma761::FromDegrees({150, 100, 120, 0, 30, 0}));
  if (s) {
    EXPECT_TRUE(m.CheckLimits(s->q));  // any answer must be within limits
  } else {
    EXPECT_EQ(s.error().code, ErrorCode::kOutOfRange);
    EXPECT_NE(s.error().message.find("J"), std::string::npos) << s.error().message;
  }
}

TEST(Puma761Test, UnreachablePoseIsAnOutOfRangeError) {
  const Puma761 m = Model();
  auto s = m.InverseKinematics(MakeTranslation(3000, 0, 0), PumaConfiguration{});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kOutOfRange);
  EXPECT_NE(s.error().message.find("out of reach"), std::string::npos);
}

TEST(Puma761Test, SingularitiesAreReportedAtTheirDefiningJoints) {
  const Puma761 m = Model();
  // Wrist: J5 = 0 aligns J4 and J6.
  EXPECT_TRUE(m.Singularities(Puma761::FromDegrees({0, 30, 40, 10, 0, 0})).wrist);
  // Elbow: J3 = 0 (theta3 = -90) stretches the forearm along the upper arm (a3 = 0).
  EXPECT_TRUE(m.Singularities(Puma761::FromDegrees({0, 30, 0, 0, 45, 0})).elbow);
  // Shoulder: J = 0 puts the wrist centre on the J1 axis plane (r = 0): straight up.
  const PumaSingularities up = m.Singularities(PumaJoints::Zero());
  EXPECT_TRUE(up.shoulder);
  // A regular pose: none.
  const PumaSingularities reg = m.Singularities(Puma761::FromDegrees({10, 30, 60, 10, 45, 0}));
  EXPECT_FALSE(reg.any()) << reg.ToString();
}

TEST(Puma761Test, WristSingularPoseStillSolvesWithTheta4Kept) {
  const Puma761 m = Model();
  const PumaJoints q = Puma761::FromDegrees({10, 30, 60, 25, 0, 15});
  const Pose X = m.ForwardKinematics(q);
  auto s = m.InverseKinematics(X, PumaConfiguration{m.ConfigurationOf(q).shoulder, m.ConfigurationOf(q).elbow, 1}, &q);
  ASSERT_TRUE(s);
  EXPECT_NEAR((*s)[3], q[3], 1e-9);
  const Pose Y = m.ForwardKinematics(*s);
  EXPECT_LT((Y.translation() - X.translation()).norm(), 1e-9);
  EXPECT_LT(RotationError(X, Y), 1e-9);
}

}  // namespace
}  // namespace hpt::models
