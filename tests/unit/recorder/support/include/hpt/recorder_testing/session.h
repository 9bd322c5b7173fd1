#pragma once
/// @file
/// A synthetic, seeded HumanPT session (images, blobs, TOB states, robot states, settings and a
/// recorder command, each a real CDR payload) for recorder tests, with the expected decoded values
/// of every message as JSON for the independent (JavaScript) reader.

#include <cstdint>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/recorder/mcap_format.h"
#include "hpt/recorder/mcap_writer.h"

namespace hpt::recorder_testing {

/// One message of the session as published.
struct SessionMessage {
  std::string topic;
  std::string type;            ///< DDS type name, e.g. "hpt::msg::TobState"
  uint64_t log_time = 0;       ///< ns
  uint64_t publish_time = 0;   ///< ns
  std::vector<uint8_t> cdr;    ///< payload with encapsulation header
  std::string json;            ///< the decoded fields, canonical JSON (see ExpectedJson)
};

/// A whole session: messages in log_time order, one attachment per calibration file, session metadata.
struct SyntheticSession {
  std::vector<SessionMessage> messages;
  std::vector<recorder::Attachment> attachments;
  recorder::Metadata metadata;
};

/// Builds a session of `cycles` 33 ms vision cycles (an image every 10th cycle) from `seed`.
SyntheticSession MakeSyntheticSession(uint32_t seed, int cycles);

/// Writes `session` to `path`: schemas from the embedded IDL, one channel per topic (its "qos"
/// metadata `qos`, its topic name followed by `topic_suffix`), every message.
Status WriteSession(const SyntheticSession& session, const std::string& path, const recorder::McapWriterOptions& options,
                    const std::string& qos = "reliability=best_effort;history=keep_last(1)",
                    const std::string& topic_suffix = "");

/// The expected values as JSON: {"messages":[{"topic","type","sequence","log_time","publish_time","value"}...],
/// "attachments":[{"name","media_type","size"}], "metadata":{...}}. Canonical form of a value:
/// int64/uint64 as decimal strings, other numbers as JSON numbers (doubles with 17 digits),
/// arrays and sequences of numbers as JSON arrays, except those longer than 64 elements, which
/// become {"length": n, "sum": s, "fnv1a32": h} (sum and 32-bit FNV-1a of the element bytes).
std::string ExpectedJson(const SyntheticSession& session);

}  // namespace hpt::recorder_testing
