#include <gtest/gtest.h>

#include <filesystem>

#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_recovery.h"
#include "hpt/recorder/mcap_writer.h"
#include "hpt/testing/env.h"
#include "recorder_test_util.h"

namespace hpt::recorder {
namespace {

constexpr int kCorruptionMessages = 300;

McapWriterOptions SmallChunks(Compression c) {
  McapWriterOptions o;
  o.compression = c;
  o.chunk_size_bytes = 8 * 1024;
  return o;
}

struct Fixture {
  std::filesystem::path dir;
  std::string path;
  std::vector<test::Written> written;
  std::vector<uint8_t> bytes;
  Summary summary;
};

Fixture Make(Compression c, uint32_t seed) {
  Fixture f;
  f.dir = testing::MakeTempDir();
  f.path = (f.dir / "in.mcap").string();
  f.written = test::WriteRandomFile(f.path, SmallChunks(c), seed, kCorruptionMessages);
  f.bytes = test::ReadFileBytes(f.path);
  auto r = McapReader::Open(f.path);
  EXPECT_TRUE(r);
  auto s = (*r)->ReadSummary();
  EXPECT_TRUE(s);
  f.summary = *s;
  return f;
}

// Messages of the chunks whose Chunk record lies wholly before `cut`: what recovery must keep.
uint64_t MessagesInCompleteChunks(const Fixture& f, uint64_t cut) {
  uint64_t n = 0;
  // Chunks hold consecutive messages and log times increase, so each message falls in the time
  // range of exactly one chunk; it survives when that chunk ends before the cut.
  for (const test::Written& w : f.written) {
    for (const ChunkIndex& ci : f.summary.chunk_indexes) {
      if (w.log_time >= ci.message_start_time && w.log_time <= ci.message_end_time) {
        if (ci.chunk_start_offset + ci.chunk_length <= cut) ++n;
        break;
      }
    }
  }
  return n;
}

TEST(McapTruncationTest, CutAtManyOffsetsKeepsEveryCompleteChunkAfterRecovery) {
  for (Compression c : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    const Fixture f = Make(c, 21);
    ASSERT_GT(f.summary.chunk_indexes.size(), 8u);
    // 40 evenly spaced cuts, and cuts around the end of every third chunk (one byte short of it,
    // exactly at it, inside its first Message Index).
    std::vector<uint64_t> cuts;
    for (uint64_t k = 0; k < 40; ++k) cuts.push_back(k * f.bytes.size() / 40);
    for (size_t i = 0; i < f.summary.chunk_indexes.size(); i += 3) {
      const ChunkIndex& ci = f.summary.chunk_indexes[i];
      for (uint64_t d : {0, 1, 10}) cuts.push_back(ci.chunk_start_offset + ci.chunk_length + d - 1);
    }
    for (uint64_t cut : cuts) {
      if (cut >= f.bytes.size()) continue;
      const std::vector<uint8_t> part(f.bytes.begin(), f.bytes.begin() + static_cast<std::ptrdiff_t>(cut));
      // The linear reader never fails on a cut file and says where it stopped.
      auto reader = McapReader::FromBytes(part);
      uint64_t delivered = 0;
      auto scan = reader->ReadLinear({}, [&](const MessageView&) { return ++delivered, true; });
      ASSERT_TRUE(scan);
      EXPECT_FALSE(scan->footer_seen);
      if (cut > 8) {
        EXPECT_GE(scan->problem_count, 1u) << "cut at " << cut;
      }
      EXPECT_FALSE(reader->ReadSummary()) << "cut at " << cut;
      const uint64_t expected = MessagesInCompleteChunks(f, cut);
      EXPECT_EQ(delivered, expected) << "cut at " << cut << ", compression " << CompressionName(c);
      if (cut < 8 + 9) continue;  // nothing to recover before the Header ends
      const std::string cut_path = (f.dir / "cut.mcap").string();
      const std::string out_path = (f.dir / "recovered.mcap").string();
      test::WriteFileBytes(cut_path, part);
      auto rep = RecoverMcap(cut_path, out_path);
      ASSERT_TRUE(rep) << "cut at " << cut << ": " << rep.error().message;
      EXPECT_EQ(rep->messages_kept, expected) << "cut at " << cut;
      auto rec = McapReader::Open(out_path);
      ASSERT_TRUE(rec);
      std::vector<test::Written> got;
      ASSERT_TRUE((*rec)->ReadIndexed({}, [&](const MessageView& m) { return got.push_back(test::FromView(m)), true; }));
      ASSERT_EQ(got.size(), expected);
      EXPECT_TRUE(std::equal(got.begin(), got.end(), f.written.begin())) << "cut at " << cut;
    }
  }
}

TEST(McapCorruptionTest, BadChunkCrcIsReportedAtTheChunkOffsetAndOtherChunksSurvive) {
  Fixture f = Make(Compression::kNone, 22);
  const ChunkIndex bad = f.summary.chunk_indexes[2];
  // Flip a byte inside the chunk's records (past its fixed fields and compression string).
  f.bytes[bad.chunk_start_offset + bad.chunk_length - 5] ^= 0x5A;
  auto r = McapReader::FromBytes(f.bytes);
  uint64_t delivered = 0;
  auto scan = r->ReadLinear({}, [&](const MessageView&) { return ++delivered, true; });
  ASSERT_TRUE(scan);
  ASSERT_GE(scan->problems.size(), 1u);
  bool found = false;
  for (const Problem& p : scan->problems) {
    if (p.offset == bad.chunk_start_offset && p.message.find("CRC") != std::string::npos) found = true;
  }
  EXPECT_TRUE(found) << scan->problems.front().ToString();
  EXPECT_EQ(scan->chunks_bad, 1u);
  EXPECT_EQ(scan->chunks_ok, f.summary.chunk_indexes.size() - 1);
  EXPECT_LT(delivered, f.written.size());
  // The indexed reader refuses the chunk, naming its offset.
  const Status s = r->ReadIndexed({}, [](const MessageView&) { return true; });
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kProtocolError);
  EXPECT_NE(s.error().message.find("byte " + std::to_string(bad.chunk_start_offset)), std::string::npos)
      << s.error().message;
}

TEST(McapCorruptionTest, CorruptZstdChunkIsReportedAtItsOffset) {
  Fixture f = Make(Compression::kZstd, 23);
  const ChunkIndex bad = f.summary.chunk_indexes[1];
  for (uint64_t i = 60; i < 80; ++i) f.bytes[bad.chunk_start_offset + i] ^= 0xFF;
  auto scan = McapReader::FromBytes(f.bytes)->ReadLinear({}, [](const MessageView&) { return true; });
  ASSERT_TRUE(scan);
  ASSERT_FALSE(scan->problems.empty());
  EXPECT_EQ(scan->problems.front().offset, bad.chunk_start_offset) << scan->problems.front().ToString();
  EXPECT_EQ(scan->chunks_bad, 1u);
}

TEST(McapCorruptionTest, RecordLengthPastTheEndIsReportedWithItsOffset) {
  Fixture f = Make(Compression::kLz4, 24);
  const ChunkIndex bad = f.summary.chunk_indexes[3];
  const uint64_t huge = uint64_t{1} << 40;
  for (int i = 0; i < 8; ++i) f.bytes[bad.chunk_start_offset + 1 + static_cast<uint64_t>(i)] = static_cast<uint8_t>(huge >> (8 * i));
  auto scan = McapReader::FromBytes(f.bytes)->ReadLinear({}, [](const MessageView&) { return true; });
  ASSERT_TRUE(scan);
  ASSERT_FALSE(scan->problems.empty());
  const Problem& p = scan->problems.front();
  EXPECT_EQ(p.offset, bad.chunk_start_offset);
  EXPECT_NE(p.message.find("content length"), std::string::npos) << p.ToString();
  EXPECT_EQ(scan->chunks_ok, 3u) << "the chunks before the bad length are read";
  EXPECT_EQ(scan->valid_end, bad.chunk_start_offset);
}

TEST(McapCorruptionTest, MessageLengthPastItsChunkIsReported) {
  Fixture f = Make(Compression::kNone, 25);
  const ChunkIndex ci = f.summary.chunk_indexes[0];
  // The first record of an uncompressed chunk's records: at chunk start + 9 + 8+8+8+4 + 4 + 8.
  const uint64_t first = ci.chunk_start_offset + 9 + 28 + 4 + 8;
  ASSERT_EQ(f.bytes[first], static_cast<uint8_t>(Opcode::kMessage));
  f.bytes[first + 1 + 5] = 0x7F;  // length now ~2^47: past the chunk
  auto scan = McapReader::FromBytes(f.bytes)->ReadLinear({}, [](const MessageView&) { return true; });
  ASSERT_TRUE(scan);
  bool found = false;
  for (const Problem& p : scan->problems) {
    // The CRC catches it first; with the CRC zeroed the length check must too (below).
    if (p.offset == ci.chunk_start_offset) found = true;
  }
  EXPECT_TRUE(found);
  // Zero the stored CRC (0 = not checked) so that the record walk itself meets the bad length.
  for (int i = 0; i < 4; ++i) f.bytes[ci.chunk_start_offset + 9 + 24 + static_cast<uint64_t>(i)] = 0;
  scan = McapReader::FromBytes(f.bytes)->ReadLinear({}, [](const MessageView&) { return true; });
  ASSERT_TRUE(scan);
  ASSERT_FALSE(scan->problems.empty());
  EXPECT_EQ(scan->problems.front().offset, ci.chunk_start_offset);
  EXPECT_NE(scan->problems.front().message.find("records offset 0"), std::string::npos) << scan->problems.front().ToString();
  EXPECT_NE(scan->problems.front().message.find("bad record length"), std::string::npos);
}

TEST(McapCorruptionTest, UnknownOpcodeIsSkippedAndReportedWithItsOffset) {
  Fixture f = Make(Compression::kZstd, 26);
  // Insert an application record (opcode 0x80, 5 content bytes) just before the first chunk.
  const uint64_t at = f.summary.chunk_indexes[0].chunk_start_offset;
  const std::vector<uint8_t> rec = {0x80, 5, 0, 0, 0, 0, 0, 0, 0, 'h', 'e', 'l', 'l', 'o'};
  f.bytes.insert(f.bytes.begin() + static_cast<std::ptrdiff_t>(at), rec.begin(), rec.end());
  uint64_t delivered = 0;
  auto scan = McapReader::FromBytes(f.bytes)->ReadLinear({}, [&](const MessageView&) { return ++delivered, true; });
  ASSERT_TRUE(scan);
  EXPECT_EQ(delivered, f.written.size()) << "every message is still read";
  EXPECT_EQ(scan->unknown_records, 1u);
  ASSERT_FALSE(scan->problems.empty());
  EXPECT_EQ(scan->problems.front().offset, at);
  EXPECT_NE(scan->problems.front().message.find("unknown opcode"), std::string::npos);
  EXPECT_NE(scan->problems.front().message.find("0x80"), std::string::npos);
}

TEST(McapCorruptionTest, SummaryCrcMismatchIsReportedAndLinearReadingStillWorks) {
  Fixture f = Make(Compression::kNone, 27);
  f.bytes[f.summary.footer.summary_start + 12] ^= 0x01;
  auto r = McapReader::FromBytes(f.bytes);
  auto s = r->ReadSummary();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("summary CRC"), std::string::npos);
  EXPECT_NE(s.error().message.find("byte " + std::to_string(f.summary.footer.summary_start)), std::string::npos);
  bool used_index = true;
  std::vector<Problem> problems;
  uint64_t n = 0;
  ASSERT_TRUE(r->ReadMessages({}, [&](const MessageView&) { return ++n, true; }, &used_index, &problems));
  EXPECT_FALSE(used_index);
  EXPECT_EQ(n, f.written.size());
  EXPECT_FALSE(problems.empty());
}

TEST(McapCorruptionTest, DataSectionCrcMismatchIsReported) {
  Fixture f = Make(Compression::kNone, 28);
  // A byte of the Header's library string: no record structure changes, only the data CRC.
  f.bytes[8 + 9 + 4 + 4 + 1] ^= 0x20;
  auto scan = McapReader::FromBytes(f.bytes)->ReadLinear({}, [](const MessageView&) { return true; });
  ASSERT_TRUE(scan);
  EXPECT_TRUE(scan->data_end_seen);
  EXPECT_FALSE(scan->data_crc_ok);
  ASSERT_EQ(scan->problems.size(), 1u);
  EXPECT_NE(scan->problems[0].message.find("data section CRC"), std::string::npos);
}

TEST(McapCorruptionTest, NonMcapInputIsReportedNotRead) {
  const std::vector<uint8_t> junk = {'P', 'K', 3, 4, 0, 0, 0, 0, 0, 0, 0, 0};
  auto r = McapReader::FromBytes(junk);
  auto scan = r->ReadLinear({}, [](const MessageView&) { return true; });
  ASSERT_TRUE(scan);
  ASSERT_FALSE(scan->problems.empty());
  EXPECT_EQ(scan->problems[0].offset, 0u);
  EXPECT_NE(scan->problems[0].message.find("magic"), std::string::npos);
  EXPECT_FALSE(r->ReadSummary());
  const auto dir = testing::MakeTempDir();
  test::WriteFileBytes((dir / "junk.bin").string(), junk);
  auto rep = RecoverMcap((dir / "junk.bin").string(), (dir / "out.mcap").string());
  ASSERT_FALSE(rep);
  EXPECT_EQ(rep.error().code, ErrorCode::kProtocolError);
}

TEST(McapRecoveryTest, CompleteFileIsCopiedWhole) {
  const Fixture f = Make(Compression::kZstd, 29);
  const std::string out = (f.dir / "copy.mcap").string();
  auto rep = RecoverMcap(f.path, out);
  ASSERT_TRUE(rep) << rep.error().message;
  EXPECT_TRUE(rep->input_complete);
  EXPECT_EQ(rep->messages_kept, f.written.size());
  EXPECT_EQ(rep->chunks_dropped, 0u);
  EXPECT_TRUE(rep->problems.empty());
  EXPECT_FALSE(RecoverMcap(f.path, f.path)) << "recovering a file onto itself is refused";
}

}  // namespace
}  // namespace hpt::recorder
