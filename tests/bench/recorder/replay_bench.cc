// Replay timing and recording over DDS (Fast DDS shared memory, two participants in one process,
// intraprocess delivery off):
//  - BM_ReplayTiming/<pacing>: a recording like a teaching session's (RobotState at 250 Hz, a VGA
//    frame and a TobState each 28 ms robot cycle, zstd chunks of 4 MiB) replayed at rate 1 by
//    DdsReplayer with each pacing below, in the same run. A raw subscriber of each topic stamps
//    every arrival; the error of each inter-arrival time against the recorded one (|dt_arrival -
//    dt_recorded|, all topics pooled) is reported as p50 / p99 / max (ms), with the same for the
//    writer's source timestamps (send_*: the player's pacing alone, seen through DDS), the
//    delivery time (source timestamp to arrival) and the player's own lateness.
//    Pacings: 0 sleep (the peer: a condition-variable wait until the due time, reading and
//    decompressing in the playing thread, the default timer slack), 1 the same with read-ahead,
//    2 spin (timer slack 1 ns, sleep to 0.5 ms before the due time, then poll the clock) with
//    read-ahead, 3 = 2 at SCHED_FIFO 50, 4 = 3 spinning the last 2 ms, 5 = 3 keeping the CPUs
//    awake from 2 ms before each due time to 1 ms after (wake_ahead_ms; apps/replay/replay.yaml's).
//    cpu_pct is this process's CPU (player, read-ahead, DDS and the subscribers) over the replay.
//    $HPT_BENCH_SINK_FIFO=1 creates the subscribers' participant at SCHED_FIFO 40 (its Fast DDS
//    threads inherit it), to separate the subscriber's own wake-up delay from the player's;
//    $HPT_BENCH_PLAYER_FIFO=1 the player's participant at SCHED_FIFO 45 (its writers' locks are
//    then never held by a preempted normal-priority thread).
//    Run with --benchmark_enable_random_interleaving=true --benchmark_repetitions=N to spread
//    the machine's load over the pacings.
//  - BM_HandOffFloor/<awake>: the machine's floor for the above in the same run: the schedule
//    handed from one SCHED_FIFO thread to another through a futex, without DDS (awake 1 keeps
//    the CPUs awake around each due time, as pacing 5).
//  - BM_RecordVgaOverDds: ComplexImageVga published at increasing rates, recorded by DdsRecorder
//    (zstd, lz4, none): received vs published, queue drops, MB/s.
// Domain: 200 + pid % 30 (override with $HPT_BENCH_DOMAIN). Output: $HPT_BENCH_DIR or ./recorder_bench_out.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "hpt/core/realtime.h"
#include "hpt/framework/domain_lease.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"
#include "hpt/framework/topics.h"
#include "hpt/host/host_timing.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/dds_recorder.h"
#include "hpt/recorder/dds_replayer.h"
#include "hpt/recorder/idl_schema.h"
#include "hpt/recorder/mcap_writer.h"

#include "bench_out_dir.h"

namespace {

using hpt::bench::OutDir;

using namespace hpt;  // NOLINT: a benchmark main

int Domain() {
  const char* env = std::getenv("HPT_BENCH_DOMAIN");
  if (env) return std::atoi(env);
  static const int leased =
      framework::LeaseDomainOrPreferred({200, 30, 200 + static_cast<int>(::getpid() % 30)}, "replay_bench");
  return leased;
}

std::shared_ptr<framework::Participant> MakeParticipant(const std::string& name, int fifo_priority = 0) {
  if (fifo_priority > 0) {
    // Fast DDS's threads inherit the scheduling of the thread that creates the participant.
    std::shared_ptr<framework::Participant> p;
    if (!RunWithRealtimeInheritance(fifo_priority, [&] { p = MakeParticipant(name); })) p.reset();
    return p;
  }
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

// A recorded message: topic index, log time.
struct Recorded {
  size_t topic;
  uint64_t log_time;
};

struct TimingTopic {
  const char* topic;
  const char* type;
};
constexpr TimingTopic kTimingTopics[] = {{"hpt/robot/state_bench", "hpt::msg::RobotState"},
                                         {"hpt/vision/complex_image_vga_bench", "hpt::msg::ComplexImageVga"},
                                         {"hpt/vision/tob_state_bench", "hpt::msg::TobState"}};

// An image with some texture, so that zstd has work to do when the player decompresses a chunk.
std::vector<uint8_t> Frame(uint64_t k) {
  std::vector<uint8_t> d(kVgaBytes, 0);
  d[1] = 1;
  uint32_t x = static_cast<uint32_t>(k) * 2654435761u + 1;
  for (size_t i = 4; i < d.size(); ++i) {
    x = x * 1664525u + 1013904223u;
    d[i] = static_cast<uint8_t>(((i % 640) / 8) + ((x >> 28) & 0x7));
  }
  return d;
}

// A teaching session's timing: RobotState every 4 ms; a VGA frame 1 ms and a TobState 3.5 ms into
// each 28 ms robot cycle. In log-time order.
std::vector<Recorded> TimingSchedule(double seconds) {
  const uint64_t t0 = 1'000'000'000;
  const auto span_ns = static_cast<uint64_t>(seconds * 1e9);
  std::vector<Recorded> events;
  for (uint64_t k = 0; k * 4'000'000 < span_ns; ++k) events.push_back({0, t0 + k * 4'000'000});
  for (uint64_t k = 0; k * 28'000'000 < span_ns; ++k) {
    events.push_back({1, t0 + k * 28'000'000 + 1'000'000});
    events.push_back({2, t0 + k * 28'000'000 + 3'500'000});
  }
  std::stable_sort(events.begin(), events.end(), [](const Recorded& a, const Recorded& b) { return a.log_time < b.log_time; });
  return events;
}

// The log times of one topic's messages, in order.
std::vector<uint64_t> LogTimesOf(const std::vector<Recorded>& recorded, size_t topic) {
  std::vector<uint64_t> t;
  for (const auto& r : recorded) {
    if (r.topic == topic) t.push_back(r.log_time);
  }
  return t;
}

// |interval between two consecutive arrivals - the recorded interval|, ms.
double IntervalErrorMs(uint64_t rec0, uint64_t rec1, TimeNs got0, TimeNs got1) {
  return std::abs(static_cast<double>(got1 - got0) - static_cast<double>(rec1 - rec0)) * 1e-6;
}

std::string WriteTimingRecording(double seconds, std::vector<Recorded>* recorded) {
  const std::string path = (OutDir() / "timing.mcap").string();
  recorder::McapWriterOptions o;
  o.compression = recorder::Compression::kZstd;
  o.compression_level = 1;
  o.chunk_size_bytes = 4u << 20;
  auto w = recorder::McapWriter::Create(path, o);
  const std::string qos = recorder::QosDescription{true, false, 64}.ToString();
  std::vector<uint16_t> channels;
  for (const auto& t : kTimingTopics) {
    auto sc = (*w)->AddSchema(t.type, "omgidl", *recorder::IdlSchemaFor(t.type));
    channels.push_back(*(*w)->AddChannel(t.topic, "cdr", *sc, {{"dds_type", t.type}, {"qos", qos}}));
  }
  const std::vector<Recorded> events = TimingSchedule(seconds);
  uint64_t k = 0;
  for (const auto& e : events) {
    const auto data = e.topic == 1 ? Frame(k) : Payload(e.topic == 0 ? kRobotStateBytes : kTobStateBytes, k);
    (void)(*w)->WriteMessage(channels[e.topic], e.log_time, e.log_time, data);
    ++k;
  }
  (void)(*w)->Close();
  *recorded = events;
  return path;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

TimeNs RealtimeNowNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

void BM_ReplayTiming(benchmark::State& state) {
  const int pacing = static_cast<int>(state.range(0));
  const double seconds = 6.0;
  static std::vector<Recorded> recorded;
  static const std::string path = WriteTimingRecording(seconds, &recorded);
  static auto player_p = MakeParticipant("bench_player", std::getenv("HPT_BENCH_PLAYER_FIFO") ? 45 : 0);
  static auto sink_p = MakeParticipant("bench_sink", std::getenv("HPT_BENCH_SINK_FIFO") ? 40 : 0);
  if (!player_p || !sink_p) return state.SkipWithError("no participant");
  struct Arrival {
    TimeNs mono_ns;
    TimeNs wall_ns;
    TimeNs source_ns;
  };
  static std::mutex m;
  static std::vector<std::vector<Arrival>> arrivals(std::size(kTimingTopics));
  static std::vector<std::unique_ptr<framework::RawSubscriber>> subs;
  if (subs.empty()) {
    framework::RawQos q;
    q.reliable = true;
    q.depth = 64;
    for (size_t i = 0; i < std::size(kTimingTopics); ++i) {
      auto sub = framework::RawSubscriber::Create(sink_p, kTimingTopics[i].topic, kTimingTopics[i].type, q,
                                                  [i](std::span<const uint8_t>, const framework::SampleMeta& meta) {
                                                    const Arrival a{MonotonicNowNs(), RealtimeNowNs(),
                                                                    meta.source_timestamp_ns};
                                                    std::lock_guard lock(m);
                                                    arrivals[i].push_back(a);
                                                  });
      if (!sub) return state.SkipWithError(sub.error().message.c_str());
      subs.push_back(std::move(*sub));
    }
  }
  for (auto _ : state) {
    {
      std::lock_guard lock(m);
      for (auto& a : arrivals) a.clear();
    }
    recorder::DdsReplayerConfig cfg;
    cfg.wait_for_readers = 1;
    cfg.wait_s = 10.0;
    auto& pc = cfg.player;
    pc.pacing = pacing >= 2 ? recorder::Pacing::kSpin : recorder::Pacing::kSleep;
    pc.timer_slack_ns = pacing >= 2 ? 1 : 0;
    pc.read_ahead_mib = pacing >= 1 ? 64.0 : 0.0;
    pc.realtime_priority = pacing >= 3 ? 50 : 0;
    pc.spin_ms = pacing == 4 ? 2.0 : 0.5;
    pc.wake_ahead_ms = pacing == 5 ? 2.0 : 0.0;
    auto rep = recorder::DdsReplayer::Create(player_p, path, cfg);
    if (!rep) return state.SkipWithError(rep.error().message.c_str());
    std::optional<host::KeepCpusAwake> awake;  // as apps/replay injects it
    if (pc.wake_ahead_ms > 0.0) {
      awake.emplace(AllowedCpus());
      (*rep)->player().SetAwakeWindowHook([&awake](TimeNs from_ns, TimeNs until_ns) { awake->During(from_ns, until_ns); });
    }
    rusage ru0{};
    ::getrusage(RUSAGE_SELF, &ru0);
    const TimeNs wall0 = MonotonicNowNs();
    if (const Status s = (*rep)->Run(); !s) return state.SkipWithError(s.error().message.c_str());
    rusage ru1{};
    ::getrusage(RUSAGE_SELF, &ru1);
    const double wall_s = NsToSeconds(MonotonicNowNs() - wall0);
    const auto cpu_s = [](const rusage& r) {
      return static_cast<double>(r.ru_utime.tv_sec + r.ru_stime.tv_sec) +
             static_cast<double>(r.ru_utime.tv_usec + r.ru_stime.tv_usec) * 1e-6;
    };
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last samples in flight
    std::vector<double> arrival_err;
    std::vector<double> send_err;
    std::vector<double> delivery;
    double lost = 0;
    {
      std::lock_guard lock(m);
      for (size_t i = 0; i < arrivals.size(); ++i) {
        const std::vector<uint64_t> rec = LogTimesOf(recorded, i);
        const auto& a = arrivals[i];
        lost += static_cast<double>(rec.size()) - static_cast<double>(a.size());
        const size_t n = std::min(rec.size(), a.size());
        for (size_t k = 0; k < n; ++k) delivery.push_back(static_cast<double>(a[k].wall_ns - a[k].source_ns) * 1e-6);
        for (size_t k = 1; k < n; ++k) {
          arrival_err.push_back(IntervalErrorMs(rec[k - 1], rec[k], a[k - 1].mono_ns, a[k].mono_ns));
          send_err.push_back(IntervalErrorMs(rec[k - 1], rec[k], a[k - 1].source_ns, a[k].source_ns));
        }
      }
    }
    if (arrival_err.empty()) return state.SkipWithError("nothing arrived");
    const auto st = (*rep)->player().stats();
    state.counters["n"] = static_cast<double>(arrival_err.size());
    state.counters["lost"] = lost;
    state.counters["p50_ms"] = Percentile(arrival_err, 0.5);
    state.counters["p99_ms"] = Percentile(arrival_err, 0.99);
    state.counters["max_ms"] = Percentile(arrival_err, 1.0);
    state.counters["send_p50_ms"] = Percentile(send_err, 0.5);
    state.counters["send_p99_ms"] = Percentile(send_err, 0.99);
    state.counters["deliv_p50_ms"] = Percentile(delivery, 0.5);
    state.counters["deliv_p99_ms"] = Percentile(delivery, 0.99);
    state.counters["late_p99_ms"] = static_cast<double>(st.lateness_p99_ns) * 1e-6;
    state.counters["late_max_ms"] = static_cast<double>(st.max_lateness_ns) * 1e-6;
    state.counters["fifo"] = st.realtime ? 1 : 0;
    state.counters["cpu_pct"] = 100.0 * (cpu_s(ru1) - cpu_s(ru0)) / wall_s;  // this process, every thread
  }
}

// The machine's floor for BM_ReplayTiming, measured in the same run: the same schedule handed
// from a SCHED_FIFO 50 "player" thread (timer slack 1 ns, sleep to 0.5 ms before each due time,
// then spin) to a SCHED_FIFO 40 "subscriber" thread through a futex, without DDS, files or
// copies; with awake = 1 the CPUs are kept awake from 2 ms before each due time to 1 ms after
// (hpt::host::KeepCpusAwake, as apps/replay does with wake_ahead_ms). Same counters as BM_ReplayTiming.
void BM_HandOffFloor(benchmark::State& state) {
  const bool awake_windows = state.range(0) != 0;
  const std::vector<Recorded> recorded = TimingSchedule(6.0);
  for (auto _ : state) {
    std::atomic<uint64_t> sent{0};
    std::vector<TimeNs> arrival(recorded.size(), 0);
    std::thread subscriber([&] {
      (void)MakeThreadRealtime(40);
      uint64_t seen = 0;
      while (seen < recorded.size()) {
        sent.wait(seen, std::memory_order_acquire);
        const TimeNs now = MonotonicNowNs();
        const uint64_t upto = sent.load(std::memory_order_acquire);
        for (; seen < upto; ++seen) arrival[seen] = now;
      }
    });
    {
      std::optional<host::KeepCpusAwake> awake;
      if (awake_windows) awake.emplace(AllowedCpus());
      std::thread player([&] {
        (void)MakeThreadRealtime(50);
        const TimeNs w0 = MonotonicNowNs() + 10'000'000;
        for (const Recorded& r : recorded) {
          const TimeNs due = w0 + static_cast<TimeNs>(r.log_time - recorded[0].log_time);
          if (awake) awake->During(due - 2'000'000, due + 1'000'000);
          const TimeNs wake = due - 500'000;
          if (MonotonicNowNs() < wake) {
            const timespec ts{static_cast<time_t>(wake / kNsPerSecond), static_cast<long>(wake % kNsPerSecond)};
            ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
          }
          while (MonotonicNowNs() < due) CpuRelax();
          sent.fetch_add(1, std::memory_order_release);
          sent.notify_one();
        }
      });
      player.join();
    }
    subscriber.join();
    std::vector<double> err;
    for (size_t topic = 0; topic < std::size(kTimingTopics); ++topic) {
      const std::vector<uint64_t> rec = LogTimesOf(recorded, topic);
      std::vector<TimeNs> got;
      for (size_t i = 0; i < recorded.size(); ++i) {
        if (recorded[i].topic == topic) got.push_back(arrival[i]);
      }
      for (size_t k = 1; k < rec.size(); ++k) err.push_back(IntervalErrorMs(rec[k - 1], rec[k], got[k - 1], got[k]));
    }
    state.counters["n"] = static_cast<double>(err.size());
    state.counters["p50_ms"] = Percentile(err, 0.5);
    state.counters["p99_ms"] = Percentile(err, 0.99);
    state.counters["max_ms"] = Percentile(err, 1.0);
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

BENCHMARK(BM_ReplayTiming)
    ->ArgName("pacing")
    ->DenseRange(0, 5)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_HandOffFloor)->ArgName("awake")->DenseRange(0, 1)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RecordVgaOverDds)->Apply(DdsRateArgs)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
