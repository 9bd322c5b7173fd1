#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "hpt/recorder/crc32.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_writer.h"
#include "hpt/testing/env.h"
#include "recorder_test_util.h"

namespace hpt::recorder {
namespace {

using test::FromView;
using test::Written;

constexpr int kMessages = 600;
constexpr uint64_t kSmallChunkBytes = 16 * 1024;

McapWriterOptions Options(Compression c) {
  McapWriterOptions o;
  o.compression = c;
  o.compression_level = c == Compression::kZstd ? 3 : 0;
  o.chunk_size_bytes = kSmallChunkBytes;
  return o;
}

std::vector<Written> ReadAllIndexed(McapReader& r, const ReadFilter& f = {}) {
  std::vector<Written> got;
  const Status s = r.ReadIndexed(f, [&](const MessageView& m) {
    got.push_back(FromView(m));
    return true;
  });
  EXPECT_TRUE(s) << s.error().message;
  return got;
}

std::vector<Written> ReadAllLinear(McapReader& r, LinearScan* scan_out = nullptr, const ReadFilter& f = {}) {
  std::vector<Written> got;
  auto scan = r.ReadLinear(f, [&](const MessageView& m) {
    got.push_back(FromView(m));
    return true;
  });
  EXPECT_TRUE(scan);
  if (scan && scan_out) *scan_out = *scan;
  return got;
}

class McapRoundTripTest : public ::testing::TestWithParam<Compression> {};

TEST_P(McapRoundTripTest, WriterThenReaderReturnsEveryMessageUnchanged) {
  const std::string path = (testing::MakeTempDir() / "rt.mcap").string();
  const auto written = test::WriteRandomFile(path, Options(GetParam()), 11, kMessages);
  auto r = McapReader::Open(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(ReadAllIndexed(**r), written);
  LinearScan scan;
  EXPECT_EQ(ReadAllLinear(**r, &scan), written);
  EXPECT_EQ(scan.problem_count, 0u) << scan.problems.front().ToString();
  EXPECT_TRUE(scan.footer_seen);
  EXPECT_TRUE(scan.data_end_seen);
  EXPECT_TRUE(scan.data_crc_ok);
  EXPECT_GT(scan.chunks_ok, 10u) << "the test needs many chunks";
}

TEST_P(McapRoundTripTest, SummaryCountsAndIndexesDescribeTheFile) {
  const std::string path = (testing::MakeTempDir() / "sum.mcap").string();
  const auto written = test::WriteRandomFile(path, Options(GetParam()), 12, kMessages);
  auto r = McapReader::Open(path);
  ASSERT_TRUE(r);
  auto s = (*r)->ReadSummary();
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_TRUE(s->statistics);
  EXPECT_EQ(s->statistics->message_count, written.size());
  EXPECT_EQ(s->statistics->schema_count, 1u);
  EXPECT_EQ(s->statistics->channel_count, 3u);
  EXPECT_EQ(s->statistics->chunk_count, s->chunk_indexes.size());
  EXPECT_EQ(s->statistics->message_start_time, written.front().log_time);
  EXPECT_EQ(s->statistics->message_end_time, written.back().log_time);
  uint64_t per_channel_total = 0;
  for (const auto& [id, n] : s->statistics->channel_message_counts) per_channel_total += n;
  EXPECT_EQ(per_channel_total, written.size());
  EXPECT_EQ(s->channels.size(), 3u);
  EXPECT_EQ(s->channels.at(1).metadata.at("dds_type"), "test::Payload");
  EXPECT_EQ(s->schemas.at(1).encoding, "omgidl");
  // Chunk indexes tile the data section in order and agree with their chunks.
  const auto bytes = test::ReadFileBytes(path);
  uint64_t prev_end = 0;
  for (const ChunkIndex& ci : s->chunk_indexes) {
    EXPECT_GE(ci.chunk_start_offset, prev_end);
    ASSERT_LT(ci.chunk_start_offset + ci.chunk_length, bytes.size());
    EXPECT_EQ(bytes[ci.chunk_start_offset], static_cast<uint8_t>(Opcode::kChunk));
    EXPECT_EQ(test::Le64At(bytes, ci.chunk_start_offset + 1) + kRecordPrefixBytes, ci.chunk_length);
    EXPECT_EQ(ci.compression, std::string(CompressionName(GetParam())));
    EXPECT_LE(ci.message_start_time, ci.message_end_time);
    for (const auto& [ch, off] : ci.message_index_offsets) {
      EXPECT_EQ(bytes[off], static_cast<uint8_t>(Opcode::kMessageIndex));
      EXPECT_GE(off, ci.chunk_start_offset + ci.chunk_length);
      EXPECT_LT(off, ci.chunk_start_offset + ci.chunk_length + ci.message_index_length);
    }
    prev_end = ci.chunk_start_offset + ci.chunk_length + ci.message_index_length;
  }
  // Summary Offsets point at groups of their opcode.
  EXPECT_GE(s->summary_offsets.size(), 4u);
  for (const SummaryOffset& so : s->summary_offsets) EXPECT_EQ(bytes[so.group_start], so.group_opcode);
}

INSTANTIATE_TEST_SUITE_P(AllCompressions, McapRoundTripTest,
                         ::testing::Values(Compression::kNone, Compression::kLz4, Compression::kZstd),
                         [](const auto& param_info) {
                           return std::string(param_info.param == Compression::kNone ? "none" : CompressionName(param_info.param));
                         });

TEST(McapLayoutTest, FileFollowsTheSpecByteLayout) {
  const std::string path = (testing::MakeTempDir() / "layout.mcap").string();
  test::WriteRandomFile(path, Options(Compression::kNone), 13, 50);
  const auto b = test::ReadFileBytes(path);
  ASSERT_GT(b.size(), 100u);
  const uint8_t magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  EXPECT_TRUE(std::equal(magic, magic + 8, b.begin()));
  EXPECT_TRUE(std::equal(magic, magic + 8, b.end() - 8));
  EXPECT_EQ(b[8], 0x01) << "Header first";
  const size_t footer = b.size() - 8 - 9 - 20;
  EXPECT_EQ(b[footer], 0x02);
  EXPECT_EQ(test::Le64At(b, footer + 1), 20u);
  const uint64_t summary_start = test::Le64At(b, footer + 9);
  const uint64_t summary_offset_start = test::Le64At(b, footer + 17);
  const uint32_t summary_crc = test::Le32At(b, footer + 25);
  // DataEnd sits just before the summary; its CRC covers every byte before it.
  const size_t data_end = summary_start - 9 - 4;
  ASSERT_EQ(b[data_end], 0x0F);
  EXPECT_EQ(test::Le32At(b, data_end + 9), ComputeCrc32(std::span<const uint8_t>(b).first(data_end)));
  // The summary CRC covers summary_start .. the Footer's summary_offset_start field.
  EXPECT_EQ(summary_crc,
            ComputeCrc32(std::span<const uint8_t>(b).subspan(summary_start, footer + 9 + 16 - summary_start)));
  EXPECT_EQ(b[summary_offset_start], 0x0E);
  // Records in the summary are grouped by opcode.
  std::vector<uint8_t> ops;
  for (size_t p = summary_start; p < summary_offset_start; p += 9 + test::Le64At(b, p + 1)) ops.push_back(b[p]);
  std::set<uint8_t> finished;
  for (size_t i = 0; i < ops.size(); ++i) {
    EXPECT_EQ(finished.count(ops[i]), 0u) << "opcode " << int{ops[i]} << " appears in two groups";
    if (i + 1 == ops.size() || ops[i + 1] != ops[i]) finished.insert(ops[i]);
  }
  EXPECT_EQ(finished.count(static_cast<uint8_t>(Opcode::kChunkIndex)), 1u);
}

TEST(McapReadTest, IndexedAndLinearReadingAgreeOnEveryFilter) {
  const std::string path = (testing::MakeTempDir() / "agree.mcap").string();
  const auto written = test::WriteRandomFile(path, Options(Compression::kZstd), 14, kMessages);
  auto r = McapReader::Open(path);
  ASSERT_TRUE(r);
  const uint64_t mid = written[kMessages / 3].log_time;
  const uint64_t late = written[2 * kMessages / 3].log_time;
  for (const ReadFilter& f : {ReadFilter{}, ReadFilter{{"hpt/robot/state"}, 0, UINT64_MAX},
                              ReadFilter{{}, mid, late}, ReadFilter{{"hpt/vision/blobs", "hpt/robot/state"}, mid, late}}) {
    std::vector<Written> expected;
    for (const auto& w : written) {
      const bool topic_ok = f.topics.empty() || std::find(f.topics.begin(), f.topics.end(), w.topic) != f.topics.end();
      if (topic_ok && w.log_time >= f.start_ns && w.log_time < f.end_ns) expected.push_back(w);
    }
    ASSERT_FALSE(expected.empty());
    EXPECT_EQ(ReadAllIndexed(**r, f), expected);
    EXPECT_EQ(ReadAllLinear(**r, nullptr, f), expected);
  }
}

TEST(McapReadTest, IndexedReadingOrdersMessagesByLogTimeWhenTheyArrivedOutOfOrder) {
  const std::string path = (testing::MakeTempDir() / "ooo.mcap").string();
  auto written = test::WriteRandomFile(path, Options(Compression::kLz4), 15, kMessages, /*monotonic=*/false);
  auto r = McapReader::Open(path);
  ASSERT_TRUE(r);
  const auto got = ReadAllIndexed(**r);
  ASSERT_EQ(got.size(), written.size());
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end(), [](const Written& a, const Written& b) {
    return a.log_time < b.log_time;
  }));
  std::stable_sort(written.begin(), written.end(), [](const Written& a, const Written& b) {
    return a.log_time < b.log_time;
  });
  // Same multiset: compare after sorting both by (time, topic, sequence).
  auto key = [](const Written& a, const Written& b) {
    return std::tie(a.log_time, a.topic, a.sequence) < std::tie(b.log_time, b.topic, b.sequence);
  };
  auto g = got;
  std::sort(g.begin(), g.end(), key);
  std::sort(written.begin(), written.end(), key);
  EXPECT_EQ(g, written);
}

TEST(McapReadTest, MetadataAndAttachmentsRoundTripThroughTheirIndexes) {
  const std::string path = (testing::MakeTempDir() / "att.mcap").string();
  {
    auto w = McapWriter::Create(path, Options(Compression::kZstd));
    ASSERT_TRUE(w);
    ASSERT_TRUE((*w)->AddMetadata({"hpt.session", {{"host", "bench-1"}, {"calibration_files", "psvs.yaml"}}}));
    ASSERT_TRUE((*w)->AddAttachment({5, 4, "calibration/psvs.yaml", "application/yaml", {'a', 'b', 'c'}}));
    ASSERT_TRUE((*w)->Close());
  }
  auto r = McapReader::Open(path);
  ASSERT_TRUE(r);
  auto s = (*r)->ReadSummary();
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->metadata_indexes.size(), 1u);
  ASSERT_EQ(s->attachment_indexes.size(), 1u);
  EXPECT_EQ(s->statistics->message_count, 0u);
  auto m = (*r)->ReadMetadata(s->metadata_indexes[0]);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->metadata.at("host"), "bench-1");
  auto a = (*r)->ReadAttachment(s->attachment_indexes[0]);
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->name, "calibration/psvs.yaml");
  EXPECT_EQ(a->data, (std::vector<uint8_t>{'a', 'b', 'c'}));
  EXPECT_EQ(s->attachment_indexes[0].data_size, 3u);
  EXPECT_TRUE((*r)->ReadIndexed({}, [](const MessageView&) { return true; })) << "an empty file reads fine";
}

TEST(McapWriterTest, InvalidOptionsNameTheirField) {
  McapWriterOptions o;
  o.chunk_size_bytes = 10;
  o.compression = Compression::kLz4;
  o.compression_level = 40;
  const Status s = o.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("chunk_size_bytes"), std::string::npos);
  EXPECT_NE(s.error().message.find("compression_level"), std::string::npos);
  EXPECT_FALSE(McapWriter::Create((testing::MakeTempDir() / "x.mcap").string(), o));
}

TEST(McapWriterTest, MessageOnAnUnknownChannelIsRejected) {
  auto w = McapWriter::Create((testing::MakeTempDir() / "u.mcap").string(), McapWriterOptions{});
  ASSERT_TRUE(w);
  const std::vector<uint8_t> d = {1, 2, 3};
  const Status s = (*w)->WriteMessage(7, 1, 1, d);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_FALSE((*w)->AddChannel("t", "cdr", 3, {})) << "schema 3 was never added";
}

TEST(McapWriterTest, SequenceNumbersCountPerChannelFromZero) {
  const std::string path = (testing::MakeTempDir() / "seq.mcap").string();
  const auto written = test::WriteRandomFile(path, Options(Compression::kNone), 16, 90);
  std::map<std::string, uint32_t> next;
  for (const auto& w : written) EXPECT_EQ(w.sequence, next[w.topic]++);
  auto r = McapReader::Open(path);
  ASSERT_TRUE(r);
  std::map<std::string, uint32_t> seen;
  ASSERT_TRUE((*r)->ReadIndexed({}, [&](const MessageView& m) {
    EXPECT_EQ(m.sequence, seen[m.channel->topic]++);
    return true;
  }));
}

}  // namespace
}  // namespace hpt::recorder
