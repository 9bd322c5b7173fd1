#pragma once
// Helpers shared by the recorder unit tests: a seeded random recording and its expected messages.

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_writer.h"

namespace hpt::recorder::test {

/// A message as written, for comparison with what a reader returns.
struct Written {
  std::string topic;
  uint32_t sequence = 0;
  uint64_t log_time = 0;
  uint64_t publish_time = 0;
  std::vector<uint8_t> data;
  bool operator==(const Written&) const = default;
};

inline Written FromView(const MessageView& m) {
  return {m.channel->topic, m.sequence, m.log_time, m.publish_time, {m.data.begin(), m.data.end()}};
}

inline const char* kTopics[] = {"hpt/vision/blobs", "hpt/vision/tob_state", "hpt/robot/state"};

/// Writes `n` messages over three channels from `seed`: sizes 0..3000 bytes, half of them
/// compressible; log times increase (or jitter backwards when `monotonic` is false).
inline std::vector<Written> WriteRandomFile(const std::string& path, const McapWriterOptions& options, uint32_t seed,
                                            int n, bool monotonic = true) {
  std::vector<Written> out;
  auto w = McapWriter::Create(path, options);
  EXPECT_TRUE(w) << w.error().message;
  if (!w) return out;
  auto schema = (*w)->AddSchema("test::Payload", "omgidl", "module test { struct Payload { sequence<octet> d; }; };");
  EXPECT_TRUE(schema);
  uint16_t ids[3];
  for (int i = 0; i < 3; ++i) {
    auto c = (*w)->AddChannel(kTopics[i], "cdr", *schema, {{"dds_type", "test::Payload"}, {"qos", "best_effort"}});
    EXPECT_TRUE(c);
    ids[i] = *c;
  }
  std::mt19937 rng(seed);
  uint32_t seq[3] = {0, 0, 0};
  uint64_t t = 1'000'000'000;
  for (int k = 0; k < n; ++k) {
    const int ch = static_cast<int>(rng() % 3);
    t += 1'000'000 + rng() % 1000;
    const uint64_t log_time = monotonic ? t : t - (rng() % 5) * 3'000'000;
    std::vector<uint8_t> data(rng() % 3000);
    const bool compressible = rng() % 2 == 0;
    for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(compressible ? (i / 16) : rng());
    Written m{kTopics[ch], seq[ch]++, log_time, log_time - 500, data};
    EXPECT_TRUE((*w)->WriteMessage(ids[ch], m.log_time, m.publish_time, m.data));
    out.push_back(std::move(m));
  }
  EXPECT_TRUE((*w)->Close());
  return out;
}

inline std::vector<uint8_t> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void WriteFileBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline uint64_t Le64At(const std::vector<uint8_t>& b, size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t{b[at + static_cast<size_t>(i)]} << (8 * i);
  return v;
}

inline uint32_t Le32At(const std::vector<uint8_t>& b, size_t at) {
  return static_cast<uint32_t>(Le64At(b, at) & 0xFFFFFFFFu);
}

}  // namespace hpt::recorder::test
