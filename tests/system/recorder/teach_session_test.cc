// A live teaching session recorded, replayed and re-taught offline:
//  1. hpt_record records everything on the domain while hpt_demo runs a short live session (the
//     emulated robot on a pseudo-terminal, the ALTER adapter, the world and the client as
//     processes over DDS shared memory: the first 30 mm of the trapezium, no playback);
//  2. hpt_replay republishes the recording (the pacing of apps/replay/replay.yaml) to ordinary
//     typed subscribers of the components' topics, with their own QoS, and to raw observers:
//     every payload arrives byte-identical and in the recorded order (reliable topics: all of
//     them; best-effort ones: what arrives is in order and identical). Inter-arrival times against
//     the recorded ones are printed, not asserted (tests/bench/recorder measures them);
//  3. hpt_lockstep --recording re-teaches the path from the recorded images and robot states and
//     its error table against the recorded truth stays within the live session's bounds.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "hpt/core/config.h"
#include "hpt/core/realtime.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"
#include "hpt/framework/topics.h"
#include "hpt/host/host_timing.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/path_store/path.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/topic_filter.h"
#include "hpt/recorder_testing/cdr.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<uint8_t>;
using testing::AppPath;
using testing::ReadMetrics;

// The teaching loop's topics, as the client, the adapter and the world publish them.
const std::vector<framework::Topic>& SessionTopics() {
  namespace t = framework::topics;
  static const std::vector<framework::Topic> topics = {t::kRobotState, t::kComplexImageVga, t::kBlobs,
                                                       t::kTobState,   t::kFlangeScrew,     t::kControllerStatus,
                                                       t::kControllerSettings, t::kPathPoint, t::kSimTruth};
  return topics;
}

struct Recorded {
  Bytes data;
  uint64_t log_time = 0;
};

struct Session {
  fs::path dir;
  std::string mcap;
  std::string demo_out;
  std::string failure;  // empty when recorded
  std::string log;      // the apps' output
  std::map<std::string, std::vector<Recorded>> messages;  // by topic, in log-time order
  std::map<std::string, std::string> qos;                 // the recorded writer QoS by topic
  std::map<std::string, std::string> types;               // the recorded DDS type by topic
};

// Records the live session (once).
const Session& RecordedSession() {
  static const Session session = [] {
    Session s;
    s.dir = testing::MakeTempDir();
    s.mcap = (s.dir / "session.mcap").string();
    s.demo_out = (s.dir / "demo").string();
    const std::string domain = std::to_string(testing::UniqueDomainId());
    const std::vector<std::string> env = {"SKIP_DEFAULT_XML_FILE=1"};
    auto rec = testing::Process::Start(
        {AppPath("record"), "-o", s.mcap, "--domain", domain, "--status-period-s", "0", "--deny", "hpt/tools/*"}, env);
    // The recorder is up when its participant is seen on the domain.
    framework::ParticipantConfig pc;
    pc.domain_id = testing::UniqueDomainId();
    pc.name = "recorder_probe";
    pc.intraprocess = false;
    {
      auto probe = framework::Participant::Create(pc);
      if (!probe || !(*probe)->WaitForParticipants(1, 20 * kNsPerSecond)) {
        s.failure = "hpt_record did not come up on domain " + domain;
        return s;
      }
    }
    const auto demo = testing::RunProcess({AppPath("demo"), "--out", s.demo_out, "--length-mm", "30", "--no-playback",
                                           "--domain", domain, "--timeout-s", "90"},
                                          std::chrono::seconds(150), env);
    s.log = demo.output;
    rec.Signal(SIGINT);
    const auto r = rec.Wait(std::chrono::seconds(30));
    s.log += "\n--- hpt_record\n" + r.output;
    if (demo.exit_code != 0) {
      s.failure = "hpt_demo exited " + std::to_string(demo.exit_code);
      return s;
    }
    if (r.exit_code != 0) {
      s.failure = "hpt_record exited " + std::to_string(r.exit_code);
      return s;
    }
    auto reader = recorder::McapReader::Open(s.mcap);
    if (!reader) {
      s.failure = reader.error().ToString();
      return s;
    }
    const Status read = (*reader)->ReadIndexed({}, [&](const recorder::MessageView& m) {
      s.messages[m.channel->topic].push_back({Bytes(m.data.begin(), m.data.end()), m.log_time});
      s.qos[m.channel->topic] = m.channel->metadata.count("qos") ? m.channel->metadata.at("qos") : "";
      s.types[m.channel->topic] = m.channel->metadata.count("dds_type") ? m.channel->metadata.at("dds_type") : "";
      return true;
    });
    if (!read) s.failure = "reading " + s.mcap + ": " + read.error().ToString();
    return s;
  }();
  return session;
}

Bytes PadTo4(Bytes b) {
  b.resize((b.size() + 3) / 4 * 4, 0);
  return b;
}

// True when `got` is `want` with some elements left out, order kept.
bool IsOrderedSubsequence(const std::vector<Bytes>& got, const std::vector<Bytes>& want) {
  size_t j = 0;
  for (const auto& g : got) {
    while (j < want.size() && want[j] != g) ++j;
    if (j == want.size()) return false;
    ++j;
  }
  return true;
}

// The recording holds the teaching loop's topics and the whole live path.
void CheckRecording(const Session& s) {
  for (const auto& t : SessionTopics()) {
    ASSERT_TRUE(s.messages.count(t.name)) << t.name << " was not recorded\n" << s.log;
    EXPECT_FALSE(s.messages.at(t.name).empty()) << t.name;
    EXPECT_FALSE(s.qos.at(t.name).empty()) << t.name << ": the channel names its QoS";
  }
  EXPECT_GE(s.messages.at(framework::topics::kComplexImageVga.name).size(), 50u) << "about 36 images a second";
  // Every vector the live session taught is in the recording (reliable, published seconds
  // after the recorder matched the path store).
  const auto m = ReadMetrics(fs::path(s.demo_out) / "metrics.txt");
  ASSERT_TRUE(m.count("taught_points")) << s.log;
  EXPECT_EQ(static_cast<double>(s.messages.at(framework::topics::kPathPoint.name).size()), m.at("taught_points"));
}

// Typed subscribers of one topic (the components' way of reading it) that keep each decoded
// sample in storage allocated and touched before the replay (a time-critical component does
// not allocate in its reception thread: a fresh 300 KB buffer costs its page faults there, up to
// a millisecond on this virtual machine, and delays every sample queued behind it). Samples are
// re-serialized with the generated serializer after the replay.
struct TypedSink {
  std::mutex m;
  size_t count = 0;
  size_t overflow = 0;                           // samples beyond the storage: a failure
  std::function<Bytes(size_t)> serialize;        // the i-th kept sample's CDR
  std::shared_ptr<void> storage;                 // the std::vector<T> of kept samples
  std::shared_ptr<void> subscriber;              // keeps the framework::Subscriber<T> alive
};

template <typename T>
Status SubscribeTyped(framework::Participant& p, const framework::Topic& topic, size_t capacity, TypedSink* sink) {
  auto kept = std::make_shared<std::vector<T>>(capacity, T{});  // copies of T{}: every page touched
  sink->storage = kept;
  sink->serialize = [kept](size_t i) { return recorder_testing::SerializeCdr((*kept)[i]); };
  HPT_ASSIGN_OR_RETURN(auto sub, p.CreateSubscriber<T>(topic, [sink, kept](const T& sample, const framework::SampleMeta&) {
    std::lock_guard lock(sink->m);
    if (sink->count == kept->size()) {
      ++sink->overflow;
      return;
    }
    (*kept)[sink->count++] = sample;
  }));
  sink->subscriber = std::shared_ptr<void>(std::move(sub));
  return Ok();
}

Status SubscribeTypedByName(framework::Participant& p, const framework::Topic& topic, size_t capacity,
                            TypedSink* sink) {
  namespace t = framework::topics;
  if (topic.name == t::kRobotState.name) return SubscribeTyped<msg::RobotState>(p, topic, capacity, sink);
  if (topic.name == t::kComplexImageVga.name) return SubscribeTyped<msg::ComplexImageVga>(p, topic, capacity, sink);
  if (topic.name == t::kBlobs.name) return SubscribeTyped<msg::BlobSet>(p, topic, capacity, sink);
  if (topic.name == t::kTobState.name) return SubscribeTyped<msg::TobState>(p, topic, capacity, sink);
  if (topic.name == t::kFlangeScrew.name) return SubscribeTyped<msg::FlangeScrew>(p, topic, capacity, sink);
  if (topic.name == t::kControllerStatus.name) return SubscribeTyped<msg::ControllerStatus>(p, topic, capacity, sink);
  if (topic.name == t::kControllerSettings.name) return SubscribeTyped<msg::ControllerSettings>(p, topic, capacity, sink);
  if (topic.name == t::kPathPoint.name) return SubscribeTyped<msg::PathPoint>(p, topic, capacity, sink);
  if (topic.name == t::kSimTruth.name) return SubscribeTyped<msg::SimTruth>(p, topic, capacity, sink);
  return MakeError(ErrorCode::kInvalidArgument, "no typed subscriber for " + topic.name);
}

// "p50 ... p99 ... max ... (sent p99 ...)" of inter-arrival errors (ms) and of the write-time
// errors beside them; "-" when there are none.
std::string TimingSummary(std::vector<double> err_ms, std::vector<double> send_err_ms) {
  if (err_ms.empty()) return "-";
  std::sort(err_ms.begin(), err_ms.end());
  std::sort(send_err_ms.begin(), send_err_ms.end());
  const auto p99 = [](const std::vector<double>& v) { return v[std::min(v.size() - 1, v.size() * 99 / 100)]; };
  char text[128];
  std::snprintf(text, sizeof text, "p50 %.3f  p99 %.3f  max %.3f  (sent p99 %.3f)", err_ms[err_ms.size() / 2],
                p99(err_ms), err_ms.back(), p99(send_err_ms));
  return text;
}

// The replay reaches component subscribers byte-identical in the recorded order.
void CheckReplay(const Session& s) {
  framework::ParticipantConfig pc;
  pc.domain_id = testing::UniqueDomainId();  // the demo's processes have ended
  pc.intraprocess = false;
  // The subscribers' participants are created at SCHED_FIFO 40 (below the replay's 45 and its
  // playing thread's 50), as a deployment's time-critical consumers are: their reception threads
  // inherit it (on this 2-core machine a normal-priority thread woken across CPUs is p99 0.8-3 ms
  // late under load, one at SCHED_FIFO 0.2 ms). Refused without CAP_SYS_NICE: then normal.
  Expected<std::shared_ptr<framework::Participant>> typed_p = MakeError(ErrorCode::kUnavailable, "not created");
  Expected<std::shared_ptr<framework::Participant>> raw_p = MakeError(ErrorCode::kUnavailable, "not created");
  const Status fifo = RunWithRealtimeInheritance(40, [&] {
    pc.name = "components";
    typed_p = framework::Participant::Create(pc);
    pc.name = "observer";  // raw readers need their own participant (one registration per type name)
    raw_p = framework::Participant::Create(pc);
  });
  if (!fifo) std::printf("subscribers at normal priority: %s\n", fifo.error().message.c_str());
  ASSERT_TRUE(typed_p && raw_p);

  // Raw readers keep each sample's bytes in one arena allocated and touched before the replay
  // (see TypedSink).
  struct RawSink {
    std::mutex m;
    std::vector<uint8_t> arena;
    size_t used = 0;
    size_t overflow = 0;                           // samples beyond the arena: a failure
    std::vector<std::pair<size_t, size_t>> spans;  // (offset, size) in the arena
    std::vector<TimeNs> arrival_ns;
    std::vector<TimeNs> source_ns;  // the replay's write times (wall clock)
    std::vector<Bytes> got() {
      std::lock_guard lock(m);
      std::vector<Bytes> out;
      for (const auto& [offset, size] : spans) out.emplace_back(arena.begin() + offset, arena.begin() + offset + size);
      return out;
    }
  };
  std::map<std::string, std::unique_ptr<TypedSink>> typed;
  std::map<std::string, std::unique_ptr<RawSink>> raw;
  std::vector<std::unique_ptr<framework::RawSubscriber>> raw_subs;
  std::vector<std::string> allow_args;
  for (const auto& t : SessionTopics()) {
    ASSERT_TRUE(s.messages.count(t.name)) << t.name;
    const auto& recorded = s.messages.at(t.name);
    auto& ts = typed[t.name] = std::make_unique<TypedSink>();
    ASSERT_TRUE(SubscribeTypedByName(**typed_p, t, recorded.size(), ts.get())) << t.name;
    auto q = recorder::QosDescription::Parse(s.qos.at(t.name));
    ASSERT_TRUE(q) << s.qos.at(t.name);
    framework::RawQos rq;
    rq.reliable = q->reliable;
    rq.transient_local = false;
    rq.depth = 64;
    auto& rs = raw[t.name] = std::make_unique<RawSink>();
    size_t bytes = 0;
    for (const auto& m : recorded) bytes += m.data.size() + 4;  // with the DATA padding
    rs->arena.assign(bytes, 0);
    rs->spans.reserve(recorded.size());
    rs->arrival_ns.reserve(recorded.size());
    rs->source_ns.reserve(recorded.size());
    auto sub = framework::RawSubscriber::Create(*raw_p, t.name, s.types.at(t.name), rq,
                                                [sink = rs.get()](std::span<const uint8_t> cdr, const framework::SampleMeta& meta) {
                                                  const TimeNs now = MonotonicNowNs();
                                                  std::lock_guard lock(sink->m);
                                                  if (sink->used + cdr.size() > sink->arena.size() ||
                                                      sink->spans.size() == sink->spans.capacity()) {
                                                    ++sink->overflow;
                                                    return;
                                                  }
                                                  std::memcpy(sink->arena.data() + sink->used, cdr.data(), cdr.size());
                                                  sink->spans.emplace_back(sink->used, cdr.size());
                                                  sink->used += cdr.size();
                                                  sink->arrival_ns.push_back(now);
                                                  sink->source_ns.push_back(meta.source_timestamp_ns);
                                                });
    ASSERT_TRUE(sub) << sub.error().ToString();
    raw_subs.push_back(std::move(*sub));
    allow_args.push_back("--allow");
    allow_args.push_back(t.name);
  }
  // Each writer of the replay waits for both of its readers: nothing is sent before they match.
  std::vector<std::string> argv = {AppPath("replay"), s.mcap, "--config",
                                   (testing::SourceDir() / "apps/replay/replay.yaml").string(), "--domain",
                                   std::to_string(pc.domain_id), "--wait-for-readers", "2", "--wait-s", "30",
                                   "--process-rt-priority", "45"};
  argv.insert(argv.end(), allow_args.begin(), allow_args.end());
  const auto r = testing::RunProcess(argv, std::chrono::seconds(120), {"SKIP_DEFAULT_XML_FILE=1"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("%s", r.output.c_str());

  // Reliable topics: wait (bounded) until every recorded sample is in; then compare.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  for (const auto& t : SessionTopics()) {
    if (!recorder::QosDescription::Parse(s.qos.at(t.name))->reliable) continue;
    const size_t want = s.messages.at(t.name).size();
    while (std::chrono::steady_clock::now() < deadline) {
      size_t have_raw = 0;
      size_t have_typed = 0;
      {
        std::lock_guard lock(raw[t.name]->m);
        have_raw = raw[t.name]->spans.size();
      }
      {
        std::lock_guard lock(typed[t.name]->m);
        have_typed = typed[t.name]->count;
      }
      if (have_raw >= want && have_typed >= want) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  std::printf("topic                              recorded      raw    typed  inter-arrival error vs recorded (ms)\n");
  std::vector<double> all_err_ms;
  std::vector<double> all_send_err_ms;
  for (const auto& t : SessionTopics()) {
    const auto& rec = s.messages.at(t.name);
    const bool reliable = recorder::QosDescription::Parse(s.qos.at(t.name))->reliable;
    std::vector<Bytes> want;
    std::vector<Bytes> want_padded;
    for (const auto& m : rec) {
      want.push_back(m.data);
      want_padded.push_back(PadTo4(m.data));
    }
    const std::vector<Bytes> got_raw = raw[t.name]->got();
    std::vector<TimeNs> arrivals;
    std::vector<TimeNs> sources;
    {
      std::lock_guard lock(raw[t.name]->m);
      EXPECT_EQ(raw[t.name]->overflow, 0u) << t.name << ": more samples than recorded";
      arrivals = raw[t.name]->arrival_ns;
      sources = raw[t.name]->source_ns;
    }
    std::vector<Bytes> got_typed;
    {
      auto& sink = *typed[t.name];
      std::lock_guard lock(sink.m);
      EXPECT_EQ(sink.overflow, 0u) << t.name << ": more samples than recorded";
      for (size_t i = 0; i < sink.count; ++i) got_typed.push_back(PadTo4(sink.serialize(i)));
    }
    EXPECT_FALSE(got_raw.empty()) << t.name;
    EXPECT_FALSE(got_typed.empty()) << t.name;
    if (reliable) {
      // Fast DDS hands a raw reader the payload with the DATA submessage's padding to 4 bytes; the
      // recorder stored it that way, so the raw bytes compare exactly.
      EXPECT_EQ(got_raw, want) << t.name << ": the bytes as recorded, all of them, in the recorded order";
      EXPECT_EQ(got_typed, want_padded) << t.name << ": what the component decoded re-serializes to the recorded bytes";
    } else {
      EXPECT_TRUE(IsOrderedSubsequence(got_raw, want)) << t.name << ": best effort; what arrives is as recorded, in order";
      EXPECT_TRUE(IsOrderedSubsequence(got_typed, want_padded)) << t.name;
    }
    // Timing, reported: inter-arrival times against the recorded ones, matched by content; the
    // same for the replay's write times (its pacing alone, seen through DDS).
    std::vector<double> err_ms;
    std::vector<double> send_err_ms;
    size_t j = 0;
    struct Pair {
      uint64_t recorded;
      TimeNs arrival;
      TimeNs source;
    };
    std::vector<Pair> pairs;
    for (size_t i = 0; i < got_raw.size(); ++i) {
      while (j < want.size() && want[j] != got_raw[i]) ++j;
      if (j == want.size()) break;
      pairs.push_back({rec[j].log_time, arrivals[i], sources[i]});
      ++j;
    }
    for (size_t k = 1; k < pairs.size(); ++k) {
      const double rec_dt = static_cast<double>(pairs[k].recorded - pairs[k - 1].recorded);
      err_ms.push_back(std::abs(static_cast<double>(pairs[k].arrival - pairs[k - 1].arrival) - rec_dt) * 1e-6);
      send_err_ms.push_back(std::abs(static_cast<double>(pairs[k].source - pairs[k - 1].source) - rec_dt) * 1e-6);
    }
    all_err_ms.insert(all_err_ms.end(), err_ms.begin(), err_ms.end());
    all_send_err_ms.insert(all_send_err_ms.end(), send_err_ms.begin(), send_err_ms.end());
    std::printf("%-32s %9zu %8zu %8zu  %s\n", t.name.c_str(), want.size(), got_raw.size(), got_typed.size(),
                TimingSummary(err_ms, send_err_ms).c_str());
  }
  std::printf("%-32s %9s %8zu %8s  %s\n", "every topic", "", all_err_ms.size(), "",
              TimingSummary(all_err_ms, all_send_err_ms).c_str());
  for (const std::string& note : host::HostTimingNotes()) std::printf("host: %s\n", note.c_str());
}

// hpt_lockstep --recording re-teaches the path within the live bounds.
void CheckLockstep(const Session& s) {
  const std::string out = (s.dir / "lockstep").string();
  const auto r = testing::RunProcess({AppPath("lockstep"), "--recording", s.mcap, "--session",
                                      (testing::SourceDir() / "config/deploy/teach_demo_session.yaml").string(),
                                      "--out", out},
                                     std::chrono::seconds(120));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("%s", r.output.c_str());
  auto offline = path_store::ReadPathCsv(fs::path(out) / "taught.csv");
  auto live = path_store::ReadPathCsv(fs::path(s.demo_out) / "taught_path.csv");
  ASSERT_TRUE(offline) << offline.error().ToString();
  ASSERT_TRUE(live) << live.error().ToString();
  // The live client may have lost a best-effort image the recorder kept (or the reverse), which
  // shifts a window: one vector more or less at most over a short run.
  EXPECT_NEAR(static_cast<double>(offline->points.size()), static_cast<double>(live->points.size()), 1.0);
  ASSERT_GE(offline->points.size(), 5u);
  // Against the recorded truth (the table of P: the recorded settings ask for the driver tip),
  // within the live session's bounds (tests/system/demo): a chain fed the
  // wrong flange pose for an image (one 28 ms cycle at 25 mm/s is 0.7 mm) or the wrong frame fails.
  const std::string errors = ReadTextFile(fs::path(out) / "errors.txt").value_or("");
  std::istringstream in(errors);
  std::string line;
  bool table = false;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("Taught P against the recorded truth", 0) == 0) table = true;
    if (!table) continue;
    std::istringstream row(line);
    std::string name;
    double x = 0, y = 0, z = 0;
    row >> name >> x >> y >> z;
    if (name == "MAE") {
      ++rows;
      for (double v : {x, y, z}) EXPECT_LE(v, 0.5) << line;
    } else if (name == "MaxE") {
      ++rows;
      for (double v : {x, y, z}) EXPECT_LE(v, 1.5) << line;
      break;
    }
  }
  EXPECT_EQ(rows, 2) << "errors.txt has the table against the truth:\n" << errors;
}

// One test, one recording: a CTest test per phase would record the session again for each.
TEST(TeachSessionTest, LiveSessionRecordedReplayedToComponentsAndRetaughtOffline) {
  const Session& s = RecordedSession();
  ASSERT_TRUE(s.failure.empty()) << s.failure << "\n" << s.log;
  {
    SCOPED_TRACE("recording");
    ASSERT_NO_FATAL_FAILURE(CheckRecording(s));
  }
  {
    SCOPED_TRACE("replay");
    ASSERT_NO_FATAL_FAILURE(CheckReplay(s));
  }
  {
    SCOPED_TRACE("lockstep on the recording");
    CheckLockstep(s);
  }
}

}  // namespace
}  // namespace hpt
