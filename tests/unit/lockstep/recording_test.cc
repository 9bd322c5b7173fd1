// The lockstep harness on a recording, bad input: a recording without images or robot states is
// refused naming the file and what is missing; a payload that does not decode is named by topic
// and log time; a recording without truth is run and says it has none.
#include <gtest/gtest.h>

#include <algorithm>

#include "hpt/lockstep/recording.h"
#include "hpt/msg/teach.h"
#include "hpt/recorder/typed_reading.h"
#include "hpt/recorder/mcap_writer.h"
#include "hpt/recorder_testing/session.h"
#include "hpt/testing/env.h"

namespace hpt::lockstep {
namespace {

std::string Write(recorder_testing::SyntheticSession session, const std::string& name) {
  const std::string path = (testing::MakeTempDir() / name).string();
  EXPECT_TRUE(recorder_testing::WriteSession(session, path, recorder::McapWriterOptions{}));
  return path;
}

size_t Count(const recorder_testing::SyntheticSession& s, const std::string& type) {
  return static_cast<size_t>(
      std::count_if(s.messages.begin(), s.messages.end(), [&](const auto& m) { return m.type == type; }));
}

TEST(LockstepRecordingTest, ARecordingWithoutImagesIsRefusedNamingTheFileAndTheMissingTopic) {
  auto session = recorder_testing::MakeSyntheticSession(5, 40);
  std::erase_if(session.messages, [](const auto& m) { return m.type == "hpt::msg::ComplexImageVga"; });
  ASSERT_GT(Count(session, "hpt::msg::RobotState"), 0u);
  const std::string path = Write(session, "no_images.mcap");
  auto r = RunOnRecording(path, RecordingRunConfig{});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("0 complex images"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("hpt/vision/complex_image_vga"), std::string::npos) << r.error().message;
}

TEST(LockstepRecordingTest, AnImagePayloadThatDoesNotDecodeIsNamedByTopicAndLogTime) {
  auto session = recorder_testing::MakeSyntheticSession(6, 40);
  auto it = std::find_if(session.messages.begin(), session.messages.end(),
                         [](const auto& m) { return m.type == "hpt::msg::ComplexImageVga"; });
  ASSERT_NE(it, session.messages.end());
  it->cdr.resize(100);  // cut short
  const uint64_t log_time = it->log_time;
  const std::string topic = it->topic;
  auto r = RunOnRecording(Write(session, "cut_image.mcap"), RecordingRunConfig{});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kProtocolError) << r.error().ToString();
  EXPECT_NE(r.error().message.find("topic '" + topic + "'"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(std::to_string(log_time)), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("100-byte payload"), std::string::npos) << r.error().message;
}

TEST(LockstepRecordingTest, EveryImageAndRobotStateIsProcessedAndMissingTruthIsSaid) {
  const auto session = recorder_testing::MakeSyntheticSession(7, 60);
  RecordingRunConfig c;
  c.record_all = true;
  auto r = RunOnRecording(Write(session, "synthetic.mcap"), c);
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(static_cast<size_t>(r->images), Count(session, "hpt::msg::ComplexImageVga"));
  EXPECT_EQ(static_cast<size_t>(r->robot_states), Count(session, "hpt::msg::RobotState"));
  EXPECT_EQ(r->frames_full + r->frames_position_only + r->frames_lost, r->images);
  EXPECT_EQ(r->recorded_frames, r->images) << "record_all offers every image to the path recorder";
  EXPECT_EQ(r->truth_samples, 0);
  EXPECT_FALSE(r->taught_errors);
  EXPECT_NE(FormatRecordingReport(*r).find("no truth in the recording"), std::string::npos);
}

TEST(LockstepRecordingTest, TheLivePathKeepsItsSegmentsAndBreaksFromTheRecording) {
  auto session = recorder_testing::MakeSyntheticSession(8, 40);
  const uint64_t t = session.messages.back().log_time + 1;
  // The live path as the path store published it: 4 points, a tob_lost break before point 2
  // (sent open, then closed), the end.
  for (std::uint32_t i = 0; i < 4; ++i) {
    msg::PathPoint p;
    p.index(i);
    p.segment(i < 2 ? 0 : 1);
    p.w().x_mm(10.0 * i);
    session.messages.push_back({"hpt/teach/path_point", "hpt::msg::PathPoint", t + i, t + i, recorder::EncodeCdr(p), ""});
  }
  const auto brk = [&](std::uint32_t number, std::uint32_t before, std::uint32_t reason, bool open, double start,
                       double end, uint64_t at) {
    msg::PathBreak b;
    b.number(number);
    b.before_index(before);
    b.reason(reason);
    b.open(open);
    b.origin_ns(5'000'000'000);
    b.start_time_s(start);
    b.end_time_s(end);
    session.messages.push_back({"hpt/teach/path_break", "hpt::msg::PathBreak", at, at, recorder::EncodeCdr(b), ""});
  };
  brk(0, 2, msg::kBreakTobLost, true, 1.0, 1.0, t + 10);
  brk(0, 2, msg::kBreakTobLost, false, 1.0, 1.6, t + 11);
  brk(1, 4, msg::kBreakEnd, false, 2.5, 2.5, t + 12);
  RecordingRunConfig c;
  c.record_all = true;
  auto r = RunOnRecording(Write(session, "live_breaks.mcap"), c);
  ASSERT_TRUE(r) << r.error().ToString();
  const path_store::Path& live = r->live_path;
  ASSERT_EQ(live.points.size(), 4u);
  EXPECT_EQ(live.points[1].segment, 0);
  EXPECT_EQ(live.points[2].segment, 1);
  ASSERT_EQ(live.breaks.size(), 2u) << "the latest sample of each break";
  EXPECT_EQ(live.breaks[0].reason, path_store::BreakReason::kTobLost);
  EXPECT_EQ(live.breaks[0].before_index, 2);
  EXPECT_DOUBLE_EQ(live.breaks[0].end_time_s, 1.6);
  EXPECT_EQ(live.breaks[1].reason, path_store::BreakReason::kEnd);
  EXPECT_EQ(live.origin_ns, 5'000'000'000);
  EXPECT_EQ(path_store::SegmentCount(live), 2);
  // A reason no release knows is named.
  brk(2, 4, 99, false, 3.0, 3.0, t + 13);
  auto bad = RunOnRecording(Write(session, "bad_break.mcap"), c);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("reason 99 is not a kBreak* value"), std::string::npos) << bad.error().message;
}

TEST(LockstepRecordingTest, AMissingFileIsAnErrorNamingIt) {
  auto r = RunOnRecording("/nonexistent/session.mcap", RecordingRunConfig{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("/nonexistent/session.mcap"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace hpt::lockstep
