// Component test of the simulated world's DDS shell over shared memory: the truth published on
// hpt/sim/truth is the world's at the tick's simulated time, and the robot state's flange pose
// is carried into it.
#include <gtest/gtest.h>

#include <chrono>

#include "hpt/core/state_vector.h"
#include "hpt/framework/topics.h"
#include "hpt/sim_world/sim_world_component.h"
#include "hpt/testing/dds.h"
#include "hpt/testing/env.h"

namespace hpt::sim_world {
namespace {

constexpr double kExactMm = 1e-9;

TEST(SimWorldComponentTest, PublishesTheTruthOfTheTicksSimulatedTimeWithTheRobotsFlange) {
  auto rig = testing::MakeTestParticipant("sim_rig");
  auto node = testing::MakeTestParticipant("sim_node");
  ASSERT_TRUE(rig && node);
  SimWorldComponentConfig cfg;
  cfg.world.script = Script::kArc;
  cfg.topic_suffix = testing::UniqueTopicSuffix();
  auto comp = SimWorldComponent::Create(cfg, node);
  ASSERT_TRUE(comp.has_value()) << comp.error().message;
  ASSERT_TRUE((*comp)->Configure().has_value());
  ASSERT_TRUE((*comp)->Activate().has_value());

  testing::Collector<msg::SimTruth> truths;
  auto sub = rig->CreateSubscriber<msg::SimTruth>(framework::topics::kSimTruth.WithSuffix(cfg.topic_suffix),
                                                  truths.Handler());
  auto robot_pub = rig->CreatePublisher<msg::RobotState>(framework::topics::kRobotState.WithSuffix(cfg.topic_suffix));
  ASSERT_TRUE(sub.has_value() && robot_pub.has_value());
  ASSERT_TRUE((*sub)->WaitForMatch(1, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*robot_pub)->WaitForMatch(1, testing::kMatchTimeoutNs));

  // The writer may match the reader a moment after the reader matched it (volatile samples sent
  // before are not delivered): tick until the first truth arrives.
  const TimeNs t0 = 5'000'000'000;
  std::uint64_t ticks = 0;
  for (; ticks < 200; ++ticks) {
    ASSERT_TRUE((*comp)->Tick(t0 + static_cast<TimeNs>(ticks) * 1'000'000).has_value());
    if (truths.WaitFor(1, std::chrono::milliseconds(50))) break;
  }
  ASSERT_TRUE(truths.WaitFor(1));
  const std::size_t before = truths.samples().size();
  ASSERT_TRUE((*comp)->Tick(t0 + SecondsToNs(4.0)).has_value());
  // Samples arrive in order (reliable); wait for the one of the 4 s tick.
  std::size_t n = before;
  while (truths.WaitFor(n + 1) && truths.samples().back().header().stamp_ns() != t0 + SecondsToNs(4.0)) {
    n = truths.samples().size();
  }
  const msg::SimTruth s = truths.samples().back();
  const StateVector expected = ToStateVector((*comp)->world().At(SecondsToNs(4.0)).X_W_G);
  EXPECT_EQ(s.header().stamp_ns(), t0 + SecondsToNs(4.0));
  EXPECT_EQ(s.header().seq(), ticks + 1);
  EXPECT_NEAR(s.w_g().x_mm(), expected.x_mm, kExactMm);
  EXPECT_NEAR(s.w_g().y_mm(), expected.y_mm, kExactMm);
  EXPECT_NEAR(s.w_g().z_mm(), 448.0, kExactMm);
  EXPECT_FALSE(s.done());

  // The robot's flange pose arrives asynchronously (and the component's reader may match the
  // robot writer a moment after the writer matched it): publish and tick until a truth carries it.
  msg::RobotState rs;
  rs.w_f().x_mm(123.25);
  bool carried = false;
  for (int i = 0; i < 200 && !carried; ++i) {
    ASSERT_TRUE((*robot_pub)->Publish(rs).has_value());
    ASSERT_TRUE((*comp)->Tick(t0 + SecondsToNs(4.1 + 0.01 * i)).has_value());
    ASSERT_TRUE(truths.WaitFor(n + 2 + static_cast<std::size_t>(i)));
    carried = truths.samples().back().w_f().x_mm() == 123.25;
  }
  EXPECT_TRUE(carried);
  // Past the script's end plus the linger time the component is done.
  ASSERT_TRUE((*comp)->Tick(t0 + SecondsToNs((*comp)->world().duration_s() + 2.0)).has_value());
  EXPECT_TRUE((*comp)->done());
  EXPECT_TRUE((*comp)->Deactivate().has_value());
  (*comp)->Shutdown();
}

}  // namespace
}  // namespace hpt::sim_world
