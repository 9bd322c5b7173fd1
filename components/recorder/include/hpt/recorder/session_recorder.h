#pragma once
/// @file
/// The recorder's core, without DDS: topics are registered, samples are offered from any thread
/// (the DDS listener threads in apps/record), queued in a bounded queue and written by one writer
/// thread into MCAP files, rotated by size or duration.
///
/// Offer() never blocks on the disk: it copies the payload into a recycled buffer and returns at
/// once; when the queue is full (bytes or messages) the sample is dropped and counted per topic,
/// never silently. The writer thread stores each topic's schema (the embedded IDL of its type,
/// encoding "omgidl") and a channel (encoding "cdr", metadata "dds_type" and "qos") in every file,
/// the session Metadata record ("hpt.session") and one Attachment per calibration file at the
/// start of every file. A write error (full disk) stops writing: the file keeps every complete
/// chunk (recover it with `hpt_mcap_tool recover`), later offers are dropped and counted, and
/// stats() and Stop() report the error.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/recorder/mcap_format.h"
#include "hpt/recorder/mcap_writer.h"

namespace hpt::recorder {

/// Config names: "none", "lz4", "zstd".
std::span<const EnumName<Compression>> EnumNames(Compression);
/// Config names: "none", "every_chunk", "on_close".
std::span<const EnumName<FsyncPolicy>> EnumNames(FsyncPolicy);

/// Settings of a SessionRecorder (the `recorder` section of apps/record's config).
struct SessionRecorderConfig {
  /// Output file. With rotation the files are <stem>_000.mcap, <stem>_001.mcap, ... beside it.
  std::string output_path = "session.mcap";
  /// Chunk compression.
  Compression compression = Compression::kZstd;
  /// Codec level (zstd -7..19, lz4 0..12).
  int compression_level = 1;
  /// Uncompressed bytes per chunk, [4096, 1 GiB]: what a crash can lose at most.
  uint64_t chunk_size_bytes = 4u << 20;
  /// When written bytes are forced to disk.
  FsyncPolicy fsync = FsyncPolicy::kOnClose;
  /// Queue bound in payload bytes, >= 1 MiB (256 MiB holds ~0.8 s of VGA frames at 1000 fps).
  uint64_t queue_capacity_bytes = 256u << 20;
  /// Queue bound in messages, >= 1.
  uint64_t queue_capacity_messages = 16384;
  /// Start a new file when the current one reaches this many bytes; 0 = never.
  uint64_t rotate_bytes = 0;
  /// Start a new file when its messages span this many seconds of log time; 0 = never.
  double rotate_duration_s = 0.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("output_path", &output_path);
    a->Visit("compression", &compression);
    a->Visit("compression_level", &compression_level);
    a->Visit("chunk_size_bytes", &chunk_size_bytes);
    a->Visit("fsync", &fsync);
    a->Visit("queue_capacity_bytes", &queue_capacity_bytes);
    a->Visit("queue_capacity_messages", &queue_capacity_messages);
    a->Visit("rotate_bytes", &rotate_bytes);
    a->Visit("rotate_duration_s", &rotate_duration_s);
  }
  /// Every out-of-range field, by name. Errors: kInvalidConfig.
  Status Validate() const;
  /// The writer options these settings imply.
  McapWriterOptions WriterOptions() const;
};

/// What goes at the start of every file of a session.
struct SessionInfo {
  /// The "hpt.session" Metadata: e.g. start_time_utc, host, hpt_version, fastdds_version,
  /// calibration_files (comma-separated paths).
  std::map<std::string, std::string> metadata;
  /// One per calibration file (name = its path, media type "application/yaml").
  std::vector<Attachment> attachments;
};

/// Live counts of one topic.
struct TopicCounts {
  std::string topic;
  std::string type_name;
  bool has_schema = false;   ///< the type's IDL was found (else recorded without schema)
  uint64_t received = 0;     ///< offered
  uint64_t written = 0;      ///< handed to the MCAP writer
  uint64_t dropped = 0;      ///< refused: queue full, recorder failed or stopped
  uint64_t bytes = 0;        ///< payload bytes written
};

/// A snapshot of the recorder.
struct RecorderStats {
  std::vector<TopicCounts> topics;
  uint64_t queued_messages = 0;
  uint64_t queued_bytes = 0;
  uint64_t files_started = 0;
  std::string current_file;
  std::optional<Error> error;  ///< the first write error, if any
  uint64_t total_dropped() const;
  uint64_t total_written() const;
};

/// Records offered samples into MCAP files on its own writer thread. Thread-safe.
class SessionRecorder {
 public:
  using TopicId = uint32_t;

  /// Validates `config`, opens the first file and starts the writer thread.
  /// Errors: kInvalidConfig (field named), the file's creation error.
  static Expected<std::unique_ptr<SessionRecorder>> Create(const SessionRecorderConfig& config, SessionInfo session);
  /// Stops (draining the queue) if Stop() was not called.
  ~SessionRecorder();
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  /// Registers a topic. A type without embedded IDL is recorded without a schema (`warning` then
  /// says so). Registering the same topic and type again returns the same id.
  /// Errors: kInvalidArgument when the topic is already registered with another type.
  Expected<TopicId> AddTopic(const std::string& topic, const std::string& type_name, const std::string& qos,
                             std::string* warning = nullptr);

  /// Queues one CDR payload (with its encapsulation header); `log_time_ns` (reception) and
  /// `publish_time_ns` (source timestamp) are wall-clock ns. Never blocks on I/O. Returns false
  /// when the sample was dropped (and counted).
  bool Offer(TopicId topic, uint64_t log_time_ns, uint64_t publish_time_ns, std::span<const uint8_t> cdr);

  /// Closes the current file after the samples queued so far and starts the next one.
  void Split();

  /// Writes everything queued, closes the file and joins the writer thread. Returns the first
  /// write error, if any. Later offers are dropped. Idempotent.
  Status Stop();

  /// Waits until the queue is empty (or `timeout_ns` passes); true when it is.
  bool WaitUntilDrained(int64_t timeout_ns);

  /// Live counts.
  RecorderStats stats() const;

  /// Paths of every file started so far.
  std::vector<std::string> files() const;

 private:
  struct Topic {
    std::string name;
    std::string type_name;
    std::string qos;
    std::string schema;  // IDL text, empty when unknown
    std::atomic<uint64_t> received{0};
    std::atomic<uint64_t> written{0};
    std::atomic<uint64_t> dropped{0};
    std::atomic<uint64_t> bytes{0};
  };
  struct Item {
    TopicId topic = 0;
    uint64_t log_time = 0;
    uint64_t publish_time = 0;
    std::vector<uint8_t> data;
    bool split = false;  // a marker: rotate here
  };

  SessionRecorder(SessionRecorderConfig config, SessionInfo session);
  void Run();
  Status OpenFile();
  Status WriteItem(Item& item);
  std::string NextPath();

  const SessionRecorderConfig config_;
  const SessionInfo session_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::condition_variable drained_cv_;
  std::deque<Item> queue_;
  std::vector<std::vector<uint8_t>> free_buffers_;
  uint64_t queued_bytes_ = 0;
  bool stopping_ = false;
  bool writing_ = false;  // the writer holds items outside the queue
  std::vector<std::unique_ptr<Topic>> topics_;
  std::optional<Error> error_;
  std::vector<std::string> files_;

  // Writer-thread state.
  std::unique_ptr<McapWriter> writer_;
  std::map<TopicId, uint16_t> channels_;  // topic -> channel id in the current file
  std::optional<uint64_t> file_first_log_time_;
  std::thread thread_;
  bool stopped_ = false;
  Status stop_status_ = Ok();
};

}  // namespace hpt::recorder
