#include "hpt/recorder/mcap_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <list>

#include "hpt/recorder/crc32.h"
#include "records.h"

namespace hpt::recorder {

std::string Problem::ToString() const { return "byte " + std::to_string(offset) + ": " + message; }

bool ReadFilter::Accepts(const Channel& channel, uint64_t log_time) const {
  if (log_time < start_ns || log_time >= end_ns) return false;
  if (topics.empty()) return true;
  return std::find(topics.begin(), topics.end(), channel.topic) != topics.end();
}

// Random access to the bytes of a file or of a buffer.
class McapReader::Source {
 public:
  virtual ~Source() = default;
  // Reads exactly n bytes at offset into out (resized). Errors: kIoError.
  virtual Status Read(uint64_t offset, uint64_t n, std::vector<uint8_t>* out) = 0;
};

namespace {

class FdSource final : public McapReader::Source {
 public:
  FdSource(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  ~FdSource() override { ::close(fd_); }
  Status Read(uint64_t offset, uint64_t n, std::vector<uint8_t>* out) override {
    out->resize(static_cast<size_t>(n));
    uint64_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd_, out->data() + done, static_cast<size_t>(n - done), static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        const int e = errno;
        return MakeError(ErrorCode::kIoError, "reading " + path_ + " at byte " + std::to_string(offset + done) + ": " +
                                                  (r == 0 ? std::string("unexpected end of file") : std::strerror(e)));
      }
      done += static_cast<uint64_t>(r);
    }
    return Ok();
  }

 private:
  int fd_;
  std::string path_;
};

class BufferSource final : public McapReader::Source {
 public:
  explicit BufferSource(std::span<const uint8_t> bytes) : bytes_(bytes.begin(), bytes.end()) {}
  Status Read(uint64_t offset, uint64_t n, std::vector<uint8_t>* out) override {
    if (offset > bytes_.size() || n > bytes_.size() - offset) {
      return MakeError(ErrorCode::kIoError, "read of " + std::to_string(n) + " bytes at " + std::to_string(offset) +
                                                " is past the end of a " + std::to_string(bytes_.size()) + "-byte buffer");
    }
    out->assign(bytes_.begin() + static_cast<std::ptrdiff_t>(offset),
                bytes_.begin() + static_cast<std::ptrdiff_t>(offset + n));
    return Ok();
  }

 private:
  std::vector<uint8_t> bytes_;
};

uint64_t Le64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t{p[i]} << (8 * i);
  return v;
}

uint32_t Le32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t{p[i]} << (8 * i);
  return v;
}

Error ProtocolError(uint64_t offset, const std::string& what) {
  return MakeError(ErrorCode::kProtocolError, "MCAP byte " + std::to_string(offset) + ": " + what);
}

}  // namespace

McapReader::McapReader(std::unique_ptr<Source> source, uint64_t size, const McapReaderOptions& options)
    : source_(std::move(source)), size_(size), options_(options) {}

McapReader::~McapReader() = default;

Expected<std::unique_ptr<McapReader>> McapReader::Open(const std::string& path, const McapReaderOptions& options) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    const ErrorCode code = e == ENOENT ? ErrorCode::kNotFound
                           : (e == EACCES || e == EPERM) ? ErrorCode::kPermissionDenied
                                                         : ErrorCode::kIoError;
    return MakeError(code, "cannot open MCAP file " + path + ": " + std::strerror(e));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return MakeError(ErrorCode::kIoError, "cannot stat " + path + ": " + std::strerror(e));
  }
  auto source = std::make_unique<FdSource>(fd, path);
  return std::unique_ptr<McapReader>(new McapReader(std::move(source), static_cast<uint64_t>(st.st_size), options));
}

std::unique_ptr<McapReader> McapReader::FromBytes(std::span<const uint8_t> bytes, const McapReaderOptions& options) {
  return std::unique_ptr<McapReader>(new McapReader(std::make_unique<BufferSource>(bytes), bytes.size(), options));
}

Status McapReader::ReadRecordAt(uint64_t offset, uint8_t expected_opcode, uint64_t max_length,
                                std::vector<uint8_t>* content) {
  if (offset > size_ || size_ - offset < kRecordPrefixBytes) {
    return ProtocolError(offset, OpcodeName(expected_opcode) + " record offset lies past the end of the " +
                                     std::to_string(size_) + "-byte file");
  }
  std::vector<uint8_t> prefix;
  HPT_TRY(source_->Read(offset, kRecordPrefixBytes, &prefix));
  if (prefix[0] != expected_opcode) {
    return ProtocolError(offset, "expected a " + OpcodeName(expected_opcode) + " record, found opcode " +
                                     OpcodeName(prefix[0]));
  }
  const uint64_t length = Le64(prefix.data() + 1);
  const uint64_t remaining = size_ - offset - kRecordPrefixBytes;
  if (length > remaining || length > max_length || length > options_.max_record_bytes) {
    return ProtocolError(offset, OpcodeName(expected_opcode) + " record declares content length " +
                                     std::to_string(length) + " but " + std::to_string(remaining) +
                                     " bytes remain in the file (limit " +
                                     std::to_string(std::min(max_length, options_.max_record_bytes)) + ")");
  }
  return source_->Read(offset + kRecordPrefixBytes, length, content);
}

Expected<Summary> McapReader::ReadSummary() {
  if (summary_) return *summary_;
  const uint64_t min_size = 8 + kRecordPrefixBytes + kFooterAndMagicBytes;
  if (size_ < min_size) {
    return ProtocolError(0, "file of " + std::to_string(size_) + " bytes is shorter than the smallest MCAP file (" +
                                std::to_string(min_size) + ")");
  }
  std::vector<uint8_t> buf;
  HPT_TRY(source_->Read(0, 8, &buf));
  if (!std::equal(buf.begin(), buf.end(), std::begin(kMcapMagic))) return ProtocolError(0, "no leading MCAP magic");
  HPT_TRY(source_->Read(size_ - 8, 8, &buf));
  if (!std::equal(buf.begin(), buf.end(), std::begin(kMcapMagic))) {
    return ProtocolError(size_ - 8, "no trailing MCAP magic: the file is incomplete (recover it with "
                                    "`hpt_mcap_tool recover`)");
  }
  Summary s;
  std::vector<uint8_t> content;
  HPT_TRY(ReadRecordAt(8, static_cast<uint8_t>(Opcode::kHeader), options_.max_record_bytes, &content));
  HPT_ASSIGN_OR_RETURN(s.header, internal::DecodeHeader(content));

  const uint64_t footer_at = size_ - kFooterAndMagicBytes;
  HPT_TRY(ReadRecordAt(footer_at, static_cast<uint8_t>(Opcode::kFooter), kFooterContentBytes, &content));
  if (content.size() != kFooterContentBytes) {
    return ProtocolError(footer_at, "Footer content is " + std::to_string(content.size()) + " bytes, not 20");
  }
  HPT_ASSIGN_OR_RETURN(s.footer, internal::DecodeFooter(content));
  if (s.footer.summary_start == 0) return MakeError(ErrorCode::kNotFound, "the file has no summary section");
  if (s.footer.summary_start < 8 || s.footer.summary_start > footer_at) {
    return ProtocolError(footer_at, "Footer summary_start " + std::to_string(s.footer.summary_start) +
                                        " lies outside [8, " + std::to_string(footer_at) + "]");
  }
  if (s.footer.summary_offset_start != 0 &&
      (s.footer.summary_offset_start < s.footer.summary_start || s.footer.summary_offset_start > footer_at)) {
    return ProtocolError(footer_at, "Footer summary_offset_start " + std::to_string(s.footer.summary_offset_start) +
                                        " lies outside the summary section");
  }
  const uint64_t summary_bytes = footer_at - s.footer.summary_start;
  if (summary_bytes > options_.max_record_bytes) {
    return ProtocolError(s.footer.summary_start, "summary section of " + std::to_string(summary_bytes) +
                                                     " bytes exceeds the reader's limit");
  }
  std::vector<uint8_t> summary;
  HPT_TRY(source_->Read(s.footer.summary_start, summary_bytes, &summary));
  if (s.footer.summary_crc != 0) {
    std::vector<uint8_t> footer_head;
    HPT_TRY(source_->Read(footer_at, kRecordPrefixBytes + 16, &footer_head));
    Crc32 crc;
    crc.Update(summary);
    crc.Update(footer_head);
    if (crc.value() != s.footer.summary_crc) {
      return ProtocolError(s.footer.summary_start, "summary CRC " + std::to_string(crc.value()) +
                                                       " does not match the Footer's " +
                                                       std::to_string(s.footer.summary_crc));
    }
  }
  size_t pos = 0;
  while (pos < summary.size()) {
    const uint64_t at = s.footer.summary_start + pos;
    if (summary.size() - pos < kRecordPrefixBytes) return ProtocolError(at, "truncated record in the summary");
    const uint8_t op = summary[pos];
    const uint64_t len = Le64(summary.data() + pos + 1);
    if (len > summary.size() - pos - kRecordPrefixBytes) {
      return ProtocolError(at, OpcodeName(op) + " record in the summary declares length " + std::to_string(len) +
                                   " past the Footer");
    }
    const std::span<const uint8_t> c(summary.data() + pos + kRecordPrefixBytes, static_cast<size_t>(len));
    auto wrap = [&](const Error& e) { return ProtocolError(at, e.message); };
    switch (static_cast<Opcode>(op)) {
      case Opcode::kSchema: {
        auto r = internal::DecodeSchema(c);
        if (!r) return wrap(r.error());
        if (r->id != 0) s.schemas[r->id] = std::move(*r);
        break;
      }
      case Opcode::kChannel: {
        auto r = internal::DecodeChannel(c);
        if (!r) return wrap(r.error());
        s.channels[r->id] = std::move(*r);
        break;
      }
      case Opcode::kStatistics: {
        auto r = internal::DecodeStatistics(c);
        if (!r) return wrap(r.error());
        s.statistics = std::move(*r);
        break;
      }
      case Opcode::kChunkIndex: {
        auto r = internal::DecodeChunkIndex(c);
        if (!r) return wrap(r.error());
        s.chunk_indexes.push_back(std::move(*r));
        break;
      }
      case Opcode::kAttachmentIndex: {
        auto r = internal::DecodeAttachmentIndex(c);
        if (!r) return wrap(r.error());
        s.attachment_indexes.push_back(std::move(*r));
        break;
      }
      case Opcode::kMetadataIndex: {
        auto r = internal::DecodeMetadataIndex(c);
        if (!r) return wrap(r.error());
        s.metadata_indexes.push_back(std::move(*r));
        break;
      }
      case Opcode::kSummaryOffset: {
        auto r = internal::DecodeSummaryOffset(c);
        if (!r) return wrap(r.error());
        s.summary_offsets.push_back(*r);
        break;
      }
      default:
        break;  // other and unknown records in the summary are skipped, as the spec asks
    }
    pos += static_cast<size_t>(kRecordPrefixBytes + len);
  }
  for (const auto& [id, ch] : s.channels) {
    if (ch.schema_id != 0 && s.schemas.count(ch.schema_id) == 0) {
      return ProtocolError(s.footer.summary_start, "summary Channel " + std::to_string(id) + " ('" + ch.topic +
                                                       "') refers to schema " + std::to_string(ch.schema_id) +
                                                       ", which the summary lacks");
    }
  }
  summary_ = s;
  return s;
}

Status McapReader::LoadChunk(const ChunkIndex& index, std::vector<uint8_t>* records) {
  std::vector<uint8_t> content;
  HPT_TRY(ReadRecordAt(index.chunk_start_offset, static_cast<uint8_t>(Opcode::kChunk), options_.max_record_bytes,
                       &content));
  auto chunk = internal::DecodeChunk(content);
  if (!chunk) return ProtocolError(index.chunk_start_offset, chunk.error().message);
  if (chunk->uncompressed_size > options_.max_record_bytes) {
    return ProtocolError(index.chunk_start_offset, "Chunk declares " + std::to_string(chunk->uncompressed_size) +
                                                       " uncompressed bytes, above the reader's limit");
  }
  if (const Status d = internal::Decompress(chunk->compression, chunk->records, chunk->uncompressed_size, records);
      !d) {
    return ProtocolError(index.chunk_start_offset, "Chunk: " + d.error().message);
  }
  if (chunk->uncompressed_crc != 0) {
    const uint32_t crc = ComputeCrc32(*records);
    if (crc != chunk->uncompressed_crc) {
      return ProtocolError(index.chunk_start_offset, "Chunk CRC " + std::to_string(crc) + " does not match the stored " +
                                                         std::to_string(chunk->uncompressed_crc));
    }
  }
  return Ok();
}

Status McapReader::ReadIndexed(const ReadFilter& filter, const MessageCallback& callback) {
  HPT_ASSIGN_OR_RETURN(const Summary& s, ReadSummary());
  if (s.chunk_indexes.empty() && (!s.statistics || s.statistics->message_count != 0)) {
    return MakeError(ErrorCode::kNotFound, "the summary has no chunk indexes");
  }
  // Every wanted message as (log_time, chunk, offset inside the chunk's records).
  struct Entry {
    uint64_t log_time;
    size_t chunk;
    uint64_t offset;
  };
  std::vector<Entry> entries;
  std::vector<uint8_t> content;
  std::vector<uint8_t> records;
  for (size_t ci = 0; ci < s.chunk_indexes.size(); ++ci) {
    const ChunkIndex& idx = s.chunk_indexes[ci];
    if (idx.message_end_time < filter.start_ns || idx.message_start_time >= filter.end_ns) continue;
    if (!idx.message_index_offsets.empty()) {
      for (const auto& [channel_id, mi_offset] : idx.message_index_offsets) {
        auto ch = s.channels.find(channel_id);
        if (ch == s.channels.end()) {
          return ProtocolError(idx.chunk_start_offset, "chunk index names channel " + std::to_string(channel_id) +
                                                           ", which the summary lacks");
        }
        if (!filter.Accepts(ch->second, filter.start_ns)) continue;  // topic check only
        HPT_TRY(ReadRecordAt(mi_offset, static_cast<uint8_t>(Opcode::kMessageIndex), options_.max_record_bytes,
                             &content));
        uint16_t id = 0;
        auto list = internal::DecodeMessageIndex(content, &id);
        if (!list) return ProtocolError(mi_offset, list.error().message);
        if (id != channel_id) {
          return ProtocolError(mi_offset, "MessageIndex is for channel " + std::to_string(id) + ", the chunk index says " +
                                              std::to_string(channel_id));
        }
        for (const auto& [t, off] : *list) {
          if (t >= filter.start_ns && t < filter.end_ns) entries.push_back({t, ci, off});
        }
      }
    } else {
      // No message index: find the messages by walking the chunk.
      HPT_TRY(LoadChunk(idx, &records));
      size_t pos = 0;
      while (records.size() - pos >= kRecordPrefixBytes) {
        const uint64_t len = Le64(records.data() + pos + 1);
        if (len > records.size() - pos - kRecordPrefixBytes) break;
        if (records[pos] == static_cast<uint8_t>(Opcode::kMessage)) {
          auto m = internal::DecodeMessage({records.data() + pos + kRecordPrefixBytes, static_cast<size_t>(len)});
          auto ch = m ? s.channels.find(m->channel_id) : s.channels.end();
          if (ch != s.channels.end() && filter.Accepts(ch->second, m->log_time)) entries.push_back({m->log_time, ci, pos});
        }
        pos += static_cast<size_t>(kRecordPrefixBytes + len);
      }
    }
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    if (a.log_time != b.log_time) return a.log_time < b.log_time;
    if (a.chunk != b.chunk) return a.chunk < b.chunk;
    return a.offset < b.offset;
  });

  // A small cache of decompressed chunks: entries come roughly in chunk order.
  std::list<std::pair<size_t, std::vector<uint8_t>>> cache;
  constexpr size_t kCacheChunks = 4;
  for (const Entry& e : entries) {
    auto it = std::find_if(cache.begin(), cache.end(), [&](const auto& c) { return c.first == e.chunk; });
    if (it == cache.end()) {
      std::vector<uint8_t> r;
      HPT_TRY(LoadChunk(s.chunk_indexes[e.chunk], &r));
      cache.emplace_front(e.chunk, std::move(r));
      if (cache.size() > kCacheChunks) cache.pop_back();
      it = cache.begin();
    } else if (it != cache.begin()) {
      cache.splice(cache.begin(), cache, it);
      it = cache.begin();
    }
    const std::vector<uint8_t>& r = it->second;
    const uint64_t chunk_at = s.chunk_indexes[e.chunk].chunk_start_offset;
    if (e.offset > r.size() || r.size() - e.offset < kRecordPrefixBytes ||
        r[static_cast<size_t>(e.offset)] != static_cast<uint8_t>(Opcode::kMessage)) {
      return ProtocolError(chunk_at, "message index points at records offset " + std::to_string(e.offset) +
                                         ", where no Message record starts");
    }
    const uint64_t len = Le64(r.data() + e.offset + 1);
    if (len > r.size() - e.offset - kRecordPrefixBytes) {
      return ProtocolError(chunk_at, "Message at records offset " + std::to_string(e.offset) + " declares length " +
                                         std::to_string(len) + " past the end of its chunk");
    }
    auto m = internal::DecodeMessage({r.data() + e.offset + kRecordPrefixBytes, static_cast<size_t>(len)});
    if (!m) return ProtocolError(chunk_at, m.error().message);
    auto ch = s.channels.find(m->channel_id);
    if (ch == s.channels.end()) {
      return ProtocolError(chunk_at, "Message on channel " + std::to_string(m->channel_id) + ", which the summary lacks");
    }
    if (!filter.Accepts(ch->second, m->log_time)) continue;
    auto sc = s.schemas.find(ch->second.schema_id);
    MessageView v{&ch->second, sc == s.schemas.end() ? nullptr : &sc->second, m->sequence, m->log_time,
                  m->publish_time, m->data, chunk_at};
    if (!callback(v)) break;
  }
  return Ok();
}

Expected<LinearScan> McapReader::ReadLinear(const ReadFilter& filter, const MessageCallback& callback) {
  LinearScan scan;
  auto problem = [&](uint64_t at, std::string what) {
    ++scan.problem_count;
    if (scan.problems.size() < options_.max_problems_kept) scan.problems.push_back({at, std::move(what)});
  };
  std::vector<uint8_t> buf;
  if (size_ < 8) {
    problem(0, "file of " + std::to_string(size_) + " bytes holds no MCAP magic");
    return scan;
  }
  HPT_TRY(source_->Read(0, 8, &buf));
  if (!std::equal(buf.begin(), buf.end(), std::begin(kMcapMagic))) {
    problem(0, "no leading MCAP magic: not an MCAP file");
    return scan;
  }
  Crc32 data_crc;
  data_crc.Update(buf);
  scan.valid_end = 8;
  bool stop = false;

  auto deliver = [&](const internal::MessageRecordView& m, uint64_t at, const std::string& where) {
    auto ch = scan.channels.find(m.channel_id);
    if (ch == scan.channels.end()) {
      problem(at, where + "Message on channel " + std::to_string(m.channel_id) + ", which no earlier Channel defines");
      return;
    }
    if (!filter.Accepts(ch->second, m.log_time)) return;
    ++scan.messages;
    auto sc = scan.schemas.find(ch->second.schema_id);
    MessageView v{&ch->second, sc == scan.schemas.end() ? nullptr : &sc->second, m.sequence, m.log_time,
                  m.publish_time, m.data, at};
    if (!callback(v)) stop = true;
  };
  auto on_schema = [&](std::span<const uint8_t> c, uint64_t at, const std::string& where) {
    auto r = internal::DecodeSchema(c);
    if (!r) return problem(at, where + r.error().message);
    if (r->id == 0) return problem(at, where + "Schema with id 0 ignored");
    scan.schemas[r->id] = std::move(*r);
  };
  auto on_channel = [&](std::span<const uint8_t> c, uint64_t at, const std::string& where) {
    auto r = internal::DecodeChannel(c);
    if (!r) return problem(at, where + r.error().message);
    scan.channels[r->id] = std::move(*r);
  };

  uint64_t pos = 8;
  bool in_summary = false;
  std::vector<uint8_t> records;
  while (pos < size_ && !stop) {
    if (size_ - pos < kRecordPrefixBytes) {
      problem(pos, "file ends " + std::to_string(size_ - pos) + " bytes into a record prefix: cut short");
      break;
    }
    std::vector<uint8_t> prefix;
    HPT_TRY(source_->Read(pos, kRecordPrefixBytes, &prefix));
    const uint8_t op = prefix[0];
    const uint64_t len = Le64(prefix.data() + 1);
    const uint64_t remaining = size_ - pos - kRecordPrefixBytes;
    if (len > remaining) {
      problem(pos, OpcodeName(op) + " record declares content length " + std::to_string(len) + " but only " +
                       std::to_string(remaining) + " bytes remain: bad record length or file cut short");
      if (op == static_cast<uint8_t>(Opcode::kChunk)) ++scan.chunks_bad;
      break;
    }
    if (len > options_.max_record_bytes) {
      problem(pos, OpcodeName(op) + " record of " + std::to_string(len) + " bytes exceeds the reader's limit");
      break;
    }
    if (op == static_cast<uint8_t>(Opcode::kFooter)) {
      if (pos + kFooterAndMagicBytes == size_ && len == kFooterContentBytes) {
        HPT_TRY(source_->Read(size_ - 8, 8, &buf));
        scan.footer_seen = std::equal(buf.begin(), buf.end(), std::begin(kMcapMagic));
        if (!scan.footer_seen) problem(size_ - 8, "no trailing MCAP magic after the Footer");
      } else {
        problem(pos, "Footer record is not at the end of the file");
      }
      if (scan.footer_seen) scan.valid_end = size_;
      break;
    }
    std::vector<uint8_t> content;
    HPT_TRY(source_->Read(pos + kRecordPrefixBytes, len, &content));
    const std::span<const uint8_t> c(content);
    const uint64_t at = pos;
    bool well_formed = true;
    if (!in_summary) {
      switch (static_cast<Opcode>(op)) {
        case Opcode::kHeader: {
          auto h = internal::DecodeHeader(c);
          if (!h) { problem(at, h.error().message); well_formed = false; }
          else if (at != 8) problem(at, "Header record after the start of the file");
          else scan.header = std::move(*h);
          break;
        }
        case Opcode::kSchema: on_schema(c, at, ""); break;
        case Opcode::kChannel: on_channel(c, at, ""); break;
        case Opcode::kMessage: {
          auto m = internal::DecodeMessage(c);
          if (!m) { problem(at, m.error().message); well_formed = false; }
          else deliver(*m, at, "");
          break;
        }
        case Opcode::kChunk: {
          auto chunk = internal::DecodeChunk(c);
          if (!chunk) {
            problem(at, chunk.error().message);
            ++scan.chunks_bad;
            well_formed = false;
            break;
          }
          if (chunk->uncompressed_size > options_.max_record_bytes) {
            problem(at, "Chunk declares " + std::to_string(chunk->uncompressed_size) +
                            " uncompressed bytes, above the reader's limit");
            ++scan.chunks_bad;
            break;
          }
          if (const Status d = internal::Decompress(chunk->compression, chunk->records, chunk->uncompressed_size, &records);
              !d) {
            problem(at, "Chunk: " + d.error().message);
            ++scan.chunks_bad;
            break;
          }
          if (chunk->uncompressed_crc != 0) {
            ++scan.chunk_crcs_checked;
            const uint32_t crc = ComputeCrc32(records);
            if (crc != chunk->uncompressed_crc) {
              problem(at, "Chunk CRC " + std::to_string(crc) + " does not match the stored " +
                              std::to_string(chunk->uncompressed_crc) + ": chunk skipped");
              ++scan.chunks_bad;
              ++scan.crc_mismatches;
              break;
            }
          }
          bool chunk_ok = true;
          size_t rp = 0;
          while (rp < records.size() && !stop) {
            const std::string where = "in Chunk, records offset " + std::to_string(rp) + ": ";
            if (records.size() - rp < kRecordPrefixBytes) {
              problem(at, where + "truncated record prefix");
              chunk_ok = false;
              break;
            }
            const uint8_t iop = records[rp];
            const uint64_t ilen = Le64(records.data() + rp + 1);
            if (ilen > records.size() - rp - kRecordPrefixBytes) {
              problem(at, where + OpcodeName(iop) + " record declares length " + std::to_string(ilen) +
                              " past the end of its chunk: bad record length");
              chunk_ok = false;
              break;
            }
            const std::span<const uint8_t> ic(records.data() + rp + kRecordPrefixBytes, static_cast<size_t>(ilen));
            switch (static_cast<Opcode>(iop)) {
              case Opcode::kSchema: on_schema(ic, at, where); break;
              case Opcode::kChannel: on_channel(ic, at, where); break;
              case Opcode::kMessage: {
                auto m = internal::DecodeMessage(ic);
                if (!m) { problem(at, where + m.error().message); chunk_ok = false; }
                else deliver(*m, at, where);
                break;
              }
              default:
                ++scan.unknown_records;
                problem(at, where + "record with opcode " + OpcodeName(iop) + " is not allowed in a chunk: skipped");
                break;
            }
            rp += static_cast<size_t>(kRecordPrefixBytes + ilen);
          }
          chunk_ok ? ++scan.chunks_ok : ++scan.chunks_bad;
          break;
        }
        case Opcode::kMessageIndex: {
          uint16_t id = 0;
          auto r = internal::DecodeMessageIndex(c, &id);
          if (!r) problem(at, r.error().message);
          break;
        }
        case Opcode::kAttachment: {
          // The stored CRC is the content's last 4 bytes, over all before it (0 = none);
          // DecodeAttachment compares it too and fails on a mismatch.
          const uint32_t stored = c.size() >= 4 ? Le32(c.data() + c.size() - 4) : 0;
          if (stored != 0) {
            ++scan.attachment_crcs_checked;
            if (ComputeCrc32(c.first(c.size() - 4)) != stored) ++scan.crc_mismatches;
          }
          auto a = internal::DecodeAttachment(c);
          if (!a) {
            problem(at, a.error().message);
          } else {
            scan.attachments.push_back(std::move(*a));
          }
          break;
        }
        case Opcode::kMetadata: {
          auto m = internal::DecodeMetadata(c);
          if (!m) problem(at, m.error().message);
          else scan.metadata.push_back(std::move(*m));
          break;
        }
        case Opcode::kDataEnd: {
          scan.data_end_seen = true;
          in_summary = true;
          auto crc = internal::DecodeDataEnd(c);
          if (!crc) {
            problem(at, crc.error().message);
          } else if (*crc != 0) {
            scan.data_crc_checked = true;
            scan.data_crc_ok = *crc == data_crc.value();
            if (!scan.data_crc_ok) {
              ++scan.crc_mismatches;
              problem(at, "data section CRC " + std::to_string(data_crc.value()) + " does not match DataEnd's " +
                              std::to_string(*crc));
            }
          }
          break;
        }
        case Opcode::kChunkIndex:
        case Opcode::kAttachmentIndex:
        case Opcode::kStatistics:
        case Opcode::kMetadataIndex:
        case Opcode::kSummaryOffset:
          problem(at, OpcodeName(op) + " record in the data section: skipped");
          break;
        default:
          ++scan.unknown_records;
          problem(at, "unknown opcode " + OpcodeName(op) + " with " + std::to_string(len) + " content bytes: skipped");
          break;
      }
      data_crc.Update(prefix);
      data_crc.Update(content);
    }
    if (well_formed) scan.valid_end = pos + kRecordPrefixBytes + len;
    pos += kRecordPrefixBytes + len;
  }
  if (!stop && !scan.footer_seen && pos >= size_) problem(size_, "file ends without a Footer: cut short");
  if (!scan.header) problem(8, "no Header record at byte 8");
  return scan;
}

Status McapReader::ReadMessages(const ReadFilter& filter, const MessageCallback& callback, bool* used_index,
                                std::vector<Problem>* problems) {
  auto s = ReadSummary();
  if (s && (!s->chunk_indexes.empty() || (s->statistics && s->statistics->message_count == 0))) {
    if (used_index) *used_index = true;
    return ReadIndexed(filter, callback);
  }
  if (used_index) *used_index = false;
  if (problems && !s) problems->push_back({0, "summary not used: " + s.error().message});
  HPT_ASSIGN_OR_RETURN(LinearScan scan, ReadLinear(filter, callback));
  if (problems) problems->insert(problems->end(), scan.problems.begin(), scan.problems.end());
  return Ok();
}

Expected<Attachment> McapReader::ReadAttachment(const AttachmentIndex& index) {
  std::vector<uint8_t> content;
  HPT_TRY(ReadRecordAt(index.offset, static_cast<uint8_t>(Opcode::kAttachment), options_.max_record_bytes, &content));
  auto a = internal::DecodeAttachment(content);
  if (!a) return ProtocolError(index.offset, a.error().message);
  return a;
}

Expected<Metadata> McapReader::ReadMetadata(const MetadataIndex& index) {
  std::vector<uint8_t> content;
  HPT_TRY(ReadRecordAt(index.offset, static_cast<uint8_t>(Opcode::kMetadata), options_.max_record_bytes, &content));
  auto m = internal::DecodeMetadata(content);
  if (!m) return ProtocolError(index.offset, m.error().message);
  return m;
}

}  // namespace hpt::recorder
