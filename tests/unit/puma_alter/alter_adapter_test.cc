#include "hpt/puma_alter/alter_adapter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "hpt/puma_alter/alter_controller.h"
#include "hpt/testing/eigen.h"

namespace hpt::puma_alter {
namespace {

constexpr TimeNs kMs = kNsPerMs;

AlterAdapter MakeAdapter() { return *AlterAdapter::Create(AdapterConfig{}); }

AlterStatus InAlter(std::uint16_t cycle) {
  AlterStatus s;
  s.cycle = cycle;
  s.flags.in_alter = true;
  s.flags.arm_power = true;
  s.w_f = {800, 190, 500, 0, 90, 0};
  return s;
}

TEST(AlterAdapterTest, NoCommandGivesAZeroCorrectionEchoingTheCycle) {
  AlterAdapter a = MakeAdapter();
  const AdapterCycle c = a.OnStatus(InAlter(17), 1000 * kMs, true);
  EXPECT_EQ(c.correction.cycle, 17);
  EXPECT_TRUE(c.correction.IsZero());
  EXPECT_FALSE(c.command_used);
  // Stamped at the estimated sampling instant: 16.15 ms of STATUS line time and the 1 ms lead
  // before its reception.
  EXPECT_EQ(c.state.stamp_ns, 1000 * kMs - 16145833 - 1 * kMs);
  EXPECT_EQ(c.state.flags, kStateInAlter | kStateArmPower | kStateLinkUp);
}

TEST(AlterAdapterTest, OutsideAlterTheAdapterAsksToEnter) {
  AlterAdapter a = MakeAdapter();
  AlterStatus s = InAlter(1);
  s.flags.in_alter = false;
  EXPECT_TRUE(a.OnStatus(s, 0, true).correction.enter);
}

TEST(AlterAdapterTest, FlangeScrewBecomesAToolModeStepOfOneCycle) {
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
  EXPECT_EQ(a.OnStatus(InAlter(65534), 0, true).state.cycle, 65534u);
  EXPECT_EQ(a.OnStatus(InAlter(65535), 0, true).state.cycle, 65535u);
  EXPECT_EQ(a.OnStatus(InAlter(0), 0, true).state.cycle, 65536u);
  EXPECT_EQ(a.OnStatus(InAlter(2), 0, true).state.cycle, 65538u);
}

TEST(AlterAdapterTest, LeaveRequestSetsLeaveAndStopsMotion) {
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
  EXPECT_EQ(c.state.stamp_ns, status_ns - AdapterConfig{}.SamplingBeforeEndNs());
}

TEST(AlterAdapterTest, WhenTheWaitRunsOutThePreviousScrewIsUsedIfFreshAtStatus) {
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
    AlterAdapter a = MakeAdapter();
    a.SetScrew(ScrewOfImage(0, status_ns - kMs, 10));
    a.BeginCycle(InAlter(1), status_ns, true);
    EXPECT_FALSE(a.AwaitsFreshCommand());
  }
  {  // a set point (playback) answers at once
    AlterAdapter a = MakeAdapter();
    SetPointCommand sp;
    sp.received_ns = status_ns - kMs;
    a.SetSetPoint(sp);
    a.BeginCycle(InAlter(1), status_ns, true);
    EXPECT_FALSE(a.AwaitsFreshCommand());
    EXPECT_TRUE(a.FinishCycle(status_ns).set_point);
  }
  {  // out of ALTER, or leaving, nothing is waited for
    AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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
  AlterAdapter a = MakeAdapter();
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

// The adaptive wait (alter_adapter.h): the screws of the last cycles arriving 8.6 ms after their
// STATUS raise the wait to 9.1 ms (under the deadline's 9.104 ms limit); a screw arriving after
// its cycle was decided is counted late; one straggler leaves the wait alone; screws within
// 3 ms leave it at command_wait_ms; adaptive_wait false never moves it.
std::uint16_t g_cycle = 300;  // the controller's cycle counter of the next STATUS

// Runs `cycles` cycles 28 ms apart from *t, the screw of each cycle's image arriving
// `screw_delay_ns` after its STATUS: before the decision when the wait covers it, else after.
// Returns the last cycle's wait.
TimeNs RunCycles(AlterAdapter* a, int cycles, TimeNs screw_delay_ns, TimeNs* t) {
  TimeNs budget = 0;
  for (int k = 0; k < cycles; ++k) {
    a->BeginCycle(InAlter(g_cycle++), *t, true);
    budget = a->wait_budget_ns();
    const ScrewCommand screw = ScrewOfImage(*t, *t + screw_delay_ns, 10);
    if (screw_delay_ns <= budget) {
      a->SetScrew(screw);
      EXPECT_TRUE(a->FinishCycle(screw.received_ns).same_cycle);
    } else {
      EXPECT_FALSE(a->FinishCycle(a->CommandWaitUntilNs()).same_cycle);
      a->SetScrew(screw);
    }
    *t += 28 * kMs;
  }
  return budget;
}

TEST(AlterAdapterTest, TheWaitFollowsTheScrewsArrivalDelayUpToTheDeadlinesLimit) {
  AdapterConfig adaptive;
  adaptive.adaptive_wait = true;
  AlterAdapter a = *AlterAdapter::Create(adaptive);
  const TimeNs limit = AdapterConfig{}.CommandWaitLimitNs();
  EXPECT_NEAR(static_cast<double>(limit) * 1e-6, 9.104, 1e-3);
  TimeNs t = 7000 * kMs;
  EXPECT_EQ(RunCycles(&a, 10, 3 * kMs, &t), 8 * kMs) << "a fast loop keeps command_wait_ms";
  EXPECT_EQ(a.late_commands(), 0u);
  EXPECT_EQ(RunCycles(&a, 1, 20 * kMs, &t), 8 * kMs);
  EXPECT_EQ(a.late_commands(), 1u) << "arrived after its cycle was decided";
  EXPECT_EQ(RunCycles(&a, 1, 3 * kMs, &t), 8 * kMs) << "one straggler does not raise the wait";
  // The first screw 8.6 ms late misses its cycle (8 ms wait); from the second on the wait is
  // 8.6 ms + the 0.5 ms margin and they make it.
  EXPECT_EQ(RunCycles(&a, 1, 8600 * 1000, &t), 8 * kMs);
  EXPECT_EQ(a.late_commands(), 2u);
  EXPECT_EQ(RunCycles(&a, 3, 8600 * 1000, &t), 9100 * 1000);
  EXPECT_EQ(a.late_commands(), 2u);
  EXPECT_EQ(RunCycles(&a, 3, 15 * kMs, &t), limit) << "never past the deadline's limit";
  EXPECT_EQ(a.late_commands(), 5u);
  // The wait ends at the cycle's phase plus the budget.
  a.BeginCycle(InAlter(g_cycle++), t, true);
  EXPECT_EQ(a.CommandWaitUntilNs(), t + limit);
  // Restarting the line forgets the delays.
  a.Reset();
  a.BeginCycle(InAlter(1), t + 28 * kMs, true);
  EXPECT_EQ(a.wait_budget_ns(), 8 * kMs);

  AdapterConfig fixed;  // the default: the wait stays command_wait_ms
  EXPECT_FALSE(fixed.adaptive_wait);
  AlterAdapter b = *AlterAdapter::Create(fixed);
  EXPECT_EQ(RunCycles(&b, 5, 8600 * 1000, &t), 8 * kMs);
  EXPECT_EQ(b.late_commands(), 5u);
  fixed.command_wait_margin_ms = -0.5;
  auto bad = AlterAdapter::Create(fixed);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("command_wait_margin_ms: -0.5"), std::string::npos) << bad.error().message;
}

// Command checks (alter_adapter.h): each refused command is counted, the one held before stays,
// and every correction sent stays finite and within the per-cycle limits.

// The per-cycle limits the adapter scales to (step_margin 0.99 of 2.8 mm and 1.68 deg).
void ExpectFiniteAndBounded(const AlterCorrection& c, const std::string& where) {
  EXPECT_TRUE(c.d_mm.allFinite() && c.r_deg.allFinite()) << where;
  if (!c.cumulative) {
    EXPECT_LE(c.d_mm.norm(), 2.8 * 0.99 + 0.01) << where;
    EXPECT_LE(c.r_deg.norm(), 1.68 * 0.99 + 0.002) << where;
  }
}

// The refusal a call returned; a failure (and a stand-in that matches no expectation) when the
// command was accepted, so that the checks of the corrections still run.
CommandProblem Refused(const std::optional<CommandProblem>& p) {
  EXPECT_TRUE(p) << "the command was accepted";
  return p.value_or(CommandProblem{static_cast<CommandRefusal>(-1), "(accepted)", 0});
}

CommandSource Writer(std::uint8_t id) {
  CommandSource s{};
  s[0] = 0x01;
  s[15] = id;
  return s;
}

ScrewCommand WorldScrew(Eigen::Vector3d v_mm_s, TimeNs received_ns, CommandSource source = {}) {
  ScrewCommand cmd;
  cmd.world_frame = true;
  cmd.v_mm_s = v_mm_s;
  cmd.received_ns = received_ns;
  cmd.source = source;
  return cmd;
}

// An adapter that saw a STATUS out of ALTER and then the entry (so it knows the nominal location
// and sends set points cumulatively); `*t` is the stamp of the last STATUS.
AlterAdapter EnteredAlter(TimeNs* t) {
  AlterAdapter a = MakeAdapter();
  AlterStatus out = InAlter(1);
  out.flags.in_alter = false;
  *t = 1000 * kMs;
  a.OnStatus(out, *t, true);
  *t += 28 * kMs;
  a.OnStatus(InAlter(2), *t, true);
  return a;
}

TEST(AdapterCommandCheckTest, NaNScrewComponentIsRefusedAndThePreviousScrewStays) {
  AlterAdapter a = MakeAdapter();
  EXPECT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, 990 * kMs)));
  const CommandProblem problem = Refused(a.SetScrew(WorldScrew({20, std::nan(""), 0}, 995 * kMs)));
  EXPECT_EQ(problem.reason, CommandRefusal::kNonFinite);
  EXPECT_STREQ(problem.field, "v_mm_s[1]");
  EXPECT_NE(problem.ToString().find("v_mm_s[1] = nan (non-finite)"), std::string::npos) << problem.ToString();
  EXPECT_EQ(a.command_counts().non_finite, 1u);
  EXPECT_EQ(a.command_counts().accepted, 1u);
  const AdapterCycle c = a.OnStatus(InAlter(2), 1000 * kMs, true);
  EXPECT_TRUE(c.command_used);
  EXPECT_EQ(c.command_received_ns, 990 * kMs);  // the good screw, not the refused one
  EXPECT_EIGEN_NEAR(c.correction.d_mm, Eigen::Vector3d(1.4, 0, 0), 1e-9);
  ExpectFiniteAndBounded(c.correction, "after the NaN screw");
  // With no good screw before it, the arm holds.
  AlterAdapter b = MakeAdapter();
  ScrewCommand inf = WorldScrew({0, 0, 0}, 995 * kMs);
  inf.w_deg_s[2] = -std::numeric_limits<double>::infinity();
  EXPECT_TRUE(b.SetScrew(inf));
  const AdapterCycle held = b.OnStatus(InAlter(2), 1000 * kMs, true);
  EXPECT_FALSE(held.command_used);
  EXPECT_TRUE(held.correction.IsZero());
  EXPECT_EQ(b.command_counts().non_finite, 1u);
}

TEST(AdapterCommandCheckTest, InfiniteSetPointIsRefusedAndLaterCumulativeOffsetsStayFinite) {
  TimeNs t = 0;
  AlterAdapter a = EnteredAlter(&t);
  const Pose X0 = ToPose(InAlter(1).w_f);
  SetPointCommand sp;
  sp.is_tool = false;
  std::vector<double> x, rz;
  // Set points 0.5 mm and 0.1 deg (about world z) apart; at cycle 5 an infinite one follows the
  // good one, at cycle 8 one with a NaN angle (what a NaN yaw on the wire becomes).
  for (std::uint16_t k = 3; k < 14; ++k) {
    const double n = k - 2;
    // World-mode composition (about the world z axis through the flange origin).
    sp.X_W_target =
        MakePose(RotationExp({0, 0, DegToRad(0.1 * n)}) * X0.linear(), X0.translation() + Eigen::Vector3d(0.5 * n, 0, 0));
    sp.received_ns = t;
    EXPECT_FALSE(a.SetSetPoint(sp)) << "cycle " << k;
    if (k == 5) {
      SetPointCommand bad = sp;
      bad.X_W_target.translation().x() = std::numeric_limits<double>::infinity();
      bad.received_ns = t + kMs;
      const CommandProblem problem = Refused(a.SetSetPoint(bad));
      EXPECT_EQ(problem.reason, CommandRefusal::kNonFinite);
      EXPECT_STREQ(problem.field, "X_W_target.translation[0]");
    }
    if (k == 8) {
      SetPointCommand bad = sp;
      bad.X_W_target = ToPose(StateVector{800, 190, 500, std::nan(""), 90, 0});
      bad.received_ns = t + kMs;
      const CommandProblem problem = Refused(a.SetSetPoint(bad));
      EXPECT_EQ(problem.reason, CommandRefusal::kNonFinite);
      EXPECT_STREQ(problem.field, "X_W_target.rotation");
    }
    t += 28 * kMs;
    const AdapterCycle c = a.OnStatus(InAlter(k), t, true);
    ExpectFiniteAndBounded(c.correction, "cycle " + std::to_string(k));
    EXPECT_TRUE(c.correction.cumulative);
    x.push_back(c.correction.d_mm.x());
    rz.push_back(c.correction.r_deg.z());
  }
  EXPECT_EQ(a.command_counts().non_finite, 2u);
  // The offsets follow the good set points before and after the refused ones.
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(x[i], 0.5 * static_cast<double>(i + 1), 0.006) << "cycle " << i + 3;
    EXPECT_NEAR(rz[i], 0.1 * static_cast<double>(i + 1), 0.0006) << "cycle " << i + 3;
  }
}

// The matrix a client gets from a quaternion without normalising it (|q|^2 R for q = |q| q_unit):
// zero for the zero quaternion, a scaled rotation for a non-unit one.
Eigen::Matrix3d UnnormalisedQuaternionMatrix(double w, double x, double y, double z) {
  Eigen::Matrix3d m;
  m << w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),      //
      2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z;
  return m;
}

TEST(AdapterCommandCheckTest, ZeroOrNonUnitQuaternionSetPointIsRefused) {
  AlterAdapter a = MakeAdapter();
  const Pose X_W_F = ToPose(InAlter(1).w_f);
  SetPointCommand good;
  good.is_tool = false;
  good.X_W_target = MakeTranslation(1, 0, 0) * X_W_F;
  good.received_ns = 990 * kMs;
  EXPECT_FALSE(a.SetSetPoint(good));
  SetPointCommand bad = good;
  bad.received_ns = 995 * kMs;
  bad.X_W_target.linear() = UnnormalisedQuaternionMatrix(0, 0, 0, 0);
  CommandProblem problem = Refused(a.SetSetPoint(bad));
  EXPECT_EQ(problem.reason, CommandRefusal::kNotARotation);
  EXPECT_NEAR(problem.value, 1.0, 1e-12);  // R^T R - I = -I
  EXPECT_NE(problem.ToString().find("X_W_target.rotation is not a rotation"), std::string::npos) << problem.ToString();
  bad.X_W_target.linear() = UnnormalisedQuaternionMatrix(1, 1, 0, 0);  // |q|^2 = 2
  EXPECT_TRUE(a.SetSetPoint(bad));
  bad.X_W_target.linear() = -Eigen::Matrix3d::Identity();  // orthonormal, a reflection
  problem = Refused(a.SetSetPoint(bad));
  EXPECT_DOUBLE_EQ(problem.value, -1.0);
  EXPECT_EQ(a.command_counts().not_a_rotation, 3u);
  const AdapterCycle c = a.OnStatus(InAlter(1), 1000 * kMs, true);
  EXPECT_EQ(c.command_received_ns, 990 * kMs);
  EXPECT_EIGEN_NEAR(c.correction.d_mm, Eigen::Vector3d(1, 0, 0), 0.006);
  EXPECT_LT(c.correction.r_deg.norm(), 1e-9);
}

TEST(AdapterCommandCheckTest, StampsFromThePastOrTheFutureAreRefused) {
  AlterAdapter a = MakeAdapter();
  const TimeNs rx = 1000 * kMs;
  ScrewCommand good = WorldScrew({50, 0, 0}, rx - 2 * kMs);
  good.capture_ns = rx - 6 * kMs;  // 4 ms of vision latency
  EXPECT_FALSE(a.SetScrew(good));
  ScrewCommand old = WorldScrew({-50, 0, 0}, rx - kMs);
  old.capture_ns = old.received_ns - 150 * kMs;  // an image 150 ms old (a replay, a stalled client)
  CommandProblem problem = Refused(a.SetScrew(old));
  EXPECT_EQ(problem.reason, CommandRefusal::kStaleStamp);
  EXPECT_STREQ(problem.field, "capture_ns");
  EXPECT_DOUBLE_EQ(problem.value, -150.0);
  EXPECT_NE(problem.ToString().find("150.000 ms before its reception, more than max_stamp_age_ms 100"), std::string::npos)
      << problem.ToString();
  ScrewCommand ahead = WorldScrew({-50, 0, 0}, rx - kMs);
  ahead.capture_ns = ahead.received_ns + 5 * kMs;
  problem = Refused(a.SetScrew(ahead));
  EXPECT_EQ(problem.reason, CommandRefusal::kFutureStamp);
  EXPECT_DOUBLE_EQ(problem.value, 5.0);
  // Set points: status_ns the same way; 100 ms and 1 ms are still accepted (the bounds are inclusive).
  SetPointCommand sp;
  sp.is_tool = false;
  sp.X_W_target = ToPose(InAlter(1).w_f);
  sp.received_ns = rx;
  sp.status_ns = rx - 101 * kMs;
  EXPECT_EQ(Refused(a.SetSetPoint(sp)).reason, CommandRefusal::kStaleStamp);
  EXPECT_EQ(a.command_counts().stale_stamp, 2u);
  EXPECT_EQ(a.command_counts().future_stamp, 1u);
  const AdapterCycle c = a.OnStatus(InAlter(1), rx, true);
  EXPECT_FALSE(c.set_point);
  EXPECT_EQ(c.command_capture_ns, rx - 6 * kMs);
  EXPECT_EIGEN_NEAR(c.correction.d_mm, Eigen::Vector3d(1.4, 0, 0), 1e-9);
  sp.status_ns = rx - 100 * kMs;
  EXPECT_FALSE(a.SetSetPoint(sp));
  ScrewCommand edge = WorldScrew({50, 0, 0}, rx);
  edge.capture_ns = rx + kMs;
  EXPECT_FALSE(a.SetScrew(edge));
  EXPECT_EQ(a.command_counts().accepted, 3u);
}

// The age at the cycle (existing semantics, made explicit): a held command counts when it was
// received at most max_command_age_ms (28 ms) before the STATUS, and by the decision time.
TEST(AdapterCommandCheckTest, HeldCommandAgeIsCheckedAtEveryCycle) {
  for (const bool set_point : {false, true}) {
    AlterAdapter a = MakeAdapter();
    const TimeNs rx = 1000 * kMs;
    if (set_point) {
      SetPointCommand sp;
      sp.is_tool = false;
      sp.X_W_target = MakeTranslation(1, 0, 0) * ToPose(InAlter(1).w_f);
      sp.received_ns = rx;
      ASSERT_FALSE(a.SetSetPoint(sp));
    } else {
      ASSERT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, rx)));
    }
    const AdapterCycle fresh = a.OnStatus(InAlter(1), rx + 28 * kMs, true);
    EXPECT_TRUE(fresh.command_used);
    EXPECT_FALSE(fresh.correction.IsZero());
    const AdapterCycle stale = a.OnStatus(InAlter(2), rx + 28 * kMs + 1, true);
    EXPECT_TRUE(stale.stale_command) << set_point;
    EXPECT_TRUE(stale.correction.IsZero());
    // Accepted commands are never refused later for their age: they go stale instead.
    EXPECT_EQ(a.command_counts().refused(), 0u);
  }
}

TEST(AdapterCommandCheckTest, ASecondWriterIsRefusedUntilTheFirstIsGoneOrAlterIsLeft) {
  TimeNs t = 0;
  AlterAdapter a = EnteredAlter(&t);
  const CommandSource first = Writer(1), second = Writer(2);
  EXPECT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, t, first)));
  ASSERT_TRUE(a.screw_writer());
  EXPECT_EQ(*a.screw_writer(), first);
  const CommandProblem problem = Refused(a.SetScrew(WorldScrew({-50, 0, 0}, t + kMs, second)));
  EXPECT_EQ(problem.reason, CommandRefusal::kOtherWriter);
  EXPECT_EQ(problem.writer, second);
  EXPECT_EQ(problem.latched, first);
  EXPECT_NE(problem.ToString().find("writer 010000000000000000000000.00000002 is not the latched writer "
                                    "010000000000000000000000.00000001"),
            std::string::npos)
      << problem.ToString();
  EXPECT_EQ(a.command_counts().other_writer, 1u);
  t += 28 * kMs;
  AdapterCycle c = a.OnStatus(InAlter(3), t, true);
  ExpectFiniteAndBounded(c.correction, "first writer's screw");
  EXPECT_NEAR(c.correction.d_mm.x(), 1.4, 1e-9);  // the first writer's screw
  // Set points latch their own writer (playback after teaching).
  SetPointCommand sp;
  sp.is_tool = false;
  sp.X_W_target = ToPose(InAlter(1).w_f);
  sp.received_ns = t;
  sp.source = Writer(3);
  EXPECT_FALSE(a.SetSetPoint(sp));
  EXPECT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, t, first)));
  // The first writer goes: its screw is dropped (the arm holds) and the second may command.
  a.WriterGone(first);
  EXPECT_FALSE(a.screw_writer());
  t += 28 * kMs;
  c = a.OnStatus(InAlter(4), t, true);
  EXPECT_FALSE(c.command_used);
  EXPECT_TRUE(c.correction.IsZero());
  EXPECT_FALSE(a.SetScrew(WorldScrew({-50, 0, 0}, t, second)));
  EXPECT_EQ(*a.screw_writer(), second);
  EXPECT_TRUE(a.SetScrew(WorldScrew({50, 0, 0}, t, first)));  // now the first is the stranger
  t += 28 * kMs;
  c = a.OnStatus(InAlter(5), t, true);
  EXPECT_NEAR(c.correction.d_mm.x(), -1.4, 1e-9);
  // Leaving ALTER releases the latches; the next writer in ALTER latches.
  AlterStatus out = InAlter(6);
  out.flags.in_alter = false;
  a.OnStatus(out, t + 28 * kMs, true);
  EXPECT_FALSE(a.screw_writer());
  EXPECT_FALSE(a.set_point_writer());
  a.OnStatus(InAlter(7), t + 56 * kMs, true);
  EXPECT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, t + 56 * kMs, first)));
  EXPECT_EQ(*a.screw_writer(), first);
  EXPECT_EQ(a.command_counts().other_writer, 2u);
}

TEST(AdapterCommandCheckTest, NothingIsLatchedOutsideAlter) {
  AlterAdapter a = MakeAdapter();
  AlterStatus out = InAlter(1);
  out.flags.in_alter = false;
  a.OnStatus(out, 1000 * kMs, true);
  EXPECT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, 1000 * kMs, Writer(1))));
  EXPECT_FALSE(a.SetScrew(WorldScrew({50, 0, 0}, 1001 * kMs, Writer(2))));
  EXPECT_FALSE(a.screw_writer());
  EXPECT_EQ(a.command_counts().accepted, 2u);
}

TEST(AdapterCommandCheckTest, InvalidStampBoundsAndANonFiniteToolNameTheirFields) {
  AdapterConfig cfg;
  cfg.max_stamp_age_ms = 0;
  cfg.max_future_stamp_ms = -1;
  cfg.tool_f_t[4] = std::nan("");
  auto a = AlterAdapter::Create(cfg);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("tool_f_t[4]: nan is not finite"), std::string::npos) << a.error().message;
  EXPECT_NE(a.error().message.find("max_stamp_age_ms: 0 must be > 0"), std::string::npos) << a.error().message;
  EXPECT_NE(a.error().message.find("max_future_stamp_ms: -1 must be >= 0"), std::string::npos) << a.error().message;
}

}  // namespace
}  // namespace hpt::puma_alter

namespace hpt::puma_alter {
namespace {

// Robot state stamps (alter_adapter.h): the estimated sampling instant, on the controller's
// 28 ms grid whatever the reception jitter: the earliest reception phase less the STATUS line
// time (16.15 ms at 38 400 bps) and the sampling lead (1 ms).
TEST(AdapterStampTest, RobotStatesAreStampedAtTheEstimatedSamplingInstantOnTheGrid) {
  AlterAdapter a = MakeAdapter();
  const TimeNs end0 = 5000 * kMs;  // end of the first STATUS on the line
  const TimeNs jitter[] = {0, 3 * kMs, 200 * 1000, 7 * kMs, 0, 1 * kMs, 4 * kMs, 0};
  for (int k = 0; k < 8; ++k) {
    const TimeNs rx = end0 + k * 28 * kMs + jitter[k];
    const RobotStateSample st = a.BeginCycle(InAlter(static_cast<std::uint16_t>(100 + k)), rx, true);
    EXPECT_EQ(st.stamp_ns, end0 + k * 28 * kMs - 16145833 - kMs) << "cycle " << k;
    EXPECT_EQ(a.status_lateness_ns(), jitter[k]) << "cycle " << k;
    (void)a.FinishCycle(rx);
  }
  // The configuration: a longer line time and lead, or reception stamps.
  AdapterConfig cfg;
  cfg.status_line_ms = 20;
  cfg.sampling_lead_ms = 2.5;
  EXPECT_EQ(cfg.SamplingBeforeEndNs(), 22500 * 1000);
  AlterAdapter b = *AlterAdapter::Create(cfg);
  EXPECT_EQ(b.BeginCycle(InAlter(1), end0, true).stamp_ns, end0 - 22500 * 1000);
  cfg.stamp_at_sampling = false;
  AlterAdapter c = *AlterAdapter::Create(cfg);
  EXPECT_EQ(c.BeginCycle(InAlter(1), end0 + 3 * kMs, true).stamp_ns, end0 + 3 * kMs);
  cfg.sampling_lead_ms = 15;
  const Status bad = cfg.Validate();
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("sampling_lead_ms: 15 is outside 0..14"), std::string::npos) << bad.error().message;
  // At 19 200 bps the line time doubles.
  AdapterConfig slow;
  slow.profile.baud_bps = 19200;
  EXPECT_EQ(slow.StatusLineNs(), 32291666);  // truncated ns
}

// The controller's program enters ALTER at every link start-up, so after the adapter's link
// start (Reset) the first STATUS is already in ALTER and is the nominal location: set points go
// out cumulatively. Without controller_enters_on_link_up the nominal location is unknown there.
TEST(AdapterStampTest, FirstStatusInAlterAfterALinkStartIsTheNominalLocation) {
  for (const bool enters : {true, false}) {
    AdapterConfig cfg;
    cfg.controller_enters_on_link_up = enters;
    AlterAdapter a = *AlterAdapter::Create(cfg);
    a.Reset();  // the link driver's start-up
    TimeNs t = 2000 * kMs;
    const RobotStateSample st = a.BeginCycle(InAlter(1), t, true);
    (void)a.FinishCycle(t);
    SetPointCommand sp;
    sp.is_tool = false;
    sp.X_W_target = ToPose(InAlter(1).w_f);
    sp.X_W_target.translation().x() += 1.0;
    sp.received_ns = t + kMs;
    sp.status_ns = st.stamp_ns;
    EXPECT_FALSE(a.SetSetPoint(sp));
    t += 28 * kMs;
    a.BeginCycle(InAlter(2), t, true);
    const AdapterCycle c = a.FinishCycle(t);
    EXPECT_TRUE(c.command_used);
    EXPECT_EQ(c.correction.cumulative, enters);
    EXPECT_NEAR(c.correction.d_mm.x(), 1.0, 0.006);
  }
}

}  // namespace
}  // namespace hpt::puma_alter
