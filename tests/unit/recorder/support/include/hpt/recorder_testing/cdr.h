#pragma once
/// @file
/// CDR bytes exactly as Fast DDS 2.9 puts them on the wire, for tests that need real payloads
/// before (or without) a DDS participant. Mirrors the generated `<Type>PubSubType::serialize()`:
/// a Fast CDR `Cdr` in DDS_CDR mode with the host's (little) endianness, the 4-byte encapsulation
/// header (0x00 0x01 0x00 0x00 for CDR_LE), then the type's own `serialize()`; the payload length is
/// `getSerializedDataLength()`, header included.

#include <cstdint>
#include <utility>
#include <vector>

#include "hpt/recorder/typed_reading.h"

namespace hpt::recorder_testing {

/// Serializes `sample` (a fastddsgen type of hpt::msgs) with its encapsulation header.
template <typename T>
std::vector<uint8_t> SerializeCdr(const T& sample) {
  return recorder::EncodeCdr(sample);
}

/// Deserializes bytes made by SerializeCdr (or by Fast DDS). Returns false on short input.
template <typename T>
bool DeserializeCdr(const std::vector<uint8_t>& bytes, T* sample) {
  auto decoded = recorder::DecodeCdr<T>(bytes, "sample");
  if (!decoded) return false;
  *sample = std::move(*decoded);
  return true;
}

}  // namespace hpt::recorder_testing
