// The lockstep harness on a recording, bad input: a recording without images or robot states is
// refused naming the file and what is missing; a payload that does not decode is named by topic
// and log time; a recording without truth is run and says it has none.
#include <gtest/gtest.h>

#include <algorithm>

#include "hpt/lockstep/recording.h"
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

TEST(LockstepRecordingTest, AMissingFileIsAnErrorNamingIt) {
  auto r = RunOnRecording("/nonexistent/session.mcap", RecordingRunConfig{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("/nonexistent/session.mcap"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace hpt::lockstep
