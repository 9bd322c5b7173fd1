#pragma once
/// @file
/// CRC-32 as the MCAP specification uses it (mcap.dev/spec, "Chunk", "Data End", "Footer"): the
/// IEEE 802.3 / zlib CRC, reflected polynomial 0xEDB88320, initial value 0xFFFFFFFF, final XOR
/// 0xFFFFFFFF. Check value: Crc32 of the nine ASCII bytes "123456789" is 0xCBF43926.

#include <cstddef>
#include <cstdint>
#include <span>

namespace hpt::recorder {

/// An incremental CRC-32: `Crc32 c; c.Update(a); c.Update(b); c.value()` equals the CRC of a
/// followed by b. Slicing-by-8, so that checksumming keeps up with a disk (several GB/s).
class Crc32 {
 public:
  /// Feeds `bytes` into the running checksum.
  void Update(std::span<const uint8_t> bytes);
  /// The CRC of everything fed so far (0 for nothing fed).
  uint32_t value() const { return ~state_; }

 private:
  uint32_t state_ = 0xFFFFFFFFu;
};

/// The CRC-32 of one buffer.
uint32_t ComputeCrc32(std::span<const uint8_t> bytes);

}  // namespace hpt::recorder
