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
/// normal priority and says so once. What the host machine does to such threads (a DAMON monitor,
/// idle CPUs) is hpt/host/host_timing.h's.

#include <functional>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt {

/// Puts the calling thread under SCHED_FIFO at `priority` (1..99) and sets its timer slack to
/// 1 ns. Errors: kInvalidArgument for a priority outside 1..99, kPermissionDenied without
/// CAP_SYS_NICE (the thread keeps its normal scheduling; the message says so and what is
/// missing).
Status MakeThreadRealtime(int priority);

/// Puts every thread of the calling process that runs under normal scheduling (SCHED_OTHER,
/// SCHED_BATCH, SCHED_IDLE) under SCHED_FIFO at `priority` (1..99) with a 1 ns timer slack, and
/// leaves the threads already real time as they are; threads created afterwards inherit their
/// creator's policy. For a process that starts at normal priority and enters real time once it
/// is ready: its start (the middleware's discovery, loading, the first renders) then never holds
/// the CPUs at a real-time priority. A kernel thread at normal priority carries every byte of a
/// serial line and a pseudo-terminal (the tty layer's flip-buffer work), so a start under
/// SCHED_FIFO that fills every CPU stalls the ALTER link whose two ends run above it (measured:
/// five missed cycles in a row, and the controller out of ALTER, while the world and the client
/// started at priority 10 on two loaded CPUs). Errors: kInvalidArgument for a priority outside
/// 1..99, kPermissionDenied without CAP_SYS_NICE (the threads keep their scheduling; the message
/// says so and what is missing), kIoError when /proc/self/task cannot be read.
Status MakeProcessRealtime(int priority);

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

/// MakeProcessRealtime(priority) when `priority` > 0, its refusal printed once on stderr prefixed
/// by `who`. Returns true when granted.
bool EnterRealtimeProcess(const char* who, int priority);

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

}  // namespace hpt
