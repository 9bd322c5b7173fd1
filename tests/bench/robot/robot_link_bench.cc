// Robot link benchmarks.
//  - BM_LiveLink: the ALTER adapter against the controller emulator over a pseudo-terminal at
//    38 400 bps for 2000 cycles (56 s): the period between STATUS receptions at the adapter, its
//    jitter |period - 28 ms|, and the adapter's processing time per cycle (from the read that
//    completed STATUS to the CORRECTION handed to the device). Targets: jitter p99 <= 1 ms,
//    processing <= 100 us. Prints a table; counters carry the same numbers.
//  - BM_AdapterOnStatus, BM_StatusDecode, BM_ControllerCycle, BM_Puma761SolveNearest: the
//    per-cycle algorithms alone.
// Run: build/<dir>/bench/robot_link_bench [--benchmark_filter=...]; HPT_BENCH_CYCLES overrides
// 2000, HPT_BENCH_RT_PRIORITY the SCHED_FIFO priority (default 20, 0 = off).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "hpt/puma_alter/adapter_link.h"
#include "hpt/puma_alter/emulator.h"

namespace hpt::puma_alter {
namespace {

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), std::floor(p * static_cast<double>(v.size() - 1) + 0.5)));
  return v[i];
}

void BM_LiveLink(benchmark::State& state) {
  const int cycles = EnvInt("HPT_BENCH_CYCLES", 2000);
  const int prio = EnvInt("HPT_BENCH_RT_PRIORITY", 20);
  for (auto _ : state) {
    const auto dir = std::filesystem::temp_directory_path() / ("hpt_robot_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    EmulatorConfig ecfg;
    ecfg.link_path = (dir / "puma").string();
    ecfg.realtime_priority = prio;
    auto emu = PumaEmulator::Create(ecfg);
    if (!emu) {
      state.SkipWithError(emu.error().message.c_str());
      return;
    }
    std::atomic<bool> stop{false};
    std::thread emu_thread([&] { (*emu)->Run(stop); });
    AdapterLinkConfig lcfg;
    lcfg.device = (*emu)->device_path();
    lcfg.realtime_priority = prio;
    auto link = AdapterLink::Open(lcfg);
    if (!link) {
      stop = true;
      emu_thread.join();
      state.SkipWithError(link.error().message.c_str());
      return;
    }
    std::mutex mu;
    std::vector<AdapterCycleTiming> timing;
    timing.reserve(static_cast<std::size_t>(cycles) + 64);
    std::atomic<int> in_alter_cycles{0};
    (*link)->SetTimingCallback([&](const AdapterCycleTiming& t) {
      std::lock_guard<std::mutex> lock(mu);
      timing.push_back(t);
    });
    (*link)->SetStateCallback([&](const RobotStateSample& s) {
      if (s.flags & kStateInAlter) ++in_alter_cycles;
    });
    std::thread link_thread([&] { (*link)->Run(); });
    std::atomic<bool> feed{true};
    std::thread feeder([&] {
      const TimeNs t0 = MonotonicNowNs();
      while (feed) {
        const double t = NsToSeconds(MonotonicNowNs() - t0);
        ScrewCommand c;
        c.world_frame = true;
        c.v_mm_s = {-20 * std::sin(t), 20 * std::cos(t), 0};
        (*link)->SetScrew(c);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
    while (in_alter_cycles.load() < cycles + 1) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    feed = false;
    feeder.join();
    (*link)->Stop();
    link_thread.join();
    const EmulatorSnapshot snap = (*emu)->Snapshot();
    stop = true;
    emu_thread.join();
    std::filesystem::remove_all(dir);

    std::vector<AdapterCycleTiming> t;
    {
      std::lock_guard<std::mutex> lock(mu);
      t = timing;
    }
    // The last `cycles` + 1 receptions give `cycles` periods.
    if (t.size() > static_cast<std::size_t>(cycles) + 1) t.erase(t.begin(), t.end() - (cycles + 1));
    std::vector<double> period_ms, jitter_ms, proc_us;
    for (std::size_t i = 1; i < t.size(); ++i) {
      const double p = NsToSeconds(t[i].status_rx_ns - t[i - 1].status_rx_ns) * 1e3;
      period_ms.push_back(p);
      jitter_ms.push_back(std::abs(p - 28.0));
    }
    for (const auto& x : t) proc_us.push_back(NsToSeconds(x.processing_ns) * 1e6);
    const double jit_p50 = Percentile(jitter_ms, 0.5), jit_p99 = Percentile(jitter_ms, 0.99),
                 jit_max = Percentile(jitter_ms, 1.0);
    const double pr_p50 = Percentile(proc_us, 0.5), pr_p99 = Percentile(proc_us, 0.99), pr_max = Percentile(proc_us, 1.0);
    std::printf("\nALTER link, adapter vs emulator on a pty, 38400 bps, %zu cycles (SCHED_FIFO %d)\n", period_ms.size(), prio);
    std::printf("  %-34s %10s %10s %10s %10s\n", "quantity", "p50", "p99", "max", "target");
    std::printf("  %-34s %10.3f %10.3f %10.3f %10s\n", "cycle period at adapter [ms]", Percentile(period_ms, 0.5),
                Percentile(period_ms, 0.99), Percentile(period_ms, 1.0), "28");
    std::printf("  %-34s %10.3f %10.3f %10.3f %10s\n", "jitter |period - 28 ms| [ms]", jit_p50, jit_p99, jit_max, "p99<=1");
    std::printf("  %-34s %10.1f %10.1f %10.1f %10s\n", "adapter processing [us]", pr_p50, pr_p99, pr_max, "<=100");
    std::printf("  emulator: %llu missed cycles, %llu late corrections, %llu STATUS skipped, min slack %.3f ms\n\n",
                static_cast<unsigned long long>(snap.all_missed), static_cast<unsigned long long>(snap.corrections_late),
                static_cast<unsigned long long>(snap.statuses_skipped), NsToSeconds(snap.min_margin_ns) * 1e3);
    std::fflush(stdout);
    state.counters["jitter_p50_ms"] = jit_p50;
    state.counters["jitter_p99_ms"] = jit_p99;
    state.counters["jitter_max_ms"] = jit_max;
    state.counters["proc_p50_us"] = pr_p50;
    state.counters["proc_p99_us"] = pr_p99;
    state.counters["proc_max_us"] = pr_max;
    state.counters["missed"] = static_cast<double>(snap.all_missed);
  }
}
BENCHMARK(BM_LiveLink)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

AlterStatus SampleStatus() {
  AlterStatus s;
  s.cycle = 7;
  s.flags.in_alter = true;
  s.flags.arm_power = true;
  s.joints_deg = {0, 30, 60, 0, 45, 0};
  s.w_f = {900, 190, 480, 0, -45, 180};
  return s;
}

void BM_AdapterOnStatus(benchmark::State& state) {
  AlterAdapter a = *AlterAdapter::Create(AdapterConfig{});
  const AlterStatus s = SampleStatus();
  std::vector<std::uint8_t> payload;
  EncodeStatus(s, &payload);
  TimeNs now = 1'000'000'000;
  for (auto _ : state) {
    ScrewCommand c;
    c.v_mm_s = {20, 0, 5};
    c.w_deg_s = {0, 1, 0};
    c.received_ns = now;
    a.SetScrew(c);
    auto st = DecodeStatus(payload);
    const AdapterCycle out = a.OnStatus(*st, now, true);
    std::vector<std::uint8_t> corr;
    EncodeCorrection(out.correction, &corr);
    benchmark::DoNotOptimize(corr.data());
    now += 28'000'000;
  }
}
BENCHMARK(BM_AdapterOnStatus);

void BM_StatusDecode(benchmark::State& state) {
  std::vector<std::uint8_t> payload;
  EncodeStatus(SampleStatus(), &payload);
  DataMessage m;
  m.data = payload;
  const auto frame = Encode(m);
  DdcmpStreamDecoder d;
  std::vector<DecodeEvent> ev;
  for (auto _ : state) {
    ev.clear();
    d.Feed(frame, &ev);
    benchmark::DoNotOptimize(ev.data());
  }
}
BENCHMARK(BM_StatusDecode);

void BM_ControllerCycle(benchmark::State& state) {
  AlterController c = *AlterController::Create(ControllerConfig{});
  AlterCorrection enter;
  enter.enter = true;
  c.EndCycle(enter);
  int i = 0;
  for (auto _ : state) {
    AlterCorrection k;
    k.d_mm = {(i++ % 200) < 100 ? 0.5 : -0.5, 0, 0};
    benchmark::DoNotOptimize(c.EndCycle(k));
  }
}
BENCHMARK(BM_ControllerCycle);

void BM_Puma761SolveNearest(benchmark::State& state) {
  const models::Puma761 m = *models::Puma761::Create();
  const models::PumaJoints q = models::Puma761::FromDegrees({10, 30, 60, 10, 45, 20});
  const Pose X = m.ForwardKinematics(q);
  for (auto _ : state) benchmark::DoNotOptimize(m.SolveNearest(X, q));
}
BENCHMARK(BM_Puma761SolveNearest);

}  // namespace
}  // namespace hpt::puma_alter

BENCHMARK_MAIN();
