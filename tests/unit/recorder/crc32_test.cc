#include "hpt/recorder/crc32.h"

#include <gtest/gtest.h>

#include <random>
#include <string_view>
#include <vector>

namespace hpt::recorder {
namespace {

std::span<const uint8_t> Bytes(std::string_view s) { return {reinterpret_cast<const uint8_t*>(s.data()), s.size()}; }

TEST(Crc32Test, CheckValueOfTheIeeeCrcMatchesTheStandard) {
  // The catalogued check value of CRC-32/ISO-HDLC (zlib, PNG, MCAP).
  constexpr uint32_t kCheck = 0xCBF43926u;
  EXPECT_EQ(ComputeCrc32(Bytes("123456789")), kCheck);
}

TEST(Crc32Test, KnownVectorsMatchZlib) {
  EXPECT_EQ(ComputeCrc32({}), 0u);
  EXPECT_EQ(ComputeCrc32(Bytes("a")), 0xE8B7BE43u);
  EXPECT_EQ(ComputeCrc32(Bytes("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
}

TEST(Crc32Test, IncrementalUpdatesEqualOneShotOverRandomSplits) {
  std::mt19937 rng(7);
  std::vector<uint8_t> data(10007);
  for (auto& b : data) b = static_cast<uint8_t>(rng());
  const uint32_t whole = ComputeCrc32(data);
  for (int trial = 0; trial < 50; ++trial) {
    Crc32 c;
    size_t pos = 0;
    while (pos < data.size()) {
      const size_t n = std::min<size_t>(data.size() - pos, rng() % 40);
      c.Update(std::span<const uint8_t>(data).subspan(pos, n));
      pos += n;
    }
    ASSERT_EQ(c.value(), whole) << "trial " << trial;
  }
}

}  // namespace
}  // namespace hpt::recorder
