#pragma once
/// @file
/// The MCAP container format, version 0 (mcap.dev/spec), as this project writes and reads it.
///
/// Layout: <Magic><Header><Data section>[<Summary section>][<Summary Offset section>]<Footer><Magic>.
/// Every record is <opcode: uint8><content length: uint64><content>; integers are little-endian;
/// a String is uint32 byte length + UTF-8; a Map/Array is a uint32 byte length + entries; times are
/// uint64 ns since an epoch the recording states (here: the recorder host's wall clock, UTC).
/// The structs below hold the decoded fields of each record, named as in the specification.

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::recorder {

/// The 8 magic bytes at both ends of a file: 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n'.
inline constexpr uint8_t kMcapMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
/// Bytes of a record's opcode and length prefix.
inline constexpr uint64_t kRecordPrefixBytes = 9;
/// Content bytes of a Footer record (summary_start, summary_offset_start, summary_crc).
inline constexpr uint64_t kFooterContentBytes = 20;
/// Bytes from the start of the Footer record to the end of the file (prefix + content + magic).
inline constexpr uint64_t kFooterAndMagicBytes = kRecordPrefixBytes + kFooterContentBytes + 8;

/// Record opcodes (mcap.dev/spec, "Records"). 0x00 is invalid; 0x80-0xFF are application
/// extensions; readers skip opcodes they do not know.
enum class Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Schema", "Channel", ... or "unknown(0x42)".
std::string OpcodeName(uint8_t opcode);

/// Chunk compression (mcap.dev/spec/registry, "Compression formats").
enum class Compression {
  kNone,  ///< "" (records stored as they are)
  kLz4,   ///< "lz4": an LZ4 frame (lz4frame.h), not a raw block
  kZstd,  ///< "zstd": a Zstandard frame
};

/// The spec's name of a compression: "", "lz4", "zstd".
std::string_view CompressionName(Compression c);
/// Parses a spec name ("", "lz4", "zstd"); also accepts "none" for the empty name.
/// Errors: kInvalidArgument naming the unknown value.
Expected<Compression> ParseCompression(std::string_view name);

/// Header (op 0x01): first record of every file.
struct Header {
  std::string profile;  ///< "" here: the schemas say everything (omgidl + cdr)
  std::string library;  ///< writer name and version, for debugging
};

/// Footer (op 0x02): last record before the trailing magic.
struct Footer {
  uint64_t summary_start = 0;         ///< file offset of the first summary record, 0 if none
  uint64_t summary_offset_start = 0;  ///< file offset of the first Summary Offset record, 0 if none
  uint32_t summary_crc = 0;           ///< CRC32 from summary_start to the end of summary_offset_start in the Footer; 0 = not available
};

/// Schema (op 0x03). Id 0 is invalid.
struct Schema {
  uint16_t id = 0;
  std::string name;      ///< here the fully qualified type, e.g. "hpt::msg::TobState"
  std::string encoding;  ///< here "omgidl"
  std::string data;      ///< here the IDL text of the type and all it depends on
};

/// Channel (op 0x04).
struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< here "cdr"
  std::map<std::string, std::string> metadata;  ///< here "dds_type", "qos"
};

/// Message (op 0x05), owning its data.
struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;      ///< per-channel counter assigned by the recorder, from 0
  uint64_t log_time = 0;      ///< ns, when the recorder received the sample
  uint64_t publish_time = 0;  ///< ns, when the sample was published (source timestamp), else log_time
  std::vector<uint8_t> data;  ///< the CDR payload with its 4-byte encapsulation header
};

/// Chunk Index (op 0x08): where a Chunk and its Message Index records are.
struct ChunkIndex {
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  uint64_t chunk_start_offset = 0;  ///< file offset of the Chunk record's opcode
  uint64_t chunk_length = 0;        ///< bytes of the Chunk record, prefix included
  std::map<uint16_t, uint64_t> message_index_offsets;  ///< channel id -> file offset of its Message Index
  uint64_t message_index_length = 0;  ///< bytes of all Message Index records after the chunk
  std::string compression;
  uint64_t compressed_size = 0;    ///< bytes of the chunk's records field as stored
  uint64_t uncompressed_size = 0;  ///< bytes of the records field once decompressed
};

/// Attachment (op 0x09), owning its data.
struct Attachment {
  uint64_t log_time = 0;
  uint64_t create_time = 0;  ///< 0 when unknown
  std::string name;          ///< e.g. "calibration/psvs.yaml"
  std::string media_type;    ///< e.g. "application/yaml"
  std::vector<uint8_t> data;
};

/// Attachment Index (op 0x0A).
struct AttachmentIndex {
  uint64_t offset = 0;  ///< file offset of the Attachment record
  uint64_t length = 0;  ///< bytes of the record, prefix included
  uint64_t log_time = 0;
  uint64_t create_time = 0;
  uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

/// Statistics (op 0x0B).
struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t attachment_count = 0;
  uint32_t metadata_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;  ///< earliest log_time, 0 without messages
  uint64_t message_end_time = 0;    ///< latest log_time, 0 without messages
  std::map<uint16_t, uint64_t> channel_message_counts;
};

/// Metadata (op 0x0C): named key/value pairs.
struct Metadata {
  std::string name;  ///< here "hpt.session" for the session record
  std::map<std::string, std::string> metadata;
};

/// Metadata Index (op 0x0D).
struct MetadataIndex {
  uint64_t offset = 0;
  uint64_t length = 0;
  std::string name;
};

/// Summary Offset (op 0x0E): one group of same-opcode records in the summary section.
struct SummaryOffset {
  uint8_t group_opcode = 0;
  uint64_t group_start = 0;   ///< file offset of the group's first record
  uint64_t group_length = 0;  ///< bytes of all records of the group
};

}  // namespace hpt::recorder
