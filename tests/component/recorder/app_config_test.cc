// The config files of hpt_record and hpt_replay: the shipped examples load and validate, defaults
// are valid, bad values are named, and configs round-trip through YAML.
// g++ 12 at -O3 reports a false -Wmaybe-uninitialized inside LoadConfigFromString<T> for these
// config types; silenced for that header only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "hpt/core/config.h"
#pragma GCC diagnostic pop

#include <gtest/gtest.h>

#include "hpt/recorder/dds_recorder.h"
#include "hpt/recorder/dds_replayer.h"
#include "hpt/testing/env.h"

namespace hpt::recorder {
namespace {

TEST(AppConfigTest, ShippedRecordAndReplayConfigsLoadAndValidate) {
  auto rec = LoadConfig<DdsRecorderConfig>(testing::SourceDir() / "apps/record/record.yaml");
  ASSERT_TRUE(rec) << rec.error().ToString();
  EXPECT_EQ(rec->recorder.compression, Compression::kZstd);
  EXPECT_EQ(rec->allow, std::vector<std::string>{"hpt/*"});
  auto rep = LoadConfig<DdsReplayerConfig>(testing::SourceDir() / "apps/replay/replay.yaml");
  ASSERT_TRUE(rep) << rep.error().ToString();
  EXPECT_EQ(rep->player.rate, 1.0);
}

TEST(AppConfigTest, DefaultsAreValidAndRoundTrip) {
  EXPECT_TRUE(DdsRecorderConfig{}.Validate());
  EXPECT_TRUE(DdsReplayerConfig{}.Validate());
  DdsRecorderConfig r;
  r.deny = {"hpt/vision/*"};
  r.recorder.rotate_duration_s = 60;
  auto back = LoadConfigFromString<DdsRecorderConfig>(ConfigToString(r));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->deny, r.deny);
  EXPECT_EQ(back->recorder.rotate_duration_s, 60.0);
}

TEST(AppConfigTest, BadValuesAreNamedByField) {
  DdsRecorderConfig r;
  r.topics = {"hpt/no/such_topic"};
  r.recorder.queue_capacity_messages = 0;
  const Status s = r.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("topics[0]"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("hpt/no/such_topic"), std::string::npos);
  EXPECT_NE(s.error().message.find("recorder.queue_capacity_messages"), std::string::npos);
  DdsReplayerConfig p;
  p.player.rate = -2;
  p.wait_s = 1e6;
  const Status q = p.Validate();
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().message.find("player.rate"), std::string::npos) << q.error().message;
  EXPECT_NE(q.error().message.find("wait_s"), std::string::npos);
  EXPECT_FALSE(LoadConfigFromString<DdsRecorderConfig>("recorder:\n  compresion: zstd\n")) << "unknown keys are errors";
}

}  // namespace
}  // namespace hpt::recorder
