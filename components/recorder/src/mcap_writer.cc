#include "hpt/recorder/mcap_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>

#include "hpt/core/config.h"
#include "records.h"

namespace hpt::recorder {

using internal::ByteWriter;

Status McapWriterOptions::Validate() const {
  ConfigProblems p;
  p.Check(chunk_size_bytes >= 4096 && chunk_size_bytes <= (uint64_t{1} << 30), "chunk_size_bytes",
          std::to_string(chunk_size_bytes) + " must be in [4096, 1073741824]");
  if (compression == Compression::kZstd) {
    p.Check(compression_level >= -7 && compression_level <= 19, "compression_level",
            std::to_string(compression_level) + " must be in [-7, 19] for zstd");
  } else if (compression == Compression::kLz4) {
    p.Check(compression_level >= 0 && compression_level <= 12, "compression_level",
            std::to_string(compression_level) + " must be in [0, 12] for lz4");
  }
  return p.ToStatus("McapWriterOptions");
}

Expected<std::unique_ptr<McapWriter>> McapWriter::Create(const std::string& path, const McapWriterOptions& options) {
  HPT_TRY(options.Validate());
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    const ErrorCode code = e == ENOENT ? ErrorCode::kNotFound
                           : (e == EACCES || e == EPERM) ? ErrorCode::kPermissionDenied
                                                         : ErrorCode::kIoError;
    return MakeError(code, "cannot create MCAP file " + path + ": " + std::strerror(e));
  }
  std::unique_ptr<McapWriter> w(new McapWriter(path, fd, options));
  std::vector<uint8_t> head(std::begin(kMcapMagic), std::end(kMcapMagic));
  internal::EncodeHeader(Header{options.profile, options.library}, &head);
  if (const Status s = w->Append(head); !s) {
    w->closed_ = true;  // nothing worth completing: the destructor only closes the descriptor
    return s.error();
  }
  return w;
}

McapWriter::McapWriter(std::string path, int fd, McapWriterOptions options)
    : path_(std::move(path)), fd_(fd), options_(std::move(options)) {
  chunk_.reserve(static_cast<size_t>(options_.chunk_size_bytes + (1u << 20)));
}

McapWriter::~McapWriter() {
  if (!closed_) {
    const Status s = Close();
    if (!s) std::fprintf(stderr, "hpt_recorder: closing %s: %s\n", path_.c_str(), s.error().message.c_str());
  }
  if (fd_ >= 0) ::close(fd_);
}

Status McapWriter::Fail(Error e) {
  if (!failed_) failed_ = std::move(e);
  return *failed_;
}

Status McapWriter::Append(std::span<const uint8_t> bytes) {
  if (failed_) return *failed_;
  if (in_data_section_) data_crc_.Update(bytes);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      return Fail(MakeError(ErrorCode::kIoError, "writing " + path_ + " at byte offset " +
                                                     std::to_string(offset_ + done) + ": " + std::strerror(e)));
    }
    done += static_cast<size_t>(n);
  }
  offset_ += bytes.size();
  return Ok();
}

Status McapWriter::Sync() {
  if (failed_) return *failed_;
  if (::fdatasync(fd_) != 0) {
    const int e = errno;
    return Fail(MakeError(ErrorCode::kIoError, "fdatasync of " + path_ + ": " + std::strerror(e)));
  }
  return Ok();
}

Expected<uint16_t> McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                         const std::string& data) {
  if (failed_) return *failed_;
  for (const Schema& s : schemas_) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (schemas_.size() >= std::numeric_limits<uint16_t>::max()) {
    return MakeError(ErrorCode::kOutOfRange, "MCAP file " + path_ + " already holds 65535 schemas");
  }
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  record_buf_.clear();
  internal::EncodeSchema(s, &record_buf_);
  HPT_TRY(Append(record_buf_));
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  return schemas_.back().id;
}

Expected<uint16_t> McapWriter::AddChannel(const std::string& topic, const std::string& message_encoding,
                                          uint16_t schema_id, const std::map<std::string, std::string>& metadata) {
  if (failed_) return *failed_;
  if (schema_id > schemas_.size()) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "channel '" + topic + "': schema id " + std::to_string(schema_id) + " was never added");
  }
  if (channels_.size() >= std::numeric_limits<uint16_t>::max()) {
    return MakeError(ErrorCode::kOutOfRange, "MCAP file " + path_ + " already holds 65535 channels");
  }
  Channel c{static_cast<uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding, metadata};
  record_buf_.clear();
  internal::EncodeChannel(c, &record_buf_);
  HPT_TRY(Append(record_buf_));
  channels_.push_back(std::move(c));
  next_sequence_.push_back(0);
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  return channels_.back().id;
}

Status McapWriter::WriteMessage(uint16_t channel_id, uint64_t log_time, uint64_t publish_time,
                                std::span<const uint8_t> data) {
  if (channel_id == 0 || channel_id > channels_.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "message on channel id " + std::to_string(channel_id) +
                                                      ", which was never added to " + path_);
  }
  return WriteMessageWithSequence(channel_id, next_sequence_[channel_id - 1u], log_time, publish_time, data);
}

Status McapWriter::WriteMessageWithSequence(uint16_t channel_id, uint32_t sequence, uint64_t log_time,
                                            uint64_t publish_time, std::span<const uint8_t> data) {
  if (failed_) return *failed_;
  if (closed_) return MakeError(ErrorCode::kUnavailable, "MCAP file " + path_ + " is closed");
  if (channel_id == 0 || channel_id > channels_.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "message on channel id " + std::to_string(channel_id) +
                                                      ", which was never added to " + path_);
  }
  next_sequence_[channel_id - 1u] = sequence + 1;
  if (chunk_.empty()) {
    chunk_start_ = log_time;
    chunk_end_ = log_time;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  internal::EncodeMessage(channel_id, sequence, log_time, publish_time, data, &chunk_);

  if (stats_.message_count == 0) {
    stats_.message_start_time = log_time;
    stats_.message_end_time = log_time;
  }
  stats_.message_start_time = std::min(stats_.message_start_time, log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  if (chunk_.size() >= options_.chunk_size_bytes) return CloseChunk();
  return Ok();
}

Status McapWriter::CloseChunk() {
  if (failed_) return *failed_;
  if (chunk_.empty()) return Ok();
  const uint32_t crc = ComputeCrc32(chunk_);
  if (const Status s = internal::Compress(options_.compression, options_.compression_level, chunk_, &scratch_); !s) {
    return Fail(MakeError(s.error().code, "compressing a chunk of " + path_ + ": " + s.error().message));
  }
  const std::string_view compression = CompressionName(options_.compression);

  ChunkIndex ci;
  ci.message_start_time = chunk_start_;
  ci.message_end_time = chunk_end_;
  ci.chunk_start_offset = offset_;
  ci.compression = std::string(compression);
  ci.compressed_size = scratch_.size();
  ci.uncompressed_size = chunk_.size();

  record_buf_.clear();
  ByteWriter w(&record_buf_);
  // The compressed records follow from scratch_ (not copied into record_buf_): the length is
  // known up front.
  const uint64_t content = 8 + 8 + 8 + 4 + 4 + compression.size() + 8 + scratch_.size();
  w.RecordPrefix(Opcode::kChunk, content);
  w.U64(chunk_start_);
  w.U64(chunk_end_);
  w.U64(chunk_.size());
  w.U32(crc);
  w.Str(compression);
  w.U64(scratch_.size());
  ci.chunk_length = kRecordPrefixBytes + content;
  HPT_TRY(Append(record_buf_));
  HPT_TRY(Append(scratch_));

  record_buf_.clear();
  const uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    ci.message_index_offsets[channel] = index_start + record_buf_.size();
    internal::EncodeMessageIndex(channel, entries, &record_buf_);
  }
  ci.message_index_length = record_buf_.size();
  HPT_TRY(Append(record_buf_));

  chunk_indexes_.push_back(std::move(ci));
  stats_.chunk_count = static_cast<uint32_t>(chunk_indexes_.size());
  chunk_.clear();
  chunk_index_.clear();
  if (options_.fsync == FsyncPolicy::kEveryChunk) HPT_TRY(Sync());
  return Ok();
}

Status McapWriter::Flush() { return CloseChunk(); }

Status McapWriter::AddMetadata(const Metadata& metadata) {
  if (failed_) return *failed_;
  if (closed_) return MakeError(ErrorCode::kUnavailable, "MCAP file " + path_ + " is closed");
  record_buf_.clear();
  internal::EncodeMetadata(metadata, &record_buf_);
  MetadataIndex mi{offset_, record_buf_.size(), metadata.name};
  HPT_TRY(Append(record_buf_));
  metadata_indexes_.push_back(std::move(mi));
  stats_.metadata_count = static_cast<uint32_t>(metadata_indexes_.size());
  return Ok();
}

Status McapWriter::AddAttachment(const Attachment& attachment) {
  if (failed_) return *failed_;
  if (closed_) return MakeError(ErrorCode::kUnavailable, "MCAP file " + path_ + " is closed");
  record_buf_.clear();
  internal::EncodeAttachment(attachment, &record_buf_);
  AttachmentIndex ai{offset_,
                     record_buf_.size(),
                     attachment.log_time,
                     attachment.create_time,
                     attachment.data.size(),
                     attachment.name,
                     attachment.media_type};
  HPT_TRY(Append(record_buf_));
  attachment_indexes_.push_back(std::move(ai));
  stats_.attachment_count = static_cast<uint32_t>(attachment_indexes_.size());
  return Ok();
}

Status McapWriter::Close() {
  if (closed_) return MakeError(ErrorCode::kUnavailable, "MCAP file " + path_ + " is already closed");
  closed_ = true;
  HPT_TRY(CloseChunk());

  record_buf_.clear();
  internal::EncodeDataEnd(data_crc_.value(), &record_buf_);
  in_data_section_ = false;
  HPT_TRY(Append(record_buf_));

  // The summary, grouped by opcode, with one Summary Offset per group.
  const uint64_t summary_start = offset_;
  std::vector<uint8_t> summary;
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, auto&& encode_all) {
    const size_t begin = summary.size();
    encode_all();
    if (summary.size() > begin) {
      groups.push_back(SummaryOffset{static_cast<uint8_t>(op), summary_start + begin, summary.size() - begin});
    }
  };
  group(Opcode::kSchema, [&] { for (const auto& s : schemas_) internal::EncodeSchema(s, &summary); });
  group(Opcode::kChannel, [&] { for (const auto& c : channels_) internal::EncodeChannel(c, &summary); });
  group(Opcode::kStatistics, [&] { internal::EncodeStatistics(stats_, &summary); });
  group(Opcode::kChunkIndex, [&] { for (const auto& c : chunk_indexes_) internal::EncodeChunkIndex(c, &summary); });
  group(Opcode::kAttachmentIndex,
        [&] { for (const auto& a : attachment_indexes_) internal::EncodeAttachmentIndex(a, &summary); });
  group(Opcode::kMetadataIndex,
        [&] { for (const auto& m : metadata_indexes_) internal::EncodeMetadataIndex(m, &summary); });
  const uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& g : groups) internal::EncodeSummaryOffset(g, &summary);

  // The summary CRC runs from summary_start through the Footer's summary_offset_start field.
  Footer footer{summary_start, summary_offset_start, 0};
  std::vector<uint8_t> tail;
  internal::EncodeFooter(footer, &tail);
  Crc32 crc;
  crc.Update(summary);
  crc.Update(std::span<const uint8_t>(tail).first(kRecordPrefixBytes + 16));
  footer.summary_crc = crc.value();
  tail.clear();
  internal::EncodeFooter(footer, &tail);
  tail.insert(tail.end(), std::begin(kMcapMagic), std::end(kMcapMagic));
  summary.insert(summary.end(), tail.begin(), tail.end());
  HPT_TRY(Append(summary));
  if (options_.fsync != FsyncPolicy::kNone) HPT_TRY(Sync());
  if (::close(fd_) != 0) {
    const int e = errno;
    fd_ = -1;
    return Fail(MakeError(ErrorCode::kIoError, "closing " + path_ + ": " + std::strerror(e)));
  }
  fd_ = -1;
  return Ok();
}

}  // namespace hpt::recorder
