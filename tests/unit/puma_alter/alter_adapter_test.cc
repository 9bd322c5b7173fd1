#include "hpt/puma_alter/alter_adapter.h"

#include <gtest/gtest.h>

#include "hpt/testing/eigen.h"

namespace hpt::puma_alter {
namespace {

constexpr TimeNs kMs = kNsPerMs;

AlterAdapter Make() { return *AlterAdapter::Create(AdapterConfig{}); }

AlterStatus InAlter(std::uint16_t cycle) {
  AlterStatus s;
  s.cycle = cycle;
  s.flags.in_alter = true;
  s.flags.arm_power = true;
  s.w_f = {800, 190, 500, 0, 90, 0};
  return s;
}

TEST(AlterAdapterTest, NoCommandGivesAZeroCorrectionEchoingTheCycle) {
  AlterAdapter a = Make();
  const AdapterCycle c = a.OnStatus(InAlter(17), 1000 * kMs, true);
  EXPECT_EQ(c.correction.cycle, 17);
  EXPECT_TRUE(c.correction.IsZero());
  EXPECT_FALSE(c.command_used);
  EXPECT_EQ(c.state.stamp_ns, 1000 * kMs);
  EXPECT_EQ(c.state.flags, kStateInAlter | kStateArmPower | kStateLinkUp);
}

TEST(AlterAdapterTest, OutsideAlterTheAdapterAsksToEnter) {
  AlterAdapter a = Make();
  AlterStatus s = InAlter(1);
  s.flags.in_alter = false;
  EXPECT_TRUE(a.OnStatus(s, 0, true).correction.enter);
}

TEST(AlterAdapterTest, FlangeScrewBecomesAToolModeStepOfOneCycle) {
  AlterAdapter a = Make();
  ScrewCommand cmd;
  cmd.v_mm_s = {50, 0, -20};
  cmd.w_deg_s = {0, 10, 0};
  cmd.received_ns = 990 * kMs;
  a.SetScrew(cmd);
  const AdapterCycle c = a.OnStatus(InAlter(2), 1000 * kMs, true);
  EXPECT_TRUE(c.command_used);
  EXPECT_TRUE(c.correction.tool_frame);
  EXPECT_FALSE(c.correction.cumulative);
  EXPECT_EIGEN_NEAR(c.correction.d_mm, Eigen::Vector3d(1.4, 0, -0.56), 1e-9);
  EXPECT_EIGEN_NEAR(c.correction.r_deg, Eigen::Vector3d(0, 0.28, 0), 1e-9);
}

TEST(AlterAdapterTest, CommandOlderThanOneCycleIsNeverSent) {
  AlterAdapter a = Make();
  ScrewCommand cmd;
  cmd.v_mm_s = {50, 0, 0};
  cmd.received_ns = 1000 * kMs;
  a.SetScrew(cmd);
  EXPECT_FALSE(a.OnStatus(InAlter(1), 1028 * kMs, true).correction.IsZero());
  const AdapterCycle late = a.OnStatus(InAlter(2), 1029 * kMs, true);
  EXPECT_TRUE(late.correction.IsZero());
  EXPECT_TRUE(late.stale_command);
}

TEST(AlterAdapterTest, FastScrewIsScaledBelowTheControllerLimitsKeepingDirection) {
  AlterAdapter a = Make();
  ScrewCommand cmd;
  cmd.v_mm_s = {300, 400, 0};
  cmd.received_ns = 1000 * kMs;
  a.SetScrew(cmd);
  const AlterCorrection c = a.OnStatus(InAlter(1), 1000 * kMs, true).correction;
  EXPECT_LE(c.d_mm.norm(), 2.8);
  EXPECT_GT(c.d_mm.norm(), 2.7);
  EXPECT_NEAR(c.d_mm.x() / c.d_mm.y(), 0.75, 5e-3);  // 0.01 mm wire resolution
}

TEST(AlterAdapterTest, SetPointBecomesAWorldStepTowardTheTarget) {
  AdapterConfig cfg;
  cfg.tool_f_t = {0, 0, 100, 0, 0, 0};
  AlterAdapter a = *AlterAdapter::Create(cfg);
  const AlterStatus s = InAlter(1);
  const Pose X_W_F = ToPose(s.w_f);
  SetPointCommand sp;
  sp.is_tool = true;
  sp.X_W_target = X_W_F * MakeTranslation(1, 0, 100);  // 1 mm along the flange x, tool 100 mm out
  sp.received_ns = 1000 * kMs;
  a.SetSetPoint(sp);
  const AlterCorrection c = a.OnStatus(s, 1000 * kMs, true).correction;
  EXPECT_FALSE(c.tool_frame);
  EXPECT_EIGEN_NEAR(c.d_mm, (X_W_F.linear() * Eigen::Vector3d(1, 0, 0)).eval(), 0.006);
  EXPECT_LT(c.r_deg.norm(), 1e-9);
}

TEST(AlterAdapterTest, CycleCounterIsUnwrappedPast65535) {
  AlterAdapter a = Make();
  EXPECT_EQ(a.OnStatus(InAlter(65534), 0, true).state.cycle, 65534u);
  EXPECT_EQ(a.OnStatus(InAlter(65535), 0, true).state.cycle, 65535u);
  EXPECT_EQ(a.OnStatus(InAlter(0), 0, true).state.cycle, 65536u);
  EXPECT_EQ(a.OnStatus(InAlter(2), 0, true).state.cycle, 65538u);
}

TEST(AlterAdapterTest, LeaveRequestSetsLeaveAndStopsMotion) {
  AlterAdapter a = Make();
  ScrewCommand cmd;
  cmd.v_mm_s = {50, 0, 0};
  cmd.received_ns = 1000 * kMs;
  a.SetScrew(cmd);
  a.RequestLeave();
  const AlterCorrection c = a.OnStatus(InAlter(1), 1000 * kMs, true).correction;
  EXPECT_TRUE(c.leave);
  EXPECT_TRUE(c.IsZero());
}

TEST(AlterAdapterTest, InvalidConfigNamesTheField) {
  AdapterConfig cfg;
  cfg.step_margin = 1.5;
  auto a = AlterAdapter::Create(cfg);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("step_margin: 1.5"), std::string::npos);
}

}  // namespace
}  // namespace hpt::puma_alter
