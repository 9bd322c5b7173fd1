#include "hpt/host/host_timing.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "hpt/core/realtime.h"

namespace hpt::host {

std::vector<std::string> HostTimingNotes(const std::string& sysfs_root) {
  namespace fs = std::filesystem;
  std::vector<std::string> notes;
  const fs::path kdamonds = fs::path(sysfs_root) / "kernel/mm/damon/admin/kdamonds";
  std::error_code ec;
  std::vector<fs::path> monitors;
  for (const auto& e : fs::directory_iterator(kdamonds, ec)) {
    if (e.is_directory(ec)) monitors.push_back(e.path());
  }
  std::sort(monitors.begin(), monitors.end());
  const auto first_word = [](const fs::path& file) {
    std::ifstream in(file);
    std::string word;
    in >> word;
    return word;
  };
  for (const auto& m : monitors) {
    const std::string state = (m / "state").string();
    if (first_word(state) != "on") continue;
    std::string note = "DAMON monitor " + state + " is on";
    const std::string sample_us = first_word(m / "contexts/0/monitoring_attrs/intervals/sample_us");
    if (!sample_us.empty() && sample_us.size() < 16 && sample_us.find_first_not_of("0123456789") == std::string::npos) {
      note += " (samples every " + std::to_string(std::strtoull(sample_us.c_str(), nullptr, 10) / 1000) + " ms)";
    }
    note += ": its passes can stall real-time threads for about a millisecond (`echo off > " + state +
            "` stops it, `echo on` restarts it; tools/quiet_host.sh does both around a command)";
    notes.push_back(std::move(note));
  }
  return notes;
}

KeepCpusAwake::KeepCpusAwake(const std::vector<int>& cpus) {
  const std::vector<int> allowed = AllowedCpus();
  for (int cpu : cpus) {
    if (std::find(allowed.begin(), allowed.end(), cpu) == allowed.end()) {
      if (!notes_.empty()) notes_ += "; ";
      notes_ += "CPU " + std::to_string(cpu) + " is not one this thread may use: not polled";
      continue;
    }
    threads_.emplace_back([this, cpu] { Poll(cpu); });
  }
  pm_qos_fd_ = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  const int32_t zero_us = 0;
  if (pm_qos_fd_ < 0 || ::write(pm_qos_fd_, &zero_us, sizeof(zero_us)) != static_cast<ssize_t>(sizeof(zero_us))) {
    if (!notes_.empty()) notes_ += "; ";
    notes_ += std::string("no PM QoS request: /dev/cpu_dma_latency: ") + std::strerror(errno);
    if (pm_qos_fd_ >= 0) ::close(pm_qos_fd_);
    pm_qos_fd_ = -1;
  }
}

void KeepCpusAwake::Poll(int cpu) {
  sched_param idle{};  // first: a thread created by a SCHED_FIFO one inherits its policy
  (void)::pthread_setschedparam(::pthread_self(), SCHED_IDLE, &idle);
  (void)PinThreadToCpu(cpu);
  constexpr TimeNs kMaxNapNs = 20'000'000;  // a nap before a far window is cut to see new ones
  // Polls while the window ending at hold_ns_ (one announced earlier, still open) or the
  // current one [from_ns_, until_ns_) holds the time; naps until the current one opens.
  const auto polling = [this](TimeNs t) {
    return t < hold_ns_.load(std::memory_order_relaxed) ||
           (t >= from_ns_.load(std::memory_order_relaxed) && t < until_ns_.load(std::memory_order_relaxed));
  };
  for (;;) {
    const uint64_t seen = generation_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    const TimeNs now = MonotonicNowNs();
    if (polling(now)) {
      while (!stop_.load(std::memory_order_relaxed) && polling(MonotonicNowNs())) CpuRelax();
      continue;
    }
    if (now < until_ns_.load(std::memory_order_acquire)) {
      const TimeNs wake = std::min(from_ns_.load(std::memory_order_acquire), now + kMaxNapNs);
      const timespec ts{static_cast<time_t>(wake / kNsPerSecond), static_cast<long>(wake % kNsPerSecond)};
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      continue;
    }
    generation_.wait(seen, std::memory_order_acquire);
  }
}

void KeepCpusAwake::During(TimeNs from_ns, TimeNs until_ns) {
  const TimeNs now = MonotonicNowNs();
  const TimeNs until = until_ns_.load(std::memory_order_relaxed);
  if (until > now && from_ns <= until) {
    until_ns_.store(std::max(until, until_ns), std::memory_order_release);  // the open window goes on
  } else {
    // A later window: the open one, if any (begun, not ended), is kept to its end; one not begun
    // is replaced. Start before end: a poller that reads the new end with the old start only
    // polls early.
    const bool open = until > now && from_ns_.load(std::memory_order_relaxed) <= now;
    if (open) hold_ns_.store(std::max(hold_ns_.load(std::memory_order_relaxed), until), std::memory_order_release);
    from_ns_.store(from_ns, std::memory_order_release);
    until_ns_.store(until_ns, std::memory_order_release);
  }
  generation_.fetch_add(1, std::memory_order_acq_rel);
  generation_.notify_all();
}

KeepCpusAwake::~KeepCpusAwake() {
  stop_.store(true, std::memory_order_release);
  generation_.fetch_add(1, std::memory_order_acq_rel);
  generation_.notify_all();
  for (auto& t : threads_) t.join();
  if (pm_qos_fd_ >= 0) ::close(pm_qos_fd_);  // closing the device withdraws the request
}

}  // namespace hpt::host
