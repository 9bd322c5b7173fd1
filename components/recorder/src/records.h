#pragma once
// Encoding and decoding of MCAP record contents (internal to hpt::recorder). Encoders append to a
// byte vector; decoders read from a span with bounds checks and return nullopt-like failures with
// the field name, so that a malformed file is reported and never read past its end.

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/recorder/mcap_format.h"

namespace hpt::recorder::internal {

/// Appends little-endian primitives and MCAP strings/maps to a byte vector.
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<uint8_t>* out) : out_(out) {}
  void U8(uint8_t v) { out_->push_back(v); }
  void U16(uint16_t v) { Le(v, 2); }
  void U32(uint32_t v) { Le(v, 4); }
  void U64(uint64_t v) { Le(v, 8); }
  void Bytes(std::span<const uint8_t> b) { out_->insert(out_->end(), b.begin(), b.end()); }
  void Str(std::string_view s);
  void StrMap(const std::map<std::string, std::string>& m);
  void U16U64Map(const std::map<uint16_t, uint64_t>& m);
  /// Writes a record's opcode and content length (bytes after the 9-byte prefix): the one place
  /// that lays out a record prefix. For content whose length is known before it is written.
  void RecordPrefix(Opcode op, uint64_t content_length);
  /// RecordPrefix with a placeholder length; returns the position to pass to EndRecord.
  size_t BeginRecord(Opcode op);
  /// Patches the length written by BeginRecord.
  void EndRecord(size_t begin);
  size_t size() const { return out_->size(); }

 private:
  void Le(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_->push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  // Overwrites `n` bytes at `at` with `v`, little-endian (a length written before its content).
  void PatchLe(size_t at, uint64_t v, int n) {
    for (int i = 0; i < n; ++i) (*out_)[at + static_cast<size_t>(i)] = static_cast<uint8_t>(v >> (8 * i));
  }
  std::vector<uint8_t>* out_;
};

/// Reads little-endian fields from a record's content; every read is bounds checked. On the first
/// failure it remembers which field ran short; later reads return zeros.
class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  uint8_t U8(const char* field) { uint8_t v = 0; Raw(field, &v, 1); return v; }
  uint16_t U16(const char* field) { return static_cast<uint16_t>(Le(field, 2)); }
  uint32_t U32(const char* field) { return static_cast<uint32_t>(Le(field, 4)); }
  uint64_t U64(const char* field) { return Le(field, 8); }
  std::string Str(const char* field);
  std::span<const uint8_t> Bytes(const char* field, uint64_t n);
  std::map<std::string, std::string> StrMap(const char* field);
  std::map<uint16_t, uint64_t> U16U64Map(const char* field);
  std::span<const uint8_t> Rest() { auto r = bytes_.subspan(pos_); pos_ = bytes_.size(); return r; }
  bool ok() const { return failed_field_ == nullptr; }
  size_t pos() const { return pos_; }
  size_t remaining() const { return bytes_.size() - pos_; }
  /// "field 'topic' needs 12 bytes at content offset 30 but 4 remain".
  const std::string& failure() const { return failure_; }

 private:
  bool Need(const char* field, uint64_t n);
  void Raw(const char* field, uint8_t* dst, size_t n);
  uint64_t Le(const char* field, int n);
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
  const char* failed_field_ = nullptr;
  std::string failure_;
};

// Record encoders: each appends one complete record (opcode, length, content).
void EncodeHeader(const Header& h, std::vector<uint8_t>* out);
void EncodeFooter(const Footer& f, std::vector<uint8_t>* out);
void EncodeSchema(const Schema& s, std::vector<uint8_t>* out);
void EncodeChannel(const Channel& c, std::vector<uint8_t>* out);
/// A Message record around `data` (not copied into a Message first).
void EncodeMessage(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                   std::span<const uint8_t> data, std::vector<uint8_t>* out);
void EncodeMessageIndex(uint16_t channel_id, const std::vector<std::pair<uint64_t, uint64_t>>& entries,
                        std::vector<uint8_t>* out);
void EncodeChunkIndex(const ChunkIndex& c, std::vector<uint8_t>* out);
void EncodeAttachment(const Attachment& a, std::vector<uint8_t>* out);
void EncodeAttachmentIndex(const AttachmentIndex& a, std::vector<uint8_t>* out);
void EncodeStatistics(const Statistics& s, std::vector<uint8_t>* out);
void EncodeMetadata(const Metadata& m, std::vector<uint8_t>* out);
void EncodeMetadataIndex(const MetadataIndex& m, std::vector<uint8_t>* out);
void EncodeSummaryOffset(const SummaryOffset& s, std::vector<uint8_t>* out);
void EncodeDataEnd(uint32_t data_section_crc, std::vector<uint8_t>* out);

/// A Chunk's fields with its records still as stored (compressed or not), pointing into the file.
struct ChunkView {
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  uint64_t uncompressed_size = 0;
  uint32_t uncompressed_crc = 0;
  std::string compression;
  std::span<const uint8_t> records;
};

/// A Message whose data points into a buffer that outlives the view.
struct MessageRecordView {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;
  uint64_t publish_time = 0;
  std::span<const uint8_t> data;
};

// Record decoders: each takes the record's content (after opcode and length). Errors:
// kProtocolError naming the record and the field that ran short or is invalid.
Expected<Header> DecodeHeader(std::span<const uint8_t> content);
Expected<Footer> DecodeFooter(std::span<const uint8_t> content);
Expected<Schema> DecodeSchema(std::span<const uint8_t> content);
Expected<Channel> DecodeChannel(std::span<const uint8_t> content);
Expected<MessageRecordView> DecodeMessage(std::span<const uint8_t> content);
Expected<ChunkView> DecodeChunk(std::span<const uint8_t> content);
Expected<std::vector<std::pair<uint64_t, uint64_t>>> DecodeMessageIndex(std::span<const uint8_t> content,
                                                                          uint16_t* channel_id);
Expected<ChunkIndex> DecodeChunkIndex(std::span<const uint8_t> content);
/// Also checks the attachment's CRC when it is non-zero.
Expected<Attachment> DecodeAttachment(std::span<const uint8_t> content);
Expected<AttachmentIndex> DecodeAttachmentIndex(std::span<const uint8_t> content);
Expected<Statistics> DecodeStatistics(std::span<const uint8_t> content);
Expected<Metadata> DecodeMetadata(std::span<const uint8_t> content);
Expected<MetadataIndex> DecodeMetadataIndex(std::span<const uint8_t> content);
Expected<SummaryOffset> DecodeSummaryOffset(std::span<const uint8_t> content);
Expected<uint32_t> DecodeDataEnd(std::span<const uint8_t> content);

/// Compresses `in` into `out` (replacing its content). Errors: kInternal from the codec.
Status Compress(Compression c, int level, std::span<const uint8_t> in, std::vector<uint8_t>* out);
/// Decompresses a chunk's records into `out`, which must come out exactly `uncompressed_size`
/// bytes. Errors: kProtocolError (corrupt stream, size mismatch), kInvalidArgument (unknown name).
Status Decompress(std::string_view compression, std::span<const uint8_t> in, uint64_t uncompressed_size,
                  std::vector<uint8_t>* out);

}  // namespace hpt::recorder::internal
