#include "hpt/puma_alter/alter_adapter.h"

#include <gtest/gtest.h>

#include "hpt/puma_alter/alter_controller.h"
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

// Same-cycle answers: the screw of this cycle's image is waited for, within the deadline.

ScrewCommand ScrewOfImage(TimeNs capture_ns, TimeNs received_ns, double vx) {
  ScrewCommand cmd;
  cmd.v_mm_s = {vx, 0, 0};
  cmd.capture_ns = capture_ns;
  cmd.received_ns = received_ns;
  return cmd;
}

TEST(AlterAdapterTest, CommandWaitIsBoundedByTheDeadlineAndTheLineTime) {
  AdapterConfig cfg;
  EXPECT_EQ(cfg.CommandWaitNs(), 8 * kMs);
  // 20 ms deadline - 38 bytes at 38 400 bps (9.8958 ms) - 1 ms guard.
  cfg.command_wait_ms = 50;
  EXPECT_EQ(cfg.CommandWaitNs(), 20 * kMs - LineTimeNs(kCorrectionFrameBytes, 38400) - kMs);
  EXPECT_NEAR(static_cast<double>(cfg.CommandWaitNs()) * 1e-6, 9.104, 1e-3);
  // At 19 200 bps the CORRECTION alone takes 19.79 ms: nothing is left to wait.
  cfg.profile.baud_bps = 19200;
  EXPECT_EQ(cfg.CommandWaitNs(), 0);
  cfg.command_wait_ms = -1;
  auto a = AlterAdapter::Create(cfg);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("command_wait_ms: -1"), std::string::npos);
}

TEST(AlterAdapterTest, ScrewOfAnEarlierImageWaitsForTheScrewOfThisCycle) {
  AlterAdapter a = Make();
  const TimeNs status_ns = 1000 * kMs;
  a.SetScrew(ScrewOfImage(status_ns - 28 * kMs, status_ns - 25 * kMs, 10));
  a.BeginCycle(InAlter(5), status_ns, true);
  EXPECT_TRUE(a.AwaitsFreshCommand());
  // The screw of this cycle's image (captured at the STATUS stamp) arrives 2.5 ms later.
  a.SetScrew(ScrewOfImage(status_ns, status_ns + 2500000, 20));
  EXPECT_FALSE(a.AwaitsFreshCommand());
  const AdapterCycle c = a.FinishCycle(status_ns + 2600000);
  EXPECT_TRUE(c.command_used);
  EXPECT_TRUE(c.same_cycle);
  EXPECT_FALSE(c.set_point);
  EXPECT_EQ(c.command_capture_ns, status_ns);
  EXPECT_EQ(c.command_received_ns, status_ns + 2500000);
  EXPECT_EIGEN_NEAR(c.correction.d_mm, Eigen::Vector3d(0.56, 0, 0), 1e-9);
  EXPECT_EQ(c.state.stamp_ns, status_ns);
}

TEST(AlterAdapterTest, WhenTheWaitRunsOutThePreviousScrewIsUsedIfFreshAtStatus) {
  AlterAdapter a = Make();
  const TimeNs status_ns = 1000 * kMs;
  a.SetScrew(ScrewOfImage(status_ns - 28 * kMs, status_ns - 25 * kMs, 10));
  a.BeginCycle(InAlter(5), status_ns, true);
  const AdapterCycle c = a.FinishCycle(status_ns + 8 * kMs);
  EXPECT_TRUE(c.command_used);
  EXPECT_FALSE(c.same_cycle);
  EXPECT_EQ(c.command_capture_ns, status_ns - 28 * kMs);
  EXPECT_EIGEN_NEAR(c.correction.d_mm, Eigen::Vector3d(0.28, 0, 0), 1e-9);
  // Older than one cycle at the STATUS: stale however long the wait, so zero.
  a.BeginCycle(InAlter(6), status_ns + 28 * kMs + 1, true);
  const AdapterCycle late = a.FinishCycle(status_ns + 30 * kMs);
  EXPECT_TRUE(late.stale_command);
  EXPECT_TRUE(late.correction.IsZero());
}

TEST(AlterAdapterTest, ACommandIsNeverUsedBeforeItWasReceived) {
  AlterAdapter a = Make();
  const TimeNs status_ns = 1000 * kMs;
  a.BeginCycle(InAlter(5), status_ns, true);
  a.SetScrew(ScrewOfImage(status_ns, status_ns + 3 * kMs, 10));
  const AdapterCycle c = a.FinishCycle(status_ns + 2 * kMs);
  EXPECT_FALSE(c.command_used);
  EXPECT_TRUE(c.correction.IsZero());
}

TEST(AlterAdapterTest, OnlyAScrewOfAnEarlierImageInAlterIsWaitedFor) {
  const TimeNs status_ns = 1000 * kMs;
  {  // a screw with no image (a test pattern, a tool) answers at once
    AlterAdapter a = Make();
    a.SetScrew(ScrewOfImage(0, status_ns - kMs, 10));
    a.BeginCycle(InAlter(1), status_ns, true);
    EXPECT_FALSE(a.AwaitsFreshCommand());
  }
  {  // a set point (playback) answers at once
    AlterAdapter a = Make();
    SetPointCommand sp;
    sp.received_ns = status_ns - kMs;
    a.SetSetPoint(sp);
    a.BeginCycle(InAlter(1), status_ns, true);
    EXPECT_FALSE(a.AwaitsFreshCommand());
    EXPECT_TRUE(a.FinishCycle(status_ns).set_point);
  }
  {  // out of ALTER, or leaving, nothing is waited for
    AlterAdapter a = Make();
    a.SetScrew(ScrewOfImage(status_ns - 28 * kMs, status_ns - 25 * kMs, 10));
    AlterStatus out = InAlter(1);
    out.flags.in_alter = false;
    a.BeginCycle(out, status_ns, true);
    EXPECT_FALSE(a.AwaitsFreshCommand());
    a.BeginCycle(InAlter(2), status_ns + 28 * kMs, true);
    EXPECT_TRUE(a.AwaitsFreshCommand());
    a.RequestLeave();
    EXPECT_FALSE(a.AwaitsFreshCommand());
  }
}

TEST(AlterAdapterTest, ASetPointOfAnEarlierStatusIsWaitedForAndThisStatussIsUsed) {
  const TimeNs status_ns = 1000 * kMs;
  AlterAdapter a = Make();
  SetPointCommand sp;
  sp.X_W_target = ToPose(InAlter(1).w_f) * MakeTranslation(0.5, 0, 0);
  sp.is_tool = false;
  sp.status_ns = status_ns - 28 * kMs;  // computed for the previous robot state
  sp.received_ns = status_ns - 27 * kMs;
  a.SetSetPoint(sp);
  a.BeginCycle(InAlter(1), status_ns, true);
  EXPECT_TRUE(a.AwaitsFreshCommand());
  sp.status_ns = status_ns;  // the set point of this robot state arrives
  sp.received_ns = status_ns + kMs;
  a.SetSetPoint(sp);
  EXPECT_FALSE(a.AwaitsFreshCommand());
  const AdapterCycle c = a.FinishCycle(status_ns + kMs);
  EXPECT_TRUE(c.set_point);
  EXPECT_TRUE(c.same_cycle);
}

// Playback against the controller when each STATUS is composed before the previous cycle's
// CORRECTION is applied (a CORRECTION may arrive after the next cycle started: the deadline runs
// from the end of STATUS). The set points advance 1.2 mm per cycle along x; the arm must follow
// them one for one, never holding a cycle and double-stepping the next.
TEST(AlterAdapterTest, SetPointsAreCumulativeSoAStatusThatLagsOneCorrectionDoesNotDoubleStep) {
  ControllerConfig ccfg;
  AlterController ctl = *AlterController::Create(ccfg);
  AlterAdapter a = Make();
  std::optional<AlterCorrection> in_flight;
  const Pose X0 = ctl.X_W_F();
  std::vector<double> x;
  for (std::uint16_t k = 0; k < 40; ++k) {
    const AlterStatus s = ctl.MakeStatus(k);  // composed first ...
    if (in_flight) ctl.EndCycle(in_flight);   // ... then the last CORRECTION lands
    const TimeNs t = 1000 * kMs + k * 28 * kMs;
    a.BeginCycle(s, t, true);
    if (s.flags.in_alter) {
      SetPointCommand sp;
      sp.is_tool = false;
      sp.X_W_target = MakeTranslation(1.2 * (k - 2), 0, 0) * X0;  // world x, from the entry pose
      sp.status_ns = t;
      sp.received_ns = t;
      a.SetSetPoint(sp);
      x.push_back(ctl.X_W_F().translation().x() - X0.translation().x());
    }
    const AdapterCycle c = a.FinishCycle(t + kMs);
    if (s.flags.in_alter) {
      EXPECT_TRUE(c.correction.cumulative) << "cycle " << k;
    }
    in_flight = c.correction;
  }
  ASSERT_GT(x.size(), 30u);
  // After the entry cycles, the arm is where the set point of two cycles before put it.
  for (std::size_t i = 3; i < x.size(); ++i) {
    EXPECT_NEAR(x[i] - x[i - 1], 1.2, 0.011) << "cycle " << i << ": a hold or a double step";
  }
  EXPECT_EQ(ctl.refusals(), 0u);
}

TEST(AlterAdapterTest, AnAdapterStartedInsideAlterSendsSetPointsIncrementally) {
  AlterAdapter a = Make();
  SetPointCommand sp;
  sp.is_tool = false;
  sp.X_W_target = MakeTranslation(1, 0, 0) * ToPose(InAlter(1).w_f);
  sp.received_ns = 1000 * kMs;
  a.SetSetPoint(sp);
  const AlterCorrection c = a.OnStatus(InAlter(1), 1000 * kMs, true).correction;
  EXPECT_FALSE(c.cumulative);
  EXPECT_EIGEN_NEAR(c.d_mm, Eigen::Vector3d(1, 0, 0), 0.006);
}

TEST(AlterAdapterTest, WaitEndsAtTheCyclesPhaseNotAfterALateReception) {
  AlterAdapter a = Make();
  const TimeNs t0 = 5000 * kMs, cycle = 28 * kMs;
  // Receptions 0.1 to 0.4 ms after the end of STATUS; cycle 7's arrives 5 ms late.
  const TimeNs delay_us[10] = {300, 100, 400, 200, 300, 100, 200, 5000, 300, 200};
  for (std::uint16_t k = 0; k < 10; ++k) {
    const TimeNs rx = t0 + k * cycle + delay_us[k] * 1000;
    a.BeginCycle(InAlter(static_cast<std::uint16_t>(100 + k)), rx, true);
    if (k == 0) {
      EXPECT_EQ(a.CommandWaitUntilNs(), rx + 8 * kMs) << "no history: the reception itself";
    }
    if (k == 7) {
      // The earliest phase seen is 0.1 ms: the wait ends 8 ms after t0 + 7 cycles + 0.1 ms.
      EXPECT_EQ(a.CommandWaitUntilNs(), t0 + 7 * cycle + 100000 + 8 * kMs);
      EXPECT_EQ(a.status_lateness_ns(), 4900000);
    }
  }
  // A restarted line forgets the phase.
  a.Reset();
  a.BeginCycle(InAlter(1), t0 + 3 * kMs, true);
  EXPECT_EQ(a.CommandWaitUntilNs(), t0 + 3 * kMs + 8 * kMs);
}

}  // namespace
}  // namespace hpt::puma_alter
