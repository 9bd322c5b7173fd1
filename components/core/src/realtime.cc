#include "hpt/core/realtime.h"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace hpt {
namespace {

// True when the process may lock any amount of memory: CAP_IPC_LOCK (bit 14 of CapEff in
// /proc/self/status) or an unlimited RLIMIT_MEMLOCK. With MCL_FUTURE and a finite limit, every
// later allocation beyond the limit would fail, so only an unlimited lock is attempted.
bool MayLockAllMemory() {
  rlimit r{};
  if (::getrlimit(RLIMIT_MEMLOCK, &r) == 0 && r.rlim_cur == RLIM_INFINITY) return true;
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("CapEff:", 0) != 0) continue;
    const unsigned long long caps = std::stoull(line.substr(7), nullptr, 16);
    return (caps >> 14) & 1ULL;
  }
  return false;
}

}  // namespace

Status MakeThreadRealtime(int priority) {
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
  if (priority < 1 || priority > 99) {
    return MakeError(ErrorCode::kInvalidArgument, "realtime_priority " + std::to_string(priority) + " is outside 1..99");
  }
  sched_param p{};
  p.sched_priority = priority;
  const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p);
  if (rc != 0) {
    return MakeError(ErrorCode::kPermissionDenied,
                     "SCHED_FIFO priority " + std::to_string(priority) + " refused (" + std::strerror(rc) +
                         "; needs CAP_SYS_NICE or an RLIMIT_RTPRIO >= " + std::to_string(priority) +
                         "): running at normal priority, the cycle timing will follow the machine's load "
                         "(set realtime_priority to 0 to silence this)");
  }
  return Ok();
}

Status MakeProcessRealtime(int priority) {
  if (priority < 1 || priority > 99) {
    return MakeError(ErrorCode::kInvalidArgument, "realtime_priority " + std::to_string(priority) + " is outside 1..99");
  }
  sched_param p{};
  p.sched_priority = priority;
  // A thread that a normal thread creates during a pass is seen by the next one; the scans stop
  // at the first pass that changes nothing.
  for (int pass = 0; pass < 8; ++pass) {
    bool changed = false;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator("/proc/self/task", ec)) {
      const std::string name = entry.path().filename().string();
      const pid_t tid = static_cast<pid_t>(std::strtol(name.c_str(), nullptr, 10));
      if (tid <= 0) continue;
      const int policy = ::sched_getscheduler(tid);
      if (policy < 0 || policy == SCHED_FIFO || policy == SCHED_RR || policy == SCHED_DEADLINE) continue;
      if (::sched_setscheduler(tid, SCHED_FIFO, &p) != 0) {
        const int err = errno;
        if (err == ESRCH) continue;  // the thread ended meanwhile
        return MakeError(ErrorCode::kPermissionDenied,
                         "SCHED_FIFO priority " + std::to_string(priority) + " for thread " + name + " refused (" +
                             std::strerror(err) + "; needs CAP_SYS_NICE or an RLIMIT_RTPRIO >= " + std::to_string(priority) +
                             "): running at normal priority, the cycle timing will follow the machine's load "
                             "(set the priority to 0 to silence this)");
      }
      changed = true;
      // The timer slack of another thread is only writable here (best effort: needs CAP_SYS_NICE).
      std::ofstream("/proc/" + name + "/timerslack_ns") << 1;
    }
    if (ec) {
      return MakeError(ErrorCode::kIoError, "/proc/self/task: " + ec.message());
    }
    if (!changed) break;
  }
  return Ok();
}

bool EnterRealtimeProcess(const char* who, int priority) {
  if (priority <= 0) return true;
  if (Status s = MakeProcessRealtime(priority); !s) {
    std::fprintf(stderr, "%s: %s\n", who, s.error().message.c_str());
    return false;
  }
  return true;
}

Status LockProcessMemory() {
  if (!MayLockAllMemory()) {
    return MakeError(ErrorCode::kPermissionDenied,
                     "mlockall not attempted (needs CAP_IPC_LOCK or an unlimited RLIMIT_MEMLOCK): pages may be faulted "
                     "in during a cycle (set lock_memory to false to silence this)");
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return Ok();
  const int err = errno;
  if (err == EPERM || err == ENOMEM || err == EAGAIN) {
    return MakeError(ErrorCode::kPermissionDenied,
                     std::string("mlockall refused (") + std::strerror(err) +
                         "; needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK): pages may be faulted in during a cycle "
                         "(set lock_memory to false to silence this)");
  }
  return MakeError(ErrorCode::kIoError, std::string("mlockall failed: ") + std::strerror(err));
}

Status PinThreadToCpu(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return MakeError(ErrorCode::kInvalidArgument, "cpu " + std::to_string(cpu) + " does not exist");
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int rc = ::pthread_setaffinity_np(::pthread_self(), sizeof(set), &set);
  if (rc != 0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "cpu " + std::to_string(cpu) + " refused (" + std::strerror(rc) + "): not a CPU this process may use");
  }
  return Ok();
}

Status RunWithRealtimeInheritance(int priority, const std::function<void()>& fn) {
  Status result = Ok();
  std::thread t([&] {
    result = MakeThreadRealtime(priority);
    fn();
  });
  t.join();
  return result;
}

bool EnterRealtime(const char* who, int priority, bool lock_memory, int cpu) {
  bool all = true;
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
  if (cpu >= 0) {
    if (Status s = PinThreadToCpu(cpu); !s) {
      std::fprintf(stderr, "%s: %s; running on any CPU\n", who, s.error().message.c_str());
      all = false;
    }
  }
  if (priority > 0) {
    if (Status s = MakeThreadRealtime(priority); !s) {
      std::fprintf(stderr, "%s: %s\n", who, s.error().message.c_str());
      all = false;
    }
  }
  if (lock_memory) {
    if (Status s = LockProcessMemory(); !s) {
      std::fprintf(stderr, "%s: %s\n", who, s.error().message.c_str());
      all = false;
    }
  }
  return all;
}

std::vector<int> AllowedCpus() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  std::vector<int> cpus;
  if (::pthread_getaffinity_np(::pthread_self(), sizeof(allowed), &allowed) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &allowed)) cpus.push_back(cpu);
  }
  return cpus;
}

}  // namespace hpt
