#include "hpt/console/bridge.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "hpt/core/config.h"
#include "hpt/core/time.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/system.h"
#include "hpt/path_store/path.h"
#include "hpt/recorder/idl_schema.h"
#include "hpt/recorder/typed_reading.h"

namespace hpt::console {

using nlohmann::json;
namespace t = framework::topics;

namespace {

const framework::TopicInfo* FindKnownTopic(const std::string& name) {
  for (const auto& info : framework::AllTopics()) {
    if (info.topic.name == name) return &info;
  }
  return nullptr;
}

std::string Base64(const std::uint8_t* data, std::size_t n) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < n; i += 3) {
    const std::uint32_t v = (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < n) {
    std::uint32_t v = std::uint32_t{data[i]} << 16;
    if (i + 1 < n) v |= std::uint32_t{data[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < n ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// Foxglove's Time: the stamp (ns on the sender's monotonic clock) split into sec and nsec.
json Time(std::int64_t ns) {
  if (ns < 0) ns = 0;
  return {{"sec", ns / 1'000'000'000}, {"nsec", ns % 1'000'000'000}};
}

json Color(double r, double g, double b, double a) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

json QuaternionJson(const Eigen::Quaterniond& q) { return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}; }

// A transform of frame `child` in `parent` (X_parent_child, mm) in Foxglove's units (m).
json Transform(std::int64_t stamp_ns, const char* parent, const char* child, const Pose& X) {
  const Eigen::Quaterniond q(X.rotation());
  return {{"timestamp", Time(stamp_ns)},
          {"parent_frame_id", parent},
          {"child_frame_id", child},
          {"translation", {{"x", X.translation().x() / 1000.0}, {"y", X.translation().y() / 1000.0},
                           {"z", X.translation().z() / 1000.0}}},
          {"rotation", QuaternionJson(q)}};
}

// The same from a state vector (mm, deg).
json Transform(std::int64_t stamp_ns, const char* parent, const char* child, const msg::StateVector& v) {
  return Transform(stamp_ns, parent, child, framework::PoseFromMsg(v));
}

json Vector(const msg::StateVector& v) {
  return json::array({v.x_mm(), v.y_mm(), v.z_mm(), v.yaw_deg(), v.pitch_deg(), v.roll_deg()});
}

// A point or a size in mm as Foxglove's Vector3 (m).
json Meters(const Eigen::Vector3d& mm) {
  return {{"x", mm.x() / 1000.0}, {"y", mm.y() / 1000.0}, {"z", mm.z() / 1000.0}};
}

json PoseJson(const Eigen::Vector3d& position_mm, const Eigen::Quaterniond& q) {
  return {{"position", Meters(position_mm)}, {"orientation", QuaternionJson(q)}};
}

// A PathBreak's reason (kBreak*, the values of path_store::BreakReason), if this build knows it.
std::optional<path_store::BreakReason> KnownReason(std::uint32_t reason) {
  if (reason > static_cast<std::uint32_t>(path_store::BreakReason::kReachLimit)) return std::nullopt;
  return static_cast<path_store::BreakReason>(reason);
}

// The reason as path_store's; one this build does not know is written as an operator stop.
path_store::BreakReason ReasonOf(std::uint32_t reason) {
  return KnownReason(reason).value_or(path_store::BreakReason::kOperatorStop);
}

// The reason's file name ("operator_stop", ...), or "reason N".
std::string BreakName(std::uint32_t reason) {
  const auto known = KnownReason(reason);
  return known ? std::string(path_store::BreakReasonName(*known)) : "reason " + std::to_string(reason);
}

json EmptyStrip() {
  return {{"type", 0},  // LINE_STRIP
          {"pose", PoseJson(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity())},
          {"thickness", 2.0},
          {"scale_invariant", true},
          {"points", json::array()},
          {"color", Color(1.0, 0.55, 0.0, 1.0)},
          {"colors", json::array()},
          {"indices", json::array()}};
}

// Minimal JSON Schemas of the derived channels: the fields these messages carry. Foxglove knows
// its well-known schemas by name; the text documents what is sent.
const char* kRawImageSchema =
    R"({"title":"foxglove.RawImage","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"frame_id":{"type":"string"},"width":{"type":"integer"},"height":{"type":"integer"},"encoding":{"type":"string"},"step":{"type":"integer"},"data":{"type":"string","contentEncoding":"base64"}}})";
const char* kImageAnnotationsSchema =
    R"({"title":"foxglove.ImageAnnotations","type":"object","properties":{"circles":{"type":"array"},"points":{"type":"array"},"texts":{"type":"array"}}})";
const char* kFrameTransformsSchema =
    R"({"title":"foxglove.FrameTransforms","type":"object","properties":{"transforms":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object"},"rotation":{"type":"object"}}}}}})";
const char* kSceneUpdateSchema =
    R"({"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array"},"entities":{"type":"array"}}})";
const char* kStateSchema =
    R"({"title":"hpt_console.State","type":"object","description":"hpt_console's summary for its page: mode, TOB, robot, path, image rate, loop latency, dropped frames","properties":{"mode":{"type":"integer"},"mode_name":{"type":"string"},"tob":{"type":"object"},"controller":{"type":"object"},"robot":{"type":"object"},"path_points":{"type":"integer"},"image_fps":{"type":"number"},"image_seq_gaps":{"type":"integer"},"loop_latency_ms":{"type":"object"},"dropped_images":{"type":"integer"},"clock_offset_ns":{"type":"integer","description":"CLOCK_REALTIME minus CLOCK_MONOTONIC of the console's host, ns"},"connections":{"type":"array"}}})";

const char* ModeName(std::uint32_t mode) {
  switch (mode) {
    case msg::kControlIdle: return "idle";
    case msg::kControlTracking: return "tracking";
    case msg::kControlPositionOnly: return "position only";
    case msg::kControlLostHold: return "lost, holding";
    case msg::kControlLostReturn: return "lost, returning";
    case msg::kControlPlayback: return "playback";
    case msg::kControlLinkLost: return "link lost";
    default: return "unknown";
  }
}

// Parameter names (Figure 5's settings).
constexpr const char* kThreshold = "extractor.threshold_dn";
constexpr const char* kInvert = "extractor.invert";
constexpr const char* kMaskLow = "extractor.mask_row_low_px";
constexpr const char* kMaskHigh = "extractor.mask_row_high_px";
constexpr const char* kZ = "pbvs.zcamera_offset_mm";
constexpr const char* kOffsets[6] = {"pbvs.offset_x_mm",   "pbvs.offset_y_mm",     "pbvs.offset_z_mm",
                                     "pbvs.offset_yaw_deg", "pbvs.offset_pitch_deg", "pbvs.offset_roll_deg"};
constexpr const char* kStop = "pbvs.stop_on_current_location";
constexpr const char* kRecord = "path.record";
constexpr const char* kRecordOf = "path.record_of";
constexpr const char* kDelay = "path.recording_delay_cycles";

enum class Owner { kExtractor, kController, kNone };

Owner OwnerOf(const std::string& name) {
  if (name.rfind("extractor.", 0) == 0) return Owner::kExtractor;
  if (name.rfind("pbvs.", 0) == 0 || name.rfind("path.", 0) == 0) return Owner::kController;
  return Owner::kNone;
}

// Checks one requested value; the message names the parameter and the value.
Status CheckParameter(const Parameter& p) {
  auto bad = [&](const std::string& why) {
    return MakeError(ErrorCode::kInvalidArgument, p.name + ": " + p.value.dump() + " " + why);
  };
  auto integer_in = [&](std::int64_t lo, std::int64_t hi) -> Status {
    if (!p.value.is_number() || std::floor(p.value.get<double>()) != p.value.get<double>()) {
      return bad("is not an integer");
    }
    const double v = p.value.get<double>();
    if (v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
      return bad("is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return Ok();
  };
  const std::string& n = p.name;
  if (n == kThreshold) return integer_in(0, 255);
  if (n == kMaskLow || n == kMaskHigh) return integer_in(0, 8192);
  if (n == kDelay) return integer_in(1, 10000);
  if (n == kInvert || n == kStop || n == kRecord) return p.value.is_boolean() ? Ok() : bad("is not a boolean");
  if (n == kRecordOf) {
    return p.value.is_string() && (p.value == "G" || p.value == "P") ? Ok() : bad("is not \"G\" or \"P\"");
  }
  if (n == kZ) {
    if (!p.value.is_number() || !std::isfinite(p.value.get<double>())) return bad("is not a finite number");
    return p.value.get<double>() > 0 ? Ok() : bad("is not above 0 mm");
  }
  for (const char* o : kOffsets) {
    if (n == o) return p.value.is_number() && std::isfinite(p.value.get<double>()) ? Ok() : bad("is not a finite number");
  }
  return MakeError(ErrorCode::kInvalidArgument, "no parameter '" + n + "'");
}

// Service ids.
constexpr std::uint32_t kStartRecording = 1;
constexpr std::uint32_t kStopRecording = 2;
constexpr std::uint32_t kSavePath = 3;
constexpr std::uint32_t kMcapStart = 4;
constexpr std::uint32_t kMcapStop = 5;
constexpr std::uint32_t kPlayBack = 6;

// As recorder::DecodeCdr, into a heap object (for the large image types).
template <typename T>
Expected<std::unique_ptr<T>> DecodeOnHeap(std::span<const std::uint8_t> cdr, const std::string& type_name) {
  std::vector<char> copy(cdr.begin(), cdr.end());
  eprosima::fastcdr::FastBuffer fb(copy.data(), copy.size());
  eprosima::fastcdr::Cdr de(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  auto sample = std::make_unique<T>();
  try {
    de.read_encapsulation();
    sample->deserialize(de);
  } catch (const eprosima::fastcdr::exception::Exception& e) {
    return MakeError(ErrorCode::kProtocolError, "a " + std::to_string(cdr.size()) + "-byte payload is not a valid " +
                                                    type_name + ": " + e.what());
  }
  return sample;
}

}  // namespace

Status BridgeConfig::Validate() const {
  ConfigProblems p;
  p.Check(set_timeout_s > 0 && std::isfinite(set_timeout_s), "set_timeout_s",
          std::to_string(set_timeout_s) + " is not > 0");
  p.Check(!save_directory.empty(), "save_directory", "is empty");
  return p.ToStatus("console bridge config");
}

ConsoleBridge::ConsoleBridge(std::shared_ptr<framework::Participant> participant, BridgeConfig config)
    : participant_(std::move(participant)), config_(std::move(config)), filter_{config_.allow, config_.deny} {}

Expected<std::unique_ptr<ConsoleBridge>> ConsoleBridge::Create(std::shared_ptr<framework::Participant> participant,
                                                               const BridgeConfig& config) {
  HPT_TRY(config.Validate());
  HPT_DEMAND(participant != nullptr, "ConsoleBridge needs a participant");
  std::unique_ptr<ConsoleBridge> b(new ConsoleBridge(participant, config));
  HPT_ASSIGN_OR_RETURN(auto camera, models::PsvsCamera::Create(config.camera));
  HPT_ASSIGN_OR_RETURN(auto tob, models::TobModel::Create(config.tob));
  b->camera_ = camera;
  b->tob_model_ = tob;
  const auto settings = framework::RawQos::FromKind(framework::QosKind::kSettings);
  HPT_ASSIGN_OR_RETURN(b->extractor_request_,
                       framework::RawPublisher::Create(participant, t::kExtractorSettings.name + config.topic_suffix,
                                                       "hpt::msg::ExtractorSettings", settings));
  HPT_ASSIGN_OR_RETURN(b->controller_request_,
                       framework::RawPublisher::Create(participant, t::kControllerSettings.name + config.topic_suffix,
                                                       "hpt::msg::ControllerSettings", settings));
  HPT_ASSIGN_OR_RETURN(b->recorder_command_,
                       framework::RawPublisher::Create(participant, t::kRecorderCommand.name + config.topic_suffix,
                                                       "hpt::msg::RecorderCommand",
                                                       framework::RawQos::FromKind(t::kRecorderCommand.qos)));
  HPT_ASSIGN_OR_RETURN(b->session_command_,
                       framework::RawPublisher::Create(participant, t::kSessionCommand.name + config.topic_suffix,
                                                       "hpt::msg::SessionCommand",
                                                       framework::RawQos::FromKind(t::kSessionCommand.qos)));
  return b;
}

ConsoleBridge::~ConsoleBridge() { Detach(); }

void ConsoleBridge::Attach(ConsoleServer* server) {
  server_ = server;
  auto json_channel = [&](const std::string& topic, const std::string& schema_name, const char* schema,
                          bool latest_only, bool image) {
    Channel c;
    c.topic = topic;
    c.encoding = "json";
    c.schema_name = schema_name;
    c.schema = schema;
    c.schema_encoding = "jsonschema";
    c.latest_only = latest_only;
    c.image = image;
    return server_->AddChannel(c);
  };
  ch_image_ = json_channel("hpt_console/image", "foxglove.RawImage", kRawImageSchema, true, true);
  ch_blobs_ = json_channel("hpt_console/blobs", "foxglove.ImageAnnotations", kImageAnnotationsSchema, false, false);
  ch_frames_ = json_channel("hpt_console/frames", "foxglove.FrameTransforms", kFrameTransformsSchema, false, false);
  // Each scene is the whole path: a newer one makes an unsent one worthless.
  ch_path_ = json_channel("hpt_console/taught_path", "foxglove.SceneUpdate", kSceneUpdateSchema, true, false);
  ch_state_ = json_channel("hpt_console/state", "hpt_console.State", kStateSchema, false, false);
  const std::string trigger_request = R"({"type":"object","properties":{}})";
  const std::string trigger_response =
      R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"}}})";
  server_->SetServices({
      {kStartRecording, "recording/start", "hpt_console/Trigger", trigger_request, trigger_response},
      {kStopRecording, "recording/stop", "hpt_console/Trigger", trigger_request, trigger_response},
      {kSavePath, "path/save", "hpt_console/SavePath",
       R"({"type":"object","properties":{"directory":{"type":"string"}}})", trigger_response},
      {kMcapStart, "mcap/start", "hpt_console/McapStart",
       R"({"type":"object","properties":{"path":{"type":"string"}}})", trigger_response},
      {kMcapStop, "mcap/stop", "hpt_console/Trigger", trigger_request, trigger_response},
      {kPlayBack, "session/play_back", "hpt_console/Trigger", trigger_request, trigger_response},
  });
  participant_->SetEndpointObserver([this](const framework::DiscoveredEndpoint& e) {
    if (!e.is_writer) return;
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.push_back(e);
  });
}

void ConsoleBridge::Detach() {
  participant_->SetEndpointObserver([](const framework::DiscoveredEndpoint&) {});
  std::vector<std::unique_ptr<framework::RawSubscriber>> readers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& f : forwards_) readers.push_back(std::move(f->reader));
  }
  readers.clear();  // each waits for its running handler
}

void ConsoleBridge::Poll() {
  std::deque<framework::DiscoveredEndpoint> found;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    found.swap(pending_);
  }
  for (const auto& e : found) Subscribe(e);
  if (server_ == nullptr) return;
  const std::uint64_t now = static_cast<std::uint64_t>(MonotonicNowNs());
  json state;
  json path_scene;
  bool send_path = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    while (!image_times_ns_.empty() && now - image_times_ns_.front() > 2'000'000'000ull) image_times_ns_.pop_front();
    while (!loop_latency_ms_.empty() && now - loop_latency_ms_.front().first > 60'000'000'000ull) {
      loop_latency_ms_.pop_front();
    }
    std::vector<double> lat;
    for (const auto& [when, ms] : loop_latency_ms_) lat.push_back(ms);
    std::sort(lat.begin(), lat.end());
    auto pct = [&](double q) { return lat[static_cast<std::size_t>(q * static_cast<double>(lat.size() - 1))]; };
    state["mode"] = status_ ? status_->mode() : 0;
    state["mode_name"] = status_ ? ModeName(status_->mode()) : "no controller";
    if (status_) {
      state["controller"] = {{"error_f", status_->error_f()}, {"screw_f", status_->screw_f()},
                             {"saturated", status_->saturated()}};
    }
    if (tob_) {
      state["tob"] = {{"status", tob_->status()}, {"sources_seen", tob_->sources_seen()},
                      {"source_mask", tob_->source_mask()}, {"w_g", Vector(tob_->w_g())}, {"w_p", Vector(tob_->w_p())},
                      {"c_g", Vector(tob_->c_g())}, {"position_sigma_mm", tob_->position_sigma_mm()}};
    }
    if (robot_) {
      state["robot"] = {{"cycle", robot_->cycle()}, {"flags", robot_->flags()},
                        {"missed_cycles", robot_->missed_cycles()}, {"w_f", Vector(robot_->w_f())},
                        {"joints_deg", robot_->joints_deg()}};
    }
    state["path_points"] = path_.size();
    state["images"] = images_;
    state["image_seq_gaps"] = image_seq_gaps_;
    state["image_fps"] = image_times_ns_.size() < 2 ? 0.0
                                                    : static_cast<double>(image_times_ns_.size() - 1) /
                                                          (static_cast<double>(image_times_ns_.back() -
                                                                               image_times_ns_.front()) / 1e9);
    if (!lat.empty()) {
      state["loop_latency_ms"] = {{"p50", pct(0.5)}, {"p99", pct(0.99)}, {"n", lat.size()}};
    }
    state["decode_errors"] = decode_errors_;
    // For the page's image age (capture -> drawn): the images' stamps are this host's monotonic
    // clock, a browser has the wall clock.
    state["clock_offset_ns"] = WallClockOffsetNs();
    if (path_changed_) {
      path_changed_ = false;
      send_path = true;
      path_scene = TaughtPathScene(path_, breaks_);
    }
    std::set<std::uint32_t> segments;
    for (const auto& [index, p] : path_) segments.insert(p.segment());
    state["segments"] = segments.size();
    json breaks = json::array();
    for (const auto& [number, b] : breaks_) {
      breaks.push_back({{"number", number}, {"reason", BreakName(b.reason())}, {"before_index", b.before_index()},
                        {"open", b.open()}, {"start_time_s", b.start_time_s()}, {"end_time_s", b.end_time_s()}});
    }
    state["breaks"] = breaks;
  }
  json conns = json::array();
  for (const auto& c : server_->Connections()) {
    conns.push_back({{"id", c.id}, {"remote", c.remote}, {"controls", c.controls}, {"dropped_images", c.dropped_images},
                     {"sent_messages", c.sent_messages}});
  }
  state["connections"] = conns;
  state["dropped_images"] = server_->total_dropped_images();
  PublishJson(ch_state_, now, state);
  if (send_path) PublishJson(ch_path_, now, path_scene);
}

void ConsoleBridge::Subscribe(const framework::DiscoveredEndpoint& e) {
  if (!filter_.Accepts(e.topic_name)) return;
  const std::string& sfx = config_.topic_suffix;
  if (!sfx.empty() && (e.topic_name.size() < sfx.size() ||
                       e.topic_name.compare(e.topic_name.size() - sfx.size(), std::string::npos, sfx) != 0)) {
    return;  // another test's topic
  }
  const std::string base = e.topic_name.substr(0, e.topic_name.size() - sfx.size());
  Forward* f = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& x : forwards_) {
      if (x->topic == e.topic_name) return;
    }
    forwards_.push_back(std::make_unique<Forward>());
    f = forwards_.back().get();
    f->topic = e.topic_name;
    f->base = base;
    f->type_name = e.type_name;
  }
  Channel c;
  c.topic = base;
  c.encoding = "cdr";
  c.schema_name = e.type_name;
  auto idl = recorder::IdlSchemaFor(e.type_name);
  c.schema = idl ? *idl : "";
  c.schema_encoding = "omgidl";
  c.latest_only = c.image = e.type_name.rfind("hpt::msg::ComplexImage", 0) == 0;
  f->channel = server_->AddChannel(c);
  framework::RawQos q;
  q.reliable = e.reliable;
  q.transient_local = e.transient_local;
  q.depth = 16;
  if (const framework::TopicInfo* known = FindKnownTopic(base)) {
    q.depth = std::max(framework::RawQos::FromKind(known->topic.qos).depth, c.latest_only ? 2 : 16);
  }
  auto reader = framework::RawSubscriber::Create(
      participant_, e.topic_name, e.type_name, q,
      [this, f](std::span<const std::uint8_t> cdr, const framework::SampleMeta& meta) { OnSample(f, cdr, meta); });
  std::lock_guard<std::mutex> lock(mutex_);
  if (!reader) {
    ++decode_errors_;
    last_decode_error_ = "topic '" + e.topic_name + "' not forwarded: " + reader.error().message;
    return;
  }
  f->reader = std::move(*reader);
}

void ConsoleBridge::PublishJson(std::uint32_t channel, std::uint64_t now_ns, const json& j) {
  const std::string text = j.dump();
  server_->Publish(channel, now_ns, std::make_shared<const std::vector<std::uint8_t>>(text.begin(), text.end()));
}

void ConsoleBridge::OnSample(Forward* f, std::span<const std::uint8_t> cdr, const framework::SampleMeta&) {
  const std::uint64_t now = static_cast<std::uint64_t>(MonotonicNowNs());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++f->received;
  }
  if (server_->HasSubscribers(f->channel)) {
    server_->Publish(f->channel, now, std::make_shared<const std::vector<std::uint8_t>>(cdr.begin(), cdr.end()));
  }
  auto fail = [&](const Error& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++decode_errors_;
    last_decode_error_ = f->topic + ": " + e.message;
  };
  const std::string& type = f->type_name;
  const std::string& topic = f->base;
  if (type == "hpt::msg::ComplexImageVga") {
    // 300 KB: decoded on the heap, never in this frame (a handler may run on a thread with a
    // small stack, such as a civetweb worker's when a sample is delivered inside a write).
    auto m = DecodeOnHeap<msg::ComplexImageVga>(cdr, type);
    if (!m) return fail(m.error());
    OnImage(**m, now);
  } else if (type == "hpt::msg::BlobSet") {
    auto m = recorder::DecodeCdr<msg::BlobSet>(cdr, type);
    if (!m) return fail(m.error());
    OnBlobs(*m, now);
  } else if (type == "hpt::msg::TobState") {
    auto m = recorder::DecodeCdr<msg::TobState>(cdr, type);
    if (!m) return fail(m.error());
    OnTob(*m, now);
  } else if (type == "hpt::msg::ExtractorSettings" && topic == t::kExtractorSettingsApplied.name) {
    auto m = recorder::DecodeCdr<msg::ExtractorSettings>(cdr, type);
    if (!m) return fail(m.error());
    OnExtractorApplied(*m);
  } else if (type == "hpt::msg::ControllerSettings" && topic == t::kControllerSettingsApplied.name) {
    auto m = recorder::DecodeCdr<msg::ControllerSettings>(cdr, type);
    if (!m) return fail(m.error());
    OnControllerApplied(*m);
  } else if (type == "hpt::msg::ControllerStatus") {
    auto m = recorder::DecodeCdr<msg::ControllerStatus>(cdr, type);
    if (!m) return fail(m.error());
    std::lock_guard<std::mutex> lock(mutex_);
    status_ = *m;
  } else if (type == "hpt::msg::RobotState") {
    auto m = recorder::DecodeCdr<msg::RobotState>(cdr, type);
    if (!m) return fail(m.error());
    std::lock_guard<std::mutex> lock(mutex_);
    robot_ = *m;
  } else if (type == "hpt::msg::PathPoint") {
    auto m = recorder::DecodeCdr<msg::PathPoint>(cdr, type);
    if (!m) return fail(m.error());
    std::lock_guard<std::mutex> lock(mutex_);
    path_[m->index()] = *m;
    path_changed_ = true;
  } else if (type == "hpt::msg::PathBreak") {
    auto m = recorder::DecodeCdr<msg::PathBreak>(cdr, type);
    if (!m) return fail(m.error());
    std::lock_guard<std::mutex> lock(mutex_);
    breaks_[m->number()] = *m;
    path_changed_ = true;
  } else if (type == "hpt::msg::CorrectionReport") {
    auto m = recorder::DecodeCdr<msg::CorrectionReport>(cdr, type);
    if (!m) return fail(m.error());
    if (m->command_stamp_ns() > 0 && m->header().stamp_ns() >= m->command_stamp_ns()) {
      std::lock_guard<std::mutex> lock(mutex_);
      loop_latency_ms_.emplace_back(now, static_cast<double>(m->header().stamp_ns() - m->command_stamp_ns()) / 1e6);
    }
  }
}

void ConsoleBridge::OnImage(const msg::ComplexImageVga& image, std::uint64_t now_ns) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++images_;
    image_times_ns_.push_back(now_ns);
    const std::uint64_t seq = image.header().seq();
    if (last_image_seq_ && seq > *last_image_seq_ + 1) image_seq_gaps_ += seq - *last_image_seq_ - 1;
    last_image_seq_ = seq;
  }
  if (!server_->HasSubscribers(ch_image_)) return;
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(image.width()) * image.height(),
                                              image.data().size());
  const json j = {{"timestamp", Time(image.header().stamp_ns())},
                  {"frame_id", "C"},
                  {"width", image.width()},
                  {"height", image.height()},
                  {"encoding", "mono8"},
                  {"step", image.width()},
                  {"data", Base64(image.data().data(), n)}};
  PublishJson(ch_image_, now_ns, j);
}

void ConsoleBridge::OnBlobs(const msg::BlobSet& blobs, std::uint64_t now_ns) {
  std::optional<msg::BlobSet> unanswered;
  std::optional<msg::TobState> tob;
  bool now = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++blob_sets_;
    // The tracker answers each blob set with a TOB state of the same stamp; a set still waiting
    // when the next one comes got none (lost, or no tracker): it is annotated without.
    // The two topics have their own readers, so the state may also come first.
    if (pending_blobs_) unanswered = std::move(pending_blobs_);
    pending_blobs_.reset();
    for (const auto& t : recent_tobs_) {
      if (t.header().stamp_ns() == blobs.header().stamp_ns()) tob = t;
    }
    if (tob_seen_ && !tob) {
      pending_blobs_ = blobs;
    } else {
      now = true;  // answered already, or no tracker (yet): no reason to wait
    }
  }
  if (unanswered) PublishBlobs(*unanswered, std::nullopt, now_ns);
  if (now) PublishBlobs(blobs, tob, now_ns);
}

void ConsoleBridge::PublishBlobs(const msg::BlobSet& blobs, const std::optional<msg::TobState>& tob,
                                 std::uint64_t now_ns) {
  if (!server_->HasSubscribers(ch_blobs_)) return;
  std::optional<Eigen::Vector3d> desired;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pbvs_applied_) {
      const auto& c = *pbvs_applied_;
      desired = Eigen::Vector3d(c.offset_mm()[0], c.offset_mm()[1], c.zcamera_offset_mm() + c.offset_mm()[2]);
    }
  }
  PublishJson(ch_blobs_, now_ns, BlobAnnotations(blobs, tob ? &*tob : nullptr, *camera_, *tob_model_, desired));
}

json TaughtPathScene(const std::map<std::uint32_t, msg::PathPoint>& path,
                     const std::map<std::uint32_t, msg::PathBreak>& breaks) {
  json lines = json::array(), spheres = json::array(), texts = json::array(), segments = json::array();
  std::int64_t stamp = 0;
  for (const auto& [index, p] : path) {
    const Eigen::Vector3d at(p.w().x_mm(), p.w().y_mm(), p.w().z_mm());
    if (lines.empty() || segments.back() != p.segment()) lines.push_back(EmptyStrip());
    lines.back()["points"].push_back(Meters(at));
    segments.push_back(p.segment());
    stamp = std::max(stamp, p.header().stamp_ns());
    const Eigen::Matrix3d cov = framework::CovarianceFromMsg(p.cov_w()).topLeftCorner<3, 3>();
    Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
    Eigen::Vector3d diameters_mm = Eigen::Vector3d::Zero();  // unknown: an empty ellipsoid
    if (cov.allFinite() && !cov.isZero(0.0)) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (cov + cov.transpose()));
      const Eigen::Vector3d variances = eig.eigenvalues();  // ascending
      if (eig.info() == Eigen::Success && variances(0) >= -1e-9 * variances(2)) {
        axes = eig.eigenvectors();
        if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
        diameters_mm = 4.0 * variances.cwiseMax(0.0).cwiseSqrt();
      }
    }
    spheres.push_back({{"pose", PoseJson(at, Eigen::Quaterniond(axes))},
                       {"size", Meters(diameters_mm)},
                       {"color", Color(1.0, 0.55, 0.0, 0.3)}});
  }
  for (const auto& [number, b] : breaks) {
    if (path.empty()) break;
    auto after = path.lower_bound(b.before_index());
    const msg::PathPoint& at = after == path.end() ? path.rbegin()->second : after->second;
    texts.push_back({{"pose", PoseJson(Eigen::Vector3d(at.w().x_mm(), at.w().y_mm(), at.w().z_mm()),
                                       Eigen::Quaterniond::Identity())},
                     {"billboard", true},
                     {"font_size", 12.0},
                     {"scale_invariant", true},
                     {"color", Color(0.9, 0.9, 0.9, 1.0)},
                     {"text", "break " + std::to_string(number + 1) + ": " + BreakName(b.reason()) +
                                  (b.open() ? " (open)" : "")}});
  }
  json entity = {{"timestamp", Time(stamp)},
                 {"frame_id", "W"},
                 {"id", "taught_path"},
                 {"lifetime", {{"sec", 0}, {"nsec", 0}}},
                 {"frame_locked", false},
                 {"metadata", json::array({{{"key", "segments"}, {"value", segments.dump()}},
                                           {{"key", "ellipsoids"}, {"value", "2 sigma"}}})},
                 {"arrows", json::array()},
                 {"cubes", json::array()},
                 {"spheres", spheres},
                 {"cylinders", json::array()},
                 {"lines", lines},
                 {"triangles", json::array()},
                 {"texts", texts},
                 {"models", json::array()}};
  return {{"deletions", json::array()}, {"entities", json::array({entity})}};
}

json BlobAnnotations(const msg::BlobSet& blobs, const msg::TobState* tob, const models::PsvsCamera& camera,
                     const models::TobModel& tob_model, const std::optional<Eigen::Vector3d>& desired_C_mm) {
  const auto& b = blobs.blobs();
  std::vector<std::string> label(b.size(), "?");
  std::vector<json> outline(b.size(), Color(0.1, 0.9, 0.2, 1.0));
  std::vector<double> diameter(b.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    diameter[i] = 2.0 * std::sqrt(static_cast<double>(b[i].area_px()) / M_PI) + 6.0;
  }
  // The tracker's identification: A, B, C placed by its pose and projected into both views.
  std::vector<bool> named(b.size(), false);
  if (tob != nullptr && tob->status() == msg::kTobFull) {
    const Pose X_C_G = framework::PoseFromMsg(tob->c_g());
    static const char* kSource[3] = {"A", "B", "C"};
    const json kColour[3] = {Color(1.0, 0.3, 0.3, 1.0), Color(0.3, 1.0, 0.3, 1.0), Color(0.4, 0.6, 1.0, 1.0)};
    struct Candidate {
      double distance;
      std::size_t blob;
      int source;
      bool left;
    };
    std::vector<Candidate> candidates;
    for (int s = 0; s < 3; ++s) {
      const auto px = camera.ProjectDistorted(X_C_G * tob_model.sources_G()[static_cast<std::size_t>(s)]);
      if (!px) continue;
      for (std::size_t i = 0; i < b.size(); ++i) {
        const Eigen::Vector2d at(b[i].u_grey_px(), b[i].v_grey_px());
        const double gate = std::max(5.0, diameter[i]);
        const double dr = (at - px->right_px).norm();
        const double dl = (at - px->left_px).norm();
        if (dr <= gate) candidates.push_back({dr, i, s, false});
        if (dl <= gate) candidates.push_back({dl, i, s, true});
      }
    }
    std::sort(candidates.begin(), candidates.end(),
              [](const Candidate& x, const Candidate& y) { return x.distance < y.distance; });
    bool taken[3][2] = {};
    for (const Candidate& c : candidates) {
      if (named[c.blob] || taken[c.source][c.left ? 1 : 0]) continue;
      named[c.blob] = true;
      taken[c.source][c.left ? 1 : 0] = true;
      label[c.blob] = std::string(kSource[c.source]) + (c.left ? "-L" : "-R");
      outline[c.blob] = kColour[c.source];
    }
  }
  // The rest by scan line: blobs within 3 px of rows are the two views of one source; the view
  // at larger u is the left virtual camera's (docs/architecture.md section 3).
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!named[i]) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return b[x].v_grey_px() < b[y].v_grey_px(); });
  std::vector<bool> used(b.size(), false);
  int pair = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    if (used[i]) continue;
    std::optional<std::size_t> mate;
    for (std::size_t m = k + 1; m < order.size(); ++m) {
      const std::size_t j = order[m];
      if (!used[j] && std::abs(b[j].v_grey_px() - b[i].v_grey_px()) <= 3.0) {
        mate = j;
        break;
      }
    }
    if (!mate) continue;
    used[i] = used[*mate] = true;
    ++pair;
    const bool i_left = b[i].u_grey_px() > b[*mate].u_grey_px();
    label[i] = (i_left ? "L" : "R") + std::to_string(pair);
    label[*mate] = (i_left ? "R" : "L") + std::to_string(pair);
  }
  json circles = json::array();
  json texts = json::array();
  json points = json::array();
  const json ts = Time(blobs.header().stamp_ns());
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double d = diameter[i];
    circles.push_back({{"timestamp", ts}, {"position", {{"x", b[i].u_grey_px()}, {"y", b[i].v_grey_px()}}},
                       {"diameter", d}, {"thickness", 2.0}, {"fill_color", Color(0, 0, 0, 0)},
                       {"outline_color", outline[i]}});
    texts.push_back({{"timestamp", ts}, {"position", {{"x", b[i].u_grey_px() + d / 2 + 2}, {"y", b[i].v_grey_px()}}},
                     {"text", label[i]}, {"font_size", 14.0}, {"text_color", Color(1, 1, 0.2, 1)},
                     {"background_color", Color(0, 0, 0, 0.6)}});
  }
  if (desired_C_mm) {
    if (const auto px = camera.ProjectDistorted(*desired_C_mm)) {
      constexpr double kArm = 8.0;  // px
      for (const auto& [at, name] : {std::pair{px->right_px, "D-R"}, std::pair{px->left_px, "D-L"}}) {
        points.push_back({{"timestamp", ts},
                          {"type", 4},  // LINE_LIST: two segments, a cross
                          {"points", json::array({{{"x", at.x() - kArm}, {"y", at.y()}}, {{"x", at.x() + kArm}, {"y", at.y()}},
                                                  {{"x", at.x()}, {"y", at.y() - kArm}}, {{"x", at.x()}, {"y", at.y() + kArm}}})},
                          {"outline_color", Color(1.0, 0.4, 1.0, 1.0)}, {"outline_colors", json::array()},
                          {"fill_color", Color(0, 0, 0, 0)}, {"thickness", 2.0}});
        texts.push_back({{"timestamp", ts}, {"position", {{"x", at.x() + kArm + 2}, {"y", at.y() - kArm}}},
                         {"text", name}, {"font_size", 12.0}, {"text_color", Color(1.0, 0.4, 1.0, 1.0)},
                         {"background_color", Color(0, 0, 0, 0.6)}});
      }
    }
  }
  return {{"circles", circles}, {"points", points}, {"texts", texts}};
}

void ConsoleBridge::OnTob(const msg::TobState& tob, std::uint64_t now_ns) {
  std::optional<msg::BlobSet> answered;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tob_ = tob;
    tob_seen_ = true;
    recent_tobs_.push_back(tob);
    if (recent_tobs_.size() > 4) recent_tobs_.pop_front();
    if (pending_blobs_ && pending_blobs_->header().stamp_ns() == tob.header().stamp_ns()) {
      answered = std::move(pending_blobs_);
      pending_blobs_.reset();
    }
  }
  if (answered) PublishBlobs(*answered, tob, now_ns);
  if (!server_->HasSubscribers(ch_frames_)) return;
  json transforms = json::array();
  const std::int64_t ts = tob.header().stamp_ns();
  if (tob.status() == msg::kTobFull || tob.status() == msg::kTobPositionOnly) {
    transforms.push_back(Transform(ts, "W", "F", tob.w_f()));
    transforms.push_back(Transform(ts, "W", "G", tob.w_g()));
    transforms.push_back(Transform(ts, "W", "P", tob.w_p()));
  }
  if (tob.status() == msg::kTobFull) {
    // The camera on the flange: X_F_C = X_W_F^-1 X_W_G X_C_G^-1 (the tracker's eq. 8 chain), so
    // that the tree is W -> F -> C.
    const Pose X_F_C = framework::PoseFromMsg(tob.w_f()).inverse() * framework::PoseFromMsg(tob.w_g()) *
                       framework::PoseFromMsg(tob.c_g()).inverse();
    transforms.push_back(Transform(ts, "F", "C", X_F_C));
  }
  if (tob.status() != msg::kTobLost) transforms.push_back(Transform(ts, "C", "G_in_C", tob.c_g()));
  PublishJson(ch_frames_, now_ns, {{"transforms", transforms}});
}

void ConsoleBridge::OnExtractorApplied(const msg::ExtractorSettings& s) {
  std::vector<Parameter> changed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    extractor_applied_ = s;
    for (auto& p : ParametersLocked()) {
      if (OwnerOf(p.name) == Owner::kExtractor) changed.push_back(std::move(p));
    }
  }
  reported_.notify_all();
  if (server_) server_->NotifyParameters(changed);
}

void ConsoleBridge::OnControllerApplied(const msg::ControllerSettings& s) {
  std::vector<Parameter> changed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (s.header().source_id() == msg::kSettingsFromPbvs) {
      pbvs_applied_ = s;
    } else if (s.header().source_id() == msg::kSettingsFromPathStore) {
      store_applied_ = s;
    } else {
      return;
    }
    for (auto& p : ParametersLocked()) {
      if (OwnerOf(p.name) == Owner::kController) changed.push_back(std::move(p));
    }
  }
  reported_.notify_all();
  if (server_) server_->NotifyParameters(changed);
}

std::vector<Parameter> ConsoleBridge::ParametersLocked() const {
  std::vector<Parameter> out;
  if (extractor_applied_) {
    const auto& e = *extractor_applied_;
    out.push_back({kThreshold, e.threshold_dn()});
    out.push_back({kInvert, e.invert()});
    out.push_back({kMaskLow, e.mask_row_low_px()});
    out.push_back({kMaskHigh, e.mask_row_high_px()});
  }
  if (pbvs_applied_) {
    const auto& c = *pbvs_applied_;
    out.push_back({kZ, c.zcamera_offset_mm()});
    for (int i = 0; i < 3; ++i) out.push_back({kOffsets[i], c.offset_mm()[static_cast<std::size_t>(i)]});
    for (int i = 0; i < 3; ++i) out.push_back({kOffsets[3 + i], c.offset_deg()[static_cast<std::size_t>(i)]});
    out.push_back({kStop, c.stop_on_current_location()});
  }
  if (store_applied_) {
    const auto& c = *store_applied_;
    out.push_back({kRecord, c.record()});
    out.push_back({kRecordOf, c.record_of() == msg::kPathOfP ? "P" : "G"});
    out.push_back({kDelay, c.recording_delay_cycles()});
  }
  return out;
}

std::vector<Parameter> ConsoleBridge::GetParameters(const std::vector<std::string>& names) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Parameter> all = ParametersLocked();
  if (names.empty()) return all;
  std::vector<Parameter> out;
  for (const auto& n : names) {
    for (const auto& p : all) {
      if (p.name == n) out.push_back(p);
    }
  }
  return out;
}

Expected<std::vector<Parameter>> ConsoleBridge::SetParameters(const std::vector<Parameter>& parameters) {
  // Every value is checked before anything is requested: one bad value applies nothing.
  std::vector<Parameter> extractor;
  std::vector<Parameter> controller;
  for (const auto& p : parameters) {
    HPT_TRY(CheckParameter(p));
    (OwnerOf(p.name) == Owner::kExtractor ? extractor : controller).push_back(p);
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (!extractor.empty() && !extractor_applied_) {
    return MakeError(ErrorCode::kUnavailable, "the blob extractor has not reported its settings (on " +
                                                  t::kExtractorSettingsApplied.name + config_.topic_suffix + ")");
  }
  if (!controller.empty() && (!pbvs_applied_ || !store_applied_)) {
    return MakeError(ErrorCode::kUnavailable,
                     std::string("the ") + (!pbvs_applied_ ? "PBVS controller" : "path store") +
                         " has not reported its settings (on " + t::kControllerSettingsApplied.name +
                         config_.topic_suffix + ")");
  }
  if (!extractor.empty()) HPT_TRY(RequestExtractor(extractor, lock));
  if (!controller.empty()) HPT_TRY(RequestController(controller, lock));
  std::vector<Parameter> all = ParametersLocked();
  std::vector<Parameter> out;
  for (const auto& p : parameters) {
    for (const auto& a : all) {
      if (a.name == p.name) out.push_back(a);
    }
  }
  return out;
}

Status ConsoleBridge::RequestExtractor(const std::vector<Parameter>& changes, std::unique_lock<std::mutex>& lock) {
  msg::ExtractorSettings r = *extractor_applied_;
  r.header().seq(++extractor_request_seq_);
  r.header().stamp_ns(MonotonicNowNs());
  r.header().source_id(config_.requester_id);
  r.refused("");
  for (const auto& p : changes) {
    if (p.name == kThreshold) r.threshold_dn(p.value.get<std::int32_t>());
    if (p.name == kInvert) r.invert(p.value.get<bool>());
    if (p.name == kMaskLow) r.mask_row_low_px(p.value.get<std::int32_t>());
    if (p.name == kMaskHigh) r.mask_row_high_px(p.value.get<std::int32_t>());
  }
  const std::uint64_t seq = r.header().seq();
  // Published without the lock: with intraprocess delivery the console's own reader of the
  // request topic runs its handler on this thread.
  lock.unlock();
  const Status sent = extractor_request_->Publish(recorder::EncodeCdr(r));
  lock.lock();
  HPT_TRY(sent);
  const bool answered = reported_.wait_for(lock, std::chrono::duration<double>(config_.set_timeout_s), [&] {
    return extractor_applied_ && extractor_applied_->header().seq() == seq;
  });
  if (!answered) {
    return MakeError(ErrorCode::kTimeout, "the blob extractor did not answer request " + std::to_string(seq) +
                                              " within " + std::to_string(config_.set_timeout_s) + " s");
  }
  const std::string refused = extractor_applied_->refused().to_string();
  if (!refused.empty()) return MakeError(ErrorCode::kInvalidArgument, "the blob extractor refused: " + refused);
  return Ok();
}

Status ConsoleBridge::RequestController(const std::vector<Parameter>& changes, std::unique_lock<std::mutex>& lock) {
  msg::ControllerSettings r;
  const auto& pbvs = *pbvs_applied_;
  const auto& store = *store_applied_;
  r.header().seq(++controller_request_seq_);
  r.header().stamp_ns(MonotonicNowNs());
  r.header().source_id(config_.requester_id);
  r.zcamera_offset_mm(pbvs.zcamera_offset_mm());
  r.offset_mm(pbvs.offset_mm());
  r.offset_deg(pbvs.offset_deg());
  r.stop_on_current_location(pbvs.stop_on_current_location());
  r.record(store.record());
  r.record_of(store.record_of());
  r.recording_delay_cycles(store.recording_delay_cycles());
  for (const auto& p : changes) {
    if (p.name == kZ) r.zcamera_offset_mm(p.value.get<double>());
    for (std::size_t i = 0; i < 3; ++i) {
      if (p.name == kOffsets[i]) r.offset_mm()[i] = p.value.get<double>();
      if (p.name == kOffsets[3 + i]) r.offset_deg()[i] = p.value.get<double>();
    }
    if (p.name == kStop) r.stop_on_current_location(p.value.get<bool>());
    if (p.name == kRecord) r.record(p.value.get<bool>());
    if (p.name == kRecordOf) r.record_of(p.value == "P" ? msg::kPathOfP : msg::kPathOfG);
    if (p.name == kDelay) r.recording_delay_cycles(p.value.get<std::uint32_t>());
  }
  const std::uint64_t pbvs_seq = pbvs.header().seq();
  const std::uint64_t store_seq = store.header().seq();
  lock.unlock();  // as in RequestExtractor
  const Status sent = controller_request_->Publish(recorder::EncodeCdr(r));
  lock.lock();
  HPT_TRY(sent);
  const bool answered = reported_.wait_for(lock, std::chrono::duration<double>(config_.set_timeout_s), [&] {
    return pbvs_applied_->header().seq() > pbvs_seq && store_applied_->header().seq() > store_seq;
  });
  if (!answered) {
    return MakeError(ErrorCode::kTimeout, std::string("the ") +
                                              (pbvs_applied_->header().seq() > pbvs_seq ? "path store" : "PBVS controller") +
                                              " did not report its settings within " +
                                              std::to_string(config_.set_timeout_s) + " s");
  }
  // A value that the component did not take is a refusal (e.g. the PBVS controller's limits).
  for (const auto& p : changes) {
    for (const auto& a : ParametersLocked()) {
      if (a.name == p.name && a.value != p.value &&
          !(a.value.is_number() && p.value.is_number() && a.value.get<double>() == p.value.get<double>())) {
        return MakeError(ErrorCode::kInvalidArgument,
                         p.name + ": " + p.value.dump() + " was not applied (in effect: " + a.value.dump() + ")");
      }
    }
  }
  return Ok();
}

Expected<std::string> ConsoleBridge::SavePath(const std::string& directory) {
  path_store::Path path;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (path_.empty()) return MakeError(ErrorCode::kUnavailable, "no path points received (on " + t::kPathPoint.name + ")");
    const std::int64_t origin = path_.begin()->second.header().stamp_ns();
    path.origin_ns = origin;
    path.of = path_.begin()->second.of() == msg::kPathOfP ? path_store::PathOf::kP : path_store::PathOf::kG;
    // A break's times on the saved path's origin (its first vector's stamp).
    auto on_origin = [origin](const msg::PathBreak& b, double t_s) {
      return t_s + static_cast<double>(b.origin_ns() - origin) / 1e9;
    };
    // The break the path store published before the vector of its `index`, if any.
    auto break_before = [&](std::uint32_t index) -> const msg::PathBreak* {
      for (const auto& [number, b] : breaks_) {
        if (b.before_index() == index) return &b;
      }
      return nullptr;
    };
    std::uint32_t segment = path_.begin()->second.segment();
    for (const auto& [index, m] : path_) {
      path_store::PathPoint p;
      p.index = static_cast<int>(path.points.size());
      p.time_s = static_cast<double>(m.header().stamp_ns() - origin) / 1e9;
      p.w = framework::FromMsg(m.w());
      p.sources_seen = static_cast<int>(m.sources_seen());
      p.frames_used = static_cast<int>(m.frames_used());
      p.cov = framework::CovarianceFromMsg(m.cov_w());
      if (m.segment() != segment && !path.points.empty()) {
        // The path store's break, with its reason and times; without it (missed, or a console
        // started late) an operator stop between the two vectors' times.
        if (const msg::PathBreak* b = break_before(index)) {
          path.breaks.push_back({p.index, ReasonOf(b->reason()),
                                 on_origin(*b, b->start_time_s()), on_origin(*b, b->end_time_s())});
        } else {
          path.breaks.push_back({p.index, path_store::BreakReason::kOperatorStop, path.points.back().time_s, p.time_s});
        }
        segment = m.segment();
      }
      path.points.push_back(p);
    }
    // A break after the last vector (teaching ended, or stopped and not resumed).
    if (const msg::PathBreak* b = break_before(path_.rbegin()->first + 1)) {
      path.breaks.push_back({static_cast<int>(path.points.size()), ReasonOf(b->reason()),
                             on_origin(*b, b->start_time_s()),
                             std::max(on_origin(*b, b->start_time_s()), on_origin(*b, b->end_time_s()))});
    }
  }
  path_store::AssignSegments(&path);
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) return MakeError(ErrorCode::kIoError, "cannot create folder '" + directory + "': " + ec.message());
  const auto txt = std::filesystem::path(directory) / "taught_path.txt";
  const auto csv = std::filesystem::path(directory) / "taught_path.csv";
  HPT_TRY(path_store::WritePathText(txt, path));
  HPT_TRY(path_store::WritePathCsv(csv, path));
  return json{{"ok", true},
              {"message", "saved " + std::to_string(path.points.size()) + " points to " + txt.string() + " and " +
                              csv.string()}}
      .dump();
}

Expected<std::string> ConsoleBridge::CallService(std::uint32_t service_id, const std::string& request) {
  json req;
  try {
    req = request.empty() ? json::object() : json::parse(request);
  } catch (const json::parse_error& e) {
    return MakeError(ErrorCode::kProtocolError, "the request is not JSON at byte " + std::to_string(e.byte));
  }
  if (!req.is_object()) return MakeError(ErrorCode::kProtocolError, "the request is not a JSON object");
  auto string_field = [&](const char* key) -> Expected<std::string> {
    auto it = req.find(key);
    if (it == req.end()) return std::string();
    if (!it->is_string()) return MakeError(ErrorCode::kInvalidArgument, std::string(key) + ": " + it->dump() + " is not a string");
    return it->get<std::string>();
  };
  switch (service_id) {
    case kStartRecording:
    case kStopRecording: {
      const bool on = service_id == kStartRecording;
      HPT_TRY(SetParameters({{kRecord, on}}));
      return json{{"ok", true}, {"message", std::string("recording ") + (on ? "on" : "off") + " (reported by the path store)"}}
          .dump();
    }
    case kSavePath: {
      HPT_ASSIGN_OR_RETURN(std::string dir, string_field("directory"));
      return SavePath(dir.empty() ? config_.save_directory : dir);
    }
    case kMcapStart:
    case kMcapStop: {
      HPT_ASSIGN_OR_RETURN(std::string path, string_field("path"));
      if (path.size() > 255) return MakeError(ErrorCode::kInvalidArgument, "path: longer than 255 characters");
      msg::RecorderCommand c;
      c.header(CommandHeader());
      c.command(service_id == kMcapStart ? msg::kRecorderStart : msg::kRecorderStop);
      c.argument(path);
      if (!HasListener(*recorder_command_, t::kRecorderCommand.name)) {
        return MakeError(ErrorCode::kUnavailable, "no recorder listens on " + t::kRecorderCommand.name +
                                                      config_.topic_suffix + " (start hpt_record --wait-for-command)");
      }
      HPT_TRY(recorder_command_->Publish(recorder::EncodeCdr(c)));
      return json{{"ok", true}, {"message", std::string("recorder ") + (service_id == kMcapStart ? "start" : "stop") + " sent"}}
          .dump();
    }
    case kPlayBack: {
      // Teaching ends, the path is saved, and the client plays it back on the robot.
      if (!HasListener(*session_command_, t::kSessionCommand.name)) {
        return MakeError(ErrorCode::kUnavailable, "no teaching session listens on " + t::kSessionCommand.name +
                                                      config_.topic_suffix + " (is hpt_client running on this domain?)");
      }
      msg::SessionCommand c;
      c.header(CommandHeader());
      c.command(msg::kSessionPlayBack);
      HPT_TRY(session_command_->Publish(recorder::EncodeCdr(c)));
      return json{{"ok", true}, {"message", "play back sent: teaching ends, the path is saved and played back"}}.dump();
    }
    default:
      return MakeError(ErrorCode::kNotFound, "no service " + std::to_string(service_id));
  }
}

msg::Header ConsoleBridge::CommandHeader() {
  msg::Header h;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    h.seq(++command_seq_);
  }
  h.stamp_ns(MonotonicNowNs());
  h.source_id(config_.requester_id);
  return h;
}

bool ConsoleBridge::HasListener(const framework::RawPublisher& writer, const std::string& base) {
  int own_readers = 0;  // the console's own reader of the topic, when another writer made it subscribe
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& f : forwards_) own_readers += f->base == base && f->reader ? 1 : 0;
  }
  return writer.matched() > own_readers;
}

json ConsoleBridge::StatsJson() {
  std::lock_guard<std::mutex> lock(mutex_);
  json topics = json::array();
  for (const auto& f : forwards_) {
    topics.push_back({{"topic", f->topic}, {"type", f->type_name}, {"channel", f->channel}, {"received", f->received},
                      {"subscribed", f->reader != nullptr}});
  }
  return {{"topics", topics}, {"images", images_}, {"blob_sets", blob_sets_}, {"path_points", path_.size()},
          {"decode_errors", decode_errors_}, {"last_decode_error", last_decode_error_}};
}

std::vector<std::string> ConsoleBridge::forwarded_topics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& f : forwards_) {
    if (f->reader) out.push_back(f->topic);
  }
  return out;
}

}  // namespace hpt::console
