#include "hpt/core/realtime.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace hpt {
namespace {

// The process's thread ids, from /proc/self/task.
std::set<pid_t> ThreadIds() {
  std::set<pid_t> ids;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) ids.insert(std::stoi(e.path().filename()));
  return ids;
}

// A thread's state letter (R running or runnable, S sleeping, ...), from /proc/self/task/<tid>/stat.
char ThreadState(pid_t tid) {
  std::ifstream in("/proc/self/task/" + std::to_string(tid) + "/stat");
  std::string line;
  std::getline(in, line);
  const size_t close = line.rfind(')');  // the name may hold spaces and parentheses
  return close == std::string::npos || close + 2 >= line.size() ? '?' : line[close + 2];
}

// Waits (bounded: 10 s) until `done` holds.
bool Eventually(const std::function<bool()>& done) {
  for (int i = 0; i < 1000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

TEST(KeepCpusAwakeTest, OneIdlePollerPinnedToEachAskedCpuPollingOnlyInsideItsWindows) {
  const std::set<pid_t> before = ThreadIds();
  {
    const std::vector<int> allowed = AllowedCpus();
    ASSERT_FALSE(allowed.empty());
    std::vector<int> asked = allowed;
    asked.push_back(CPU_SETSIZE - 1);  // not this machine's: noted, not polled
    KeepCpusAwake awake(asked);
    ASSERT_EQ(awake.pollers(), static_cast<int>(allowed.size()));
    EXPECT_NE(awake.notes().find("CPU " + std::to_string(CPU_SETSIZE - 1)), std::string::npos) << awake.notes();
    if (!awake.holds_pm_qos()) {
      EXPECT_NE(awake.notes().find("/dev/cpu_dma_latency"), std::string::npos) << awake.notes();
    }
    // Each poller sets its policy and CPU as it starts.
    std::vector<pid_t> pollers;
    std::set<int> cpus;
    ASSERT_TRUE(Eventually([&] {
      pollers.clear();
      cpus.clear();
      for (pid_t tid : ThreadIds()) {
        if (before.count(tid) || ::sched_getscheduler(tid) != SCHED_IDLE) continue;
        cpu_set_t s;
        CPU_ZERO(&s);
        if (::sched_getaffinity(tid, sizeof(s), &s) != 0 || CPU_COUNT(&s) != 1) continue;
        for (int c = 0; c < CPU_SETSIZE; ++c) {
          if (CPU_ISSET(c, &s)) cpus.insert(c);
        }
        pollers.push_back(tid);
      }
      return static_cast<int>(pollers.size()) == awake.pollers() && cpus.size() == pollers.size();
    })) << pollers.size() << " pinned SCHED_IDLE threads on " << cpus.size() << " CPUs";
    const auto all_in = [&](char state) {
      return [&, state] {
        for (pid_t tid : pollers) {
          if (ThreadState(tid) != state) return false;
        }
        return true;
      };
    };
    EXPECT_TRUE(Eventually(all_in('S'))) << "no window yet: every poller sleeps";
    // A window open now: every poller polls (runnable) until it closes, then sleeps again.
    awake.During(MonotonicNowNs(), MonotonicNowNs() + 2 * kNsPerSecond);
    EXPECT_TRUE(Eventually(all_in('R'))) << "inside the window every poller polls";
    EXPECT_TRUE(Eventually(all_in('S'))) << "after the window every poller sleeps";
    // A window far ahead: the pollers sleep until it, and the object ends without waiting for it.
    awake.During(MonotonicNowNs() + 60 * kNsPerSecond, MonotonicNowNs() + 61 * kNsPerSecond);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_TRUE(Eventually(all_in('S'))) << "before the window every poller sleeps";
  }
  EXPECT_EQ(ThreadIds(), before) << "the pollers end with the object";
}

}  // namespace
}  // namespace hpt
