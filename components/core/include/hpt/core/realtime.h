#pragma once
/// @file
/// Real-time scheduling for the link loops (the 28 ms cycle leaves under 2 ms of slack at
/// 38 400 bps, see alter_profile.h).
///
/// Both ends of the ALTER link (apps/puma_sim and apps/alter_adapter) run their cycle loop
/// under SCHED_FIFO when they may: a loop at normal priority shares the CPU with every other
/// process and wakes a scheduler slice (up to a 4 ms tick) late under load. Memory is locked
/// (mlockall) so that a page fault never stalls a cycle. Both need privileges (CAP_SYS_NICE or an
/// RLIMIT_RTPRIO at least the priority; CAP_IPC_LOCK or a large RLIMIT_MEMLOCK); without them the
/// loop keeps running at normal priority and says so once.

#include "hpt/core/expected.h"

namespace hpt::puma_alter {

/// The default SCHED_FIFO priority of the link loops: above every normal process, below the
/// kernel's own real-time threads (threaded interrupts run at 50, migration and watchdog at 99).
constexpr int kDefaultRealtimePriority = 20;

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

/// What a link loop does at start: CPU `cpu` when >= 0, SCHED_FIFO at `priority` when > 0 and,
/// when `lock_memory`, mlockall. Each refusal is printed once on stderr prefixed by `who`
/// ("puma_sim: ..."); the loop runs on either way. Returns true when everything asked for was
/// granted.
bool EnterRealtime(const char* who, int priority, bool lock_memory, int cpu = -1);

}  // namespace hpt::puma_alter
