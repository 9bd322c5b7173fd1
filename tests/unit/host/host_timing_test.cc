#include "hpt/host/host_timing.h"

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

#include "hpt/core/realtime.h"

namespace hpt::host {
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
    // A later window announced while one is open (a player announces its next due time right
    // after the last): the open one is polled to its end, then the pollers sleep until the next.
    awake.During(MonotonicNowNs(), MonotonicNowNs() + 2 * kNsPerSecond);
    ASSERT_TRUE(Eventually(all_in('R')));
    awake.During(MonotonicNowNs() + 60 * kNsPerSecond, MonotonicNowNs() + 61 * kNsPerSecond);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_TRUE(all_in('R')()) << "the open window is kept to its end";
    EXPECT_TRUE(Eventually(all_in('S'))) << "between two windows every poller sleeps";
    // A window far ahead: the pollers sleep until it, and the object ends without waiting for it.
    awake.During(MonotonicNowNs() + 60 * kNsPerSecond, MonotonicNowNs() + 61 * kNsPerSecond);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_TRUE(Eventually(all_in('S'))) << "before the window every poller sleeps";
  }
  EXPECT_EQ(ThreadIds(), before) << "the pollers end with the object";
}

// A directory laid out as /sys with DAMON monitors in the given states ("" = no state file).
class FakeSysfs {
 public:
  FakeSysfs() : root_(std::filesystem::temp_directory_path() / ("hpt_sysfs_" + std::to_string(::getpid()))) {}
  ~FakeSysfs() { std::filesystem::remove_all(root_); }
  void Monitor(int n, const std::string& state, const std::string& sample_us) {
    const auto dir = Kdamond(n);
    std::filesystem::create_directories(dir / "contexts/0/monitoring_attrs/intervals");
    if (!state.empty()) std::ofstream(dir / "state") << state << "\n";
    if (!sample_us.empty()) std::ofstream(dir / "contexts/0/monitoring_attrs/intervals/sample_us") << sample_us << "\n";
  }
  std::filesystem::path Kdamond(int n) const { return root_ / "kernel/mm/damon/admin/kdamonds" / std::to_string(n); }
  std::string root() const { return root_.string(); }

 private:
  std::filesystem::path root_;
};

TEST(HostTimingNotesTest, NamesEachRunningDamonMonitorWithItsIntervalAndHowToStopIt) {
  FakeSysfs sys;
  sys.Monitor(0, "on", "500000");
  sys.Monitor(1, "off", "100000");
  sys.Monitor(2, "on", "not a number");
  const std::vector<std::string> notes = HostTimingNotes(sys.root());
  ASSERT_EQ(notes.size(), 2u) << "the two monitors that are on";
  const std::string state0 = (sys.Kdamond(0) / "state").string();
  EXPECT_NE(notes[0].find(state0 + " is on (samples every 500 ms)"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("echo off > " + state0), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("tools/quiet_host.sh"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find((sys.Kdamond(2) / "state").string() + " is on:"), std::string::npos)
      << "an unreadable interval is left out: " << notes[1];
}

TEST(HostTimingNotesTest, NothingIsReportedWithoutMonitorsOrWithThemOff) {
  FakeSysfs sys;
  EXPECT_TRUE(HostTimingNotes(sys.root()).empty()) << "no DAMON directory at all";
  sys.Monitor(0, "off", "500000");
  sys.Monitor(1, "", "500000");
  EXPECT_TRUE(HostTimingNotes(sys.root()).empty()) << "one off, one without a state file";
}

}  // namespace
}  // namespace hpt::host
