#include "hpt/recorder/session_recorder.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "hpt/recorder/idl_schema.h"

namespace hpt::recorder {

namespace {
constexpr EnumName<Compression> kCompressionNames[] = {
    {Compression::kNone, "none"}, {Compression::kLz4, "lz4"}, {Compression::kZstd, "zstd"}};
constexpr EnumName<FsyncPolicy> kFsyncNames[] = {
    {FsyncPolicy::kNone, "none"}, {FsyncPolicy::kEveryChunk, "every_chunk"}, {FsyncPolicy::kOnClose, "on_close"}};
constexpr size_t kMaxFreeBuffers = 64;
}  // namespace

std::span<const EnumName<Compression>> EnumNames(Compression) { return kCompressionNames; }
std::span<const EnumName<FsyncPolicy>> EnumNames(FsyncPolicy) { return kFsyncNames; }

Status SessionRecorderConfig::Validate() const {
  ConfigProblems p;
  p.Check(!output_path.empty(), "output_path", "must not be empty");
  p.Merge("writer", WriterOptions().Validate());
  p.Check(queue_capacity_bytes >= (1u << 20), "queue_capacity_bytes",
          ValueToString(queue_capacity_bytes) + " must be >= 1048576");
  p.Check(queue_capacity_messages >= 1, "queue_capacity_messages", ValueToString(queue_capacity_messages) + " must be >= 1");
  p.Check(rotate_bytes == 0 || rotate_bytes >= chunk_size_bytes, "rotate_bytes",
          ValueToString(rotate_bytes) + " must be 0 (never) or >= chunk_size_bytes");
  p.Check(rotate_duration_s >= 0.0, "rotate_duration_s", ValueToString(rotate_duration_s) + " must be >= 0");
  return p.ToStatus("SessionRecorderConfig");
}

McapWriterOptions SessionRecorderConfig::WriterOptions() const {
  McapWriterOptions o;
  o.compression = compression;
  o.compression_level = compression_level;
  o.chunk_size_bytes = chunk_size_bytes;
  o.fsync = fsync;
  return o;
}

uint64_t RecorderStats::total_dropped() const {
  uint64_t n = 0;
  for (const auto& t : topics) n += t.dropped;
  return n;
}

uint64_t RecorderStats::total_written() const {
  uint64_t n = 0;
  for (const auto& t : topics) n += t.written;
  return n;
}

SessionRecorder::SessionRecorder(SessionRecorderConfig config, SessionInfo session)
    : config_(std::move(config)), session_(std::move(session)) {}

Expected<std::unique_ptr<SessionRecorder>> SessionRecorder::Create(const SessionRecorderConfig& config,
                                                                   SessionInfo session) {
  HPT_TRY(config.Validate());
  std::unique_ptr<SessionRecorder> r(new SessionRecorder(config, std::move(session)));
  HPT_TRY(r->OpenFile());
  r->thread_ = std::thread([p = r.get()] { p->Run(); });
  return r;
}

SessionRecorder::~SessionRecorder() {
  const Status s = Stop();
  if (!s) std::fprintf(stderr, "hpt_recorder: %s\n", s.error().message.c_str());
}

std::string SessionRecorder::NextPath() {
  const bool rotating = config_.rotate_bytes > 0 || config_.rotate_duration_s > 0.0;
  if (!rotating && files_.empty()) return config_.output_path;
  const std::filesystem::path base(config_.output_path);
  char index[16];
  std::snprintf(index, sizeof index, "_%03zu", files_.size());
  return (base.parent_path() / (base.stem().string() + index + base.extension().string())).string();
}

Status SessionRecorder::OpenFile() {
  const std::string path = NextPath();
  HPT_ASSIGN_OR_RETURN(writer_, McapWriter::Create(path, config_.WriterOptions()));
  {
    std::lock_guard lock(mutex_);
    files_.push_back(path);
  }
  channels_.clear();
  file_first_log_time_.reset();
  Metadata m{"hpt.session", session_.metadata};
  m.metadata["file_index"] = std::to_string(files_.size() - 1);
  HPT_TRY(writer_->AddMetadata(m));
  for (const Attachment& a : session_.attachments) HPT_TRY(writer_->AddAttachment(a));
  return Ok();
}

Expected<SessionRecorder::TopicId> SessionRecorder::AddTopic(const std::string& topic, const std::string& type_name,
                                                              const std::string& qos, std::string* warning) {
  std::lock_guard lock(mutex_);
  for (size_t i = 0; i < topics_.size(); ++i) {
    if (topics_[i]->name != topic) continue;
    if (topics_[i]->type_name == type_name) return static_cast<TopicId>(i);
    return MakeError(ErrorCode::kInvalidArgument, "topic '" + topic + "' is recorded with type " +
                                                      topics_[i]->type_name + ", not " + type_name);
  }
  auto t = std::make_unique<Topic>();
  t->name = topic;
  t->type_name = type_name;
  t->qos = qos;
  auto idl = IdlSchemaFor(type_name);
  if (idl) {
    t->schema = std::move(*idl);
  } else if (warning) {
    *warning = "topic '" + topic + "': " + idl.error().message + "; recorded without schema";
  }
  topics_.push_back(std::move(t));
  return static_cast<TopicId>(topics_.size() - 1);
}

bool SessionRecorder::Offer(TopicId topic, uint64_t log_time_ns, uint64_t publish_time_ns,
                            std::span<const uint8_t> cdr) {
  std::unique_lock lock(mutex_);
  if (topic >= topics_.size()) return false;
  Topic& t = *topics_[topic];
  t.received.fetch_add(1, std::memory_order_relaxed);
  if (stopping_ || error_ || queue_.size() >= config_.queue_capacity_messages ||
      queued_bytes_ + cdr.size() > config_.queue_capacity_bytes) {
    t.dropped.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  Item item;
  item.topic = topic;
  item.log_time = log_time_ns;
  item.publish_time = publish_time_ns;
  if (!free_buffers_.empty()) {
    item.data = std::move(free_buffers_.back());
    free_buffers_.pop_back();
  }
  queued_bytes_ += cdr.size();
  lock.unlock();
  item.data.assign(cdr.begin(), cdr.end());  // the copy happens outside the lock
  lock.lock();
  if (stopping_) {  // Stop() began while the payload was copied: the writer may be gone
    queued_bytes_ -= item.data.size();
    t.dropped.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  queue_.push_back(std::move(item));
  lock.unlock();
  cv_.notify_one();
  return true;
}

void SessionRecorder::Split() {
  {
    std::lock_guard lock(mutex_);
    Item marker;
    marker.split = true;
    queue_.push_back(std::move(marker));
  }
  cv_.notify_one();
}

Status SessionRecorder::WriteItem(Item& item) {
  if (item.split) {
    HPT_TRY(writer_->Close());
    return OpenFile();
  }
  const bool by_size = config_.rotate_bytes > 0 && writer_->bytes_written() >= config_.rotate_bytes;
  const bool by_time = config_.rotate_duration_s > 0.0 && file_first_log_time_ &&
                       static_cast<double>(item.log_time - *file_first_log_time_) >= config_.rotate_duration_s * 1e9;
  if (by_size || by_time) {
    HPT_TRY(writer_->Close());
    HPT_TRY(OpenFile());
  }
  if (!file_first_log_time_) file_first_log_time_ = item.log_time;
  Topic* t = nullptr;
  {
    std::lock_guard lock(mutex_);
    t = topics_[item.topic].get();
  }
  auto ch = channels_.find(item.topic);
  if (ch == channels_.end()) {
    uint16_t schema_id = 0;
    if (!t->schema.empty()) {
      HPT_ASSIGN_OR_RETURN(schema_id, writer_->AddSchema(t->type_name, std::string(kSchemaEncodingOmgIdl), t->schema));
    }
    HPT_ASSIGN_OR_RETURN(const uint16_t id, writer_->AddChannel(t->name, std::string(kMessageEncodingCdr), schema_id,
                                                               {{"dds_type", t->type_name}, {"qos", t->qos}}));
    ch = channels_.emplace(item.topic, id).first;
  }
  HPT_TRY(writer_->WriteMessage(ch->second, item.log_time, item.publish_time, item.data));
  t->written.fetch_add(1, std::memory_order_relaxed);
  t->bytes.fetch_add(item.data.size(), std::memory_order_relaxed);
  return Ok();
}

void SessionRecorder::Run() {
  std::deque<Item> batch;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      writing_ = false;
      drained_cv_.notify_all();
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty() && stopping_) return;
      batch.swap(queue_);
      writing_ = true;
    }
    for (Item& item : batch) {
      bool failed = false;
      {
        std::lock_guard lock(mutex_);
        failed = error_.has_value();
      }
      if (!failed) {
        const Status s = WriteItem(item);
        if (!s) {
          std::lock_guard lock(mutex_);
          error_ = s.error();
        }
      }
      if (failed && !item.split) {
        std::lock_guard lock(mutex_);
        topics_[item.topic]->dropped.fetch_add(1, std::memory_order_relaxed);
      }
      std::lock_guard lock(mutex_);
      queued_bytes_ -= item.data.size();
      if (free_buffers_.size() < kMaxFreeBuffers && item.data.capacity() > 0) {
        free_buffers_.push_back(std::move(item.data));
      }
    }
    batch.clear();
  }
}

bool SessionRecorder::WaitUntilDrained(int64_t timeout_ns) {
  std::unique_lock lock(mutex_);
  return drained_cv_.wait_for(lock, std::chrono::nanoseconds(timeout_ns), [&] { return queue_.empty() && !writing_; });
}

Status SessionRecorder::Stop() {
  if (stopped_) return stop_status_;
  stopped_ = true;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
  Status close = writer_ ? writer_->Close() : Ok();
  std::lock_guard lock(mutex_);
  if (error_) {
    stop_status_ = *error_;
  } else if (!close) {
    error_ = close.error();
    stop_status_ = close;
  }
  return stop_status_;
}

RecorderStats SessionRecorder::stats() const {
  std::lock_guard lock(mutex_);
  RecorderStats s;
  for (const auto& t : topics_) {
    s.topics.push_back({t->name, t->type_name, !t->schema.empty(), t->received.load(), t->written.load(),
                        t->dropped.load(), t->bytes.load()});
  }
  s.queued_messages = queue_.size();
  s.queued_bytes = queued_bytes_;
  s.files_started = files_.size();
  s.current_file = files_.empty() ? std::string() : files_.back();
  s.error = error_;
  return s;
}

std::vector<std::string> SessionRecorder::files() const {
  std::lock_guard lock(mutex_);
  return files_;
}

}  // namespace hpt::recorder
