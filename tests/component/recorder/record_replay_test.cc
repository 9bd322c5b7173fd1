// Record and replay over Fast DDS shared memory: the recorder stores exactly the CDR bytes Fast DDS
// delivers (equal to what the generated PubSubTypes serialize), and the player's output reaches
// ordinary typed subscribers byte-identical and in the recorded order.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "hpt/framework/raw.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/system.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/dds_recorder.h"
#include "hpt/recorder/dds_replayer.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder_testing/cdr.h"
#include "hpt/recorder_testing/session.h"
#include "hpt/testing/dds.h"
#include "hpt/testing/env.h"

namespace hpt::recorder {
namespace {

using testing::kMatchTimeoutNs;
using Bytes = std::vector<uint8_t>;

constexpr auto kWait = std::chrono::seconds(15);

// Polls `rec` until `pred` holds or the wait runs out (Poll() is what the app calls every 100 ms).
template <typename Pred>
bool PollUntil(DdsRecorder& rec, Pred pred) {
  const auto end = std::chrono::steady_clock::now() + kWait;
  while (std::chrono::steady_clock::now() < end) {
    for (const auto& w : rec.Poll()) std::printf("recorder warning: %s\n", w.c_str());
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

msg::RobotState MakeRobotState(uint32_t k) {
  msg::RobotState r;
  r.header().seq(k);
  r.header().stamp_ns(1000 + k);
  r.cycle(k);
  r.joints_deg({1.0 * k, 2.0, 3.0, 4.0, 5.0, -6.5});
  r.w_f().z_mm(600.0 + k);
  return r;
}

TEST(RecordReplayTest, RecorderStoresTheExactCdrThatFastDdsDeliversFromDiscoveredTopics) {
  const std::string suffix = testing::UniqueTopicSuffix() + "_rec";
  auto pub_p = testing::MakeTestParticipant("pub");
  auto rec_p = testing::MakeTestParticipant("rec");
  ASSERT_TRUE(pub_p && rec_p);
  const auto robot_topic = framework::topics::kRobotState.WithSuffix(suffix);
  const auto path_topic = framework::topics::kPathPoint.WithSuffix(suffix);
  auto robot_pub = pub_p->CreatePublisher<msg::RobotState>(robot_topic);
  auto path_pub = pub_p->CreatePublisher<msg::PathPoint>(path_topic);
  ASSERT_TRUE(robot_pub && path_pub);

  DdsRecorderConfig cfg;
  cfg.recorder.output_path = (testing::MakeTempDir() / "rec.mcap").string();
  cfg.topic_suffix = suffix;
  cfg.deny = {"*/path_point*"};
  auto rec = DdsRecorder::Create(rec_p, cfg, SessionInfo{{{"host", "test"}}, {}});
  ASSERT_TRUE(rec) << rec.error().ToString();
  ASSERT_TRUE(PollUntil(**rec, [&] { return Contains((*rec)->subscribed_topics(), robot_topic.name); }))
      << "the recorder never subscribed to the discovered " << robot_topic.name;
  ASSERT_TRUE((*robot_pub)->WaitForMatch(1, kMatchTimeoutNs));

  constexpr uint32_t kCount = 50;
  std::vector<Bytes> expected;
  for (uint32_t k = 0; k < kCount; ++k) {
    const auto s = MakeRobotState(k);
    expected.push_back(recorder_testing::SerializeCdr(s));
    ASSERT_TRUE((*robot_pub)->Publish(s));
  }
  msg::PathPoint pp;
  ASSERT_TRUE((*path_pub)->Publish(pp));
  ASSERT_TRUE(PollUntil(**rec, [&] { return (*rec)->stats().total_written() >= kCount; }));
  EXPECT_FALSE(Contains((*rec)->subscribed_topics(), path_topic.name)) << "denied by pattern";
  ASSERT_TRUE((*rec)->Stop());
  const auto st = (*rec)->stats();
  EXPECT_EQ(st.total_dropped(), 0u);

  auto reader = McapReader::Open(cfg.recorder.output_path);
  ASSERT_TRUE(reader);
  std::vector<Bytes> got;
  uint64_t prev_log = 0;
  ASSERT_TRUE((*reader)->ReadIndexed({}, [&](const MessageView& m) -> bool {
    EXPECT_EQ(m.channel->topic, robot_topic.name);
    EXPECT_EQ(m.channel->metadata.at("dds_type"), "hpt::msg::RobotState");
    EXPECT_NE(m.channel->metadata.at("qos").find("reliability=reliable"), std::string::npos);
    EXPECT_NE(m.schema, nullptr);
    if (m.schema != nullptr) {
      EXPECT_EQ(m.schema->name, "hpt::msg::RobotState");
    }
    EXPECT_GE(m.log_time, prev_log);
    EXPECT_GT(m.publish_time, 0u);
    prev_log = m.log_time;
    got.emplace_back(m.data.begin(), m.data.end());
    return true;
  }));
  EXPECT_EQ(got, expected) << "byte-identical to the generated serializer, in publication order";
}

TEST(RecordReplayTest, TopicOfAnUnknownTypeIsRecordedWithoutSchemaAndAWarning) {
  const std::string suffix = testing::UniqueTopicSuffix() + "_foreign";
  auto pub_p = testing::MakeTestParticipant("vendor");
  auto rec_p = testing::MakeTestParticipant("rec");
  ASSERT_TRUE(pub_p && rec_p);
  const std::string topic = "hpt/vendor/thing" + suffix;
  framework::RawQos q;
  q.reliable = true;
  q.depth = 16;
  auto pub = framework::RawPublisher::Create(pub_p, topic, "vendor::msg::Thing", q);
  ASSERT_TRUE(pub) << pub.error().ToString();
  DdsRecorderConfig cfg;
  cfg.recorder.output_path = (testing::MakeTempDir() / "foreign.mcap").string();
  cfg.allow = {topic};
  auto rec = DdsRecorder::Create(rec_p, cfg, {});
  ASSERT_TRUE(rec) << rec.error().ToString();
  std::vector<std::string> warnings;
  const auto end = std::chrono::steady_clock::now() + kWait;
  while (!Contains((*rec)->subscribed_topics(), topic) && std::chrono::steady_clock::now() < end) {
    for (auto& w : (*rec)->Poll()) warnings.push_back(w);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(Contains((*rec)->subscribed_topics(), topic));
  ASSERT_TRUE((*pub)->WaitForMatch(1, kMatchTimeoutNs));
  const Bytes payload = {0x00, 0x01, 0x00, 0x00, 0xDE, 0xAD, 0xBE, 0xEF};
  for (int k = 0; k < 5; ++k) ASSERT_TRUE((*pub)->Publish(payload));
  ASSERT_TRUE(PollUntil(**rec, [&] { return (*rec)->stats().total_written() >= 5; }));
  ASSERT_TRUE((*rec)->Stop());
  bool warned = false;
  for (const auto& w : warnings) warned |= w.find("vendor::msg::Thing") != std::string::npos;
  EXPECT_TRUE(warned) << "a warning names the unknown type";
  auto reader = McapReader::Open(cfg.recorder.output_path);
  ASSERT_TRUE(reader);
  int n = 0;
  ASSERT_TRUE((*reader)->ReadIndexed({}, [&](const MessageView& m) -> bool {
    EXPECT_EQ(m.schema, nullptr) << "no IDL for a foreign type";
    EXPECT_EQ(m.channel->metadata.at("dds_type"), "vendor::msg::Thing");
    EXPECT_EQ(Bytes(m.data.begin(), m.data.end()), payload);
    ++n;
    return true;
  }));
  EXPECT_EQ(n, 5);
}

TEST(RecordReplayTest, RecorderStartsAndStopsOnTheCommandTopic) {
  const std::string suffix = testing::UniqueTopicSuffix() + "_cmd";
  auto tool_p = testing::MakeTestParticipant("tool");
  auto rec_p = testing::MakeTestParticipant("rec");
  ASSERT_TRUE(tool_p && rec_p);
  DdsRecorderConfig cfg;
  const auto dir = testing::MakeTempDir();
  cfg.recorder.output_path = (dir / "unused.mcap").string();
  cfg.topic_suffix = suffix;
  cfg.start_immediately = false;
  auto rec = DdsRecorder::Create(rec_p, cfg, {});
  ASSERT_TRUE(rec) << rec.error().ToString();
  EXPECT_FALSE((*rec)->recording());
  auto cmd_pub = tool_p->CreatePublisher<msg::RecorderCommand>(framework::topics::kRecorderCommand.WithSuffix(suffix));
  ASSERT_TRUE(cmd_pub);
  ASSERT_TRUE((*cmd_pub)->WaitForMatch(1, kMatchTimeoutNs));
  msg::RecorderCommand c;
  c.command(msg::kRecorderStart);
  const std::string out = (dir / "commanded.mcap").string();
  c.argument(out);
  ASSERT_TRUE((*cmd_pub)->Publish(c));
  ASSERT_TRUE(PollUntil(**rec, [&] { return (*rec)->recording(); }));
  c.command(msg::kRecorderStop);
  ASSERT_TRUE((*cmd_pub)->Publish(c));
  ASSERT_TRUE(PollUntil(**rec, [&] { return !(*rec)->recording(); }));
  EXPECT_TRUE(Contains((*rec)->files(), out));
  auto reader = McapReader::Open(out);
  ASSERT_TRUE(reader);
  EXPECT_TRUE((*reader)->ReadSummary()) << "a complete file";
}

TEST(RecordReplayTest, ReplayDeliversByteIdenticalPayloadsInOrderToTypedSubscribers) {
  const std::string suffix = testing::UniqueTopicSuffix() + "_play";
  const auto session = recorder_testing::MakeSyntheticSession(77, 30);
  const std::string path = (testing::MakeTempDir() / "play.mcap").string();
  ASSERT_TRUE(recorder_testing::WriteSession(session, path, McapWriterOptions{},
                                             QosDescription{true, false, 64}.ToString()));
  auto play_p = testing::MakeTestParticipant("player");
  auto sub_p = testing::MakeTestParticipant("consumer");
  // Raw observers get their own participant: one participant registers a type name once, so a
  // raw reader beside a typed reader of the same type would be handed typed samples.
  auto raw_p = testing::MakeTestParticipant("observer");
  ASSERT_TRUE(play_p && sub_p && raw_p);

  // An ordinary component subscriber (typed) and a byte-level observer for every topic.
  testing::Collector<msg::RobotState> robot;
  auto robot_sub = sub_p->CreateSubscriber<msg::RobotState>(framework::topics::kRobotState.WithSuffix(suffix),
                                                            robot.Handler());
  ASSERT_TRUE(robot_sub);
  std::mutex m;
  std::vector<std::pair<std::string, Bytes>> raw;
  std::vector<std::pair<std::string, int64_t>> arrivals;
  std::vector<std::unique_ptr<framework::RawSubscriber>> raw_subs;
  std::map<std::string, std::string> types;
  for (const auto& msg : session.messages) types[msg.topic] = msg.type;
  for (const auto& [topic, type] : types) {
    framework::RawQos q;
    q.reliable = true;
    q.depth = 64;
    auto s = framework::RawSubscriber::Create(raw_p, topic + suffix, type, q,
                                              [&, topic = topic](std::span<const uint8_t> cdr, const framework::SampleMeta&) {
                                                std::lock_guard lock(m);
                                                raw.emplace_back(topic, Bytes(cdr.begin(), cdr.end()));
                                                arrivals.emplace_back(topic, MonotonicNowNs());
                                              });
    ASSERT_TRUE(s) << s.error().ToString();
    raw_subs.push_back(std::move(*s));
  }
  DdsReplayerConfig cfg;
  cfg.topic_suffix = suffix;
  cfg.wait_for_readers = 1;  // the raw observers (and the typed reader on robot/state)
  cfg.wait_s = 10.0;
  auto replayer = DdsReplayer::Create(play_p, path, cfg);
  ASSERT_TRUE(replayer) << replayer.error().ToString();
  EXPECT_EQ((*replayer)->topics().size(), types.size());
  ASSERT_TRUE((*replayer)->Run());
  ASSERT_TRUE(robot.WaitFor(30));
  {
    const auto end = std::chrono::steady_clock::now() + kWait;
    while (std::chrono::steady_clock::now() < end) {
      std::lock_guard lock(m);
      if (raw.size() >= session.messages.size()) break;
    }
  }
  std::lock_guard lock(m);
  ASSERT_EQ(raw.size(), session.messages.size());
  // Per topic, the same payloads in the same order (topics are independent DDS streams).
  for (const auto& [topic, type] : types) {
    std::vector<Bytes> want;
    std::vector<Bytes> have;
    // Fast DDS 2.9 pads a DATA submessage's serialized payload to a multiple of 4 bytes and
    // readers receive that padding (zeros) as part of the payload; only RecorderCommand (a string)
    // has a length that is not already a multiple of 4.
    for (const auto& msg : session.messages) {
      if (msg.topic != topic) continue;
      Bytes padded = msg.cdr;
      padded.resize((padded.size() + 3) / 4 * 4, 0);
      want.push_back(padded);
    }
    for (const auto& [t, b] : raw) {
      if (t == topic) have.push_back(b);
    }
    EXPECT_EQ(have, want) << topic;
  }
  const auto robots = robot.samples();
  for (size_t k = 0; k < robots.size(); ++k) EXPECT_EQ(robots[k].header().seq(), k);
  // Inter-arrival times against the recorded ones (printed; timing is measured in the benchmark).
  std::vector<double> err_ms;
  std::vector<int64_t> recorded;
  std::vector<int64_t> played;
  for (const auto& msg : session.messages) {
    if (msg.topic == "hpt/robot/state") recorded.push_back(static_cast<int64_t>(msg.log_time));
  }
  for (const auto& [t, when] : arrivals) {
    if (t == "hpt/robot/state") played.push_back(when);
  }
  for (size_t k = 1; k < std::min(recorded.size(), played.size()); ++k) {
    err_ms.push_back(std::abs(static_cast<double>((played[k] - played[k - 1]) - (recorded[k] - recorded[k - 1]))) * 1e-6);
  }
  std::sort(err_ms.begin(), err_ms.end());
  if (!err_ms.empty()) {
    std::printf("robot/state inter-arrival error vs recording: p50 %.3f ms, max %.3f ms over %zu gaps\n",
                err_ms[err_ms.size() / 2], err_ms.back(), err_ms.size());
  }
}

TEST(RecordReplayTest, LiveSessionRecordedThenReplayedArrivesByteIdenticalInRecordedOrder) {
  const std::string suffix = testing::UniqueTopicSuffix() + "_live";
  const auto topic = framework::topics::kRobotState.WithSuffix(suffix);
  const std::string path = (testing::MakeTempDir() / "live.mcap").string();
  constexpr uint32_t kCount = 100;
  constexpr auto kPeriod = std::chrono::milliseconds(4);
  std::vector<Bytes> published;
  {
    auto pub_p = testing::MakeTestParticipant("robot");
    auto rec_p = testing::MakeTestParticipant("rec");
    ASSERT_TRUE(pub_p && rec_p);
    auto pub = pub_p->CreatePublisher<msg::RobotState>(topic);
    ASSERT_TRUE(pub);
    DdsRecorderConfig cfg;
    cfg.recorder.output_path = path;
    cfg.allow = {topic.name};
    auto rec = DdsRecorder::Create(rec_p, cfg, {});
    ASSERT_TRUE(rec) << rec.error().ToString();
    ASSERT_TRUE(PollUntil(**rec, [&] { return Contains((*rec)->subscribed_topics(), topic.name); }));
    ASSERT_TRUE((*pub)->WaitForMatch(1, kMatchTimeoutNs));
    const auto start = std::chrono::steady_clock::now();
    for (uint32_t k = 0; k < kCount; ++k) {
      std::this_thread::sleep_until(start + kPeriod * k);
      const auto s = MakeRobotState(k);
      published.push_back(recorder_testing::SerializeCdr(s));
      ASSERT_TRUE((*pub)->Publish(s));
    }
    ASSERT_TRUE(PollUntil(**rec, [&] { return (*rec)->stats().total_written() >= kCount; }));
    ASSERT_TRUE((*rec)->Stop());
  }  // the live publisher is gone; the replay takes its topic
  std::vector<int64_t> recorded_times;
  {
    auto reader = McapReader::Open(path);
    ASSERT_TRUE(reader);
    ASSERT_TRUE((*reader)->ReadIndexed({}, [&](const MessageView& m) {
      recorded_times.push_back(static_cast<int64_t>(m.log_time));
      return true;
    }));
  }
  ASSERT_EQ(recorded_times.size(), kCount);
  auto play_p = testing::MakeTestParticipant("player");
  auto obs_p = testing::MakeTestParticipant("observer");
  ASSERT_TRUE(play_p && obs_p);
  std::mutex m;
  std::vector<Bytes> got;
  std::vector<int64_t> arrivals;
  framework::RawQos q = framework::RawQos::FromKind(topic.qos);
  auto obs = framework::RawSubscriber::Create(obs_p, topic.name, "hpt::msg::RobotState", q,
                                              [&](std::span<const uint8_t> cdr, const framework::SampleMeta&) {
                                                std::lock_guard lock(m);
                                                got.emplace_back(cdr.begin(), cdr.end());
                                                arrivals.push_back(MonotonicNowNs());
                                              });
  ASSERT_TRUE(obs) << obs.error().ToString();
  DdsReplayerConfig cfg;
  cfg.wait_for_readers = 1;
  cfg.wait_s = 10.0;
  auto replayer = DdsReplayer::Create(play_p, path, cfg);
  ASSERT_TRUE(replayer) << replayer.error().ToString();
  ASSERT_TRUE((*replayer)->Run());
  const auto end = std::chrono::steady_clock::now() + kWait;
  while (std::chrono::steady_clock::now() < end) {
    std::lock_guard lock(m);
    if (got.size() >= kCount) break;
  }
  std::lock_guard lock(m);
  ASSERT_EQ(got.size(), kCount);
  EXPECT_EQ(got, published) << "replayed payloads equal the live ones, in the recorded order";
  std::vector<double> err_ms;
  for (size_t k = 1; k < kCount; ++k) {
    err_ms.push_back(std::abs(static_cast<double>((arrivals[k] - arrivals[k - 1]) -
                                                  (recorded_times[k] - recorded_times[k - 1]))) * 1e-6);
  }
  std::sort(err_ms.begin(), err_ms.end());
  std::printf("live round trip: inter-arrival error vs recording p50 %.3f ms, p99 %.3f ms (%zu gaps)\n",
              err_ms[err_ms.size() / 2], err_ms[err_ms.size() * 99 / 100], err_ms.size());
}

TEST(RecordReplayTest, ReplayOntoADomainWhereTheTopicHasAnotherTypeIsAClearError) {
  const std::string suffix = testing::UniqueTopicSuffix() + "_clash";
  const auto session = recorder_testing::MakeSyntheticSession(78, 3);
  const std::string path = (testing::MakeTempDir() / "clash.mcap").string();
  ASSERT_TRUE(recorder_testing::WriteSession(session, path, McapWriterOptions{}));
  auto other_p = testing::MakeTestParticipant("other");
  auto play_p = testing::MakeTestParticipant("player");
  ASSERT_TRUE(other_p && play_p);
  // Someone publishes BlobSet on the topic the recording holds TobState for.
  auto wrong = other_p->CreatePublisher<msg::BlobSet>(framework::Topic{"hpt/vision/tob_state" + suffix,
                                                                       framework::QosKind::kSensor});
  ASSERT_TRUE(wrong);
  const auto end = std::chrono::steady_clock::now() + kWait;
  bool seen = false;
  while (!seen && std::chrono::steady_clock::now() < end) {
    for (const auto& e : play_p->DiscoveredEndpoints()) seen |= e.topic_name == "hpt/vision/tob_state" + suffix;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(seen) << "discovery never saw the conflicting writer";
  DdsReplayerConfig cfg;
  cfg.topic_suffix = suffix;
  cfg.wait_s = 0.0;
  auto replayer = DdsReplayer::Create(play_p, path, cfg);
  ASSERT_FALSE(replayer);
  EXPECT_EQ(replayer.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(replayer.error().message.find("hpt::msg::BlobSet"), std::string::npos) << replayer.error().message;
  EXPECT_NE(replayer.error().message.find("hpt::msg::TobState"), std::string::npos);
  EXPECT_NE(replayer.error().message.find("hpt/vision/tob_state"), std::string::npos);
}

}  // namespace
}  // namespace hpt::recorder
