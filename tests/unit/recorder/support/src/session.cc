#include "hpt/recorder_testing/session.h"

#include <cstdio>
#include <map>
#include <random>
#include <sstream>

#include "hpt/msg/robot.h"
#include "hpt/msg/system.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/idl_schema.h"
#include "hpt/recorder_testing/cdr.h"

// The generated types' constructors call these TypeObject registrations, whose code hpt::framework
// compiles. Naming them here makes the linker take them from libhpt_framework.a even when it
// scans that library before libhpt_msgs.a.
void registercommonTypes();
void registervisionTypes();
void registerrobotTypes();
void registerteachTypes();
void registersystemTypes();

namespace hpt::recorder_testing {
namespace {

// Canonical JSON pieces (see ExpectedJson).
std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string Num(uint32_t v) { return std::to_string(v); }
std::string Big(int64_t v) { return "\"" + std::to_string(v) + "\""; }
std::string Big(uint64_t v) { return "\"" + std::to_string(v) + "\""; }
std::string Bool(bool v) { return v ? "true" : "false"; }
std::string Str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}
template <typename A>
std::string NumArray(const A& a) {
  std::string o = "[";
  for (size_t i = 0; i < a.size(); ++i) o += (i ? "," : "") + Num(a[i]);
  return o + "]";
}
template <size_t N>
std::string Octets(const std::array<uint8_t, N>& a) {
  if (N <= 64) {
    std::string o = "[";
    for (size_t i = 0; i < N; ++i) o += (i ? "," : "") + std::to_string(a[i]);
    return o + "]";
  }
  uint64_t sum = 0;
  uint32_t h = 2166136261u;
  for (uint8_t b : a) {
    sum += b;
    h = (h ^ b) * 16777619u;
  }
  return "{\"length\":" + std::to_string(N) + ",\"sum\":" + std::to_string(sum) + ",\"fnv1a32\":" + std::to_string(h) + "}";
}

class Obj {
 public:
  Obj& F(const std::string& k, const std::string& v) {
    s_ += (s_.size() > 1 ? "," : "") + Str(k) + ":" + v;
    return *this;
  }
  std::string str() const { return s_ + "}"; }

 private:
  std::string s_ = "{";
};

std::string J(const msg::Header& h) {
  return Obj().F("stamp_ns", Big(h.stamp_ns())).F("seq", Big(h.seq())).F("source_id", Num(h.source_id()))
      .F("frame_id", Num(h.frame_id())).str();
}
std::string J(const msg::StateVector& v) {
  return Obj().F("x_mm", Num(v.x_mm())).F("y_mm", Num(v.y_mm())).F("z_mm", Num(v.z_mm()))
      .F("yaw_deg", Num(v.yaw_deg())).F("pitch_deg", Num(v.pitch_deg())).F("roll_deg", Num(v.roll_deg())).str();
}
std::string J(const msg::ComplexImageVga& m) {
  return Obj().F("header", J(m.header())).F("width", Num(m.width())).F("height", Num(m.height()))
      .F("encoding", Num(m.encoding())).F("exposure_us", Num(m.exposure_us())).F("data", Octets(m.data())).str();
}
std::string J(const msg::BlobSet& m) {
  std::string blobs = "[";
  for (size_t i = 0; i < m.blobs().size(); ++i) {
    const msg::Blob& b = m.blobs()[i];
    blobs += (i ? "," : "") + Obj().F("u_px", Num(b.u_px())).F("v_px", Num(b.v_px())).F("u_grey_px", Num(b.u_grey_px()))
                                  .F("v_grey_px", Num(b.v_grey_px())).F("area_px", Num(b.area_px()))
                                  .F("peak_dn", Num(b.peak_dn())).F("tracked", Num(b.tracked()))
                                  .F("flags", Num(b.flags())).F("mu20_px2", Num(b.mu20_px2()))
                                  .F("mu11_px2", Num(b.mu11_px2())).F("mu02_px2", Num(b.mu02_px2())).str();
  }
  blobs += "]";
  return Obj().F("header", J(m.header())).F("width", Num(m.width())).F("height", Num(m.height()))
      .F("overflow", Bool(m.overflow())).F("blobs", blobs).str();
}
std::string J(const msg::TobState& m) {
  return Obj().F("header", J(m.header())).F("status", Num(m.status())).F("sources_seen", Num(m.sources_seen()))
      .F("source_mask", Num(m.source_mask())).F("c_g", J(m.c_g())).F("w_g", J(m.w_g())).F("w_p", J(m.w_p()))
      .F("w_f", J(m.w_f())).F("position_sigma_mm", NumArray(m.position_sigma_mm()))
      .F("cov_g_w", NumArray(m.cov_g_w())).str();
}
std::string J(const msg::RobotState& m) {
  return Obj().F("header", J(m.header())).F("cycle", Num(m.cycle())).F("flags", Num(m.flags()))
      .F("missed_cycles", Num(m.missed_cycles())).F("total_missed", Num(m.total_missed()))
      .F("joints_deg", NumArray(m.joints_deg())).F("w_f", J(m.w_f())).str();
}
std::string J(const msg::ControllerSettings& m) {
  return Obj().F("header", J(m.header())).F("zcamera_offset_mm", Num(m.zcamera_offset_mm()))
      .F("offset_mm", NumArray(m.offset_mm())).F("offset_deg", NumArray(m.offset_deg()))
      .F("stop_on_current_location", Bool(m.stop_on_current_location())).F("record", Bool(m.record()))
      .F("record_of", Num(m.record_of())).F("recording_delay_cycles", Num(m.recording_delay_cycles())).str();
}
std::string J(const msg::RecorderCommand& m) {
  return Obj().F("header", J(m.header())).F("command", Num(m.command())).F("argument", Str(m.argument().to_string())).str();
}

template <typename T>
void Add(SyntheticSession* s, const std::string& topic, const std::string& type, const T& sample, uint64_t log_time,
         uint64_t publish_time) {
  s->messages.push_back({topic, type, log_time, publish_time, SerializeCdr(sample), J(sample)});
}

msg::Header MakeHeader(int64_t stamp, uint64_t seq, uint32_t source, uint32_t frame) {
  msg::Header h;
  h.stamp_ns(stamp);
  h.seq(seq);
  h.source_id(source);
  h.frame_id(frame);
  return h;
}

msg::StateVector MakeVector(std::mt19937& rng) {
  std::uniform_real_distribution<double> mm(-800.0, 800.0);
  std::uniform_real_distribution<double> deg(-180.0, 180.0);
  msg::StateVector v;
  v.x_mm(mm(rng));
  v.y_mm(mm(rng));
  v.z_mm(mm(rng));
  v.yaw_deg(deg(rng));
  v.pitch_deg(deg(rng) / 2.0);
  v.roll_deg(deg(rng));
  return v;
}

}  // namespace

SyntheticSession MakeSyntheticSession(uint32_t seed, int cycles) {
  for (auto* reg : {&registercommonTypes, &registervisionTypes, &registerrobotTypes, &registerteachTypes,
                    &registersystemTypes}) {
    reg();
  }
  SyntheticSession s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> px(0.0, 640.0);
  const uint64_t t0 = 1'765'000'000'000'000'000ull;  // a wall-clock epoch in ns, late 2025
  const uint64_t cycle_ns = 33'333'333;

  msg::ControllerSettings settings;
  settings.header(MakeHeader(static_cast<int64_t>(t0), 0, 7, 2));
  settings.zcamera_offset_mm(600.0);
  settings.offset_mm({1.5, -2.25, 0.0});
  settings.offset_deg({0.0, 10.0, -5.5});
  settings.stop_on_current_location(true);
  settings.record(false);
  settings.record_of(msg::kPathOfP);
  settings.recording_delay_cycles(10);
  Add(&s, "hpt/teach/controller_settings", "hpt::msg::ControllerSettings", settings, t0, t0);

  msg::RecorderCommand cmd;
  cmd.header(MakeHeader(static_cast<int64_t>(t0 + 1000), 0, 9, 0));
  cmd.command(msg::kRecorderStart);
  cmd.argument("session \"teach-1\".mcap");
  Add(&s, "hpt/tools/recorder_command", "hpt::msg::RecorderCommand", cmd, t0 + 1000, t0 + 900);

  for (int c = 0; c < cycles; ++c) {
    const uint64_t t = t0 + 1'000'000 + static_cast<uint64_t>(c) * cycle_ns;
    const auto seq = static_cast<uint64_t>(c);
    if (c % 10 == 0) {
      msg::ComplexImageVga img;
      img.header(MakeHeader(static_cast<int64_t>(t), seq / 10, 1, 0));
      img.width(640);
      img.height(480);
      img.encoding(msg::kEncodingMono8);
      img.exposure_us(2000 + static_cast<uint32_t>(c));
      for (size_t i = 0; i < img.data().size(); ++i) {
        img.data()[i] = static_cast<uint8_t>((i * 7 + static_cast<size_t>(c) * 13 + (i / 640) * 3) & 0xFF);
      }
      Add(&s, "hpt/vision/complex_image_vga", "hpt::msg::ComplexImageVga", img, t + 2'000'000, t);
    }
    msg::BlobSet blobs;
    blobs.header(MakeHeader(static_cast<int64_t>(t), seq, 1, 0));
    blobs.width(640);
    blobs.height(480);
    blobs.overflow(c % 7 == 3);
    const int n = 4 + c % 3;
    for (int i = 0; i < n; ++i) {
      msg::Blob b;
      b.u_px(px(rng));
      b.v_px(px(rng) * 0.75);
      b.u_grey_px(b.u_px() + 0.125);
      b.v_grey_px(b.v_px() - 0.0625);
      b.area_px(20 + static_cast<uint32_t>(i));
      b.peak_dn(200 + static_cast<uint32_t>(c % 50));
      b.flags(static_cast<uint32_t>(i % 2));
      b.mu20_px2(7.5 + 0.01 * static_cast<double>(c));
      b.mu11_px2(-0.25 * static_cast<double>(i));
      b.mu02_px2(3.75);
      b.tracked(static_cast<uint32_t>(i % 2));
      blobs.blobs().push_back(b);
    }
    Add(&s, "hpt/vision/blobs", "hpt::msg::BlobSet", blobs, t + 4'000'000, t + 3'900'000);

    msg::TobState tob;
    tob.header(MakeHeader(static_cast<int64_t>(t), seq, 1, 1));
    tob.status(c % 5 == 4 ? msg::kTobPositionOnly : msg::kTobFull);
    tob.sources_seen(c % 5 == 4 ? 2 : 3);
    tob.source_mask(c % 5 == 4 ? 3 : 7);
    tob.c_g(MakeVector(rng));
    tob.w_g(MakeVector(rng));
    tob.w_p(MakeVector(rng));
    tob.w_f(MakeVector(rng));
    tob.position_sigma_mm({0.1 * c, 0.2, 0.3});
    for (std::size_t k = 0; k < 36; ++k) tob.cov_g_w()[k] = k % 7 == 0 ? 1e-4 * static_cast<double>(c + 1) : 0.0;
    Add(&s, "hpt/vision/tob_state", "hpt::msg::TobState", tob, t + 6'000'000, t + 5'950'000);

    msg::RobotState robot;
    robot.header(MakeHeader(static_cast<int64_t>(t + 500), seq, 2, 1));
    robot.cycle(static_cast<uint32_t>(1000 + c));
    robot.flags(msg::kRobotInAlter | msg::kRobotLinkUp);
    robot.missed_cycles(0);
    robot.total_missed(static_cast<uint32_t>(c / 11));
    robot.joints_deg({10.0 + c, -20.5, 30.25, -40.0, 50.0, -60.125});
    robot.w_f(MakeVector(rng));
    Add(&s, "hpt/robot/state", "hpt::msg::RobotState", robot, t + 7'000'000, t + 6'990'000);
  }
  s.attachments.push_back({t0, t0 - 1000, "calibration/psvs.yaml", "application/yaml",
                           {'%', 'Y', 'A', 'M', 'L', ':', '1', '.', '0', '\n', 'b', '_', 'm', 'm', ':', ' ', '1', '2', '0', '\n'}});
  s.attachments.push_back({t0, 0, "calibration/hand_eye.yaml", "application/yaml", {'X', '_', 'F', '_', 'C', ':', ' ', '[', ']', '\n'}});
  s.metadata.name = "hpt.session";
  s.metadata.metadata = {{"start_time_utc", "2025-12-06T05:46:40Z"},
                         {"host", "test-host"},
                         {"calibration_files", "calibration/psvs.yaml,calibration/hand_eye.yaml"},
                         {"hpt_version", "0.1.0"},
                         {"fastdds_version", "2.9.1"}};
  return s;
}

Status WriteSession(const SyntheticSession& session, const std::string& path,
                    const recorder::McapWriterOptions& options, const std::string& qos,
                    const std::string& topic_suffix) {
  HPT_ASSIGN_OR_RETURN(auto writer, recorder::McapWriter::Create(path, options));
  HPT_TRY(writer->AddMetadata(session.metadata));
  for (const auto& a : session.attachments) HPT_TRY(writer->AddAttachment(a));
  std::map<std::string, uint16_t> channels;
  for (const SessionMessage& m : session.messages) {
    auto it = channels.find(m.topic);
    if (it == channels.end()) {
      HPT_ASSIGN_OR_RETURN(const std::string idl, recorder::IdlSchemaFor(m.type));
      HPT_ASSIGN_OR_RETURN(const uint16_t schema,
                           writer->AddSchema(m.type, std::string(recorder::kSchemaEncodingOmgIdl), idl));
      HPT_ASSIGN_OR_RETURN(const uint16_t channel,
                           writer->AddChannel(m.topic + topic_suffix, std::string(recorder::kMessageEncodingCdr), schema,
                                              {{"dds_type", m.type}, {"qos", qos}}));
      it = channels.emplace(m.topic, channel).first;
    }
    HPT_TRY(writer->WriteMessage(it->second, m.log_time, m.publish_time, m.cdr));
  }
  return writer->Close();
}

std::string ExpectedJson(const SyntheticSession& session) {
  std::ostringstream os;
  std::map<std::string, uint32_t> seq;
  os << "{\"messages\":[\n";
  for (size_t i = 0; i < session.messages.size(); ++i) {
    const SessionMessage& m = session.messages[i];
    os << (i ? ",\n" : "") << Obj().F("topic", Str(m.topic)).F("type", Str(m.type)).F("sequence", Num(seq[m.topic]++))
                                  .F("log_time", Big(m.log_time)).F("publish_time", Big(m.publish_time))
                                  .F("value", m.json).str();
  }
  os << "\n],\"attachments\":[";
  for (size_t i = 0; i < session.attachments.size(); ++i) {
    const auto& a = session.attachments[i];
    os << (i ? "," : "") << Obj().F("name", Str(a.name)).F("media_type", Str(a.media_type))
                                .F("size", std::to_string(a.data.size())).str();
  }
  os << "],\"metadata\":{\"name\":" << Str(session.metadata.name) << ",\"values\":{";
  bool first = true;
  for (const auto& [k, v] : session.metadata.metadata) {
    os << (first ? "" : ",") << Str(k) << ":" << Str(v);
    first = false;
  }
  os << "}}}\n";
  return os.str();
}

}  // namespace hpt::recorder_testing
