#include "hpt/recorder/session_recorder.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "hpt/core/config.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/testing/env.h"

namespace hpt::recorder {
namespace {

constexpr int64_t kDrainTimeoutNs = 10'000'000'000;

SessionInfo Info() {
  SessionInfo s;
  s.metadata = {{"host", "rig-1"}, {"calibration_files", "psvs.yaml"}};
  s.attachments.push_back({1, 0, "psvs.yaml", "application/yaml", {'k', ':', ' ', '1', '\n'}});
  return s;
}

std::vector<uint8_t> Payload(uint32_t k, size_t n = 64) {
  std::vector<uint8_t> d(n);
  d[0] = 0;
  d[1] = 1;
  for (size_t i = 4; i < n; ++i) d[i] = static_cast<uint8_t>(k + i);
  return d;
}

struct FileContent {
  Summary summary;
  std::vector<std::pair<std::string, uint64_t>> messages;  // topic, log time
};

FileContent ReadBack(const std::string& path) {
  FileContent c;
  auto r = McapReader::Open(path);
  EXPECT_TRUE(r) << path;
  if (!r) return c;
  auto s = (*r)->ReadSummary();
  EXPECT_TRUE(s) << path << ": " << (s ? "" : s.error().message);
  if (!s) return c;
  c.summary = *s;
  EXPECT_TRUE((*r)->ReadIndexed({}, [&](const MessageView& m) {
    c.messages.emplace_back(m.channel->topic, m.log_time);
    return true;
  }));
  return c;
}

TEST(SessionRecorderTest, RecordsOfferedSamplesWithSchemasChannelsAndSessionRecords) {
  SessionRecorderConfig cfg;
  cfg.output_path = (testing::MakeTempDir() / "s.mcap").string();
  auto rec = SessionRecorder::Create(cfg, Info());
  ASSERT_TRUE(rec) << rec.error().message;
  std::string warning;
  auto tob = (*rec)->AddTopic("hpt/vision/tob_state", "hpt::msg::TobState", "best_effort", &warning);
  ASSERT_TRUE(tob);
  EXPECT_TRUE(warning.empty());
  auto other = (*rec)->AddTopic("foreign/topic", "vendor::Thing", "reliable", &warning);
  ASSERT_TRUE(other);
  EXPECT_NE(warning.find("vendor::Thing"), std::string::npos) << "unknown types are recorded with a warning";
  EXPECT_EQ(*(*rec)->AddTopic("hpt/vision/tob_state", "hpt::msg::TobState", "best_effort"), *tob);
  EXPECT_FALSE((*rec)->AddTopic("hpt/vision/tob_state", "hpt::msg::BlobSet", "best_effort"));
  for (uint32_t k = 0; k < 100; ++k) {
    ASSERT_TRUE((*rec)->Offer(k % 2 ? *tob : *other, 1000 + k, 900 + k, Payload(k)));
  }
  ASSERT_TRUE((*rec)->Stop());
  const auto st = (*rec)->stats();
  EXPECT_EQ(st.total_written(), 100u);
  EXPECT_EQ(st.total_dropped(), 0u);
  const FileContent c = ReadBack(cfg.output_path);
  ASSERT_EQ(c.messages.size(), 100u);
  EXPECT_EQ(c.messages[0], (std::pair<std::string, uint64_t>{"foreign/topic", 1000}));
  ASSERT_EQ(c.summary.channels.size(), 2u);
  for (const auto& [id, ch] : c.summary.channels) {
    EXPECT_EQ(ch.message_encoding, "cdr");
    if (ch.topic == "hpt/vision/tob_state") {
      ASSERT_NE(ch.schema_id, 0);
      EXPECT_EQ(c.summary.schemas.at(ch.schema_id).name, "hpt::msg::TobState");
      EXPECT_EQ(c.summary.schemas.at(ch.schema_id).encoding, "omgidl");
      EXPECT_EQ(ch.metadata.at("qos"), "best_effort");
    } else {
      EXPECT_EQ(ch.schema_id, 0) << "no schema for an unknown type";
      EXPECT_EQ(ch.metadata.at("dds_type"), "vendor::Thing");
    }
  }
  ASSERT_EQ(c.summary.metadata_indexes.size(), 1u);
  EXPECT_EQ(c.summary.metadata_indexes[0].name, "hpt.session");
  ASSERT_EQ(c.summary.attachment_indexes.size(), 1u);
  EXPECT_EQ(c.summary.attachment_indexes[0].name, "psvs.yaml");
}

TEST(SessionRecorderTest, OversizeSampleAndSamplesAfterStopAreDroppedAndCounted) {
  SessionRecorderConfig cfg;
  cfg.output_path = (testing::MakeTempDir() / "d.mcap").string();
  cfg.queue_capacity_bytes = 1u << 20;
  auto rec = SessionRecorder::Create(cfg, {});
  ASSERT_TRUE(rec);
  auto t = (*rec)->AddTopic("hpt/vision/complex_image_vga", "hpt::msg::ComplexImageVga", "best_effort");
  ASSERT_TRUE(t);
  EXPECT_FALSE((*rec)->Offer(*t, 1, 1, Payload(0, 2u << 20))) << "larger than the whole queue";
  EXPECT_TRUE((*rec)->Offer(*t, 2, 2, Payload(1, 1000)));
  ASSERT_TRUE((*rec)->Stop());
  EXPECT_FALSE((*rec)->Offer(*t, 3, 3, Payload(2)));
  const auto st = (*rec)->stats();
  ASSERT_EQ(st.topics.size(), 1u);
  EXPECT_EQ(st.topics[0].received, 3u);
  EXPECT_EQ(st.topics[0].written, 1u);
  EXPECT_EQ(st.topics[0].dropped, 2u);
  EXPECT_EQ(st.topics[0].received, st.topics[0].written + st.topics[0].dropped);
}

TEST(SessionRecorderTest, FloodOfOffersNeverBlocksAndEveryOfferIsWrittenOrCounted) {
  SessionRecorderConfig cfg;
  cfg.output_path = (testing::MakeTempDir() / "f.mcap").string();
  cfg.compression = Compression::kNone;
  cfg.queue_capacity_messages = 8;
  auto rec = SessionRecorder::Create(cfg, {});
  ASSERT_TRUE(rec);
  auto t = (*rec)->AddTopic("hpt/vision/blobs", "hpt::msg::BlobSet", "best_effort");
  const auto big = Payload(3, 300'000);
  constexpr int kOffers = 2000;
  uint64_t accepted = 0;
  for (int k = 0; k < kOffers; ++k) accepted += (*rec)->Offer(*t, static_cast<uint64_t>(k), 0, big) ? 1 : 0;
  ASSERT_TRUE((*rec)->Stop());
  const auto st = (*rec)->stats();
  EXPECT_EQ(st.topics[0].received, static_cast<uint64_t>(kOffers));
  EXPECT_EQ(st.topics[0].written, accepted);
  EXPECT_EQ(st.topics[0].written + st.topics[0].dropped, static_cast<uint64_t>(kOffers));
  EXPECT_EQ(ReadBack(cfg.output_path).messages.size(), accepted);
}

TEST(SessionRecorderTest, RotationBySizeSplitsTheSessionIntoCompleteFiles) {
  const auto dir = testing::MakeTempDir();
  SessionRecorderConfig cfg;
  cfg.output_path = (dir / "rot.mcap").string();
  cfg.compression = Compression::kNone;
  cfg.chunk_size_bytes = 16 * 1024;
  cfg.rotate_bytes = 64 * 1024;
  auto rec = SessionRecorder::Create(cfg, Info());
  ASSERT_TRUE(rec);
  auto t = (*rec)->AddTopic("hpt/robot/state", "hpt::msg::RobotState", "reliable");
  constexpr uint32_t kCount = 400;  // 400 x 1 KB: about six files of 64 KB
  for (uint32_t k = 0; k < kCount; ++k) {
    ASSERT_TRUE((*rec)->Offer(*t, 10 + k, 10 + k, Payload(k, 1000)));
    if (k % 50 == 0) {
      ASSERT_TRUE((*rec)->WaitUntilDrained(kDrainTimeoutNs));
    }
  }
  ASSERT_TRUE((*rec)->Stop());
  const auto files = (*rec)->files();
  ASSERT_GE(files.size(), 5u);
  EXPECT_EQ(std::filesystem::path(files[0]).filename(), "rot_000.mcap");
  std::vector<uint64_t> times;
  for (const auto& f : files) {
    const FileContent c = ReadBack(f);
    EXPECT_EQ(c.summary.metadata_indexes.size(), 1u) << f << " starts with the session metadata";
    EXPECT_EQ(c.summary.attachment_indexes.size(), 1u);
    EXPECT_LE(std::filesystem::file_size(f), cfg.rotate_bytes + cfg.chunk_size_bytes + 8192);
    for (const auto& m : c.messages) times.push_back(m.second);
  }
  ASSERT_EQ(times.size(), kCount) << "no message lost or duplicated across files";
  for (uint32_t k = 0; k < kCount; ++k) EXPECT_EQ(times[k], 10 + k);
}

TEST(SessionRecorderTest, RotationByDurationAndSplitStartNewFiles) {
  const auto dir = testing::MakeTempDir();
  SessionRecorderConfig cfg;
  cfg.output_path = (dir / "dur.mcap").string();
  cfg.rotate_duration_s = 1.0;
  auto rec = SessionRecorder::Create(cfg, {});
  ASSERT_TRUE(rec);
  auto t = (*rec)->AddTopic("hpt/teach/path_point", "hpt::msg::PathPoint", "reliable");
  const uint64_t t0 = 5'000'000'000;
  for (uint32_t k = 0; k < 40; ++k) ASSERT_TRUE((*rec)->Offer(*t, t0 + k * 100'000'000ull, 0, Payload(k)));  // 4 s
  ASSERT_TRUE((*rec)->WaitUntilDrained(kDrainTimeoutNs));
  (*rec)->Split();
  ASSERT_TRUE((*rec)->Offer(*t, t0 + 4'000'000'000ull, 0, Payload(99)));
  ASSERT_TRUE((*rec)->Stop());
  const auto files = (*rec)->files();
  ASSERT_EQ(files.size(), 5u) << "4 one-second files, then one after the split";
  EXPECT_EQ(ReadBack(files[0]).messages.size(), 10u);
  EXPECT_EQ(ReadBack(files[4]).messages.size(), 1u);
}

TEST(SessionRecorderTest, InvalidConfigNamesEveryBadField) {
  SessionRecorderConfig cfg;
  cfg.output_path = "";
  cfg.queue_capacity_bytes = 10;
  cfg.rotate_duration_s = -1;
  cfg.chunk_size_bytes = 1;
  const Status s = cfg.Validate();
  ASSERT_FALSE(s);
  for (const char* field : {"output_path", "queue_capacity_bytes", "rotate_duration_s", "writer.chunk_size_bytes"}) {
    EXPECT_NE(s.error().message.find(field), std::string::npos) << field << " in " << s.error().message;
  }
}

TEST(SessionRecorderTest, ConfigRoundTripsThroughYaml) {
  SessionRecorderConfig cfg;
  cfg.compression = Compression::kLz4;
  cfg.fsync = FsyncPolicy::kEveryChunk;
  cfg.rotate_bytes = 1u << 30;
  auto back = LoadConfigFromString<SessionRecorderConfig>(ConfigToString(cfg));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->compression, Compression::kLz4);
  EXPECT_EQ(back->fsync, FsyncPolicy::kEveryChunk);
  EXPECT_EQ(back->rotate_bytes, 1u << 30);
  EXPECT_FALSE(LoadConfigFromString<SessionRecorderConfig>("compression: brotli\n"));
}

}  // namespace
}  // namespace hpt::recorder
