// `hpt_mcap_tool info` compares every CRC the file holds, says so, and fails on a corrupted chunk
// naming the chunk's byte offset; `check` and `recover` catch the same chunk.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_writer.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt::recorder {
namespace {

namespace fs = std::filesystem;

testing::ProcessResult McapTool(const std::vector<std::string>& args) {
  std::vector<std::string> argv{testing::AppPath("mcap_tool")};
  argv.insert(argv.end(), args.begin(), args.end());
  return testing::RunProcess(argv, std::chrono::seconds(60));
}

// An uncompressed recording of 4 chunks (so that a byte of a payload sits in the file as it is),
// with one attachment.
void WriteRecording(const fs::path& file) {
  McapWriterOptions o;
  o.compression = Compression::kNone;
  o.chunk_size_bytes = 4096;
  auto w = McapWriter::Create(file.string(), o);
  ASSERT_TRUE(w) << w.error().message;
  auto schema = (*w)->AddSchema("hpt::msg::Blob", "omgidl", "struct Blob { sequence<octet> b; };");
  ASSERT_TRUE(schema);
  auto channel = (*w)->AddChannel("hpt/test/blob", "cdr", *schema, {});
  ASSERT_TRUE(channel);
  std::vector<uint8_t> payload(1000);
  for (uint64_t i = 0; i < 16; ++i) {
    for (size_t k = 0; k < payload.size(); ++k) payload[k] = static_cast<uint8_t>(k * 7 + i);
    ASSERT_TRUE((*w)->WriteMessage(*channel, 1'000'000 * (i + 1), 1'000'000 * (i + 1), payload));
  }
  Attachment a;
  a.name = "calibration.yaml";
  a.media_type = "application/yaml";
  a.data = {'a', ':', ' ', '1', '\n'};
  ASSERT_TRUE((*w)->AddAttachment(a));
  ASSERT_TRUE((*w)->Close());
}

TEST(McapToolInfoTest, InfoVerifiesEveryCrcAndFailsOnACorruptedChunkNamingItsOffset) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path good = dir / "good.mcap";
  WriteRecording(good);
  auto reader = McapReader::Open(good.string());
  ASSERT_TRUE(reader);
  auto summary = (*reader)->ReadSummary();
  ASSERT_TRUE(summary) << summary.error().message;
  ASSERT_GE(summary->chunk_indexes.size(), 3u);
  const ChunkIndex chunk = summary->chunk_indexes[1];

  auto r = McapTool({"info", good.string()});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("crc:         verified " + std::to_string(summary->chunk_indexes.size()) +
                          " chunk CRCs, 1 attachment CRCs, data section CRC compared: all match"),
            std::string::npos)
      << r.output;

  // One byte in the middle of the second chunk's records: the summary and its indexes still hold.
  const fs::path bad = dir / "bad.mcap";
  fs::copy_file(good, bad);
  {
    std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
    const auto at = static_cast<std::streamoff>(chunk.chunk_start_offset + chunk.chunk_length / 2);
    f.seekg(at);
    char c = 0;
    f.get(c);
    f.seekp(at);
    f.put(static_cast<char>(c ^ 0x5a));
  }
  r = McapTool({"info", bad.string()});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("messages:    16"), std::string::npos) << "the summary is still read: " << r.output;
  EXPECT_NE(r.output.find("do not match"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("problem: byte " + std::to_string(chunk.chunk_start_offset) + ": Chunk CRC"),
            std::string::npos)
      << "names the chunk's offset: " << r.output;

  r = McapTool({"info", "--no-verify", bad.string()});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("crc:         not verified"), std::string::npos) << r.output;

  r = McapTool({"check", bad.string()});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("byte " + std::to_string(chunk.chunk_start_offset) + ": Chunk CRC"), std::string::npos)
      << r.output;
  r = McapTool({"recover", bad.string(), (dir / "recovered.mcap").string()});
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = McapTool({"info", (dir / "recovered.mcap").string()});
  EXPECT_EQ(r.exit_code, 0) << "the recovered copy has no bad chunk: " << r.output;
  EXPECT_EQ(r.output.find("messages:    16"), std::string::npos) << "the bad chunk's messages are gone: " << r.output;
}

}  // namespace
}  // namespace hpt::recorder
