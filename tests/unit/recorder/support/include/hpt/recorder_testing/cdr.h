#pragma once
/// @file
/// CDR bytes exactly as Fast DDS 2.9 puts them on the wire, for tests that need real payloads
/// before (or without) a DDS participant. Mirrors the generated `<Type>PubSubType::serialize()`:
/// a Fast CDR `Cdr` in DDS_CDR mode with the host's (little) endianness, the 4-byte encapsulation
/// header (0x00 0x01 0x00 0x00 for CDR_LE), then the type's own `serialize()`; the payload length is
/// `getSerializedDataLength()`, header included.

#include <cstdint>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

namespace hpt::recorder_testing {

/// Serializes `sample` (a fastddsgen type of hpt::msgs) with its encapsulation header.
template <typename T>
std::vector<uint8_t> SerializeCdr(const T& sample) {
  std::vector<uint8_t> buf(T::getCdrSerializedSize(sample) + 4 + 8);
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(buf.data()), buf.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  sample.serialize(ser);
  buf.resize(ser.getSerializedDataLength());
  return buf;
}

/// Deserializes bytes made by SerializeCdr (or by Fast DDS). Returns false on short input.
template <typename T>
bool DeserializeCdr(const std::vector<uint8_t>& bytes, T* sample) {
  std::vector<uint8_t> copy = bytes;
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(copy.data()), copy.size());
  eprosima::fastcdr::Cdr de(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    de.read_encapsulation();
    sample->deserialize(de);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
  return true;
}

}  // namespace hpt::recorder_testing
