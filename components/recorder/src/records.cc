#include "records.h"

#include <lz4frame.h>
#include <zstd.h>

#include "hpt/recorder/crc32.h"

namespace hpt::recorder::internal {

void ByteWriter::Str(std::string_view s) {
  U32(static_cast<uint32_t>(s.size()));
  out_->insert(out_->end(), s.begin(), s.end());
}

void ByteWriter::StrMap(const std::map<std::string, std::string>& m) {
  const size_t at = out_->size();
  U32(0);
  for (const auto& [k, v] : m) {
    Str(k);
    Str(v);
  }
  PatchLe(at, out_->size() - at - 4, 4);
}

void ByteWriter::U16U64Map(const std::map<uint16_t, uint64_t>& m) {
  U32(static_cast<uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    U16(k);
    U64(v);
  }
}

void ByteWriter::RecordPrefix(Opcode op, uint64_t content_length) {
  U8(static_cast<uint8_t>(op));
  U64(content_length);
}

size_t ByteWriter::BeginRecord(Opcode op) {
  const size_t at = out_->size();
  RecordPrefix(op, 0);
  return at;
}

void ByteWriter::EndRecord(size_t begin) { PatchLe(begin + 1, out_->size() - begin - kRecordPrefixBytes, 8); }

bool ByteReader::Need(const char* field, uint64_t n) {
  if (failed_field_ != nullptr) return false;
  if (n > remaining()) {
    failed_field_ = field;
    failure_ = "field '" + std::string(field) + "' needs " + std::to_string(n) + " bytes at content offset " +
               std::to_string(pos_) + " but " + std::to_string(remaining()) + " remain";
    return false;
  }
  return true;
}

void ByteReader::Raw(const char* field, uint8_t* dst, size_t n) {
  if (!Need(field, n)) {
    std::memset(dst, 0, n);
    return;
  }
  std::memcpy(dst, bytes_.data() + pos_, n);
  pos_ += n;
}

uint64_t ByteReader::Le(const char* field, int n) {
  if (!Need(field, static_cast<uint64_t>(n))) return 0;
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= uint64_t{bytes_[pos_ + static_cast<size_t>(i)]} << (8 * i);
  pos_ += static_cast<size_t>(n);
  return v;
}

std::string ByteReader::Str(const char* field) {
  const uint32_t n = U32(field);
  if (!Need(field, n)) return {};
  std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
  pos_ += n;
  return s;
}

std::span<const uint8_t> ByteReader::Bytes(const char* field, uint64_t n) {
  if (!Need(field, n)) return {};
  auto s = bytes_.subspan(pos_, static_cast<size_t>(n));
  pos_ += static_cast<size_t>(n);
  return s;
}

std::map<std::string, std::string> ByteReader::StrMap(const char* field) {
  std::map<std::string, std::string> m;
  const uint32_t n = U32(field);
  if (!Need(field, n)) return m;
  ByteReader inner(bytes_.subspan(pos_, n));
  pos_ += n;
  while (inner.ok() && inner.remaining() > 0) {
    std::string k = inner.Str(field);
    std::string v = inner.Str(field);
    if (inner.ok()) m.emplace(std::move(k), std::move(v));
  }
  if (!inner.ok()) {
    failed_field_ = field;
    failure_ = "map '" + std::string(field) + "': " + inner.failure();
  }
  return m;
}

std::map<uint16_t, uint64_t> ByteReader::U16U64Map(const char* field) {
  std::map<uint16_t, uint64_t> m;
  const uint32_t n = U32(field);
  if (!Need(field, n)) return m;
  if (n % 10 != 0) {
    failed_field_ = field;
    failure_ = "map '" + std::string(field) + "' has " + std::to_string(n) + " bytes, not a multiple of 10";
    return m;
  }
  ByteReader inner(bytes_.subspan(pos_, n));
  pos_ += n;
  while (inner.remaining() > 0) {
    const uint16_t k = inner.U16(field);
    m[k] = inner.U64(field);
  }
  return m;
}

namespace {

Error Malformed(const char* record, const ByteReader& r) {
  return MakeError(ErrorCode::kProtocolError, std::string(record) + " record: " + r.failure());
}

}  // namespace

void EncodeHeader(const Header& h, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kHeader);
  w.Str(h.profile);
  w.Str(h.library);
  w.EndRecord(b);
}

void EncodeFooter(const Footer& f, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kFooter);
  w.U64(f.summary_start);
  w.U64(f.summary_offset_start);
  w.U32(f.summary_crc);
  w.EndRecord(b);
}

void EncodeSchema(const Schema& s, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kSchema);
  w.U16(s.id);
  w.Str(s.name);
  w.Str(s.encoding);
  w.Str(s.data);  // uint32 length-prefixed bytes: the same layout as a String
  w.EndRecord(b);
}

void EncodeChannel(const Channel& c, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kChannel);
  w.U16(c.id);
  w.U16(c.schema_id);
  w.Str(c.topic);
  w.Str(c.message_encoding);
  w.StrMap(c.metadata);
  w.EndRecord(b);
}

void EncodeMessage(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                   std::span<const uint8_t> data, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  w.RecordPrefix(Opcode::kMessage, 2 + 4 + 8 + 8 + data.size());  // no patching: payloads are large
  w.U16(channel_id);
  w.U32(sequence);
  w.U64(log_time);
  w.U64(publish_time);
  w.Bytes(data);
}

void EncodeMessageIndex(uint16_t channel_id, const std::vector<std::pair<uint64_t, uint64_t>>& entries,
                        std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kMessageIndex);
  w.U16(channel_id);
  w.U32(static_cast<uint32_t>(entries.size() * 16));
  for (const auto& [t, off] : entries) {
    w.U64(t);
    w.U64(off);
  }
  w.EndRecord(b);
}

void EncodeChunkIndex(const ChunkIndex& c, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kChunkIndex);
  w.U64(c.message_start_time);
  w.U64(c.message_end_time);
  w.U64(c.chunk_start_offset);
  w.U64(c.chunk_length);
  w.U16U64Map(c.message_index_offsets);
  w.U64(c.message_index_length);
  w.Str(c.compression);
  w.U64(c.compressed_size);
  w.U64(c.uncompressed_size);
  w.EndRecord(b);
}

void EncodeAttachment(const Attachment& a, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kAttachment);
  w.U64(a.log_time);
  w.U64(a.create_time);
  w.Str(a.name);
  w.Str(a.media_type);
  w.U64(a.data.size());
  w.Bytes(a.data);
  // The CRC covers the content fields before it (not the opcode and length).
  const uint32_t crc = ComputeCrc32(std::span<const uint8_t>(*out).subspan(b + kRecordPrefixBytes));
  w.U32(crc);
  w.EndRecord(b);
}

void EncodeAttachmentIndex(const AttachmentIndex& a, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kAttachmentIndex);
  w.U64(a.offset);
  w.U64(a.length);
  w.U64(a.log_time);
  w.U64(a.create_time);
  w.U64(a.data_size);
  w.Str(a.name);
  w.Str(a.media_type);
  w.EndRecord(b);
}

void EncodeStatistics(const Statistics& s, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kStatistics);
  w.U64(s.message_count);
  w.U16(s.schema_count);
  w.U32(s.channel_count);
  w.U32(s.attachment_count);
  w.U32(s.metadata_count);
  w.U32(s.chunk_count);
  w.U64(s.message_start_time);
  w.U64(s.message_end_time);
  w.U16U64Map(s.channel_message_counts);
  w.EndRecord(b);
}

void EncodeMetadata(const Metadata& m, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kMetadata);
  w.Str(m.name);
  w.StrMap(m.metadata);
  w.EndRecord(b);
}

void EncodeMetadataIndex(const MetadataIndex& m, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kMetadataIndex);
  w.U64(m.offset);
  w.U64(m.length);
  w.Str(m.name);
  w.EndRecord(b);
}

void EncodeSummaryOffset(const SummaryOffset& s, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kSummaryOffset);
  w.U8(s.group_opcode);
  w.U64(s.group_start);
  w.U64(s.group_length);
  w.EndRecord(b);
}

void EncodeDataEnd(uint32_t data_section_crc, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  const size_t b = w.BeginRecord(Opcode::kDataEnd);
  w.U32(data_section_crc);
  w.EndRecord(b);
}

// Decoders read the fields the spec defines and ignore any bytes after them (records may grow).

Expected<Header> DecodeHeader(std::span<const uint8_t> content) {
  ByteReader r(content);
  Header h;
  h.profile = r.Str("profile");
  h.library = r.Str("library");
  if (!r.ok()) return Malformed("Header", r);
  return h;
}

Expected<Footer> DecodeFooter(std::span<const uint8_t> content) {
  ByteReader r(content);
  Footer f;
  f.summary_start = r.U64("summary_start");
  f.summary_offset_start = r.U64("summary_offset_start");
  f.summary_crc = r.U32("summary_crc");
  if (!r.ok()) return Malformed("Footer", r);
  return f;
}

Expected<Schema> DecodeSchema(std::span<const uint8_t> content) {
  ByteReader r(content);
  Schema s;
  s.id = r.U16("id");
  s.name = r.Str("name");
  s.encoding = r.Str("encoding");
  s.data = r.Str("data");
  if (!r.ok()) return Malformed("Schema", r);
  return s;
}

Expected<Channel> DecodeChannel(std::span<const uint8_t> content) {
  ByteReader r(content);
  Channel c;
  c.id = r.U16("id");
  c.schema_id = r.U16("schema_id");
  c.topic = r.Str("topic");
  c.message_encoding = r.Str("message_encoding");
  c.metadata = r.StrMap("metadata");
  if (!r.ok()) return Malformed("Channel", r);
  return c;
}

Expected<MessageRecordView> DecodeMessage(std::span<const uint8_t> content) {
  ByteReader r(content);
  MessageRecordView m;
  m.channel_id = r.U16("channel_id");
  m.sequence = r.U32("sequence");
  m.log_time = r.U64("log_time");
  m.publish_time = r.U64("publish_time");
  if (!r.ok()) return Malformed("Message", r);
  m.data = r.Rest();
  return m;
}

Expected<ChunkView> DecodeChunk(std::span<const uint8_t> content) {
  ByteReader r(content);
  ChunkView c;
  c.message_start_time = r.U64("message_start_time");
  c.message_end_time = r.U64("message_end_time");
  c.uncompressed_size = r.U64("uncompressed_size");
  c.uncompressed_crc = r.U32("uncompressed_crc");
  c.compression = r.Str("compression");
  const uint64_t n = r.U64("records length");
  c.records = r.Bytes("records", n);
  if (!r.ok()) return Malformed("Chunk", r);
  return c;
}

Expected<std::vector<std::pair<uint64_t, uint64_t>>> DecodeMessageIndex(std::span<const uint8_t> content,
                                                                          uint16_t* channel_id) {
  ByteReader r(content);
  *channel_id = r.U16("channel_id");
  const uint32_t n = r.U32("records length");
  auto body = r.Bytes("records", n);
  if (!r.ok()) return Malformed("MessageIndex", r);
  if (n % 16 != 0) {
    return MakeError(ErrorCode::kProtocolError,
                     "MessageIndex record: records field has " + std::to_string(n) + " bytes, not a multiple of 16");
  }
  std::vector<std::pair<uint64_t, uint64_t>> entries;
  entries.reserve(n / 16);
  ByteReader e(body);
  while (e.remaining() > 0) {
    const uint64_t t = e.U64("log_time");
    entries.emplace_back(t, e.U64("offset"));
  }
  return entries;
}

Expected<ChunkIndex> DecodeChunkIndex(std::span<const uint8_t> content) {
  ByteReader r(content);
  ChunkIndex c;
  c.message_start_time = r.U64("message_start_time");
  c.message_end_time = r.U64("message_end_time");
  c.chunk_start_offset = r.U64("chunk_start_offset");
  c.chunk_length = r.U64("chunk_length");
  c.message_index_offsets = r.U16U64Map("message_index_offsets");
  c.message_index_length = r.U64("message_index_length");
  c.compression = r.Str("compression");
  c.compressed_size = r.U64("compressed_size");
  c.uncompressed_size = r.U64("uncompressed_size");
  if (!r.ok()) return Malformed("ChunkIndex", r);
  return c;
}

Expected<Attachment> DecodeAttachment(std::span<const uint8_t> content) {
  ByteReader r(content);
  Attachment a;
  a.log_time = r.U64("log_time");
  a.create_time = r.U64("create_time");
  a.name = r.Str("name");
  a.media_type = r.Str("media_type");
  const uint64_t n = r.U64("data length");
  auto data = r.Bytes("data", n);
  const size_t crc_end = r.pos();
  const uint32_t crc = r.U32("crc");
  if (!r.ok()) return Malformed("Attachment", r);
  if (crc != 0) {
    const uint32_t actual = ComputeCrc32(content.first(crc_end));
    if (actual != crc) {
      return MakeError(ErrorCode::kProtocolError, "Attachment '" + a.name + "': CRC " + std::to_string(actual) +
                                                      " does not match the stored " + std::to_string(crc));
    }
  }
  a.data.assign(data.begin(), data.end());
  return a;
}

Expected<AttachmentIndex> DecodeAttachmentIndex(std::span<const uint8_t> content) {
  ByteReader r(content);
  AttachmentIndex a;
  a.offset = r.U64("offset");
  a.length = r.U64("length");
  a.log_time = r.U64("log_time");
  a.create_time = r.U64("create_time");
  a.data_size = r.U64("data_size");
  a.name = r.Str("name");
  a.media_type = r.Str("media_type");
  if (!r.ok()) return Malformed("AttachmentIndex", r);
  return a;
}

Expected<Statistics> DecodeStatistics(std::span<const uint8_t> content) {
  ByteReader r(content);
  Statistics s;
  s.message_count = r.U64("message_count");
  s.schema_count = r.U16("schema_count");
  s.channel_count = r.U32("channel_count");
  s.attachment_count = r.U32("attachment_count");
  s.metadata_count = r.U32("metadata_count");
  s.chunk_count = r.U32("chunk_count");
  s.message_start_time = r.U64("message_start_time");
  s.message_end_time = r.U64("message_end_time");
  s.channel_message_counts = r.U16U64Map("channel_message_counts");
  if (!r.ok()) return Malformed("Statistics", r);
  return s;
}

Expected<Metadata> DecodeMetadata(std::span<const uint8_t> content) {
  ByteReader r(content);
  Metadata m;
  m.name = r.Str("name");
  m.metadata = r.StrMap("metadata");
  if (!r.ok()) return Malformed("Metadata", r);
  return m;
}

Expected<MetadataIndex> DecodeMetadataIndex(std::span<const uint8_t> content) {
  ByteReader r(content);
  MetadataIndex m;
  m.offset = r.U64("offset");
  m.length = r.U64("length");
  m.name = r.Str("name");
  if (!r.ok()) return Malformed("MetadataIndex", r);
  return m;
}

Expected<SummaryOffset> DecodeSummaryOffset(std::span<const uint8_t> content) {
  ByteReader r(content);
  SummaryOffset s;
  s.group_opcode = r.U8("group_opcode");
  s.group_start = r.U64("group_start");
  s.group_length = r.U64("group_length");
  if (!r.ok()) return Malformed("SummaryOffset", r);
  return s;
}

Expected<uint32_t> DecodeDataEnd(std::span<const uint8_t> content) {
  ByteReader r(content);
  const uint32_t crc = r.U32("data_section_crc");
  if (!r.ok()) return Malformed("DataEnd", r);
  return crc;
}

Status Compress(Compression c, int level, std::span<const uint8_t> in, std::vector<uint8_t>* out) {
  switch (c) {
    case Compression::kNone:
      out->assign(in.begin(), in.end());
      return Ok();
    case Compression::kZstd: {
      out->resize(ZSTD_compressBound(in.size()));
      const size_t n = ZSTD_compress(out->data(), out->size(), in.data(), in.size(), level);
      if (ZSTD_isError(n)) return MakeError(ErrorCode::kInternal, std::string("zstd: ") + ZSTD_getErrorName(n));
      out->resize(n);
      return Ok();
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();
      prefs.compressionLevel = level;
      out->resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const size_t n = LZ4F_compressFrame(out->data(), out->size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) return MakeError(ErrorCode::kInternal, std::string("lz4: ") + LZ4F_getErrorName(n));
      out->resize(n);
      return Ok();
    }
  }
  return MakeError(ErrorCode::kInternal, "unknown compression");
}

Status Decompress(std::string_view compression, std::span<const uint8_t> in, uint64_t uncompressed_size,
                  std::vector<uint8_t>* out) {
  HPT_ASSIGN_OR_RETURN(const Compression c, ParseCompression(compression));
  out->resize(static_cast<size_t>(uncompressed_size));
  switch (c) {
    case Compression::kNone:
      if (in.size() != uncompressed_size) {
        return MakeError(ErrorCode::kProtocolError, "uncompressed chunk holds " + std::to_string(in.size()) +
                                                        " bytes but declares " + std::to_string(uncompressed_size));
      }
      std::memcpy(out->data(), in.data(), in.size());
      return Ok();
    case Compression::kZstd: {
      const size_t n = ZSTD_decompress(out->data(), out->size(), in.data(), in.size());
      if (ZSTD_isError(n)) return MakeError(ErrorCode::kProtocolError, std::string("zstd: ") + ZSTD_getErrorName(n));
      if (n != uncompressed_size) {
        return MakeError(ErrorCode::kProtocolError, "zstd chunk decompressed to " + std::to_string(n) +
                                                        " bytes but declares " + std::to_string(uncompressed_size));
      }
      return Ok();
    }
    case Compression::kLz4: {
      LZ4F_dctx* dctx = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
        return MakeError(ErrorCode::kInternal, "lz4: cannot create a decompression context");
      }
      size_t in_pos = 0;
      size_t out_pos = 0;
      size_t hint = 1;
      while (hint != 0 && in_pos < in.size()) {
        size_t src = in.size() - in_pos;
        size_t dst = out->size() - out_pos;
        hint = LZ4F_decompress(dctx, out->data() + out_pos, &dst, in.data() + in_pos, &src, nullptr);
        if (LZ4F_isError(hint)) {
          const std::string why = LZ4F_getErrorName(hint);
          LZ4F_freeDecompressionContext(dctx);
          return MakeError(ErrorCode::kProtocolError, "lz4: " + why);
        }
        in_pos += src;
        out_pos += dst;
        if (src == 0 && dst == 0) break;  // no progress: output full or input exhausted
      }
      LZ4F_freeDecompressionContext(dctx);
      if (hint != 0 || out_pos != uncompressed_size) {
        return MakeError(ErrorCode::kProtocolError, "lz4 chunk decompressed to " + std::to_string(out_pos) +
                                                        " bytes (frame " + (hint == 0 ? "complete" : "incomplete") +
                                                        ") but declares " + std::to_string(uncompressed_size));
      }
      return Ok();
    }
  }
  return MakeError(ErrorCode::kInternal, "unknown compression");
}

}  // namespace hpt::recorder::internal
