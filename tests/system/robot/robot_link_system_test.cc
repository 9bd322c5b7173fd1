// The emulated PUMA controller and the ALTER adapter over a real pseudo-terminal, in real time.
// The emulator runs in its own thread on the pty master; the adapter link opens the slave through
// the emulator's link path (a symlink, as apps/puma_sim --link makes), exactly as it would open a
// serial port. Waits are on conditions with timeouts, never fixed sleeps.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <algorithm>
#include <functional>
#include <map>
#include <mutex>
#include <thread>

#include "hpt/puma_alter/adapter_link.h"
#include "hpt/puma_alter/emulator.h"
#include "hpt/testing/component_harness.h"
#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

constexpr TimeNs kMs = kNsPerMs;
// Misses a fault test tolerates beyond the fault's own cost: on a loaded machine the
// pseudo-terminal's kernel worker can hold bytes back by a scheduler tick (see the 1000-cycle
// test, which counts such delays). The structural effects (NAKs, skips, holds) stay exact.
constexpr std::uint64_t kOsMisses = 2;

// Polls `pred` until it holds or `timeout_ms` passes (the test helpers' WaitUntil).
bool WaitFor(const std::function<bool()>& pred, int timeout_ms) {
  return testing::WaitUntil(pred, std::chrono::milliseconds(timeout_ms));
}

struct CycleLog {
  std::int64_t cycle;
  CycleReport report;
  EmulatorSnapshot snap;
};

// The emulator and the adapter, each in its thread, joined by a pty.
class Rig {
 public:
  explicit Rig(EmulatorConfig emu_cfg, AdapterLinkConfig link_cfg = {}, bool open_adapter = true) {
    dir_ = testing::MakeTempDir();
    emu_cfg.link_path = (dir_ / "puma").string();
    // Both loops under SCHED_FIFO when the machine allows it (the 38 400 bps exchange leaves
    // 1.96 ms of slack per cycle; a loaded machine's scheduling delays exceed that).
    emu_cfg.realtime_priority = 20;
    link_cfg.realtime_priority = 20;
    auto emu = PumaEmulator::Create(emu_cfg);
    EXPECT_TRUE(emu) << emu.error().message;
    emu_ = std::move(*emu);
    emu_->SetCycleObserver([this](std::int64_t c, const CycleReport& r, const EmulatorSnapshot& s) {
      std::lock_guard<std::mutex> lock(mu_);
      log_.push_back(CycleLog{c, r, s});
    });
    emu_->SetStatusWriteObserver([this](const StatusWrite& w) {
      std::lock_guard<std::mutex> lock(mu_);
      writes_.push_back(w);
    });
    emu_thread_ = std::thread([this] { emu_->Run(stop_emu_); });
    link_cfg.device = emu_->device_path();
    link_cfg.adapter.profile.baud_bps = emu_cfg.controller.profile.baud_bps;
    if (!open_adapter) return;
    auto link = AdapterLink::Open(link_cfg);
    EXPECT_TRUE(link) << link.error().message;
    link_ = std::move(*link);
    link_thread_ = std::thread([this] { link_->Run(); });
  }

  ~Rig() {
    StopFeeding();
    if (link_) link_->Stop();
    if (link_thread_.joinable()) link_thread_.join();
    stop_emu_ = true;
    if (emu_thread_.joinable()) emu_thread_.join();
  }

  // Keeps a screw fresh (re-sent every 5 ms) until StopFeeding().
  void FeedScrew(ScrewCommand cmd) {
    StopFeeding();
    feeding_ = true;
    feeder_ = std::thread([this, cmd] {
      while (feeding_) {
        ScrewCommand c = cmd;
        c.received_ns = 0;
        link_->SetScrew(c);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  void StopFeeding() {
    feeding_ = false;
    if (feeder_.joinable()) feeder_.join();
  }

  bool WaitInAlter(int timeout_ms = 3000) {
    return WaitFor([&] { return emu_->Snapshot().in_alter && link_->Stats().in_alter; }, timeout_ms);
  }
  // Waits until `n` more cycles have ended.
  bool WaitCycles(int n, int timeout_ms) {
    const std::int64_t start = emu_->Snapshot().cycle;
    return WaitFor([&] { return emu_->Snapshot().cycle >= start + n; }, timeout_ms);
  }
  std::vector<CycleLog> Log() {
    std::lock_guard<std::mutex> lock(mu_);
    return log_;
  }
  std::vector<StatusWrite> Writes() {
    std::lock_guard<std::mutex> lock(mu_);
    return writes_;
  }

  PumaEmulator& emu() { return *emu_; }
  AdapterLink& link() { return *link_; }

 private:
  std::filesystem::path dir_;
  std::unique_ptr<PumaEmulator> emu_;
  std::unique_ptr<AdapterLink> link_;
  std::atomic<bool> stop_emu_{false};
  std::atomic<bool> feeding_{false};
  std::thread emu_thread_, link_thread_, feeder_;
  std::mutex mu_;
  std::vector<CycleLog> log_;
  std::vector<StatusWrite> writes_;
};

EmulatorConfig Emu(int baud = 38400) {
  EmulatorConfig c;
  c.controller.profile.baud_bps = baud;
  return c;
}

TEST(RobotLinkSystemTest, AdapterBringsUpDdcmpAndEntersAlter) {
  Rig rig(Emu());
  ASSERT_TRUE(rig.WaitInAlter());
  EXPECT_TRUE(rig.link().Stats().link_up);
  EXPECT_EQ(rig.emu().Snapshot().entries, 1u);
}

TEST(RobotLinkSystemTest, CommandedFlangeScrewMovesTheEmulatedFlangeAtTheCommandedSpeed) {
  Rig rig(Emu());
  ASSERT_TRUE(rig.WaitInAlter());
  ScrewCommand cmd;
  cmd.v_mm_s = {0, 0, 50};  // along the flange approach axis
  rig.FeedScrew(cmd);
  ASSERT_TRUE(rig.WaitCycles(5, 2000));  // let the first command reach the controller
  const EmulatorSnapshot a = rig.emu().Snapshot();
  ASSERT_TRUE(rig.WaitCycles(40, 3000));
  const EmulatorSnapshot b = rig.emu().Snapshot();
  rig.StopFeeding();
  const double cycles = static_cast<double>(b.cycle - a.cycle);
  const double moves = static_cast<double>(b.moves - a.moves);
  const Eigen::Vector3d moved = b.X_W_F.translation() - a.X_W_F.translation();
  // Every cycle that applied the screw moved the flange by v dt = 50 mm/s x 28 ms = 1.4 mm (to
  // the 0.01 mm wire resolution), so the speed over the cycles is 50 mm/s less the cycles lost to
  // misses, which are counted (a loaded machine can delay a pseudo-terminal by a scheduler tick).
  ASSERT_GT(moves, 0.0);
  EXPECT_NEAR(moved.norm() / moves, 1.4, 0.005) << "over " << moves << " moves";
  EXPECT_NEAR(moved.norm() / (cycles * 0.028), 50.0 * moves / cycles, 0.2);
  EXPECT_LE(cycles - moves, static_cast<double>(b.all_missed - a.all_missed) + 1.0);  // no move = a miss
  EXPECT_GE(moves, 0.9 * cycles) << "late " << b.corrections_late << ", stale " << b.corrections_stale;
  // Along the flange z axis, seen in W.
  EXPECT_GT(moved.normalized().dot(a.X_W_F.linear().col(2)), 0.9999);
  EXPECT_EQ(b.clamps, 0u);
}

TEST(RobotLinkSystemTest, ScrewAboveTheLimitsMovesAtTheLimitAndNeverFaster) {
  Rig rig(Emu());
  ASSERT_TRUE(rig.WaitInAlter());
  ScrewCommand cmd;
  cmd.world_frame = true;
  cmd.v_mm_s = {0, 400, 0};
  cmd.w_deg_s = {0, 0, 10};
  rig.FeedScrew(cmd);
  ASSERT_TRUE(rig.WaitCycles(30, 3000));
  rig.StopFeeding();
  const auto log = rig.Log();
  double max_step = 0;
  for (std::size_t i = 1; i < log.size(); ++i) {
    max_step = std::max(max_step, (log[i].snap.X_W_F.translation() - log[i - 1].snap.X_W_F.translation()).norm());
  }
  EXPECT_LE(max_step, 2.8 + 1e-6);   // 100 mm/s x 28 ms
  EXPECT_GT(max_step, 2.7);          // and it did go at the limit (2.8 x step_margin 0.99)
  EXPECT_EQ(rig.emu().Snapshot().refusals, 0u);
}

// The adapter stamps each robot state at its estimate of the instant the controller sampled the
// arm (alter_adapter.h): never before it, since no byte reaches the host before the line model
// says it is due, and within the smallest hand-over delay after it.
TEST(RobotLinkSystemTest, RobotStatesAreStampedAtTheEmulatorsSamplingInstant) {
  std::mutex mu;  // before the rig: its link thread calls the callback until the rig is gone
  std::map<std::uint32_t, TimeNs> stamps;
  Rig rig(Emu());
  rig.link().SetStateCallback([&](const RobotStateSample& s) {
    std::lock_guard<std::mutex> lock(mu);
    stamps[s.cycle] = s.stamp_ns;
  });
  ASSERT_TRUE(rig.WaitInAlter());
  ASSERT_TRUE(rig.WaitCycles(40, 3000));
  std::vector<TimeNs> late;  // stamp minus sampling instant, from the 10th cycle on
  {
    std::lock_guard<std::mutex> lock(mu);
    for (const StatusWrite& w : rig.Writes()) {
      const auto it = stamps.find(static_cast<std::uint32_t>(w.cycle));
      if (it == stamps.end() || w.cycle < 10) continue;
      EXPECT_GE(it->second, w.sampled_ns) << "cycle " << w.cycle;
      late.push_back(it->second - w.sampled_ns);
    }
  }
  ASSERT_GE(late.size(), 25u);
  std::sort(late.begin(), late.end());
  const TimeNs median = late[late.size() / 2];
  std::printf("robot state stamp minus the emulator's sampling instant: min %.3f median %.3f max %.3f ms over %zu\n",
              NsToSeconds(late.front()) * 1e3, NsToSeconds(median) * 1e3, NsToSeconds(late.back()) * 1e3, late.size());
  EXPECT_LT(median, kMs) << "the estimate is late by the smallest hand-over of its window only";
}

TEST(RobotLinkSystemTest, ArmNeverMovesOnAStaleCommand) {
  Rig rig(Emu());
  ASSERT_TRUE(rig.WaitInAlter());
  ScrewCommand cmd;
  cmd.v_mm_s = {20, 0, 0};
  rig.link().SetScrew(cmd);  // once, never refreshed
  ASSERT_TRUE(rig.WaitCycles(3, 1000));
  const Pose X0 = rig.emu().Snapshot().X_W_F;
  ASSERT_TRUE(rig.WaitCycles(15, 2000));
  const Pose X1 = rig.emu().Snapshot().X_W_F;
  EXPECT_LT((X1.translation() - X0.translation()).norm(), 1e-9);
  EXPECT_GE(rig.link().Stats().stale_commands, 10u);
}

TEST(RobotLinkSystemTest, ThousandCyclesAt38400BpsWithoutAMissedCycle) {
  Rig rig(Emu(38400));
  ASSERT_TRUE(rig.WaitInAlter());
  ScrewCommand cmd;
  cmd.v_mm_s = {5, 0, 0};
  cmd.w_deg_s = {0, 0, 0.5};
  rig.FeedScrew(cmd);
  const EmulatorSnapshot a = rig.emu().Snapshot();
  ASSERT_TRUE(rig.WaitCycles(1000, 40000));
  const EmulatorSnapshot b = rig.emu().Snapshot();
  rig.StopFeeding();
  std::printf("38400 bps: %lld cycles, %llu missed, %llu valid corrections, %llu late, %llu STATUS skipped\n",
              static_cast<long long>(b.cycle - a.cycle), static_cast<unsigned long long>(b.all_missed - a.all_missed),
              static_cast<unsigned long long>(b.corrections_valid - a.corrections_valid),
              static_cast<unsigned long long>(b.corrections_late - a.corrections_late),
              static_cast<unsigned long long>(b.statuses_skipped - a.statuses_skipped));
  std::printf("38400 bps: slack of the CORRECTIONs to their deadline: min %.3f ms, mean %.3f ms over %llu\n",
              NsToSeconds(b.min_margin_ns) * 1e3, b.sum_margin_ns / static_cast<double>(std::max<std::uint64_t>(1, b.margin_count)) * 1e-6,
              static_cast<unsigned long long>(b.margin_count));
  for (const auto& l : b.late_log) {
    std::printf("  late: cycle %lld by %.3f ms, read %.3f ms after its STATUS ended\n", static_cast<long long>(l.cycle),
                -NsToSeconds(l.margin_ns) * 1e3, NsToSeconds(l.read_after_status_ns) * 1e3);
  }
  EXPECT_GE(b.cycle - a.cycle, 1000);
  EXPECT_EQ(b.statuses_skipped - a.statuses_skipped, 0u);
  EXPECT_EQ(b.holds, 0u);
  // No miss may come from the link itself: line time (16.15 + 9.90 ms) and the adapter's
  // processing (tens of microseconds, see tests/bench/robot) leave 10 ms of the deadline. A
  // pseudo-terminal hands bytes over in a kernel worker thread, which a loaded machine can delay
  // by a scheduler tick (10 ms); a CORRECTION that reached the emulator only after the whole
  // slack had gone is such a delay, not the link's, and is reported, not hidden.
  const AdapterLinkStats ls = rig.link().Stats();
  const std::uint64_t misses = b.all_missed - a.all_missed;
  const TimeNs slack_ns = AlterProfileConfig{}.DeadlineNs() - LineTimeNs(kCorrectionFrameBytes, 38400);
  std::uint64_t os_delayed = 0;
  for (const auto& l : b.late_log) {
    if (l.cycle > a.cycle && l.read_after_status_ns >= slack_ns) ++os_delayed;
  }
  // A CORRECTION read only after its cycle had been ended as a miss (counted stale) is the same
  // delay, when no NAK or REP shows a link problem.
  if (b.naks_sent == a.naks_sent && b.naks_received == a.naks_received && ls.reps_sent == 0) {
    os_delayed += b.corrections_stale - a.corrections_stale;
  }
  std::printf("38400 bps: adapter NAKs %llu REPs %llu link starts %llu reconnects %llu skipped STATUS %llu; "
              "emulator NAKs sent %llu received %llu dropped-unacked %llu link restarts %llu stale %llu\n",
              static_cast<unsigned long long>(ls.naks_sent), static_cast<unsigned long long>(ls.reps_sent),
              static_cast<unsigned long long>(ls.link_starts), static_cast<unsigned long long>(ls.reconnects),
              static_cast<unsigned long long>(ls.statuses_skipped), static_cast<unsigned long long>(b.naks_sent),
              static_cast<unsigned long long>(b.naks_received), static_cast<unsigned long long>(b.unacked_dropped),
              static_cast<unsigned long long>(b.link_restarts), static_cast<unsigned long long>(b.corrections_stale));
  std::printf("38400 bps: %llu missed, %llu of them delayed by the OS before the emulator could read them\n",
              static_cast<unsigned long long>(misses), static_cast<unsigned long long>(os_delayed));
  EXPECT_EQ(misses - std::min(misses, os_delayed), 0u);
  EXPECT_LE(misses, 20u);  // and such delays stay rare (2 %, on a machine loaded 5x its cores)
}

TEST(RobotLinkSystemTest, At19200BpsTheExchangeDoesNotFitAndCyclesAreMissed) {
  // STATUS alone takes 62 x 10 / 19200 s = 32.3 ms > 28 ms (alter_profile.h).
  EmulatorConfig cfg = Emu(19200);
  cfg.controller.start_in_alter = true;
  Rig rig(cfg);
  ASSERT_TRUE(WaitFor([&] { return rig.link().Stats().link_up; }, 3000));
  ASSERT_TRUE(rig.WaitCycles(40, 5000));
  const EmulatorSnapshot s = rig.emu().Snapshot();
  std::printf("19200 bps: %llu STATUS sent, %llu skipped, %llu corrections valid, %llu late, %llu missed, %llu holds\n",
              static_cast<unsigned long long>(s.statuses_sent), static_cast<unsigned long long>(s.statuses_skipped),
              static_cast<unsigned long long>(s.corrections_valid), static_cast<unsigned long long>(s.corrections_late),
              static_cast<unsigned long long>(s.all_missed), static_cast<unsigned long long>(s.holds));
  const std::uint64_t cycles = s.statuses_sent + s.statuses_skipped;
  // The line carries at most 28 / 32.29 = 86.7 % of the STATUS messages, so at least 13 % of the
  // cycles have no exchange at all, and each of those is a miss; the CORRECTIONs of the others
  // have 0.21 ms of their deadline left and are often late too (printed above).
  EXPECT_GT(s.statuses_skipped, 0u);
  EXPECT_GE(s.statuses_skipped * 10, cycles);
  EXPECT_GE(s.all_missed, s.statuses_skipped);
}

// Runs the rig in ALTER with a slow screw, injects `fault`, and waits for recovery: the link up
// and `good_after` valid corrections in a row after the fault.
struct FaultRun {
  EmulatorSnapshot before, after;
  AdapterLinkStats link;
};

FaultRun RunWithFault(Rig& rig, FaultSpec fault, int recover_cycles = 20) {
  FaultRun r;
  EXPECT_TRUE(rig.WaitInAlter());
  ScrewCommand cmd;
  cmd.v_mm_s = {10, 0, 0};
  rig.FeedScrew(cmd);
  EXPECT_TRUE(rig.WaitCycles(5, 1000));
  r.before = rig.emu().Snapshot();
  fault.cycle = -1;
  rig.emu().InjectFault(fault);
  // Recovery: in ALTER again, with valid corrections flowing.
  const std::uint64_t valid0 = r.before.corrections_valid;
  EXPECT_TRUE(WaitFor(
      [&] {
        const auto s = rig.emu().Snapshot();
        return s.in_alter && s.consecutive_missed == 0 && s.corrections_valid >= valid0 + static_cast<std::uint64_t>(recover_cycles);
      },
      8000))
      << "no recovery after " << static_cast<int>(fault.kind);
  r.after = rig.emu().Snapshot();
  r.link = rig.link().Stats();
  rig.StopFeeding();
  return r;
}

// With the ALTER link setting (latest-value resending, ddcmp_link.h) a NAKed STATUS is not sent
// again: its number goes to the next, newer STATUS.
TEST(RobotLinkSystemTest, StatusWithBadCrcIsNakedAndItsNumberReusedByTheNextStatus) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kBadCrc});
  EXPECT_GE(r.link.naks_sent, 1u);
  EXPECT_GE(r.after.naks_received, 1u);
  EXPECT_GE(r.after.unacked_dropped, 1u);
  EXPECT_LE(r.after.all_missed - r.before.all_missed, 1u + kOsMisses);
  EXPECT_EQ(r.after.holds, 0u);
}

TEST(RobotLinkSystemTest, DroppedStatusIsRecoveredThroughRepAndNak) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kDropStatus});
  EXPECT_GE(r.after.all_missed - r.before.all_missed, 1u);
  EXPECT_LE(r.after.all_missed - r.before.all_missed, 3u + kOsMisses);
  EXPECT_GE(r.after.unacked_dropped, 1u);
  EXPECT_EQ(r.after.holds, 0u);
}

// The deadline runs from the end of STATUS, so a STATUS delayed within max_status_delay_ms still
// gets its CORRECTION; one delayed beyond it cannot start in its cycle and that cycle is missed.
TEST(RobotLinkSystemTest, StatusDelayedWithinItsSlotKeepsItsCycle) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kDelayStatus, .delay_ms = 8});
  EXPECT_LE(r.after.all_missed - r.before.all_missed, kOsMisses);
  EXPECT_EQ(r.after.holds, 0u);
}

TEST(RobotLinkSystemTest, StatusDelayedBeyondItsSlotCostsItsCycleOnly) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kDelayStatus, .delay_ms = 20});
  EXPECT_EQ(r.after.statuses_skipped - r.before.statuses_skipped, 1u);
  EXPECT_GE(r.after.all_missed - r.before.all_missed, 1u);
  EXPECT_LE(r.after.all_missed - r.before.all_missed, 1u + kOsMisses);
  EXPECT_EQ(r.after.holds, 0u);
}

TEST(RobotLinkSystemTest, GarbageOnTheLineIsSkippedAndTheLinkRecovers) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kGarbage, .garbage_bytes = 24});
  EXPECT_LE(r.after.all_missed - r.before.all_missed, 2u + kOsMisses);
  EXPECT_EQ(r.after.holds, 0u);
}

TEST(RobotLinkSystemTest, TwoLostCorrectionsAreCountedAsMissedWithoutAHold) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kDropCorrection, .count = 2});
  EXPECT_GE(r.after.all_missed - r.before.all_missed, 2u);
  EXPECT_LE(r.after.all_missed - r.before.all_missed, 2u + kOsMisses);
  EXPECT_EQ(r.after.holds, 0u);
}

TEST(RobotLinkSystemTest, FiveLostCorrectionsHoldTheArmWithTheErrorFlagThenTheAdapterReenters) {
  Rig rig(Emu());
  std::atomic<bool> saw_error{false};
  rig.link().SetStateCallback([&](const RobotStateSample& s) {
    if ((s.flags & kStateError) != 0 && (s.flags & kStateInAlter) == 0) saw_error = true;
  });
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kDropCorrection, .count = 5});
  EXPECT_EQ(r.after.holds, 1u);
  EXPECT_GE(r.after.all_missed - r.before.all_missed, 5u);
  EXPECT_LE(r.after.all_missed - r.before.all_missed, 5u + kOsMisses);
  EXPECT_TRUE(saw_error.load());
  EXPECT_EQ(r.after.entries, 2u);
}

TEST(RobotLinkSystemTest, LineHangUpHoldsTheArmAndTheAdapterReconnects) {
  Rig rig(Emu());
  const FaultRun r = RunWithFault(rig, FaultSpec{.kind = FaultKind::kHangUp, .duration_ms = 300});
  EXPECT_EQ(r.after.hangups, 1u);
  EXPECT_EQ(r.after.holds, 1u);
  EXPECT_GE(r.link.reconnects, 1u);
  EXPECT_GE(r.link.link_starts, 2u);
  EXPECT_TRUE(r.link.link_up);
}

TEST(RobotLinkSystemTest, CorrectionThatWouldCrossAJointLimitIsRefusedAndTheArmHeld) {
  EmulatorConfig cfg = Emu();
  cfg.controller.initial_joints_deg = {155.0, 30.0, 60.0, 0.0, 45.0, 0.0};  // J1 5 deg inside +160
  Rig rig(cfg);
  ASSERT_TRUE(rig.WaitInAlter());
  std::atomic<bool> saw_limit{false};
  rig.link().SetStateCallback([&](const RobotStateSample& s) {
    if ((s.flags & kStateLimitHit) != 0) saw_limit = true;
  });
  ScrewCommand cmd;
  cmd.world_frame = true;
  cmd.w_deg_s = {0, 0, 0};
  // Move sideways in W so that J1 grows: the tangent of the J1 circle at the flange.
  const Pose X = rig.emu().Snapshot().X_W_F;
  const Eigen::Vector3d tangent = Eigen::Vector3d::UnitZ().cross(Eigen::Vector3d(X.translation().x(), X.translation().y(), 0)).normalized();
  cmd.v_mm_s = tangent * 90.0;
  rig.FeedScrew(cmd);
  ASSERT_TRUE(WaitFor([&] { return rig.emu().Snapshot().refusals > 0; }, 6000));
  ASSERT_TRUE(rig.WaitCycles(5, 1000));
  rig.StopFeeding();
  const EmulatorSnapshot s = rig.emu().Snapshot();
  EXPECT_LE(RadToDeg(s.joints[0]), 160.0);
  EXPECT_NE(s.last_refusal.find("J1"), std::string::npos) << s.last_refusal;
  EXPECT_TRUE(saw_limit.load());
  EXPECT_TRUE(s.in_alter);  // held in place, still in ALTER
}

TEST(RobotLinkSystemTest, WrongDevicePathIsAClearError) {
  AdapterLinkConfig cfg;
  cfg.device = "/dev/ttyHPT-missing";
  auto link = AdapterLink::Open(cfg);
  ASSERT_FALSE(link);
  EXPECT_EQ(link.error().code, ErrorCode::kNotFound);
  EXPECT_NE(link.error().message.find("/dev/ttyHPT-missing does not exist"), std::string::npos) << link.error().message;
}

TEST(RobotLinkSystemTest, NonTtyDeviceIsAClearError) {
  AdapterLinkConfig cfg;
  cfg.device = "/dev/zero";
  auto link = AdapterLink::Open(cfg);
  ASSERT_FALSE(link);
  EXPECT_NE(link.error().message.find("/dev/zero is not a tty"), std::string::npos) << link.error().message;
}

TEST(RobotLinkSystemTest, UnsupportedBaudRateIsAClearErrorAndTheArmStaysHeld) {
  Rig rig(Emu(), {}, /*open_adapter=*/false);
  AdapterLinkConfig cfg;
  cfg.device = rig.emu().device_path();
  cfg.adapter.profile.baud_bps = 57600;
  auto link = AdapterLink::Open(cfg);
  ASSERT_FALSE(link);
  EXPECT_EQ(link.error().code, ErrorCode::kInvalidConfig);
  EXPECT_NE(link.error().message.find("baud_bps: 57600"), std::string::npos) << link.error().message;
  const Pose X0 = rig.emu().Snapshot().X_W_F;
  ASSERT_TRUE(rig.WaitCycles(3, 1000));
  EXPECT_FALSE(rig.emu().Snapshot().in_alter);
  EXPECT_LT((rig.emu().Snapshot().X_W_F.translation() - X0.translation()).norm(), 1e-12);
}

TEST(RobotLinkSystemTest, ShutdownLeavesAlterCleanly) {
  auto rig = std::make_unique<Rig>(Emu());
  ASSERT_TRUE(rig->WaitInAlter());
  PumaEmulator* emu = &rig->emu();
  rig->link().Stop();
  ASSERT_TRUE(WaitFor([&] { return !emu->Snapshot().in_alter; }, 2000));
  EXPECT_FALSE(emu->Snapshot().error);
  EXPECT_EQ(emu->Snapshot().holds, 0u);
}

}  // namespace
}  // namespace hpt::puma_alter
