#include "hpt/recorder/typed_reading.h"

#include <gtest/gtest.h>

#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder_testing/cdr.h"
#include "hpt/recorder_testing/session.h"
#include "hpt/testing/env.h"

namespace hpt::recorder {
namespace {

TEST(TypedReadingTest, EverySampleOfATypeIsDecodedAsPublished) {
  const auto session = recorder_testing::MakeSyntheticSession(41, 20);
  const std::string path = (testing::MakeTempDir() / "typed.mcap").string();
  ASSERT_TRUE(recorder_testing::WriteSession(session, path, McapWriterOptions{}));
  auto reader = McapReader::Open(path);
  ASSERT_TRUE(reader);
  std::vector<msg::RobotState> want;
  for (const auto& m : session.messages) {
    if (m.type != "hpt::msg::RobotState") continue;
    msg::RobotState r;
    ASSERT_TRUE(recorder_testing::DeserializeCdr(m.cdr, &r));
    want.push_back(r);
  }
  std::vector<msg::RobotState> got;
  ASSERT_TRUE(ForEachSample<msg::RobotState>(**reader, "hpt::msg::RobotState", {},
                                             [&](const msg::RobotState& r, const MessageView&) {
                                               got.push_back(r);
                                               return true;
                                             }));
  ASSERT_EQ(got.size(), want.size());
  for (size_t k = 0; k < got.size(); ++k) EXPECT_TRUE(got[k] == want[k]) << "sample " << k;
  int images = 0;
  ASSERT_TRUE(ForEachSample<msg::ComplexImageVga>(**reader, "hpt::msg::ComplexImageVga", {},
                                                  [&](const msg::ComplexImageVga& img, const MessageView&) {
                                                    EXPECT_EQ(img.width(), 640u);
                                                    ++images;
                                                    return true;
                                                  }));
  EXPECT_EQ(images, 2);
}

TEST(TypedReadingTest, TruncatedPayloadIsAProtocolErrorNamingTheType) {
  msg::TobState t;
  auto bytes = recorder_testing::SerializeCdr(t);
  bytes.resize(bytes.size() / 2);
  auto r = DecodeCdr<msg::TobState>(bytes, "hpt::msg::TobState");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kProtocolError);
  EXPECT_NE(r.error().message.find("hpt::msg::TobState"), std::string::npos);
}

}  // namespace
}  // namespace hpt::recorder
