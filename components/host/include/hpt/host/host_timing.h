#pragma once
/// @file
/// Diagnostics and tuning of the host machine for the project's real-time threads: what the
/// machine runs that is known to stall them (HostTimingNotes), and CPUs kept out of idle around
/// announced moments (KeepCpusAwake). The process's own scheduling (SCHED_FIFO, memory locking,
/// CPU pinning) is hpt/core/realtime.h's.

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "hpt/core/time.h"

namespace hpt::host {

/// What this machine runs that is known to stall real-time threads, one sentence each naming
/// the setting and how to stop it; empty when nothing is found. Read under `sysfs_root`
/// (normally /sys; a test passes a directory of its own). Found so far:
///  - a running DAMON monitor (kernel/mm/damon/admin/kdamonds/<n>/state "on"). On the project's
///    2-vCPU paravirtual machine each of its sampling passes (every 500 ms there) stalled the
///    replay's and its subscribers' threads for about 1.2 ms (the session replay of
///    tests/system/recorder: inter-arrival p99 within 1 ms in 14 of 26 runs with it on, 16 of 18
///    with it paused).
/// Reading never fails: what cannot be read is not reported.
std::vector<std::string> HostTimingNotes(const std::string& sysfs_root = "/sys");

/// Keeps CPUs from halting through windows of time announced ahead (During()). A halted CPU
/// wakes late for its timer or for another CPU's wake-up interrupt: on the project's 2-vCPU
/// virtual machine a SCHED_FIFO thread sleeping 28 ms woke p50 86 us / p99 0.74 ms late, and
/// 27 / 112 us on a CPU kept awake (on bare metal a deep C-state's exit costs tens to hundreds of
/// microseconds). But a virtual machine whose vCPUs are all busy all the time has them preempted
/// by its host (measured here with both vCPUs busy: 12-23 stalls > 0.5 ms in 5 s, up to 3.6 ms;
/// with one busy, none), so CPUs are kept awake only around the moments that need a prompt
/// wake-up, such as a player's due times. Two means, each used where allowed:
///  - one thread on each CPU of `cpus` (those the process may use), pinned there at SCHED_IDLE,
///    sleeps until a window opens and polls with the pause instruction until it closes. SCHED_IDLE
///    gives way to every other thread at once, so it delays no one on its CPU;
///  - the PM QoS request "CPU wake-up latency 0 us" (/dev/cpu_dma_latency, held open while the
///    object lives), which keeps a cpuidle driver's CPUs out of deep idle states (it needs write
///    access to the device).
/// Nothing here fails: notes() says what was refused. During() is for one thread at a time.
class KeepCpusAwake {
 public:
  explicit KeepCpusAwake(const std::vector<int>& cpus);
  ~KeepCpusAwake();
  KeepCpusAwake(const KeepCpusAwake&) = delete;
  KeepCpusAwake& operator=(const KeepCpusAwake&) = delete;

  /// Keeps the CPUs awake from `from_ns` to `until_ns` (MonotonicNowNs time); a window that
  /// overlaps the current one extends it, a later one is polled after the open one ends and
  /// the pollers sleep between the two. Windows are announced in time order. Each poller wakes
  /// on its own timer at `from_ns`, so announce a window at least a wake-up latency ahead.
  /// Lock-free; one futex wake per call.
  void During(TimeNs from_ns, TimeNs until_ns);

  /// Polling threads started (one per allowed CPU of `cpus`).
  int pollers() const { return static_cast<int>(threads_.size()); }
  /// True while the PM QoS request is held.
  bool holds_pm_qos() const { return pm_qos_fd_ >= 0; }
  /// What was refused, "" when nothing was.
  const std::string& notes() const { return notes_; }

 private:
  void Poll(int cpu);

  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> generation_{0};  // bumped by each During() and by the destructor
  std::atomic<TimeNs> from_ns_{0};
  std::atomic<TimeNs> until_ns_{0};
  std::atomic<TimeNs> hold_ns_{0};  // the end of an earlier window still open when a later one came
  std::vector<std::thread> threads_;
  int pm_qos_fd_ = -1;
  std::string notes_;
};

}  // namespace hpt::host
