// Writes the synthetic session in every compression for the independent reader test:
//   hpt_recorder_write_session <out_dir>
// produces <out_dir>/session_{none,lz4,zstd}.mcap and <out_dir>/expected.json.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "hpt/recorder/mcap_writer.h"
#include "hpt/recorder_testing/session.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <out_dir>\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  constexpr uint32_t kSeed = 20251206;
  constexpr int kCycles = 40;
  const auto session = hpt::recorder_testing::MakeSyntheticSession(kSeed, kCycles);
  using hpt::recorder::Compression;
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    hpt::recorder::McapWriterOptions o;
    o.compression = c;
    o.chunk_size_bytes = 64 * 1024;  // several chunks, each image in its own
    const std::string name = c == Compression::kNone ? "none" : std::string(hpt::recorder::CompressionName(c));
    const auto path = dir / ("session_" + name + ".mcap");
    const hpt::Status s = hpt::recorder_testing::WriteSession(session, path.string(), o);
    if (!s) {
      std::fprintf(stderr, "writing %s: %s\n", path.c_str(), s.error().message.c_str());
      return 1;
    }
  }
  std::ofstream(dir / "expected.json") << hpt::recorder_testing::ExpectedJson(session);
  std::printf("wrote %zu messages x 3 compressions to %s\n", session.messages.size(), dir.c_str());
  return 0;
}
