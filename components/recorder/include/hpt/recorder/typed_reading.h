#pragma once
/// @file
/// Typed access to recordings for offline tools (calibration, the lockstep harness): decode the
/// recorded CDR payloads back into the fastddsgen types of hpt::msgs, and encode them.
///
/// Header-only, so that hpt::recorder itself stays free of the wire types; include it from code
/// that links hpt::msgs.
///
///   auto reader = McapReader::Open("teach.mcap");
///   Status s = ForEachSample<msg::ComplexImageVga>(**reader, "hpt::msg::ComplexImageVga", {},
///       [&](const msg::ComplexImageVga& img, const MessageView& m) { ...; return true; });

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/recorder/mcap_reader.h"

namespace hpt::recorder {

/// Decodes one CDR payload (encapsulation header first) into a T. Errors: kProtocolError naming
/// `type_name` and the payload size when the bytes are too short or malformed.
template <typename T>
Expected<T> DecodeCdr(std::span<const uint8_t> cdr, const std::string& type_name) {
  // Fast CDR reads from a mutable buffer; copy so that the caller's bytes stay untouched.
  std::vector<char> copy(cdr.begin(), cdr.end());
  eprosima::fastcdr::FastBuffer fb(copy.data(), copy.size());
  eprosima::fastcdr::Cdr de(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  T sample;
  try {
    de.read_encapsulation();
    sample.deserialize(de);
  } catch (const eprosima::fastcdr::exception::Exception& e) {
    return MakeError(ErrorCode::kProtocolError, "a " + std::to_string(cdr.size()) + "-byte payload is not a valid " +
                                                    type_name + ": " + e.what());
  }
  return sample;
}

/// Encodes a T as Fast DDS puts it on the wire and a recording holds it: the 4-byte
/// encapsulation header, then the CDR body (the inverse of DecodeCdr; for writing recordings in
/// tools and tests).
template <typename T>
std::vector<uint8_t> EncodeCdr(const T& sample) {
  std::vector<uint8_t> buf(T::getCdrSerializedSize(sample) + 4 + 8);
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(buf.data()), buf.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  sample.serialize(ser);
  buf.resize(ser.getSerializedDataLength());
  return buf;
}

/// Calls `callback` with every message whose channel carries `type_name` (metadata "dds_type",
/// or the schema name) and passes `filter`, decoded; stop by returning false. Errors: the
/// reader's (indexed when possible, else linear), or the first payload that does not decode.
template <typename T>
Status ForEachSample(McapReader& reader, const std::string& type_name, const ReadFilter& filter,
                     const std::function<bool(const T&, const MessageView&)>& callback) {
  Status decode = Ok();
  const Status read = reader.ReadMessages(filter, [&](const MessageView& m) {
    const auto t = m.channel->metadata.find("dds_type");
    const std::string& channel_type =
        t != m.channel->metadata.end() ? t->second : (m.schema ? m.schema->name : std::string());
    if (channel_type != type_name) return true;
    auto sample = DecodeCdr<T>(m.data, type_name);
    if (!sample) {
      decode = MakeError(sample.error().code, "topic '" + m.channel->topic + "' at log time " +
                                                  std::to_string(m.log_time) + ": " + sample.error().message);
      return false;
    }
    return callback(*sample, m);
  });
  HPT_TRY(read);
  return decode;
}

}  // namespace hpt::recorder
