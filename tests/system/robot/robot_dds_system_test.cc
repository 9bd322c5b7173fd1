// The ALTER adapter with its DDS shell: a FlangeScrew published over shared memory moves the
// emulated flange through the pseudo-terminal link, and RobotState comes back every cycle,
// stamped at STATUS reception, with the flange pose the emulator holds.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "hpt/puma_alter/alter_dds_shell.h"
#include "hpt/puma_alter/emulator.h"
#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

TEST(RobotDdsSystemTest, ScrewTopicMovesTheFlangeAndRobotStateReportsIt) {
  const auto dir = testing::MakeTempDir();
  EmulatorConfig ecfg;
  ecfg.link_path = (dir / "puma").string();
  ecfg.realtime_priority = 20;
  auto emu = PumaEmulator::Create(ecfg);
  ASSERT_TRUE(emu) << emu.error().message;
  std::atomic<bool> stop{false};
  std::thread emu_thread([&] { (*emu)->Run(stop); });

  AdapterLinkConfig lcfg;
  lcfg.device = (*emu)->device_path();
  lcfg.realtime_priority = 20;
  auto link = AdapterLink::Open(lcfg);
  ASSERT_TRUE(link) << link.error().message;

  framework::ParticipantConfig pcfg;
  pcfg.domain_id = testing::UniqueDomainId();
  pcfg.intraprocess = false;
  auto participant = framework::Participant::Create(pcfg);
  ASSERT_TRUE(participant) << participant.error().message;
  const std::string suffix = testing::UniqueTopicSuffix();
  auto shell = AlterDdsShell::Create(*participant, link->get(), suffix);
  ASSERT_TRUE(shell) << shell.error().message;

  std::mutex mu;
  std::vector<msg::RobotState> states;
  auto state_sub = (*participant)->CreateSubscriber<msg::RobotState>(
      framework::topics::kRobotState.WithSuffix(suffix), [&](const msg::RobotState& s, const framework::SampleMeta&) {
        std::lock_guard<std::mutex> lock(mu);
        states.push_back(s);
      });
  ASSERT_TRUE(state_sub);
  auto screw_pub = (*participant)->CreatePublisher<msg::FlangeScrew>(framework::topics::kFlangeScrew.WithSuffix(suffix));
  ASSERT_TRUE(screw_pub);

  std::thread link_thread([&] { (*link)->Run(); });
  ASSERT_TRUE((*screw_pub)->WaitForMatch(1, 5 * kNsPerSecond));
  auto wait = [&](auto pred, int ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < end && !pred()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return pred();
  };
  ASSERT_TRUE(wait([&] { return (*emu)->Snapshot().in_alter; }, 5000));
  const Pose X0 = (*emu)->Snapshot().X_W_F;
  // 30 mm/s along the world x axis, published every 5 ms for about one second.
  msg::FlangeScrew screw;
  screw.frame(msg::kScrewWorld);
  screw.v_mm_s()[0] = 30.0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1000);
  while (std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE((*screw_pub)->Publish(screw));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(wait([&] { return (*emu)->Snapshot().moves >= 20; }, 2000));
  const EmulatorSnapshot snap = (*emu)->Snapshot();
  ASSERT_TRUE(wait(
      [&] {
        std::lock_guard<std::mutex> lock(mu);
        return !states.empty() && std::abs(states.back().w_f().x_mm() - snap.X_W_F.translation().x()) < 3.0;
      },
      2000));
  (*link)->Stop();
  link_thread.join();
  stop = true;
  emu_thread.join();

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

}  // namespace
}  // namespace hpt::puma_alter
