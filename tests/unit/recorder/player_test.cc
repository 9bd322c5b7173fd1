#include "hpt/recorder/player.h"

#include <gtest/gtest.h>

#include <thread>

#include "hpt/recorder/topic_filter.h"
#include "hpt/testing/env.h"
#include "recorder_test_util.h"

namespace hpt::recorder {
namespace {

constexpr int kMessages = 120;

struct Recording {
  std::string path;
  std::vector<test::Written> written;
};

Recording Make(uint32_t seed) {
  Recording r;
  r.path = (testing::MakeTempDir() / "play.mcap").string();
  McapWriterOptions o;
  o.chunk_size_bytes = 8192;
  r.written = test::WriteRandomFile(r.path, o, seed, kMessages);
  return r;
}

TEST(PlayerTest, StepModeSendsExactlyOneMessagePerStepInRecordedOrder) {
  const Recording rec = Make(31);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  ManualClock clock;
  std::mutex m;
  std::condition_variable cv;
  std::vector<test::Written> got;
  PlayerConfig cfg;
  cfg.step = true;
  auto player = Player::Create(reader->get(), cfg, clock, [&](const MessageView& v) {
    std::lock_guard lock(m);
    got.push_back(test::FromView(v));
    cv.notify_all();
    return Ok();
  });
  ASSERT_TRUE(player);
  Status result = Ok();
  std::thread t([&] { result = (*player)->Run(); });
  for (size_t k = 1; k <= 5; ++k) {
    (*player)->Step();
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return got.size() >= k; }));
    EXPECT_EQ(got.size(), k) << "one step, one message";
  }
  (*player)->Step(kMessages);
  t.join();
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_EQ(got, rec.written);
  EXPECT_EQ((*player)->stats().sent, static_cast<uint64_t>(kMessages));
}

TEST(PlayerTest, TopicFilterAndTimeWindowSelectTheMessages) {
  const Recording rec = Make(32);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  const uint64_t t_first = rec.written.front().log_time;
  PlayerConfig cfg;
  cfg.rate = 1000.0;  // as fast as allowed: the window is what is tested
  cfg.start_s = static_cast<double>(rec.written[30].log_time - t_first) * 1e-9;
  cfg.end_s = static_cast<double>(rec.written[90].log_time - t_first) * 1e-9;
  cfg.deny = {"hpt/robot/*"};
  std::vector<test::Written> got;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView& v) {
    got.push_back(test::FromView(v));
    return Ok();
  });
  ASSERT_TRUE(player);
  ASSERT_TRUE((*player)->Run());
  std::vector<test::Written> expected;
  const uint64_t lo = t_first + static_cast<uint64_t>(cfg.start_s * 1e9);
  const uint64_t hi = t_first + static_cast<uint64_t>(cfg.end_s * 1e9);
  for (const auto& w : rec.written) {
    if (w.log_time >= lo && w.log_time < hi && w.topic != "hpt/robot/state") expected.push_back(w);
  }
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(got, expected);
}

TEST(PlayerTest, LoopPlaysTheWindowAgainUntilStopped) {
  const Recording rec = Make(33);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.rate = 1000.0;
  cfg.loop = true;
  uint64_t sent = 0;
  Player* self = nullptr;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView&) {
    if (++sent == 3 * kMessages) self->Stop();
    return Ok();
  });
  ASSERT_TRUE(player);
  self = player->get();
  ASSERT_TRUE((*player)->Run());
  EXPECT_EQ(sent, 3u * kMessages);
  EXPECT_EQ((*player)->stats().loops, 3u) << "Stop() came with the last message of the third pass";
}

TEST(PlayerTest, SinkErrorEndsPlayingWithThatError) {
  const Recording rec = Make(34);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.rate = 1000.0;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView& v) -> Status {
    if (v.sequence == 3) return MakeError(ErrorCode::kInvalidArgument, "type mismatch on " + v.channel->topic);
    return Ok();
  });
  ASSERT_TRUE(player);
  const Status s = (*player)->Run();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("type mismatch"), std::string::npos);
}

TEST(PlayerTest, InvalidConfigNamesItsFields) {
  PlayerConfig cfg;
  cfg.rate = 0.0;
  cfg.start_s = 5;
  cfg.end_s = 2;
  const Status s = cfg.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("rate"), std::string::npos);
  EXPECT_NE(s.error().message.find("end_s"), std::string::npos);
}

TEST(TopicFilterTest, AllowAndDenyPatternsCombine) {
  const TopicFilter f{{"hpt/*"}, {"hpt/vision/complex_image*"}};
  EXPECT_TRUE(f.Accepts("hpt/vision/blobs"));
  EXPECT_TRUE(f.Accepts("hpt/robot/state"));
  EXPECT_FALSE(f.Accepts("hpt/vision/complex_image_vga"));
  EXPECT_FALSE(f.Accepts("rt/chatter"));
  EXPECT_TRUE(TopicFilter{}.Accepts("anything"));
}

TEST(QosDescriptionTest, TextFormRoundTripsAndBadTextIsNamed) {
  const QosDescription q{true, true, 100000};
  auto back = QosDescription::Parse(q.ToString());
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->reliable);
  EXPECT_TRUE(back->transient_local);
  EXPECT_EQ(back->depth, 100000);
  auto bad = QosDescription::Parse("reliability=sometimes");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("reliability=sometimes"), std::string::npos);
}

}  // namespace
}  // namespace hpt::recorder
