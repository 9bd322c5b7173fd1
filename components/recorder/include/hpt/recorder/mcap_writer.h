#pragma once
/// @file
/// An incremental, crash-safe MCAP writer (mcap.dev/spec).
///
/// What it writes, in order:
///   Magic, Header, then the data section as it goes: each Schema and Channel record directly in
///   the data section when it is added (so that every later chunk can be decoded even if an earlier
///   chunk is lost), Metadata and Attachment records when they are added, and Chunk records (zstd,
///   lz4 or uncompressed, with the CRC32 of the uncompressed records) each followed by one Message
///   Index record per channel that occurs in it. Close() appends DataEnd (CRC32 of the whole data
///   section), the summary section grouped by opcode (Schemas, Channels, Statistics, Chunk Indexes,
///   Attachment Indexes, Metadata Indexes), one Summary Offset record per group, the Footer (with
///   the summary CRC) and the trailing magic.
///
/// Crash safety: a chunk is built in memory and handed to the kernel with write(2) in one piece
/// together with its Message Index records as soon as it reaches `chunk_size_bytes` (or on
/// Flush()); Schema, Channel, Metadata and Attachment records are handed over at once. A process
/// that dies (SIGKILL, abort, power loss after an fsync) therefore leaves a file whose every
/// complete chunk is readable by a linear reader and by RecoverMcap(); only the open chunk (at most
/// `chunk_size_bytes` of messages) is lost. fsync policy: with FsyncPolicy::kEveryChunk each chunk
/// is fdatasync'ed before the next one is started, so that it survives an OS crash or power loss as
/// well; kOnClose syncs once in Close(); kNone leaves it to the kernel (page cache). Messages
/// survive a process crash under every policy once their chunk is written.
///
/// Errors: every call returns a Status; the first I/O error (ENOSPC, EFBIG, EIO) puts the writer in
/// a failed state in which every later call returns that same error (naming the file, the byte
/// offset and errno). Bytes already written stay a valid prefix; recover them with RecoverMcap().
/// Not thread-safe: one thread writes (the recorder's writer thread).

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/recorder/crc32.h"
#include "hpt/recorder/mcap_format.h"

namespace hpt::recorder {

/// When the writer forces written bytes to stable storage.
enum class FsyncPolicy {
  kNone,        ///< never (page cache only; survives a process crash, not an OS crash)
  kEveryChunk,  ///< fdatasync after each chunk and its indexes (survives power loss, chunk-wise)
  kOnClose,     ///< once, when the file is closed
};

/// Options of McapWriter.
struct McapWriterOptions {
  Compression compression = Compression::kZstd;  ///< chunk compression
  /// Codec level: zstd 1..19 (1 fastest; negative levels are faster still), lz4 0..12 (0 fast mode).
  int compression_level = 1;
  /// A chunk is closed once its uncompressed records reach this many bytes; [4096, 1 GiB].
  uint64_t chunk_size_bytes = 4u << 20;
  FsyncPolicy fsync = FsyncPolicy::kOnClose;
  std::string profile;                          ///< Header profile ("" : schemas are self-describing)
  std::string library = "hpt_recorder 0.1.0";   ///< Header library
  /// Checks the ranges above. Errors: kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// Writes one MCAP file. Create() opens it and writes the magic and Header; Close() completes it.
class McapWriter {
 public:
  /// Creates (truncates) `path` and writes magic and Header. Errors: kInvalidConfig (options),
  /// kIoError / kPermissionDenied / kNotFound naming the path and errno.
  static Expected<std::unique_ptr<McapWriter>> Create(const std::string& path, const McapWriterOptions& options);

  /// Closes the file if Close() was not called (errors are then only printed to stderr).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Adds a schema (or returns the id of an identical one already added) and writes its record.
  /// Ids start at 1. Errors: the failed state, or kOutOfRange after 65535 schemas.
  Expected<uint16_t> AddSchema(const std::string& name, const std::string& encoding, const std::string& data);

  /// Adds a channel on `topic` using schema `schema_id` (0 = none) and writes its record.
  /// Ids start at 1 (0 is avoided so that a zeroed field never names a real channel).
  /// Errors: kInvalidArgument for an unknown schema id, the failed state, kOutOfRange after 65535.
  Expected<uint16_t> AddChannel(const std::string& topic, const std::string& message_encoding, uint16_t schema_id,
                                const std::map<std::string, std::string>& metadata);

  /// Appends a message on `channel_id` with the channel's next sequence number (from 0).
  /// `log_time` and `publish_time` are ns. Errors: kInvalidArgument (unknown channel), I/O errors.
  Status WriteMessage(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, std::span<const uint8_t> data);

  /// As WriteMessage with an explicit sequence number (recovery and conversion keep the original).
  Status WriteMessageWithSequence(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                                  std::span<const uint8_t> data);

  /// Writes a Metadata record (outside chunks) and indexes it in the summary.
  Status AddMetadata(const Metadata& metadata);

  /// Writes an Attachment record (outside chunks, with its CRC) and indexes it in the summary.
  Status AddAttachment(const Attachment& attachment);

  /// Writes the open chunk (if it holds anything) and its Message Index records now.
  Status Flush();

  /// Flushes, writes DataEnd, the summary, Summary Offsets, Footer and magic, syncs (kOnClose,
  /// kEveryChunk) and closes the file. Calling it twice is an error (kUnavailable).
  Status Close();

  /// Bytes handed to the kernel so far (the file size if nothing is buffered).
  uint64_t bytes_written() const { return offset_; }
  /// Messages accepted so far (written or in the open chunk).
  uint64_t message_count() const { return stats_.message_count; }
  /// Chunks written so far.
  uint64_t chunk_count() const { return stats_.chunk_count; }
  /// The file path.
  const std::string& path() const { return path_; }

 private:
  McapWriter(std::string path, int fd, McapWriterOptions options);
  Status Append(std::span<const uint8_t> bytes);  // to the file, updating the data-section CRC
  Status Fail(Error e);
  Status CloseChunk();
  Status Sync();

  std::string path_;
  int fd_ = -1;
  McapWriterOptions options_;
  uint64_t offset_ = 0;
  bool in_data_section_ = true;
  bool closed_ = false;
  std::optional<Error> failed_;
  Crc32 data_crc_;

  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<uint32_t> next_sequence_;  // by channel id - 1
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  Statistics stats_;

  // The open chunk: uncompressed records, and per channel (log_time, offset in records).
  std::vector<uint8_t> chunk_;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;
  uint64_t chunk_start_ = 0;
  uint64_t chunk_end_ = 0;
  std::vector<uint8_t> scratch_;      // compressed records
  std::vector<uint8_t> record_buf_;   // a record being assembled
};

}  // namespace hpt::recorder
