// Robot link benchmarks.
//  - BM_LiveLink: the ALTER adapter against the controller emulator at 38 400 bps for 2000
//    cycles (56 s) per leg, four legs in one run:
//      adapter/pty   the product: AdapterLink on the emulator's pseudo-terminal;
//      loop/pty      the adapter's loop (SerialPort, DDCMP, AlterAdapter, as AdapterLink::Run)
//                    on a pseudo-terminal;
//      loop/pty-master  the same, the emulator writing the pty master (its bytes then wait for
//                    the kernel's flip-buffer worker) instead of injecting into the slave;
//      loop/peer     the same loop and the same emulator on a socketpair instead of the pty.
//    Per leg: the period between STATUS receptions at the adapter, its jitter |period - 28 ms|,
//    the adapter's processing per cycle (from the read that completed STATUS to the CORRECTION
//    handed to the device, without the wait for the line), the emulator's lateness (the last
//    byte of STATUS written after it was due by the line model) and the transfer (written by the
//    emulator -> received by the adapter: the kernel's hand-over and the adapter's wake-up), each
//    p50/p99/max, the emulator's missed cycles, and the machine's floor (how late a SCHED_FIFO
//    thread wakes from 1 ms absolute sleeps meanwhile). The pty's share is the ratio of each pty
//    leg over loop/peer of the same quantity in the same run. Targets: jitter p99 <= 1 ms,
//    processing <= 100 us.
//  - BM_AdapterOnStatus, BM_StatusDecode, BM_ControllerCycle, BM_Puma761SolveNearest: the
//    per-cycle algorithms alone.
// Run: build/<dir>/bench/robot_link_bench [--benchmark_filter=...]. Environment:
// HPT_BENCH_CYCLES (2000), HPT_BENCH_RT_PRIORITY (SCHED_FIFO priority of both ends, default 20,
// 0 = off), HPT_BENCH_LEGS (comma list of adapter,pty,master,peer; default all), HPT_BENCH_LINE_WRITES
// (per_message or per_byte, default per_message), HPT_BENCH_SPIN_US (the emulator's spin_us,
// default 2000), HPT_BENCH_CPU (pin both ends to this CPU, default
// the last one, -1 unpinned).
#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hpt/puma_alter/adapter_link.h"
#include "hpt/puma_alter/emulator.h"
#include "hpt/core/realtime.h"

namespace hpt::puma_alter {
namespace {

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

std::string EnvString(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), std::floor(p * static_cast<double>(v.size() - 1) + 0.5)));
  return v[i];
}

struct Quantiles {
  double p50 = 0, p99 = 0, max = 0;
};
Quantiles Q(const std::vector<double>& v) { return {Percentile(v, 0.5), Percentile(v, 0.99), Percentile(v, 1.0)}; }

// The adapter's loop of AdapterLink::Run (read, DDCMP, AlterAdapter::OnStatus, CORRECTION,
// write), without reconnection and leaving, on any SerialPort: the host of the loop/pty and
// loop/peer legs, so that the two differ in the line only.
class LoopHost {
 public:
  LoopHost(SerialPort port, int prio) : port_(std::move(port)), prio_(prio), link_(AlterDdcmpDefaults()), decoder_(static_cast<std::size_t>(AlterDdcmpDefaults().max_data_bytes)),
                                        adapter_(*AlterAdapter::Create(AdapterConfig{})) {}
  void SetScrew(ScrewCommand c) {
    c.received_ns = MonotonicNowNs();
    std::lock_guard<std::mutex> lock(mu_);
    adapter_.SetScrew(c);
  }
  void Stop() { stop_ = true; }
  std::function<void(const AdapterCycleTiming&, bool in_alter)> on_cycle;

  void Run() {
    EnterRealtime("robot_link_bench", prio_, false);
    std::vector<std::uint8_t> tx;
    link_.Start(MonotonicNowNs(), &tx);
    (void)port_.WriteAll(tx, MonotonicNowNs() + 100 * kNsPerMs);
    std::uint8_t buf[512];
    std::vector<DecodeEvent> events;
    std::vector<std::vector<std::uint8_t>> delivered;
    while (!stop_.load()) {
      TimeNs now = MonotonicNowNs();
      auto n = port_.Read(buf, std::min(now + 5 * kNsPerMs, link_.NextTimerNs()));
      now = MonotonicNowNs();
      if (!n) break;
      tx.clear();
      delivered.clear();
      bool in_alter = false, answered = false;
      if (*n > 0) {
        events.clear();
        decoder_.Feed(std::span<const std::uint8_t>(buf, *n), &events);
        for (const DecodeEvent& e : events) link_.OnEvent(e, now, &tx, &delivered);
        if (!delivered.empty()) {
          auto status = DecodeStatus(delivered.back());
          if (status) {
            std::lock_guard<std::mutex> lock(mu_);
            const AdapterCycle cyc = adapter_.OnStatus(*status, now, link_.running());
            in_alter = status->flags.in_alter;
            if (link_.unacked() >= 2) link_.SendRep(now, &tx);
            std::vector<std::uint8_t> payload;
            EncodeCorrection(cyc.correction, &payload);
            (void)link_.SendData(payload, now, &tx);
            answered = true;
          }
        }
      }
      link_.Poll(now, &tx);
      if (link_.state() == DdcmpState::kFailed) {
        tx.clear();
        link_.Start(now, &tx);
      }
      if (!tx.empty()) (void)port_.WriteAll(tx, now + 28 * kNsPerMs);
      if (answered && on_cycle) on_cycle(AdapterCycleTiming{now, MonotonicNowNs() - now}, in_alter);
    }
  }

 private:
  SerialPort port_;
  int prio_;
  DdcmpLink link_;
  DdcmpStreamDecoder decoder_;
  std::mutex mu_;
  AlterAdapter adapter_;
  std::atomic<bool> stop_{false};
};

// Pins a thread to one CPU (cpu < 0: leaves it alone).
void Pin(std::thread& t, int cpu) {
  if (cpu < 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)::pthread_setaffinity_np(t.native_handle(), sizeof(set), &set);
}

// The machine's own floor: a SCHED_FIFO thread (one below the link's priority, so it never
// delays the link) sleeping to absolute 1 ms ticks of CLOCK_MONOTONIC and measuring how late it
// wakes. What it sees late, no loop on this machine can do better.
class TimerProbe {
 public:
  explicit TimerProbe(int prio) : thread_([this, prio] { Run(prio); }) {}
  ~TimerProbe() { Stop(); }
  std::vector<double> Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return late_us_;
  }

 private:
  void Run(int prio) {
    if (prio > 1) (void)MakeThreadRealtime(prio - 1);
    TimeNs next = MonotonicNowNs() + kNsPerMs;
    while (!stop_) {
      timespec ts{static_cast<time_t>(next / kNsPerSecond), static_cast<long>(next % kNsPerSecond)};
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      late_us_.push_back(NsToSeconds(MonotonicNowNs() - next) * 1e6);
      next += kNsPerMs;
    }
  }
  std::atomic<bool> stop_{false};
  std::vector<double> late_us_;
  std::thread thread_;
};

struct Leg {
  std::string name;
  std::vector<double> probe_us;
  bool ok = false;
  std::string error;
  std::vector<double> period_ms, jitter_ms, proc_us, late_us, transfer_us, emu_jitter_ms;
  std::uint64_t missed = 0, late = 0, skipped = 0;
  double min_slack_ms = 0;
  std::vector<EmulatorSnapshot::Late> late_log;
};

enum class LegKind { kAdapterPty, kLoopPty, kLoopPtyMaster, kLoopPeer };

const char* LegName(LegKind k) {
  switch (k) {
    case LegKind::kAdapterPty: return "adapter/pty";
    case LegKind::kLoopPty: return "loop/pty";
    case LegKind::kLoopPtyMaster: return "loop/pty-master";
    case LegKind::kLoopPeer: return "loop/peer";
  }
  return "?";
}
const char* LegKey(LegKind k) {
  switch (k) {
    case LegKind::kAdapterPty: return "adapter";
    case LegKind::kLoopPty: return "pty";
    case LegKind::kLoopPtyMaster: return "master";
    case LegKind::kLoopPeer: return "peer";
  }
  return "?";
}

Leg RunLeg(LegKind kind, int cycles, int prio, const EmulatorConfig& base, int cpu) {
  Leg leg;
  leg.name = LegName(kind);
  const auto dir = std::filesystem::temp_directory_path() / ("hpt_robot_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  EmulatorConfig ecfg = base;
  ecfg.realtime_priority = prio;
  if (kind == LegKind::kLoopPtyMaster) ecfg.pty_input = PtyInput::kMaster;
  Expected<std::unique_ptr<PumaEmulator>> emu = MakeError(ErrorCode::kInvalidArgument, "no leg");
  int host_fd = -1;
  if (kind == LegKind::kLoopPeer) {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      leg.error = "socketpair failed";
      return leg;
    }
    emu = PumaEmulator::CreateOnPeer(ecfg, sv[0]);
    host_fd = sv[1];
  } else {
    ecfg.link_path = (dir / "puma").string();
    emu = PumaEmulator::Create(ecfg);
  }
  if (!emu) {
    leg.error = emu.error().message;
    return leg;
  }
  std::mutex mu;
  std::vector<StatusWrite> writes;
  std::vector<AdapterCycleTiming> timing;
  writes.reserve(static_cast<std::size_t>(cycles) + 256);
  timing.reserve(static_cast<std::size_t>(cycles) + 256);
  (*emu)->SetStatusWriteObserver([&](const StatusWrite& w) {
    std::lock_guard<std::mutex> lock(mu);
    writes.push_back(w);
  });
  std::atomic<bool> stop{false};
  TimerProbe probe(prio);
  std::thread emu_thread([&] { (*emu)->Run(stop); });
  Pin(emu_thread, cpu);
  std::atomic<int> in_alter_cycles{0};
  auto record = [&](const AdapterCycleTiming& t) {
    std::lock_guard<std::mutex> lock(mu);
    timing.push_back(t);
  };
  std::function<void(const ScrewCommand&)> set_screw;
  std::function<void()> stop_host;
  std::thread host_thread;
  std::unique_ptr<AdapterLink> link;
  std::unique_ptr<LoopHost> loop;
  if (kind == LegKind::kAdapterPty) {
    AdapterLinkConfig lcfg;
    lcfg.device = (*emu)->device_path();
    lcfg.realtime_priority = prio;
    auto opened = AdapterLink::Open(lcfg);
    if (!opened) {
      stop = true;
      emu_thread.join();
      leg.error = opened.error().message;
      return leg;
    }
    link = std::move(*opened);
    link->SetTimingCallback(record);
    link->SetStateCallback([&](const RobotStateSample& s) {
      if (s.flags & kStateInAlter) ++in_alter_cycles;
    });
    set_screw = [&](const ScrewCommand& c) { link->SetScrew(c); };
    stop_host = [&] { link->Stop(); };
    host_thread = std::thread([&] { link->Run(); });
    Pin(host_thread, cpu);
  } else {
    auto port = kind == LegKind::kLoopPeer ? SerialPort::AdoptPeer(host_fd, "socketpair", 38400) : SerialPort::Open((*emu)->device_path(), 38400);
    if (!port) {
      stop = true;
      emu_thread.join();
      leg.error = port.error().message;
      return leg;
    }
    loop = std::make_unique<LoopHost>(std::move(*port), prio);
    loop->on_cycle = [&](const AdapterCycleTiming& t, bool in_alter) {
      record(t);
      if (in_alter) ++in_alter_cycles;
    };
    set_screw = [&](const ScrewCommand& c) { loop->SetScrew(c); };
    stop_host = [&] { loop->Stop(); };
    host_thread = std::thread([&] { loop->Run(); });
    Pin(host_thread, cpu);
  }
  std::atomic<bool> feed{true};
  std::thread feeder([&] {
    const TimeNs t0 = MonotonicNowNs();
    while (feed) {
      const double t = NsToSeconds(MonotonicNowNs() - t0);
      ScrewCommand c;
      c.world_frame = true;
      c.v_mm_s = {-20 * std::sin(t), 20 * std::cos(t), 0};
      set_screw(c);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const TimeNs give_up = MonotonicNowNs() + static_cast<TimeNs>(cycles + 200) * 28 * kNsPerMs;
  while (in_alter_cycles.load() < cycles + 1 && MonotonicNowNs() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  feed = false;
  feeder.join();
  stop_host();
  host_thread.join();
  const EmulatorSnapshot snap = (*emu)->Snapshot();
  stop = true;
  emu_thread.join();
  leg.probe_us = probe.Stop();
  std::filesystem::remove_all(dir);

  std::vector<AdapterCycleTiming> t;
  std::vector<StatusWrite> w;
  {
    std::lock_guard<std::mutex> lock(mu);
    t = timing;
    w = writes;
  }
  // The last `cycles` + 1 receptions give `cycles` periods.
  if (t.size() > static_cast<std::size_t>(cycles) + 1) t.erase(t.begin(), t.end() - (cycles + 1));
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double p = NsToSeconds(t[i].status_rx_ns - t[i - 1].status_rx_ns) * 1e3;
    leg.period_ms.push_back(p);
    leg.jitter_ms.push_back(std::abs(p - 28.0));
  }
  for (const auto& x : t) leg.proc_us.push_back(NsToSeconds(x.processing_ns) * 1e6);
  // Each reception against the last STATUS written before it.
  std::size_t j = 0;
  const StatusWrite* prev = nullptr;
  for (const auto& x : t) {
    while (j < w.size() && w[j].written_ns <= x.status_rx_ns) ++j;
    if (j == 0) continue;
    const StatusWrite& sw = w[j - 1];
    leg.transfer_us.push_back(NsToSeconds(x.status_rx_ns - sw.written_ns) * 1e6);
    leg.late_us.push_back(NsToSeconds(sw.written_ns - sw.due_ns) * 1e6);
    if (prev != nullptr && sw.cycle == prev->cycle + 1) {
      leg.emu_jitter_ms.push_back(std::abs(NsToSeconds(sw.written_ns - prev->written_ns) * 1e3 - 28.0));
    }
    prev = &sw;
  }
  leg.missed = snap.all_missed;
  leg.late = snap.corrections_late;
  leg.skipped = snap.statuses_skipped;
  leg.min_slack_ms = NsToSeconds(snap.min_margin_ns) * 1e3;
  leg.late_log = snap.late_log;
  leg.ok = t.size() > static_cast<std::size_t>(cycles);
  if (!leg.ok) leg.error = "only " + std::to_string(t.size()) + " cycles in ALTER";
  return leg;
}

void PrintRow(const char* what, const Quantiles& q, const char* fmt_unit, const char* target) {
  if (std::string(fmt_unit) == "us") {
    std::printf("    %-40s %10.1f %10.1f %10.1f %10s\n", what, q.p50, q.p99, q.max, target);
  } else {
    std::printf("    %-40s %10.3f %10.3f %10.3f %10s\n", what, q.p50, q.p99, q.max, target);
  }
}

double Ratio(double a, double b) { return b > 0 ? a / b : 0; }

void BM_LiveLink(benchmark::State& state) {
  const int cycles = EnvInt("HPT_BENCH_CYCLES", 2000);
  const int prio = EnvInt("HPT_BENCH_RT_PRIORITY", kDefaultRealtimePriority);
  const std::string legs = EnvString("HPT_BENCH_LEGS", "adapter,pty,master,peer");
  EmulatorConfig base;
  // The emulator at its most punctual: one wake-up per message, 2 ms of spin before it is due.
  base.line_writes = LineWrites::kPerMessage;
  base.spin_us = 2000;
  const std::string writes = EnvString("HPT_BENCH_LINE_WRITES", "");
  if (writes == "per_byte") base.line_writes = LineWrites::kPerByte;
  if (writes == "per_message") base.line_writes = LineWrites::kPerMessage;
  if (std::getenv("HPT_BENCH_SPIN_US") != nullptr) base.spin_us = EnvInt("HPT_BENCH_SPIN_US", 0);
  // Both ends on the last CPU by default (local hand-overs, see realtime.h); -1 unpinned.
  const int cpu = EnvInt("HPT_BENCH_CPU", static_cast<int>(std::thread::hardware_concurrency()) - 1);
  for (auto _ : state) {
    std::map<std::string, Leg> done;
    std::printf("\nALTER link, adapter vs emulator, 38400 bps, %d cycles per leg, SCHED_FIFO %d, emulator writes %s, spin %.0f us, %s\n",
                cycles, prio, base.line_writes == LineWrites::kPerByte ? "per byte" : "per message", base.spin_us,
                cpu < 0 ? "threads unpinned" : ("both ends on CPU " + std::to_string(cpu)).c_str());
    for (LegKind kind : {LegKind::kAdapterPty, LegKind::kLoopPty, LegKind::kLoopPtyMaster, LegKind::kLoopPeer}) {
      const char* key = LegKey(kind);
      if (legs.find(key) == std::string::npos) continue;
      Leg leg = RunLeg(kind, cycles, prio, base, cpu);
      if (!leg.ok) {
        state.SkipWithError((leg.name + ": " + leg.error).c_str());
        return;
      }
      std::printf("  %s\n    %-40s %10s %10s %10s %10s\n", leg.name.c_str(), "quantity", "p50", "p99", "max", "target");
      PrintRow("cycle period at adapter [ms]", Q(leg.period_ms), "ms", "28");
      PrintRow("jitter |period - 28 ms| [ms]", Q(leg.jitter_ms), "ms", "p99<=1");
      PrintRow("adapter processing [us]", Q(leg.proc_us), "us", "<=100");
      PrintRow("emulator: STATUS written after due [us]", Q(leg.late_us), "us", "");
      PrintRow("emulator: jitter of its writes [ms]", Q(leg.emu_jitter_ms), "ms", "");
      PrintRow("transfer written -> received [us]", Q(leg.transfer_us), "us", "");
      PrintRow("machine: FIFO 1 ms timer wakes late [us]", Q(leg.probe_us), "us", "");
      const auto worst = std::max_element(leg.period_ms.begin(), leg.period_ms.end());
      if (worst != leg.period_ms.end() && *worst > 29.0) {
        std::printf("    longest period %.3f ms at reception %zu of %zu\n", *worst, static_cast<std::size_t>(worst - leg.period_ms.begin()),
                    leg.period_ms.size());
      }
      std::printf("    emulator: %llu missed cycles, %llu late corrections, %llu STATUS skipped, min slack %.3f ms\n",
                  static_cast<unsigned long long>(leg.missed), static_cast<unsigned long long>(leg.late),
                  static_cast<unsigned long long>(leg.skipped), leg.min_slack_ms);
      if (!leg.late_log.empty()) {
        // A CORRECTION is 9.9 ms on the line and due 20 ms after STATUS: read more than ~10 ms
        // after STATUS it was held up before the emulator could read it (host or kernel), not on
        // the line.
        std::printf("    late corrections, read by the emulator after the end of their STATUS [ms]:");
        for (const auto& l : leg.late_log) std::printf(" %.1f", NsToSeconds(l.read_after_status_ns) * 1e3);
        std::printf("\n");
      }
      std::fflush(stdout);
      std::string c = leg.name + "_";
      std::replace(c.begin(), c.end(), '/', '_');
      std::replace(c.begin(), c.end(), '-', '_');
      state.counters[c + "jitter_p99_ms"] = Q(leg.jitter_ms).p99;
      state.counters[c + "jitter_max_ms"] = Q(leg.jitter_ms).max;
      state.counters[c + "proc_p99_us"] = Q(leg.proc_us).p99;
      state.counters[c + "transfer_p99_us"] = Q(leg.transfer_us).p99;
      state.counters[c + "missed"] = static_cast<double>(leg.missed);
      done[key] = std::move(leg);
    }
    // The pty's share: each pty leg over the peer leg (same loop, same emulator, same run).
    for (const char* key : {"pty", "master"}) {
      if (done.count(key) == 0 || done.count("peer") == 0) continue;
      const Leg& a = done[key];
      const Leg& b = done["peer"];
      std::printf("  the pty's share, %s over %s (same loop and emulator):\n", a.name.c_str(), b.name.c_str());
      std::printf("    jitter p99 %.3f / %.3f ms = %.1fx, max %.3f / %.3f ms = %.1fx\n", Q(a.jitter_ms).p99, Q(b.jitter_ms).p99,
                  Ratio(Q(a.jitter_ms).p99, Q(b.jitter_ms).p99), Q(a.jitter_ms).max, Q(b.jitter_ms).max, Ratio(Q(a.jitter_ms).max, Q(b.jitter_ms).max));
      std::printf("    transfer p50 %.1f / %.1f us = %.1fx, p99 %.1f / %.1f us = %.1fx, max %.1f / %.1f us = %.1fx\n", Q(a.transfer_us).p50,
                  Q(b.transfer_us).p50, Ratio(Q(a.transfer_us).p50, Q(b.transfer_us).p50), Q(a.transfer_us).p99, Q(b.transfer_us).p99,
                  Ratio(Q(a.transfer_us).p99, Q(b.transfer_us).p99), Q(a.transfer_us).max, Q(b.transfer_us).max,
                  Ratio(Q(a.transfer_us).max, Q(b.transfer_us).max));
      std::printf("    processing p99 %.1f / %.1f us = %.1fx; misses %llu / %llu\n", Q(a.proc_us).p99, Q(b.proc_us).p99,
                  Ratio(Q(a.proc_us).p99, Q(b.proc_us).p99), static_cast<unsigned long long>(a.missed), static_cast<unsigned long long>(b.missed));
      const std::string k = std::string(key) + "_over_peer_";
      state.counters[k + "jitter_p99"] = Ratio(Q(a.jitter_ms).p99, Q(b.jitter_ms).p99);
      state.counters[k + "transfer_p99"] = Ratio(Q(a.transfer_us).p99, Q(b.transfer_us).p99);
    }
    std::printf("\n");
    std::fflush(stdout);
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
