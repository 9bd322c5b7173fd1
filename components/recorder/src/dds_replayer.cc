#include "hpt/recorder/dds_replayer.h"

#include <chrono>
#include <thread>

#include "hpt/recorder/topic_filter.h"

namespace hpt::recorder {

Status DdsReplayerConfig::Validate() const {
  ConfigProblems p;
  p.Merge("player", player.Validate());
  p.Check(wait_for_readers >= 0 && wait_for_readers <= 1000, "wait_for_readers",
          ValueToString(wait_for_readers) + " must be in [0, 1000]");
  p.Check(wait_s >= 0.0 && wait_s <= 600.0, "wait_s", ValueToString(wait_s) + " must be in [0, 600]");
  return p.ToStatus("DdsReplayerConfig");
}

Expected<std::unique_ptr<DdsReplayer>> DdsReplayer::Create(std::shared_ptr<framework::Participant> participant,
                                                           const std::string& path, const DdsReplayerConfig& config,
                                                           const Clock& clock) {
  HPT_TRY(config.Validate());
  HPT_DEMAND(participant != nullptr, "DdsReplayer needs a participant");
  std::unique_ptr<DdsReplayer> r(new DdsReplayer());
  r->participant_ = participant;
  r->config_ = config;
  HPT_ASSIGN_OR_RETURN(r->reader_, McapReader::Open(path));
  std::map<uint16_t, Channel> channels;
  std::map<uint16_t, Schema> schemas;
  if (auto s = r->reader_->ReadSummary()) {
    channels = s->channels;
    schemas = s->schemas;
  } else {
    HPT_ASSIGN_OR_RETURN(LinearScan scan, r->reader_->ReadLinear({}, [](const MessageView&) { return true; }));
    channels = scan.channels;
    schemas = scan.schemas;
  }
  const TopicFilter filter{config.player.allow, config.player.deny};
  for (const auto& [id, ch] : channels) {
    if (!filter.Accepts(ch.topic) || r->writers_.count(ch.topic)) continue;
    std::string type_name;
    if (auto t = ch.metadata.find("dds_type"); t != ch.metadata.end()) {
      type_name = t->second;
    } else if (auto sc = schemas.find(ch.schema_id); sc != schemas.end()) {
      type_name = sc->second.name;
    }
    if (type_name.empty()) {
      return MakeError(ErrorCode::kInvalidArgument, path + ": channel '" + ch.topic +
                                                        "' names no DDS type (no dds_type metadata, no schema)");
    }
    QosDescription q{true, false, 64};
    if (auto m = ch.metadata.find("qos"); m != ch.metadata.end()) {
      auto parsed = QosDescription::Parse(m->second);
      if (parsed) q = *parsed;
    }
    framework::RawQos rq;
    rq.reliable = q.reliable;
    rq.transient_local = q.transient_local;
    rq.depth = q.depth;
    Writer w{ch.topic + config.topic_suffix, type_name, nullptr};
    HPT_ASSIGN_OR_RETURN(w.publisher, framework::RawPublisher::Create(participant, w.topic, type_name, rq));
    r->writers_.emplace(ch.topic, std::move(w));
  }
  // Let discovery see the domain's endpoints, then compare types.
  if (config.wait_s > 0.0) participant->WaitForParticipants(1, SecondsToNs(std::min(config.wait_s, 1.0)));
  HPT_TRY(r->CheckDomainTypes());
  HPT_ASSIGN_OR_RETURN(r->player_, Player::Create(r->reader_.get(), config.player, clock, [p = r.get()](const MessageView& m) -> Status {
                         auto w = p->writers_.find(m.channel->topic);
                         if (w == p->writers_.end()) return Ok();
                         const Status s = w->second.publisher->Publish(m.data);
                         if (!s) {
                           return MakeError(s.error().code, "publishing on " + w->second.topic + ": " + s.error().message);
                         }
                         return Ok();
                       }));
  return r;
}

DdsReplayer::~DdsReplayer() = default;

Status DdsReplayer::CheckDomainTypes() const {
  for (const auto& e : participant_->DiscoveredEndpoints()) {
    for (const auto& [recorded, w] : writers_) {
      if (e.topic_name == w.topic && e.type_name != w.type_name) {
        return MakeError(ErrorCode::kInvalidArgument,
                         "topic '" + w.topic + "' carries type " + e.type_name + " on this domain (" +
                             (e.is_writer ? "a writer" : "a reader") + " of participant '" + e.participant_name +
                             "'), but the recording has " + w.type_name + ": not replayed");
      }
    }
  }
  return Ok();
}

Status DdsReplayer::Run() {
  if (config_.wait_for_readers > 0) {
    for (const auto& [recorded, w] : writers_) {
      if (!w.publisher->WaitForMatch(config_.wait_for_readers, SecondsToNs(config_.wait_s))) {
        return MakeError(ErrorCode::kTimeout, "topic '" + w.topic + "': " + std::to_string(config_.wait_for_readers) +
                                                  " readers did not match within " + ValueToString(config_.wait_s) + " s");
      }
    }
  }
  HPT_TRY(CheckDomainTypes());
  return player_->Run();
}

std::vector<std::string> DdsReplayer::topics() const {
  std::vector<std::string> t;
  for (const auto& [recorded, w] : writers_) t.push_back(w.topic);
  return t;
}

}  // namespace hpt::recorder
