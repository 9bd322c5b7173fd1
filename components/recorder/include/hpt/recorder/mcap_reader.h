#pragma once
/// @file
/// An MCAP reader (mcap.dev/spec) for files this project writes and for any conforming file.
///
/// Two ways in:
///  - indexed: through the Footer and the summary section (Schemas, Channels, Statistics, Chunk
///    Indexes, Message Indexes after each chunk), by topic and time range, messages in log_time
///    order. Needs a complete file; every structural problem is an error naming its byte offset.
///  - linear: record by record from the start, for files without a summary or cut short. It never
///    fails on bad content: each problem (bad CRC, a record length running past the end of the file
///    or its chunk, an unknown opcode, which is skipped as the spec requires, a malformed field) is
///    collected as a Problem with its byte offset, and reading goes on where it safely can.
/// No input can make the reader read out of bounds, allocate more than `max_record_bytes` for one
/// record or chunk, or crash (a libFuzzer target, fuzz_mcap_reader, holds it to that).

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/recorder/mcap_format.h"

namespace hpt::recorder {

/// Limits of McapReader.
struct McapReaderOptions {
  /// Largest record, and largest decompressed chunk, the reader accepts (bytes). Larger ones are
  /// reported as problems, never allocated.
  uint64_t max_record_bytes = uint64_t{1} << 30;
  /// At most this many problems are kept in a LinearScan (all are counted).
  size_t max_problems_kept = 1000;
};

/// One problem found in a file. `offset` is the file offset of the record concerned (for records
/// inside a chunk: of the Chunk record; the message then gives the offset inside the decompressed
/// records).
struct Problem {
  uint64_t offset = 0;
  std::string message;
  /// "byte 1234: <message>".
  std::string ToString() const;
};

/// The summary section and footer of a complete, indexed file.
struct Summary {
  Header header;
  Footer footer;
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<SummaryOffset> summary_offsets;
};

/// A message handed to a callback. `data` is valid only during the call.
struct MessageView {
  const Channel* channel = nullptr;  ///< never null
  const Schema* schema = nullptr;    ///< null when the channel has no (known) schema
  uint32_t sequence = 0;
  uint64_t log_time = 0;      ///< ns
  uint64_t publish_time = 0;  ///< ns
  std::span<const uint8_t> data;
  uint64_t record_offset = 0;  ///< file offset of the Message record, or of its Chunk record
};

/// Which messages to read: topics (empty = all), and log_time in [start_ns, end_ns).
struct ReadFilter {
  std::vector<std::string> topics;
  uint64_t start_ns = 0;
  uint64_t end_ns = UINT64_MAX;
  /// True when `channel` and `log_time` pass.
  bool Accepts(const Channel& channel, uint64_t log_time) const;
};

/// Called once per message; return false to stop reading.
using MessageCallback = std::function<bool(const MessageView&)>;

/// What a linear pass found.
struct LinearScan {
  std::optional<Header> header;
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<Metadata> metadata;
  std::vector<Attachment> attachments;
  uint64_t messages = 0;        ///< messages delivered to the callback or counted
  uint64_t chunks_ok = 0;       ///< chunks whose records were all read
  uint64_t chunks_bad = 0;      ///< chunks skipped (bad CRC, codec error, malformed)
  uint64_t unknown_records = 0; ///< records with an opcode unknown to this reader, skipped
  bool data_end_seen = false;   ///< the DataEnd record was reached
  bool data_crc_ok = false;     ///< DataEnd held a CRC and it matched (false when 0 / absent)
  bool data_crc_checked = false;  ///< DataEnd held a CRC (not 0), compared with the data section's
  uint64_t chunk_crcs_checked = 0;       ///< chunks whose stored CRC (not 0) was compared, matching or not
  uint64_t attachment_crcs_checked = 0;  ///< attachments whose stored CRC (not 0) was compared
  uint64_t crc_mismatches = 0;  ///< CRCs compared that did not match (each also a Problem)
  bool footer_seen = false;     ///< the Footer and trailing magic were found where they belong
  uint64_t valid_end = 0;       ///< file offset just after the last complete, well-formed record
  uint64_t problem_count = 0;   ///< all problems, including those not kept
  std::vector<Problem> problems;
};

/// Reads one MCAP file (or a byte buffer). Not thread-safe.
class McapReader {
 public:
  /// Opens `path`. Errors: kNotFound / kPermissionDenied / kIoError naming the path.
  static Expected<std::unique_ptr<McapReader>> Open(const std::string& path, const McapReaderOptions& options = {});
  /// Reads from a copy of `bytes` (tests, fuzzing).
  static std::unique_ptr<McapReader> FromBytes(std::span<const uint8_t> bytes, const McapReaderOptions& options = {});
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  /// File size in bytes.
  uint64_t size() const { return size_; }

  /// Reads the Footer and the summary section, checking magic at both ends and the summary CRC.
  /// Errors: kProtocolError naming the offset (no trailing magic, bad Footer, bad CRC, malformed
  /// record), kNotFound when the file has no summary section.
  Expected<Summary> ReadSummary();

  /// Reads messages through the summary's indexes, ordered by log_time (ties in file order).
  /// Errors: those of ReadSummary, kProtocolError with the offset of a bad chunk or index.
  Status ReadIndexed(const ReadFilter& filter, const MessageCallback& callback);

  /// Reads every record from the start, delivering messages that pass `filter` in file order.
  /// Problems are collected, never returned as errors; only an I/O failure is an error.
  Expected<LinearScan> ReadLinear(const ReadFilter& filter, const MessageCallback& callback);

  /// Indexed when the file has a valid summary with chunk indexes, else linear. `used_index`
  /// (optional) tells which; `problems` (optional) receives the linear pass's problems or the
  /// reason the summary could not be used.
  Status ReadMessages(const ReadFilter& filter, const MessageCallback& callback, bool* used_index = nullptr,
                      std::vector<Problem>* problems = nullptr);

  /// Reads the attachment an index points to (CRC checked). Errors: kProtocolError with offset.
  Expected<Attachment> ReadAttachment(const AttachmentIndex& index);
  /// Reads the metadata record an index points to. Errors: kProtocolError with offset.
  Expected<Metadata> ReadMetadata(const MetadataIndex& index);

 /// Internal: random access to the bytes being read (a file or a buffer).
  class Source;

 private:
  McapReader(std::unique_ptr<Source> source, uint64_t size, const McapReaderOptions& options);
  Status ReadRecordAt(uint64_t offset, uint8_t expected_opcode, uint64_t max_length, std::vector<uint8_t>* content);
  Status LoadChunk(const ChunkIndex& index, std::vector<uint8_t>* records);

  std::unique_ptr<Source> source_;
  uint64_t size_ = 0;
  McapReaderOptions options_;
  std::optional<Summary> summary_;
};

}  // namespace hpt::recorder
