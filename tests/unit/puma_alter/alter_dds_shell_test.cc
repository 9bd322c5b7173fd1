// The adapter's command checks through its DDS shell, over real shared memory: the emulated
// controller on a pseudo-terminal, the adapter link in ALTER, and writers on the command topics.
// A NaN screw, a stale stamp, a second writer and an infinite set point are each refused and
// counted, the first refusal of a topic is logged with the topic, the field and the value, the
// latch moves to the second writer once the first is deleted, and every CORRECTION reported
// stays finite and within the per-cycle limits. Waits are on conditions, with timeouts.
#include "hpt/puma_alter/alter_dds_shell.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hpt/puma_alter/emulator.h"
#include "hpt/testing/dds.h"
#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

template <typename Pred>
bool WaitUntil(Pred pred, int timeout_ms = 10000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end && !pred()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return pred();
}

msg::FlangeScrew WorldScrew(double vx, double vy) {
  msg::FlangeScrew m;
  m.frame(msg::kScrewWorld);
  m.v_mm_s()[0] = vx;
  m.v_mm_s()[1] = vy;
  return m;
}

class AlterDdsShellTest : public ::testing::Test {
 protected:
  void SetUp() override {
    EmulatorConfig ecfg;
    ecfg.link_path = (dir_ / "puma").string();
    ecfg.realtime_priority = 0;
    ecfg.lock_memory = false;
    auto emu = PumaEmulator::Create(ecfg);
    ASSERT_TRUE(emu) << emu.error().message;
    emu_ = std::move(*emu);
    AdapterLinkConfig lcfg;
    lcfg.device = emu_->device_path();
    lcfg.realtime_priority = 0;
    lcfg.lock_memory = false;
    auto link = AdapterLink::Open(lcfg);
    ASSERT_TRUE(link) << link.error().message;
    link_ = std::move(*link);
    participant_ = testing::MakeTestParticipant("alter_shell_test");
    ASSERT_TRUE(participant_);
    auto shell = AlterDdsShell::Create(participant_, link_.get(), suffix_, 1, [this](const std::string& line) {
      std::lock_guard<std::mutex> lock(mu_);
      log_.push_back(line);
    });
    ASSERT_TRUE(shell) << shell.error().message;
    shell_ = std::move(*shell);
    auto reports = participant_->CreateSubscriber<msg::CorrectionReport>(
        T(framework::topics::kRobotCorrection), [this](const msg::CorrectionReport& r, const framework::SampleMeta&) {
          std::lock_guard<std::mutex> lock(mu_);
          reports_.push_back(r);
        });
    ASSERT_TRUE(reports) << reports.error().message;
    report_sub_ = std::move(*reports);
    emu_thread_ = std::thread([this] { emu_->Run(stop_); });
    link_thread_ = std::thread([this] { link_->Run(); });
  }
  void TearDown() override {
    if (link_thread_.joinable()) {
      link_->Stop();
      link_thread_.join();
    }
    stop_ = true;
    if (emu_thread_.joinable()) emu_thread_.join();
  }
  framework::Topic T(const framework::Topic& t) const { return t.WithSuffix(suffix_); }
  CommandCounts Counts() const { return link_->Stats().commands; }
  std::vector<std::string> Log() {
    std::lock_guard<std::mutex> lock(mu_);
    return log_;
  }

  std::filesystem::path dir_ = testing::MakeTempDir();
  std::string suffix_ = testing::UniqueTopicSuffix() + "_shell";
  std::unique_ptr<PumaEmulator> emu_;
  std::unique_ptr<AdapterLink> link_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<AlterDdsShell> shell_;
  std::unique_ptr<framework::Subscriber<msg::CorrectionReport>> report_sub_;
  std::mutex mu_;
  std::vector<std::string> log_;
  std::vector<msg::CorrectionReport> reports_;
  std::atomic<bool> stop_{false};
  std::thread emu_thread_, link_thread_;
};

TEST_F(AlterDdsShellTest, BadCommandsAndASecondWriterAreRefusedCountedAndLogged) {
  auto first = participant_->CreatePublisher<msg::FlangeScrew>(T(framework::topics::kFlangeScrew));
  ASSERT_TRUE(first);
  auto other_participant = testing::MakeTestParticipant("alter_shell_test_second_client");
  ASSERT_TRUE(other_participant);
  auto second = other_participant->CreatePublisher<msg::FlangeScrew>(T(framework::topics::kFlangeScrew));
  ASSERT_TRUE(second);
  auto set_points = participant_->CreatePublisher<msg::PathSetPoint>(T(framework::topics::kPathSetPoint));
  ASSERT_TRUE(set_points);
  ASSERT_TRUE((*first)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*second)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*set_points)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE(WaitUntil([&] { return link_->Stats().in_alter; })) << "the adapter never entered ALTER";

  // The first writer commands and is latched.
  ASSERT_TRUE((*first)->Publish(WorldScrew(10, 0)));
  ASSERT_TRUE(WaitUntil([&] { return Counts().accepted >= 1; }));
  // A NaN component: refused, counted, logged with topic, field and value.
  ASSERT_TRUE((*first)->Publish(WorldScrew(10, std::nan(""))));
  ASSERT_TRUE(WaitUntil([&] { return Counts().non_finite >= 1; }));
  const std::vector<std::string> log = Log();
  ASSERT_FALSE(log.empty());
  const std::string topic = T(framework::topics::kFlangeScrew).name;
  EXPECT_NE(log[0].find("refused a screw on " + topic + " from writer "), std::string::npos) << log[0];
  EXPECT_NE(log[0].find("v_mm_s[1] = nan (non-finite)"), std::string::npos) << log[0];
  // An image stamp a second old (on the adapter's clock, as robot state stamps are).
  msg::FlangeScrew old = WorldScrew(10, 0);
  old.header().stamp_ns(MonotonicNowNs() - kNsPerSecond);
  ASSERT_TRUE((*first)->Publish(old));
  ASSERT_TRUE(WaitUntil([&] { return Counts().stale_stamp >= 1; }));
  // A second writer (another participant) while the first holds the latch.
  ASSERT_TRUE((*second)->Publish(WorldScrew(-10, 0)));
  ASSERT_TRUE(WaitUntil([&] { return Counts().other_writer >= 1; }));
  // The first writer is deleted: its latch goes, and the second writer's screws are taken.
  const std::uint64_t accepted = Counts().accepted;
  first->reset();
  ASSERT_TRUE(WaitUntil([&] {
    (void)(*second)->Publish(WorldScrew(-10, 0));
    return Counts().accepted > accepted;
  }));
  // An infinite set point (X_W_T on the wire).
  msg::PathSetPoint sp;
  sp.w_t().x_mm(std::numeric_limits<double>::infinity());
  sp.w_t().y_mm(190);
  sp.w_t().z_mm(500);
  ASSERT_TRUE((*set_points)->Publish(sp));
  ASSERT_TRUE(WaitUntil([&] { return Counts().non_finite >= 2; }));
  // A few more cycles of the second writer's screw, then stop.
  const std::size_t seen = [&] {
    std::lock_guard<std::mutex> lock(mu_);
    return reports_.size();
  }();
  ASSERT_TRUE(WaitUntil([&] {
    (void)(*second)->Publish(WorldScrew(-10, 0));
    std::lock_guard<std::mutex> lock(mu_);
    return reports_.size() >= seen + 5;
  }));
  TearDown();

  const CommandCounts c = Counts();
  EXPECT_EQ(c.non_finite, 2u);
  EXPECT_EQ(c.stale_stamp, 1u);
  EXPECT_GE(c.other_writer, 1u);
  EXPECT_EQ(c.not_a_rotation, 0u);
  EXPECT_EQ(c.future_stamp, 0u);
  const std::vector<std::string> lines = Log();
  EXPECT_LE(lines.size(), c.refused());
  for (const std::string& line : lines) {
    EXPECT_NE(line.find("refused a "), std::string::npos) << line;
    std::printf("%s\n", line.c_str());
  }
  std::lock_guard<std::mutex> lock(mu_);
  ASSERT_FALSE(reports_.empty());
  std::size_t moving = 0;
  for (const msg::CorrectionReport& r : reports_) {
    const Eigen::Vector3d d(r.d_mm()[0], r.d_mm()[1], r.d_mm()[2]);
    const Eigen::Vector3d w(r.r_deg()[0], r.r_deg()[1], r.r_deg()[2]);
    EXPECT_TRUE(d.allFinite() && w.allFinite()) << "cycle " << r.cycle();
    EXPECT_LE(d.norm(), 2.8) << "cycle " << r.cycle();
    EXPECT_LE(w.norm(), 1.68) << "cycle " << r.cycle();
    if (r.kind() == msg::kCorrectionScrew) ++moving;
  }
  EXPECT_GT(moving, 0u);
  std::printf("command checks: accepted %llu, non-finite %llu, stale stamp %llu, other writer %llu; %zu log lines, "
              "%zu corrections reported (%zu from a screw)\n",
              static_cast<unsigned long long>(c.accepted), static_cast<unsigned long long>(c.non_finite),
              static_cast<unsigned long long>(c.stale_stamp), static_cast<unsigned long long>(c.other_writer), lines.size(),
              reports_.size(), moving);
}

}  // namespace
}  // namespace hpt::puma_alter
