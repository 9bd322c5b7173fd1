#pragma once
/// @file
/// Real-time scheduling for the project's time-critical threads and processes.
///
/// Both ends of the ALTER link (apps/puma_sim and apps/alter_adapter) run their cycle loop under
/// SCHED_FIFO when they may (the 28 ms cycle leaves under 2 ms of slack at 38 400 bps, see
/// puma_alter/alter_profile.h), and so may the processes of the capture -> CORRECTION chain (the
/// world, the client, the adapter's middleware threads: `--rt-priority`) and a replay's
/// subscribers: a thread at normal priority shares the CPU with every other process and wakes a
/// scheduler slice (up to a 4 ms tick) late under load. A thread created by a SCHED_FIFO thread
/// inherits its policy (the default of pthread_create), so a process that enters real time at
/// the top of main, before it creates its participant, runs its middleware's reception and event
/// threads and its own threads at that priority. Memory is locked (mlockall) so that a page fault
/// never stalls a cycle. Both need privileges (CAP_SYS_NICE or an RLIMIT_RTPRIO at least the
/// priority; CAP_IPC_LOCK or a large RLIMIT_MEMLOCK); without them the thread keeps running at
/// normal priority and says so once.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt {

/// Puts the calling thread under SCHED_FIFO at `priority` (1..99) and sets its timer slack to
/// 1 ns. Errors: kInvalidArgument for a priority outside 1..99, kPermissionDenied without
/// CAP_SYS_NICE (the thread keeps its normal scheduling; the message says so and what is
/// missing).
Status MakeThreadRealtime(int priority);

/// Locks the process's current and future pages in memory (mlockall). Only attempted with
/// CAP_IPC_LOCK or an unlimited RLIMIT_MEMLOCK (under a finite limit MCL_FUTURE would make later
/// allocations fail). Errors: kPermissionDenied when not attempted or refused (nothing is
/// locked), kIoError otherwise.
Status LockProcessMemory();

/// Restricts the calling thread to CPU `cpu` (>= 0). Running both ends of a link on one CPU
/// turns every hand-over into a local wake-up: a wake-up on another CPU needs an interrupt to
/// that CPU, which a virtual machine under load may deliver milliseconds late. Errors:
/// kInvalidArgument for a CPU that does not exist or is not allowed to the process.
Status PinThreadToCpu(int cpu);

/// Runs `fn` on a new thread put under SCHED_FIFO `priority` (1..99) and waits for it: what `fn`
/// creates (a participant, and with it the middleware's reception and event threads) inherits
/// the policy, while the caller keeps its own. Returns the refusal (MakeThreadRealtime's errors;
/// `fn` then ran at normal priority) or Ok.
Status RunWithRealtimeInheritance(int priority, const std::function<void()>& fn);

/// What a real-time thread (a link loop, or a process's main thread before it starts any other) does at start: CPU `cpu` when >= 0, SCHED_FIFO at `priority` when > 0 and,
/// when `lock_memory`, mlockall. Each refusal is printed once on stderr prefixed by `who`
/// ("puma_sim: ..."); the loop runs on either way. Returns true when everything asked for was
/// granted.
bool EnterRealtime(const char* who, int priority, bool lock_memory, int cpu = -1);

/// One step of a busy-wait: the pause (x86) or yield (Arm) instruction, which lets the core's
/// sibling thread run and saves power while polling.
inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

/// The CPUs the calling thread may run on (its affinity mask), ascending; empty when it cannot be read.
std::vector<int> AllowedCpus();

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

}  // namespace hpt
