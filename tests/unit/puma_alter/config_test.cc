#include <gtest/gtest.h>

#include "hpt/core/config.h"
#include "hpt/puma_alter/adapter_link.h"
#include "hpt/puma_alter/emulator.h"
#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

TEST(PumaAlterConfigTest, DefaultsAreValidAndCarryTheProfileNumbers) {
  const EmulatorConfig e;
  EXPECT_TRUE(e.Validate());
  EXPECT_DOUBLE_EQ(e.controller.profile.cycle_ms, 28.0);
  EXPECT_DOUBLE_EQ(e.controller.profile.correction_deadline_ms, 20.0);
  EXPECT_DOUBLE_EQ(e.controller.profile.max_translation_mm_s, 100.0);
  EXPECT_DOUBLE_EQ(e.controller.profile.max_rotation_deg_s, 60.0);
  EXPECT_EQ(e.controller.profile.max_consecutive_misses, 5);
  EXPECT_EQ(e.controller.profile.baud_bps, 38400);
  EXPECT_EQ(e.ddcmp.reply_timeout_ms, 3000);
  EXPECT_EQ(e.ddcmp.max_failures, 8);
  EXPECT_EQ(e.ddcmp.max_data_bytes, 512);
  EXPECT_TRUE(AdapterLinkConfig{}.Validate());
}

TEST(PumaAlterConfigTest, EmulatorConfigWithFaultsRoundTripsThroughAFile) {
  EmulatorConfig e;
  e.controller.profile.baud_bps = 19200;
  e.link_path = "/tmp/puma";
  e.faults.push_back(FaultSpec{.kind = FaultKind::kHangUp, .cycle = 30, .duration_ms = 250});
  e.faults.push_back(FaultSpec{.kind = FaultKind::kDropCorrection, .cycle = 50, .count = 6});
  const auto path = testing::MakeTempDir() / "sim.yaml";
  ASSERT_TRUE(SaveConfig(path, e));
  auto back = LoadConfig<EmulatorConfig>(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->controller.profile.baud_bps, 19200);
  ASSERT_EQ(back->faults.size(), 2u);
  EXPECT_EQ(back->faults[0].kind, FaultKind::kHangUp);
  EXPECT_DOUBLE_EQ(back->faults[0].duration_ms, 250);
  EXPECT_EQ(back->faults[1].count, 6);
  EXPECT_EQ(back->link_path, "/tmp/puma");
}

TEST(PumaAlterConfigTest, EveryInvalidValueIsNamedWithItsPath) {
  auto e = LoadConfigFromString<EmulatorConfig>(
      "controller: {profile: {cycle_ms: 0, baud_bps: 9600}, arm: {flange_mm: -1}}\n"
      "faults: [{kind: garbage, cycle: -3}]\nddcmp: {max_data_bytes: 0}\n",
      "sim.yaml");
  ASSERT_FALSE(e);
  const std::string& m = e.error().message;
  EXPECT_NE(m.find("sim.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("controller.profile.cycle_ms: 0"), std::string::npos) << m;
  EXPECT_NE(m.find("controller.profile.baud_bps: 9600"), std::string::npos) << m;
  EXPECT_NE(m.find("controller.arm.flange_mm: -1"), std::string::npos) << m;
  EXPECT_NE(m.find("faults[0].cycle: -3"), std::string::npos) << m;
  EXPECT_NE(m.find("ddcmp.max_data_bytes: 0"), std::string::npos) << m;
}

TEST(PumaAlterConfigTest, UnknownKeysAndFaultKindsAreRejected) {
  auto e = LoadConfigFromString<EmulatorConfig>("faults: [{kind: meteor}]\nbogus: 1\n");
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("'meteor' is not one of"), std::string::npos) << e.error().message;
  EXPECT_NE(e.error().message.find("bogus: unknown key"), std::string::npos) << e.error().message;
  auto a = LoadConfigFromString<AdapterLinkConfig>("adapter: {max_command_age_ms: -5}\ndevice: ''\n");
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("adapter.max_command_age_ms: -5"), std::string::npos) << a.error().message;
  EXPECT_NE(a.error().message.find("device: must name"), std::string::npos) << a.error().message;
}

}  // namespace
}  // namespace hpt::puma_alter
