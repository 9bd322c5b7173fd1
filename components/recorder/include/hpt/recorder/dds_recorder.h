#pragma once
/// @file
/// The recorder's DDS shell: subscribes to HumanPT topics with raw (serialized) readers and feeds
/// their CDR payloads to a SessionRecorder.
///
/// Inputs: every topic a remote writer announces (discovery) that passes the allow/deny patterns,
/// or the listed topics of topics.h; each is read with the writer's reliability and durability
/// (a transient-local path is received whole) and recorded with its type's IDL schema, or without
/// schema (and a warning) when the type is not a HumanPT type. Commands: msg::RecorderCommand on
/// topics::kRecorderCommand (kRecorderStart with an optional output path, kRecorderStop,
/// kRecorderSplit). Outputs: MCAP files; nothing is published.
/// Threads: Fast DDS listener threads only copy payloads into the bounded queue (SessionRecorder);
/// subscriptions are created and commands executed in Poll(), on the caller's thread.
/// The command topic itself is read by the typed command reader (a raw reader of the same type in
/// the same participant would share its type registration) and recorded re-serialized with Fast
/// CDR as Fast DDS 2.9 serializes it (without the transport's trailing alignment padding).

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"
#include "hpt/msg/system.h"
#include "hpt/recorder/session_recorder.h"
#include "hpt/recorder/topic_filter.h"

namespace hpt::recorder {

/// Settings of the DDS recorder (apps/record's config file).
struct DdsRecorderConfig {
  /// Files, compression, queue, rotation.
  SessionRecorderConfig recorder;
  /// Topic patterns to record (fnmatch); the default takes every HumanPT topic.
  std::vector<std::string> allow = {"hpt/*"};
  /// Topic patterns never to record.
  std::vector<std::string> deny;
  /// Topic names of topics.h to subscribe to at once, whether or not a writer is discovered.
  std::vector<std::string> topics;
  /// Subscribe to every discovered writer's topic that passes allow/deny.
  bool discover = true;
  /// Start recording at once; otherwise wait for kRecorderStart.
  bool start_immediately = true;
  /// Appended to every topic name (tests isolate themselves this way); "" in production.
  std::string topic_suffix;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("recorder", &recorder);
    a->Visit("allow", &allow);
    a->Visit("deny", &deny);
    a->Visit("topics", &topics);
    a->Visit("discover", &discover);
    a->Visit("start_immediately", &start_immediately);
    a->Visit("topic_suffix", &topic_suffix);
  }
  /// Every bad field by name (unknown names in `topics` included). Errors: kInvalidConfig.
  Status Validate() const;
};

/// Records DDS topics into MCAP files. Create() validates and never returns a half-built object.
class DdsRecorder {
 public:
  /// Errors: kInvalidConfig; the first file's creation error when start_immediately.
  static Expected<std::unique_ptr<DdsRecorder>> Create(std::shared_ptr<framework::Participant> participant,
                                                       const DdsRecorderConfig& config, SessionInfo session);
  ~DdsRecorder();
  DdsRecorder(const DdsRecorder&) = delete;
  DdsRecorder& operator=(const DdsRecorder&) = delete;

  /// Starts a session (a no-op when recording). `output_path` overrides the config's.
  Status Start(const std::string& output_path = "");
  /// Ends the session: drains the queue and closes the file. Returns the session's write error.
  Status Stop();
  /// Closes the current file and continues in the next.
  void Split();
  /// Creates subscriptions for newly discovered topics and executes received commands. Call it
  /// regularly (apps: every 100 ms). Returns warnings produced since the last call.
  std::vector<std::string> Poll();
  bool recording() const;
  /// Live counts of the current (or last) session.
  RecorderStats stats() const;
  /// Topics subscribed so far (with suffix).
  std::vector<std::string> subscribed_topics() const;
  /// Files written by every session so far.
  std::vector<std::string> files() const;

 private:
  struct Subscription {
    std::string topic;
    std::string type_name;
    QosDescription qos;
    std::unique_ptr<framework::RawSubscriber> reader;
    bool typed = false;  // the command topic: read by the typed command reader, re-serialized
    std::optional<SessionRecorder::TopicId> id;  // in the current session
  };
  DdsRecorder(std::shared_ptr<framework::Participant> participant, DdsRecorderConfig config, SessionInfo session);
  Status Subscribe(const std::string& topic, const std::string& type_name, const QosDescription& qos);
  void OnSample(size_t index, std::span<const uint8_t> cdr, const framework::SampleMeta& meta);
  void OnCommand(const msg::RecorderCommand& command, const framework::SampleMeta& meta);

  std::shared_ptr<framework::Participant> participant_;
  const DdsRecorderConfig config_;
  const SessionInfo session_info_;
  TopicFilter filter_;

  mutable std::mutex mutex_;  // guards session_, subs_ ids, pending_, commands_, warnings_
  std::shared_ptr<SessionRecorder> session_;
  std::optional<RecorderStats> last_stats_;
  std::vector<std::unique_ptr<Subscription>> subs_;
  std::deque<framework::DiscoveredEndpoint> pending_;
  std::deque<std::pair<uint32_t, std::string>> commands_;
  std::vector<std::string> warnings_;
  std::vector<std::string> files_;
  std::unique_ptr<framework::Subscriber<msg::RecorderCommand>> command_reader_;
};

}  // namespace hpt::recorder
