#include "hpt/puma_alter/alter_controller.h"

#include <gtest/gtest.h>

#include "hpt/testing/eigen.h"

namespace hpt::puma_alter {
namespace {

AlterController MakeController(ControllerConfig cfg = {}) {
  auto c = AlterController::Create(cfg);
  EXPECT_TRUE(c) << c.error().message;
  return std::move(*c);
}

AlterCorrection Enter() {
  AlterCorrection c;
  c.enter = true;
  return c;
}

TEST(AlterControllerTest, DefaultConfigIsValidAndStartsOutOfAlter) {
  AlterController c = MakeController();
  EXPECT_FALSE(c.in_alter());
  const AlterStatus s = c.MakeStatus(3);
  EXPECT_EQ(s.cycle, 3);
  EXPECT_TRUE(s.flags.arm_power);
  EXPECT_FALSE(s.flags.in_alter);
}

TEST(AlterControllerTest, CorrectionWithoutEnterIsIgnoredOutsideAlter) {
  AlterController c = MakeController();
  const Pose X0 = c.X_W_F();
  AlterCorrection k;
  k.d_mm = {1, 0, 0};
  const CycleReport r = c.EndCycle(k);
  EXPECT_FALSE(r.moved);
  EXPECT_FALSE(c.in_alter());
  EXPECT_EIGEN_NEAR(c.X_W_F().matrix(), X0.matrix(), 0.0);
}

TEST(AlterControllerTest, WorldCorrectionMovesTheFlangeByItsTranslation) {
  AlterController c = MakeController();
  ASSERT_TRUE(c.EndCycle(Enter()).entered);
  const Pose X0 = c.X_W_F();
  AlterCorrection k;
  k.d_mm = {1.5, -0.5, 0.25};
  k.r_deg = {0.0, 0.5, 0.0};
  const CycleReport r = c.EndCycle(k);
  EXPECT_TRUE(r.moved);
  EXPECT_FALSE(r.clamped);
  EXPECT_EIGEN_NEAR(c.X_W_F().translation(), (X0.translation() + k.d_mm).eval(), 1e-9);
  EXPECT_EIGEN_NEAR(c.X_W_F().linear(), (RotationExp(Eigen::Vector3d(0, DegToRad(0.5), 0)) * X0.linear()).eval(), 1e-9);
}

TEST(AlterControllerTest, StepBeyondTheCycleLimitIsClampedToItAndFlagged) {
  AlterController c = MakeController();
  c.EndCycle(Enter());
  const Pose X0 = c.X_W_F();
  AlterCorrection k;
  k.d_mm = {0, 0, 10};  // 357 mm/s
  const CycleReport r = c.EndCycle(k);
  EXPECT_TRUE(r.clamped);
  EXPECT_TRUE(c.limit_hit());
  EXPECT_TRUE(c.MakeStatus(0).flags.limit_hit);
  EXPECT_NEAR((c.X_W_F().translation() - X0.translation()).norm(), 2.8, 1e-9);
}

TEST(AlterControllerTest, CorrectionThatWouldCrossAJointLimitIsRefusedAndTheArmHeld) {
  ControllerConfig cfg;
  cfg.initial_joints_deg = {0.0, 30.0, 60.0, 0.0, 99.0, 0.0};  // J5 one degree inside its limit
  AlterController c = MakeController(cfg);
  c.EndCycle(Enter());
  const models::PumaJoints q0 = c.joints();
  // Tilting the tool about the flange's J5 axis: the rotation that increases theta5.
  const Eigen::Vector3d axis = c.arm().LinkFrames(q0)[4].linear().col(2);
  int refused = 0;
  for (int i = 0; i < 5; ++i) {
    AlterCorrection k;
    k.r_deg = axis * 1.5;
    const CycleReport r = c.EndCycle(k);
    if (r.refused) {
      ++refused;
      EXPECT_NE(r.refusal.find("J5"), std::string::npos) << r.refusal;
    }
  }
  EXPECT_GE(refused, 1);
  EXPECT_LE(RadToDeg(c.joints()[4]), 100.0);
  EXPECT_TRUE(c.in_alter());
}

TEST(AlterControllerTest, MissedCyclesHoldTheArmAfterTheConfiguredCount) {
  AlterController c = MakeController();
  c.EndCycle(Enter());
  for (int i = 1; i < 5; ++i) {
    const CycleReport r = c.EndCycle(std::nullopt);
    EXPECT_TRUE(r.missed);
    EXPECT_FALSE(r.held);
    EXPECT_EQ(c.consecutive_missed(), i);
  }
  const CycleReport r = c.EndCycle(std::nullopt);
  EXPECT_TRUE(r.held);
  EXPECT_FALSE(c.in_alter());
  EXPECT_TRUE(c.error());
  EXPECT_TRUE(c.MakeStatus(0).flags.error);
  // Re-entry clears the error.
  EXPECT_TRUE(c.EndCycle(Enter()).entered);
  EXPECT_FALSE(c.error());
}

TEST(AlterControllerTest, AValidCorrectionResetsTheConsecutiveMissCount) {
  AlterController c = MakeController();
  c.EndCycle(Enter());
  c.EndCycle(std::nullopt);
  c.EndCycle(std::nullopt);
  c.EndCycle(AlterCorrection{});
  EXPECT_EQ(c.consecutive_missed(), 0);
  EXPECT_EQ(c.total_missed(), 2u);
}

TEST(AlterControllerTest, CumulativeCorrectionsRestateTheOffsetFromTheNominalLocation) {
  AlterController c = MakeController();
  c.EndCycle(Enter());
  const Pose X0 = c.X_W_F();
  AlterCorrection k;
  k.cumulative = true;
  k.d_mm = {2, 0, 0};
  c.EndCycle(k);
  c.EndCycle(k);
  EXPECT_EIGEN_NEAR(c.X_W_F().translation(), (X0.translation() + k.d_mm).eval(), 1e-9);
}

TEST(AlterControllerTest, LeaveEndsAlterWithoutError) {
  AlterController c = MakeController();
  c.EndCycle(Enter());
  AlterCorrection k;
  k.leave = true;
  EXPECT_TRUE(c.EndCycle(k).left);
  EXPECT_FALSE(c.in_alter());
  EXPECT_FALSE(c.error());
}

TEST(AlterControllerTest, SingularOrOutOfLimitInitialJointsAreInvalidConfig) {
  ControllerConfig cfg;
  cfg.initial_joints_deg = {0, 0, 0, 0, 0, 0};  // straight up: singular
  auto c = AlterController::Create(cfg);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("initial_joints_deg"), std::string::npos) << c.error().message;
}

}  // namespace
}  // namespace hpt::puma_alter

namespace hpt::puma_alter {
namespace {

// The program enters ALTER (emulator: at link-up); with accept_enter off the ENTER and LEAVE
// bits of the project's extension are ignored.
TEST(AlterControllerTest, TheProgramEntersAlterAndEnterBitsCanBeSwitchedOff) {
  ControllerConfig cfg;
  cfg.accept_enter = false;
  AlterController c = MakeController(cfg);
  EXPECT_FALSE(c.EndCycle(Enter()).entered);
  EXPECT_FALSE(c.in_alter());
  EXPECT_FALSE(c.EndCycle(std::nullopt).missed) << "no miss out of ALTER";
  ASSERT_TRUE(c.Enter());
  EXPECT_TRUE(c.in_alter());
  const Pose X0 = c.X_W_F();
  AlterCorrection k;
  k.d_mm = {1, 0, 0};
  k.leave = true;
  EXPECT_TRUE(c.EndCycle(k).moved);
  EXPECT_TRUE(c.in_alter()) << "LEAVE ignored";
  EXPECT_NEAR(c.X_W_F().translation().x() - X0.translation().x(), 1.0, 1e-9);
  // Five misses hold the arm; the program's entry clears the error.
  for (int i = 0; i < 5; ++i) c.EndCycle(std::nullopt);
  EXPECT_TRUE(c.error());
  EXPECT_FALSE(c.in_alter());
  ASSERT_TRUE(c.Enter());
  EXPECT_FALSE(c.error());
  EXPECT_TRUE(c.Leave());
  EXPECT_FALSE(c.in_alter());
  EXPECT_FALSE(c.error());
  cfg.arm_power = false;
  AlterController off = MakeController(cfg);
  EXPECT_FALSE(off.Enter()) << "no ALTER without arm power";
}

}  // namespace
}  // namespace hpt::puma_alter
