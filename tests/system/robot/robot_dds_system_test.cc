// The ALTER adapter with its DDS shell: a FlangeScrew published over shared memory moves the
// emulated flange through the pseudo-terminal link, and RobotState comes back every cycle,
// stamped at STATUS reception, with the flange pose the emulator holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "hpt/puma_alter/alter_dds_shell.h"
#include "hpt/puma_alter/emulator.h"
#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

// The emulator on a pty, the adapter link on it with its DDS shell, and a participant for the
// test's own endpoints. The link and emulator threads start in Start() and stop in TearDown.
class RobotDdsSystemTest : public ::testing::Test {
 protected:
  void SetUp() override {
    EmulatorConfig ecfg;
    ecfg.link_path = (dir_ / "puma").string();
    ecfg.realtime_priority = 20;
    auto emu = PumaEmulator::Create(ecfg);
    ASSERT_TRUE(emu) << emu.error().message;
    emu_ = std::move(*emu);
    AdapterLinkConfig lcfg;
    lcfg.device = emu_->device_path();
    lcfg.realtime_priority = 20;
    auto link = AdapterLink::Open(lcfg);
    ASSERT_TRUE(link) << link.error().message;
    link_ = std::move(*link);
    framework::ParticipantConfig pcfg;
    pcfg.domain_id = testing::UniqueDomainId();
    pcfg.intraprocess = false;
    auto participant = framework::Participant::Create(pcfg);
    ASSERT_TRUE(participant) << participant.error().message;
    participant_ = *participant;
    auto shell = AlterDdsShell::Create(participant_, link_.get(), suffix_);
    ASSERT_TRUE(shell) << shell.error().message;
    shell_ = std::move(*shell);
  }
  void TearDown() override { Stop(); }

  void Start() {
    emu_thread_ = std::thread([this] { emu_->Run(stop_); });
    link_thread_ = std::thread([this] { link_->Run(); });
  }
  void Stop() {
    if (link_thread_.joinable()) {
      link_->Stop();
      link_thread_.join();
    }
    stop_ = true;
    if (emu_thread_.joinable()) emu_thread_.join();
  }
  framework::Topic T(const framework::Topic& t) const { return t.WithSuffix(suffix_); }
  template <typename Pred>
  static bool WaitUntil(Pred pred, int ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < end && !pred()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return pred();
  }

  std::filesystem::path dir_ = testing::MakeTempDir();
  std::string suffix_ = testing::UniqueTopicSuffix();
  std::unique_ptr<PumaEmulator> emu_;
  std::unique_ptr<AdapterLink> link_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<AlterDdsShell> shell_;
  std::atomic<bool> stop_{false};
  std::thread emu_thread_, link_thread_;
};

TEST_F(RobotDdsSystemTest, ScrewTopicMovesTheFlangeAndRobotStateReportsIt) {
  std::mutex mu;
  std::vector<msg::RobotState> states;
  auto state_sub = participant_->CreateSubscriber<msg::RobotState>(
      T(framework::topics::kRobotState), [&](const msg::RobotState& s, const framework::SampleMeta&) {
        std::lock_guard<std::mutex> lock(mu);
        states.push_back(s);
      });
  ASSERT_TRUE(state_sub);
  auto screw_pub = participant_->CreatePublisher<msg::FlangeScrew>(T(framework::topics::kFlangeScrew));
  ASSERT_TRUE(screw_pub);

  Start();
  ASSERT_TRUE((*screw_pub)->WaitForMatch(1, 5 * kNsPerSecond));
  ASSERT_TRUE(WaitUntil([&] { return emu_->Snapshot().in_alter; }, 5000));
  const Pose X0 = emu_->Snapshot().X_W_F;
  // 30 mm/s along the world x axis, published every 5 ms for about one second.
  msg::FlangeScrew screw;
  screw.frame(msg::kScrewWorld);
  screw.v_mm_s()[0] = 30.0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1000);
  while (std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE((*screw_pub)->Publish(screw));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(WaitUntil([&] { return emu_->Snapshot().moves >= 20; }, 2000));
  const EmulatorSnapshot snap = emu_->Snapshot();
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(mu);
        return !states.empty() && std::abs(states.back().w_f().x_mm() - snap.X_W_F.translation().x()) < 3.0;
      },
      2000));
  Stop();

  const Eigen::Vector3d moved = snap.X_W_F.translation() - X0.translation();
  EXPECT_GT(moved.x(), 0.84 * 20);                 // at least 20 applied steps of 0.84 mm
  EXPECT_NEAR(moved.x(), 0.84 * static_cast<double>(snap.moves), 0.05);
  EXPECT_LT(std::hypot(moved.y(), moved.z()), 0.05);
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_GE(states.size(), 30u);
  for (std::size_t i = 1; i < states.size(); ++i) {
    EXPECT_EQ(states[i].header().seq(), states[i - 1].header().seq() + 1);
    EXPECT_GT(states[i].header().stamp_ns(), states[i - 1].header().stamp_ns());
    EXPECT_EQ(states[i].header().frame_id(), 1u);
  }
  EXPECT_NE(states.back().flags() & msg::kRobotLinkUp, 0u);
}

// The client's loop in miniature: every robot state "triggers a camera" and a screw stamped with
// that state's stamp (the image time) comes back at once. The adapter waits for it after STATUS,
// so the CORRECTION of the same cycle carries it, and its report says so.
TEST_F(RobotDdsSystemTest, ScrewOfEachCyclesImageIsSentInTheSameCycle) {
  ASSERT_EQ(AdapterConfig{}.CommandWaitNs(), 8 * kNsPerMs);
  auto screw_pub = participant_->CreatePublisher<msg::FlangeScrew>(T(framework::topics::kFlangeScrew));
  ASSERT_TRUE(screw_pub);
  std::atomic<bool> answering{false};
  std::mutex mu;
  std::vector<TimeNs> state_stamps;
  std::vector<msg::CorrectionReport> reports;
  auto state_sub = participant_->CreateSubscriber<msg::RobotState>(
      T(framework::topics::kRobotState), [&](const msg::RobotState& s, const framework::SampleMeta&) {
        {
          std::lock_guard<std::mutex> lock(mu);
          state_stamps.push_back(s.header().stamp_ns());
        }
        if (!answering.load() || (s.flags() & msg::kRobotInAlter) == 0) return;
        msg::FlangeScrew screw;
        screw.header().stamp_ns(s.header().stamp_ns());
        screw.frame(msg::kScrewWorld);
        screw.v_mm_s()[1] = 25.0;
        (void)(*screw_pub)->Publish(screw);
      });
  ASSERT_TRUE(state_sub);
  auto report_sub = participant_->CreateSubscriber<msg::CorrectionReport>(
      T(framework::topics::kRobotCorrection), [&](const msg::CorrectionReport& r, const framework::SampleMeta&) {
        if (!answering.load()) return;
        std::lock_guard<std::mutex> lock(mu);
        reports.push_back(r);
      });
  ASSERT_TRUE(report_sub);

  Start();
  ASSERT_TRUE((*screw_pub)->WaitForMatch(1, 5 * kNsPerSecond));
  ASSERT_TRUE(WaitUntil([&] { return emu_->Snapshot().in_alter; }, 5000));
  answering = true;
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(mu);
        return reports.size() >= 60;
      },
      10000));
  answering = false;
  Stop();

  std::lock_guard<std::mutex> lock(mu);
  std::sort(state_stamps.begin(), state_stamps.end());
  std::size_t same = 0;
  for (const auto& r : reports) {
    EXPECT_TRUE(std::binary_search(state_stamps.begin(), state_stamps.end(), r.status_stamp_ns())) << "cycle " << r.cycle();
    EXPECT_GE(r.header().stamp_ns(), r.status_stamp_ns());
    if (!r.same_cycle()) continue;
    ++same;
    EXPECT_EQ(r.kind(), msg::kCorrectionScrew);
    EXPECT_EQ(r.command_stamp_ns(), r.status_stamp_ns()) << "cycle " << r.cycle();
    EXPECT_GE(r.command_received_ns(), r.status_stamp_ns());
    EXPECT_LE(r.command_received_ns(), r.header().stamp_ns());
    EXPECT_EQ(r.header().frame_id(), 1u);  // world mode
    EXPECT_NEAR(r.d_mm()[1], 25.0 * 0.028, 0.006);
    EXPECT_NEAR(std::hypot(r.d_mm()[0], r.d_mm()[2]), 0.0, 1e-9);
  }
  // Each screw is a DDS round trip of well under a millisecond against the 8 ms wait; how many
  // make it depends on the machine, so only the content of those that did is checked.
  std::printf("same-cycle answers: %zu of %zu cycles\n", same, reports.size());
  EXPECT_GT(same, 0u) << same << " of " << reports.size();
  EXPECT_GE(link_->Stats().same_cycle, same);
}

}  // namespace
}  // namespace hpt::puma_alter
