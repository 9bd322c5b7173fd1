// Replay timing and recording over DDS (Fast DDS shared memory, two participants in one process,
// intraprocess delivery off):
//  - BM_ReplayTiming: a recording of RobotState at 250 Hz and TobState at 30 Hz (with a VGA
//    frame every 10th TobState) replayed at rate 1; the inter-arrival times at a raw reader are
//    compared with the recorded ones: p50 / p99 / max error (ms).
//  - BM_RecordVgaOverDds: ComplexImageVga published at increasing rates, recorded by DdsRecorder
//    (zstd, lz4, none): received vs published, queue drops, MB/s.
// Domain: 200 + pid % 30 (override with $HPT_BENCH_DOMAIN). Output: $HPT_BENCH_DIR or ./recorder_bench_out.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/dds_recorder.h"
#include "hpt/recorder/dds_replayer.h"
#include "hpt/recorder/idl_schema.h"
#include "hpt/recorder/mcap_writer.h"

namespace {

using namespace hpt;  // NOLINT: a benchmark main

std::filesystem::path OutDir() {
  const char* env = std::getenv("HPT_BENCH_DIR");
  std::filesystem::path d = env ? env : "recorder_bench_out";
  std::filesystem::create_directories(d);
  return d;
}

int Domain() {
  const char* env = std::getenv("HPT_BENCH_DOMAIN");
  return env ? std::atoi(env) : 200 + static_cast<int>(::getpid() % 30);
}

std::shared_ptr<framework::Participant> MakeParticipant(const std::string& name) {
  framework::ParticipantConfig c;
  c.domain_id = Domain();
  c.name = name;
  c.intraprocess = false;
  c.shm_segment_mib = 64;
  auto p = framework::Participant::Create(c);
  return p ? *p : nullptr;
}

// Payload sizes as Fast DDS serializes these types (see tests/component/recorder).
constexpr size_t kRobotStateBytes = 140;
constexpr size_t kTobStateBytes = 4 + 24 + 12 + 4 + 4 * 48 + 24;
constexpr size_t kVgaBytes = 4 + 24 + 16 + 307200;

std::vector<uint8_t> Payload(size_t n, uint64_t k) {
  std::vector<uint8_t> d(n, 0);
  d[1] = 1;
  for (size_t i = 4; i < std::min<size_t>(n, 64); ++i) d[i] = static_cast<uint8_t>(k + i);
  return d;
}

std::string WriteTimingRecording(double seconds) {
  const std::string path = (OutDir() / "timing.mcap").string();
  recorder::McapWriterOptions o;
  o.compression = recorder::Compression::kLz4;
  o.compression_level = 0;
  auto w = recorder::McapWriter::Create(path, o);
  const std::string qos = recorder::QosDescription{true, false, 64}.ToString();
  auto add = [&](const std::string& topic, const std::string& type) {
    auto s = (*w)->AddSchema(type, "omgidl", *recorder::IdlSchemaFor(type));
    return *(*w)->AddChannel(topic, "cdr", *s, {{"dds_type", type}, {"qos", qos}});
  };
  const uint16_t robot = add("hpt/robot/state_bench", "hpt::msg::RobotState");
  const uint16_t tob = add("hpt/vision/tob_state_bench", "hpt::msg::TobState");
  const uint16_t img = add("hpt/vision/complex_image_vga_bench", "hpt::msg::ComplexImageVga");
  const uint64_t t0 = 1'000'000'000;
  std::vector<std::tuple<uint64_t, uint16_t, size_t>> events;
  const auto span_ns = static_cast<uint64_t>(seconds * 1e9);
  for (uint64_t k = 0; k * 4'000'000 < span_ns; ++k) events.emplace_back(t0 + k * 4'000'000, robot, kRobotStateBytes);
  for (uint64_t k = 0; k * 33'333'333 < span_ns; ++k) {
    events.emplace_back(t0 + k * 33'333'333 + 1'000'000, tob, kTobStateBytes);
    if (k % 10 == 0) events.emplace_back(t0 + k * 33'333'333, img, kVgaBytes);
  }
  std::sort(events.begin(), events.end());
  uint64_t k = 0;
  for (const auto& [t, ch, n] : events) (void)(*w)->WriteMessage(ch, t, t, Payload(n, k++));
  (void)(*w)->Close();
  return path;
}

void BM_ReplayTiming(benchmark::State& state) {
  const double seconds = 5.0;
  const std::string path = WriteTimingRecording(seconds);
  auto player_p = MakeParticipant("bench_player");
  auto sink_p = MakeParticipant("bench_sink");
  if (!player_p || !sink_p) return state.SkipWithError("no participant");
  std::mutex m;
  std::vector<int64_t> arrivals;
  framework::RawQos q;
  q.reliable = true;
  q.depth = 64;
  auto robot_sub = framework::RawSubscriber::Create(sink_p, "hpt/robot/state_bench", "hpt::msg::RobotState", q,
                                                    [&](std::span<const uint8_t>, const framework::SampleMeta&) {
                                                      std::lock_guard lock(m);
                                                      arrivals.push_back(MonotonicNowNs());
                                                    });
  auto tob_sub = framework::RawSubscriber::Create(sink_p, "hpt/vision/tob_state_bench", "hpt::msg::TobState", q,
                                                  [](std::span<const uint8_t>, const framework::SampleMeta&) {});
  auto img_sub = framework::RawSubscriber::Create(sink_p, "hpt/vision/complex_image_vga_bench",
                                                  "hpt::msg::ComplexImageVga", q,
                                                  [](std::span<const uint8_t>, const framework::SampleMeta&) {});
  if (!robot_sub || !tob_sub || !img_sub) return state.SkipWithError("no raw subscriber");
  for (auto _ : state) {
    arrivals.clear();
    recorder::DdsReplayerConfig cfg;
    cfg.wait_for_readers = 1;
    cfg.wait_s = 10.0;
    auto rep = recorder::DdsReplayer::Create(player_p, path, cfg);
    if (!rep) return state.SkipWithError(rep.error().message.c_str());
    if (const Status s = (*rep)->Run(); !s) return state.SkipWithError(s.error().message.c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last samples in flight
    std::vector<double> err;
    {
      std::lock_guard lock(m);
      for (size_t i = 1; i < arrivals.size(); ++i) {
        err.push_back(std::abs(static_cast<double>(arrivals[i] - arrivals[i - 1]) - 4e6) * 1e-6);
      }
    }
    std::sort(err.begin(), err.end());
    if (err.empty()) return state.SkipWithError("nothing arrived");
    state.counters["received"] = static_cast<double>(err.size() + 1);
    state.counters["p50_ms"] = err[err.size() / 2];
    state.counters["p99_ms"] = err[err.size() * 99 / 100];
    state.counters["max_ms"] = err.back();
    state.counters["player_max_late_ms"] = static_cast<double>((*rep)->player().stats().max_lateness_ns) * 1e-6;
  }
}

void BM_RecordVgaOverDds(benchmark::State& state) {
  const auto compression = static_cast<recorder::Compression>(state.range(0));
  const double fps = static_cast<double>(state.range(1));
  const double seconds = 2.0;
  auto pub_p = MakeParticipant("bench_camera");
  auto rec_p = MakeParticipant("bench_recorder");
  if (!pub_p || !rec_p) return state.SkipWithError("no participant");
  const std::string topic = "hpt/vision/complex_image_vga_rec" + std::to_string(state.range(0)) + "_" +
                            std::to_string(state.range(1));
  framework::RawQos q;
  q.reliable = false;
  q.depth = 4;
  auto pub = framework::RawPublisher::Create(pub_p, topic, "hpt::msg::ComplexImageVga", q);
  if (!pub) return state.SkipWithError(pub.error().message.c_str());
  for (auto _ : state) {
    recorder::DdsRecorderConfig cfg;
    cfg.recorder.output_path = (OutDir() / "dds_frames.mcap").string();
    cfg.recorder.compression = compression;
    cfg.recorder.compression_level = compression == recorder::Compression::kZstd ? 1 : 0;
    cfg.allow = {topic};
    auto rec = recorder::DdsRecorder::Create(rec_p, cfg, {});
    if (!rec) return state.SkipWithError(rec.error().message.c_str());
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while ((*rec)->subscribed_topics().empty() && std::chrono::steady_clock::now() < until) {
      (*rec)->Poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    (*pub)->WaitForMatch(1, 10 * kNsPerSecond);
    auto frame = Payload(kVgaBytes, 0);
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / fps));
    const auto frames = static_cast<uint64_t>(fps * seconds);
    const auto start = std::chrono::steady_clock::now();
    for (uint64_t k = 0; k < frames; ++k) {
      std::this_thread::sleep_until(start + period * static_cast<int64_t>(k));
      frame[4 + (k % 4000)] = static_cast<uint8_t>(k);
      (void)(*pub)->Publish(frame);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    (void)(*rec)->Stop();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto st = (*rec)->stats();
    const double received = st.topics.empty() ? 0.0 : static_cast<double>(st.topics[0].received);
    state.counters["published"] = static_cast<double>(frames);
    state.counters["received"] = received;
    state.counters["dds_lost"] = static_cast<double>(frames) - received;
    state.counters["queue_drops"] = static_cast<double>(st.total_dropped());
    state.counters["offered_MBps"] = fps * static_cast<double>(kVgaBytes) / 1e6;
    state.counters["written_MBps"] =
        (st.topics.empty() ? 0.0 : static_cast<double>(st.topics[0].bytes)) / 1e6 / elapsed;
  }
}

void DdsRateArgs(benchmark::internal::Benchmark* b) {
  for (int c : {0, 1, 2}) {
    for (int fps : {100, 300, 500, 800}) b->Args({c, fps});
  }
  b->ArgNames({"compression(0none,1lz4,2zstd)", "fps"});
}

BENCHMARK(BM_ReplayTiming)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RecordVgaOverDds)->Apply(DdsRateArgs)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
