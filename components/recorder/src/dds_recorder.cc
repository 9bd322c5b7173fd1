#include "hpt/recorder/dds_recorder.h"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <algorithm>

namespace hpt::recorder {

namespace {

const framework::TopicInfo* FindKnownTopic(const std::string& name) {
  for (const auto& t : framework::AllTopics()) {
    if (t.topic.name == name) return &t;
  }
  return nullptr;
}

QosDescription FromRaw(const framework::RawQos& q) { return {q.reliable, q.transient_local, q.depth}; }

// Smallest KEEP_LAST depth of a recording reader (32 VGA frames are 10 MB).
constexpr int kMinRecordingDepth = 32;

// The CDR of a command as the generated PubSubType serializes it: DDS_CDR, encapsulation header.
std::vector<uint8_t> SerializeCommand(const msg::RecorderCommand& c) {
  std::vector<uint8_t> buf(msg::RecorderCommand::getCdrSerializedSize(c) + 4 + 8);
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(buf.data()), buf.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  c.serialize(ser);
  buf.resize(ser.getSerializedDataLength());
  return buf;
}

}  // namespace

Status DdsRecorderConfig::Validate() const {
  ConfigProblems p;
  p.Merge("recorder", recorder.Validate());
  for (size_t i = 0; i < topics.size(); ++i) {
    p.Check(FindKnownTopic(topics[i]) != nullptr, "topics[" + std::to_string(i) + "]",
            "'" + topics[i] + "' is not a topic of topics.h");
  }
  p.Check(discover || !topics.empty(), "discover", "false with an empty topic list records nothing");
  return p.ToStatus("DdsRecorderConfig");
}

DdsRecorder::DdsRecorder(std::shared_ptr<framework::Participant> participant, DdsRecorderConfig config,
                         SessionInfo session)
    : participant_(std::move(participant)), config_(std::move(config)), session_info_(std::move(session)),
      filter_{config_.allow, config_.deny} {}

Expected<std::unique_ptr<DdsRecorder>> DdsRecorder::Create(std::shared_ptr<framework::Participant> participant,
                                                           const DdsRecorderConfig& config, SessionInfo session) {
  HPT_TRY(config.Validate());
  HPT_DEMAND(participant != nullptr, "DdsRecorder needs a participant");
  std::unique_ptr<DdsRecorder> r(new DdsRecorder(participant, config, std::move(session)));
  const framework::Topic command_topic = framework::topics::kRecorderCommand.WithSuffix(config.topic_suffix);
  {
    auto sub = std::make_unique<Subscription>();
    sub->topic = command_topic.name;
    sub->type_name = "hpt::msg::RecorderCommand";
    sub->qos = FromRaw(framework::RawQos::FromKind(command_topic.qos));
    sub->typed = true;
    r->subs_.push_back(std::move(sub));
  }
  HPT_ASSIGN_OR_RETURN(r->command_reader_,
                       participant->CreateSubscriber<msg::RecorderCommand>(
                           command_topic, [p = r.get()](const msg::RecorderCommand& c, const framework::SampleMeta& m) {
                             p->OnCommand(c, m);
                           }));
  for (const std::string& name : config.topics) {
    const framework::TopicInfo* t = FindKnownTopic(name);
    HPT_TRY(r->Subscribe(name + config.topic_suffix, t->type_name, FromRaw(framework::RawQos::FromKind(t->topic.qos))));
  }
  if (config.start_immediately) HPT_TRY(r->Start());
  if (config.discover) {
    participant->SetEndpointObserver([p = r.get()](const framework::DiscoveredEndpoint& e) {
      if (!e.is_writer) return;
      std::lock_guard lock(p->mutex_);
      p->pending_.push_back(e);
    });
  }
  return r;
}

DdsRecorder::~DdsRecorder() {
  if (config_.discover) participant_->SetEndpointObserver([](const framework::DiscoveredEndpoint&) {});
  // Readers go first (each waits for its running handler), without holding the mutex a handler needs.
  std::vector<std::unique_ptr<framework::RawSubscriber>> readers;
  {
    std::lock_guard lock(mutex_);
    for (auto& s : subs_) readers.push_back(std::move(s->reader));
  }
  readers.clear();
  command_reader_.reset();
  (void)Stop();
}

Status DdsRecorder::Subscribe(const std::string& topic, const std::string& type_name, const QosDescription& qos) {
  size_t index = 0;
  {
    std::lock_guard lock(mutex_);
    for (const auto& s : subs_) {
      if (s->topic == topic) return Ok();
    }
    auto sub = std::make_unique<Subscription>();
    sub->topic = topic;
    sub->type_name = type_name;
    sub->qos = qos;
    if (session_) {
      std::string warning;
      auto id = session_->AddTopic(topic, type_name, qos.ToString(), &warning);
      if (id) sub->id = *id;
      if (!warning.empty()) warnings_.push_back(warning);
    }
    index = subs_.size();
    subs_.push_back(std::move(sub));
  }
  framework::RawQos rq;
  rq.reliable = qos.reliable;
  rq.transient_local = qos.transient_local;
  rq.depth = qos.depth;
  auto reader = framework::RawSubscriber::Create(
      participant_, topic, type_name, rq,
      [this, index](std::span<const uint8_t> cdr, const framework::SampleMeta& meta) { OnSample(index, cdr, meta); });
  std::lock_guard lock(mutex_);
  if (!reader) {
    warnings_.push_back("topic '" + topic + "' (" + type_name + ") not recorded: " + reader.error().message);
    return reader.error();
  }
  subs_[index]->reader = std::move(*reader);
  return Ok();
}

void DdsRecorder::OnCommand(const msg::RecorderCommand& command, const framework::SampleMeta& meta) {
  std::shared_ptr<SessionRecorder> session;
  std::optional<SessionRecorder::TopicId> id;
  {
    std::lock_guard lock(mutex_);
    commands_.emplace_back(command.command(), command.argument().to_string());
    for (const auto& s : subs_) {
      if (s->typed && filter_.Accepts(s->topic)) id = s->id;
    }
    session = session_;
  }
  if (!session || !id) return;
  const auto log_time = static_cast<uint64_t>(meta.reception_timestamp_ns);
  const auto publish_time = meta.source_timestamp_ns > 0 ? static_cast<uint64_t>(meta.source_timestamp_ns) : log_time;
  session->Offer(*id, log_time, publish_time, SerializeCommand(command));
}

void DdsRecorder::OnSample(size_t index, std::span<const uint8_t> cdr, const framework::SampleMeta& meta) {
  std::shared_ptr<SessionRecorder> session;
  SessionRecorder::TopicId id = 0;
  {
    std::lock_guard lock(mutex_);
    if (!session_ || !subs_[index]->id) return;
    session = session_;
    id = *subs_[index]->id;
  }
  const auto log_time = static_cast<uint64_t>(meta.reception_timestamp_ns);
  const auto publish_time = meta.source_timestamp_ns > 0 ? static_cast<uint64_t>(meta.source_timestamp_ns) : log_time;
  session->Offer(id, log_time, publish_time, cdr);
}

Status DdsRecorder::Start(const std::string& output_path) {
  std::lock_guard lock(mutex_);
  if (session_) return Ok();
  SessionRecorderConfig cfg = config_.recorder;
  if (!output_path.empty()) cfg.output_path = output_path;
  HPT_ASSIGN_OR_RETURN(auto session, SessionRecorder::Create(cfg, session_info_));
  session_ = std::move(session);
  for (auto& s : subs_) {
    if (s->typed && !filter_.Accepts(s->topic)) continue;
    std::string warning;
    auto id = session_->AddTopic(s->topic, s->type_name, s->qos.ToString(), &warning);
    s->id = id ? std::optional<SessionRecorder::TopicId>(*id) : std::nullopt;
    if (!warning.empty()) warnings_.push_back(warning);
  }
  return Ok();
}

Status DdsRecorder::Stop() {
  std::shared_ptr<SessionRecorder> session;
  {
    std::lock_guard lock(mutex_);
    session.swap(session_);
    for (auto& s : subs_) s->id.reset();
  }
  if (!session) return Ok();
  const Status s = session->Stop();  // handlers holding a copy finish their Offer first
  std::lock_guard lock(mutex_);
  last_stats_ = session->stats();
  for (const auto& f : session->files()) files_.push_back(f);
  return s;
}

void DdsRecorder::Split() {
  std::lock_guard lock(mutex_);
  if (session_) session_->Split();
}

std::vector<std::string> DdsRecorder::Poll() {
  std::deque<framework::DiscoveredEndpoint> found;
  std::deque<std::pair<uint32_t, std::string>> commands;
  {
    std::lock_guard lock(mutex_);
    found.swap(pending_);
    commands.swap(commands_);
  }
  const std::string command_topic = framework::topics::kRecorderCommand.name + config_.topic_suffix;
  for (const auto& e : found) {
    if (!filter_.Accepts(e.topic_name)) continue;
    if (!config_.topic_suffix.empty() &&
        (e.topic_name.size() < config_.topic_suffix.size() ||
         e.topic_name.compare(e.topic_name.size() - config_.topic_suffix.size(), std::string::npos,
                              config_.topic_suffix) != 0)) {
      continue;  // another test's topic
    }
    // The writer's reliability and durability; a deeper history than the topic's own, so that a
    // listener thread delayed by a busy CPU does not lose samples a component would not need.
    QosDescription q{e.reliable, e.transient_local, 64};
    const std::string base = config_.topic_suffix.empty()
                                 ? e.topic_name
                                 : e.topic_name.substr(0, e.topic_name.size() - config_.topic_suffix.size());
    if (const framework::TopicInfo* t = FindKnownTopic(base)) {
      q.depth = std::max(framework::RawQos::FromKind(t->topic.qos).depth, kMinRecordingDepth);
    }
    (void)Subscribe(e.topic_name, e.type_name, q);  // a failure is kept as a warning
  }
  for (const auto& [command, argument] : commands) {
    Status s = Ok();
    if (command == msg::kRecorderStart) {
      s = Start(argument);
    } else if (command == msg::kRecorderStop) {
      s = Stop();
    } else if (command == msg::kRecorderSplit) {
      Split();
    } else {
      s = MakeError(ErrorCode::kInvalidArgument, "unknown recorder command " + std::to_string(command));
    }
    if (!s) {
      std::lock_guard lock(mutex_);
      warnings_.push_back("command " + std::to_string(command) + " on " + command_topic + ": " + s.error().message);
    }
  }
  std::lock_guard lock(mutex_);
  std::vector<std::string> w;
  w.swap(warnings_);
  return w;
}

bool DdsRecorder::recording() const {
  std::lock_guard lock(mutex_);
  return session_ != nullptr;
}

RecorderStats DdsRecorder::stats() const {
  std::shared_ptr<SessionRecorder> session;
  {
    std::lock_guard lock(mutex_);
    if (!session_) return last_stats_.value_or(RecorderStats{});
    session = session_;
  }
  return session->stats();
}

std::vector<std::string> DdsRecorder::subscribed_topics() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> t;
  for (const auto& s : subs_) {
    if (s->reader || (s->typed && filter_.Accepts(s->topic))) t.push_back(s->topic);
  }
  return t;
}

std::vector<std::string> DdsRecorder::files() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> f = files_;
  if (session_) {
    for (const auto& x : session_->files()) f.push_back(x);
  }
  return f;
}

}  // namespace hpt::recorder
