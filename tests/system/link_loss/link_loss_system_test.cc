// A lost robot link in the live session. The demo's four processes run as in hpt_demo (the
// emulated PUMA 761 on a pseudo-terminal, the ALTER adapter, the world, the client) over DDS
// shared memory, with the demo's own session, participant and adapter files (hpt_demo writes
// them before it looks for the apps; an empty --bin-dir stops it there). Mid-teach the adapter
// is stopped for 2 s (SIGSTOP, then SIGCONT: robot states really stop, the emulator holds the
// arm) or killed (SIGKILL: the link is lost for good). A reader of its own on the session's
// domain watches the robot states, the controller's status and the path points.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/time.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/teach.h"
#include "hpt/path_store/path.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using testing::AppPath;
using testing::Process;
using testing::RunProcess;

constexpr double kCycleMs = 28.0;  // the ALTER cycle
// The watchdog's requirement: a lost link is detected within 3 ALTER cycles of the first robot
// state that did not come, i.e. within 4 cycles of the last one that did.
constexpr double kDetectBoundMs = 4 * kCycleMs;
// The operator moves 25 mm/s and the path keeps a vector every 10 cycles: 7 mm apart. A 2 s
// outage left a silent hole of 57.7 mm in the trial; inside one segment no two vectors may lie
// further apart than 20 mm (about three spacings).
constexpr double kMaxStepInSegmentMm = 20.0;
// The robot's limit (the PBVS's linear_limit_mm_s, 2.8 mm a cycle) with 5 % for the wire's
// resolution, measured over 10 cycles of the controller's counter: the emulator applies a
// CORRECTION when it lands, so a STATUS may report one step late and the next two at once (seen
// on a loaded machine: 123.6 mm/s over 3 cycles, i.e. 4 steps in 3), so a window of N cycles may
// hold N + 1 steps. And the resume ramp's bound over the first 3 cycles after the first motion:
// from zero at 250 mm/s^2 the speed is at most 7, 14, 21 mm/s, so on average 14 mm/s; the trial's
// catch-up reached 66 mm/s on average over 1.1 s.
constexpr int kSpeedWindowCycles = 10;
constexpr double kSpeedLimitMmS = 100.0 * 1.05 * (kSpeedWindowCycles + 1) / kSpeedWindowCycles;
constexpr double kRampBoundMmS = 21.0;

// One robot state as seen by the test's reader.
struct State {
  TimeNs stamp_ns = 0;
  std::uint32_t cycle = 0;
  Eigen::Vector3d p_mm = Eigen::Vector3d::Zero();
};

// The test's reader of the session: robot states, controller statuses, path points.
class Watch {
 public:
  bool Open(int domain) {
    framework::ParticipantConfig c;
    c.domain_id = domain;
    c.transport = framework::TransportProfile::kShm;
    c.name = "link_loss_test";
    auto p = framework::Participant::Create(c);
    if (!p) {
      ADD_FAILURE() << p.error().ToString();
      return false;
    }
    participant_ = *p;
    framework::EndpointOpener open(*participant_);
    auto a = open.Reader<msg::RobotState>(framework::topics::kRobotState, &robot_sub_,
                                          [this](const msg::RobotState& s, const framework::SampleMeta&) {
                                            std::lock_guard<std::mutex> lock(mutex_);
                                            states_.push_back({static_cast<TimeNs>(s.header().stamp_ns()), s.cycle(),
                                                               Eigen::Vector3d(s.w_f().x_mm(), s.w_f().y_mm(), s.w_f().z_mm())});
                                          });
    auto b = open.Reader<msg::ControllerStatus>(framework::topics::kControllerStatus, &status_sub_,
                                                [this](const msg::ControllerStatus& s, const framework::SampleMeta&) {
                                                  if (s.mode() == msg::kControlLinkLost) ++link_lost_statuses_;
                                                });
    auto c2 = open.Reader<msg::PathPoint>(framework::topics::kPathPoint, &point_sub_,
                                          [this](const msg::PathPoint&, const framework::SampleMeta&) { ++points_; });
    auto d = open.Reader<msg::PathBreak>(framework::topics::kPathBreak, &break_sub_,
                                         [this](const msg::PathBreak& m, const framework::SampleMeta&) {
                                           std::lock_guard<std::mutex> lock(mutex_);
                                           if (breaks_.size() <= m.number()) breaks_.resize(m.number() + 1);
                                           breaks_[m.number()] = m;  // the latest sample of each
                                         });
    for (const Status* s : {&a, &b, &c2, &d}) {
      if (!*s) {
        ADD_FAILURE() << s->error().ToString();
        return false;
      }
    }
    return true;
  }
  std::vector<State> states() {
    std::lock_guard<std::mutex> lock(mutex_);
    return states_;
  }
  int points() const { return points_.load(); }
  int link_lost_statuses() const { return link_lost_statuses_.load(); }
  // The path's breaks as published on hpt/teach/path_break, by number.
  std::vector<msg::PathBreak> breaks() {
    std::lock_guard<std::mutex> lock(mutex_);
    return breaks_;
  }

 private:
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_sub_;
  std::unique_ptr<framework::Subscriber<msg::ControllerStatus>> status_sub_;
  std::unique_ptr<framework::Subscriber<msg::PathPoint>> point_sub_;
  std::unique_ptr<framework::Subscriber<msg::PathBreak>> break_sub_;
  std::mutex mutex_;
  std::vector<State> states_;
  std::vector<msg::PathBreak> breaks_;
  std::atomic<int> points_{0};
  std::atomic<int> link_lost_statuses_{0};
};

bool WaitUntil(const std::function<bool()>& cond, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!cond()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// The demo's session, its processes, and the test's reader.
class LiveSession {
 public:
  // `domain`: the session's DDS domain (the test process's own by default).
  explicit LiveSession(double length_mm, int domain = testing::UniqueDomainId())
      : out_(testing::MakeTempDir()), domain_(domain) {
    // hpt_demo writes session.yaml, participant.yaml and adapter.yaml, then finds no app in the
    // empty --bin-dir and exits 3 before starting anything.
    std::filesystem::create_directories(out_ / "no_apps");
    const auto r = RunProcess({AppPath("demo"), "--out", out_.string(), "--length-mm", std::to_string(length_mm),
                               "--no-playback", "--domain", std::to_string(domain_), "--bin-dir",
                               (out_ / "no_apps").string()},
                              std::chrono::seconds(60));
    setup_output_ = r.output;
    ok_ = r.exit_code == 3 && std::filesystem::exists(out_ / "session.yaml") &&
          std::filesystem::exists(out_ / "adapter.yaml") && std::filesystem::exists(out_ / "participant.yaml");
  }

  // Starts the four processes as hpt_demo's deployment does; each one's output goes to a log
  // file (read while it runs).
  ::testing::AssertionResult Start() {
    if (!ok_) return ::testing::AssertionFailure() << "hpt_demo did not write the session files:\n" << setup_output_;
    if (!watch_.Open(domain_)) return ::testing::AssertionFailure() << "no reader on domain " << domain_;
    const std::string pty = (out_ / "puma.pty").string(), part = (out_ / "participant.yaml").string(),
                      session = (out_ / "session.yaml").string();
    robot_.emplace(Logged("robot", {AppPath("puma_sim"), "--link", pty}));
    if (!WaitUntil([&] { return std::filesystem::exists(pty); }, std::chrono::seconds(30))) {
      return ::testing::AssertionFailure() << "the emulator made no pty:\n" << Log("robot");
    }
    adapter_.emplace(Logged("server", {AppPath("alter_adapter"), "--device", pty, "--config",
                                        (out_ / "adapter.yaml").string(), "--participant", part}));
    world_.emplace(Logged("world", {AppPath("world"), "--config", session, "--participant", part}));
    client_.emplace(Logged("client", {AppPath("client"), "--config", session, "--participant", part, "--out",
                                       out_.string()}));
    return ::testing::AssertionSuccess();
  }

  std::string Log(const std::string& name) const {
    return ReadTextFile(out_ / (name + ".log")).value_or("(no " + name + ".log)");
  }
  std::string Logs() const {
    return "--- client\n" + Log("client") + "--- server\n" + Log("server") + "--- robot\n" + Log("robot") +
           "--- world\n" + Log("world");
  }
  Watch& watch() { return watch_; }
  Process& adapter() { return *adapter_; }
  Process& client() { return *client_; }
  const std::filesystem::path& out() const { return out_; }

 private:
  Process Logged(const std::string& name, const std::vector<std::string>& argv) {
    // exec: the process is the app itself (its pid is the one to signal).
    std::vector<std::string> sh{"/bin/sh", "-c", "exec \"$0\" \"$@\" >'" + (out_ / (name + ".log")).string() + "' 2>&1"};
    sh.insert(sh.end(), argv.begin(), argv.end());
    return Process::Start(sh);
  }

  std::filesystem::path out_;
  int domain_;
  bool ok_ = false;
  std::string setup_output_;
  Watch watch_;
  // Destroyed in reverse order: the client first, the emulator last (each stopped if running).
  std::optional<Process> robot_, adapter_, world_, client_;
};

// The first "no robot state for N ms" of the client's log, or -1.
double DetectionMs(const std::string& log) {
  std::smatch m;
  if (!std::regex_search(log, m, std::regex("link lost: no robot state for ([0-9.]+) ms"))) return -1;
  return std::stod(m[1].str());
}

// The largest distance between consecutive vectors of one segment, mm.
double MaxStepInASegment(const path_store::Path& p) {
  const std::vector<double> steps = path_store::StepsWithinSegments(p);
  return steps.empty() ? 0.0 : *std::max_element(steps.begin(), steps.end());
}

TEST(LinkLossSystemTest, AStoppedAdapterBreaksThePathAndTheArmResumesWithoutAJump) {
  LiveSession s(200.0);
  ASSERT_TRUE(s.Start());
  // Teaching is under way: a few path points recorded.
  ASSERT_TRUE(WaitUntil([&] { return s.watch().points() >= 6; }, std::chrono::seconds(90))) << s.Logs();
  const TimeNs t_stop = MonotonicNowNs();
  s.adapter().Signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the outage itself
  const TimeNs t_cont = MonotonicNowNs();
  s.adapter().Signal(SIGCONT);
  const auto r = s.client().Wait(std::chrono::seconds(120));
  ASSERT_FALSE(r.timed_out) << s.Logs();
  const std::string log = s.Log("client");
  ASSERT_EQ(r.exit_code, 0) << s.Logs();

  // The client said so, soon, and told the monitors.
  const double detect_ms = DetectionMs(log);
  ASSERT_GT(detect_ms, 0.0) << log;
  EXPECT_LE(detect_ms, kDetectBoundMs) << log;
  EXPECT_NE(log.find("link back after"), std::string::npos) << log;
  EXPECT_NE(log.find("recording resumed in segment 1"), std::string::npos) << log;
  EXPECT_GE(s.watch().link_lost_statuses(), 1);

  // The path holds a link_lost break whose times bracket the outage, and no hole elsewhere.
  auto path = path_store::ReadPathCsv(s.out() / "taught_path.csv");
  ASSERT_TRUE(path) << path.error().ToString();
  auto txt = path_store::ReadPathText(s.out() / "taught_path.txt");
  ASSERT_TRUE(txt) << txt.error().ToString();
  EXPECT_EQ(txt->breaks.size(), path->breaks.size());
  ASSERT_NE(path->origin_ns, 0);
  // The break of the outage: link_lost, from a cycle before the stop to one after the continue.
  // (A loaded machine may stall the robot states for a few cycles elsewhere too: each such gap
  // is a break of its own, never a hole.)
  const path_store::PathBreak* link = nullptr;
  for (const auto& b : path->breaks) {
    if (b.reason == path_store::BreakReason::kLinkLost && path->origin_ns + SecondsToNs(b.start_time_s) <= t_stop &&
        path->origin_ns + SecondsToNs(b.end_time_s) >= t_cont) {
      link = &b;
    }
  }
  ASSERT_NE(link, nullptr) << "no link_lost break brackets the outage\n"
                           << ReadTextFile(s.out() / "taught_path.csv").value_or("");
  const TimeNs break_start = path->origin_ns + SecondsToNs(link->start_time_s);
  const TimeNs break_end = path->origin_ns + SecondsToNs(link->end_time_s);
  // It starts at the last cycle recorded before the stop (within the detection time and a
  // recording window of it), and ends once the loop tracks again after the continue.
  EXPECT_GE(break_start, t_stop - SecondsToNs(1.0));
  EXPECT_LE(break_end, t_cont + SecondsToNs(10.0));
  EXPECT_GT(link->before_index, 0);
  EXPECT_LT(link->before_index, static_cast<int>(path->points.size())) << "no vector after the break";
  EXPECT_GE(path_store::SegmentCount(*path), 2);
  EXPECT_EQ(path->breaks.back().reason, path_store::BreakReason::kEnd);
  EXPECT_LE(MaxStepInASegment(*path), kMaxStepInSegmentMm);
  // The same breaks went out on DDS, closed, with the file's reasons and times.
  const std::vector<msg::PathBreak> sent = s.watch().breaks();
  ASSERT_EQ(sent.size(), path->breaks.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(sent[i].reason(), static_cast<std::uint32_t>(path->breaks[i].reason)) << i;
    EXPECT_EQ(static_cast<int>(sent[i].before_index()), path->breaks[i].before_index) << i;
    EXPECT_NEAR(sent[i].start_time_s(), path->breaks[i].start_time_s, 1e-6) << i;
    EXPECT_NEAR(sent[i].end_time_s(), path->breaks[i].end_time_s, 1e-6) << i;
    EXPECT_FALSE(sent[i].open()) << i;
    EXPECT_EQ(sent[i].origin_ns(), path->origin_ns) << i;
  }
  std::printf("link loss: detected after %.0f ms; outage %.3f s (SIGSTOP to SIGCONT); break from %.3f s before the "
              "stop to %.3f s after the continue (%.3f s)\n",
              detect_ms, NsToSeconds(t_cont - t_stop), NsToSeconds(t_stop - break_start),
              NsToSeconds(break_end - t_cont), link->end_time_s - link->start_time_s);

  // The arm after the outage (the robot states from the continue on): within the speed limit,
  // and no jump: the first cycles of motion stay on the resume ramp.
  const auto states = s.watch().states();
  std::vector<State> after;
  for (const State& st : states) {
    if (st.stamp_ns >= t_cont) after.push_back(st);
  }
  ASSERT_GE(after.size(), 20u);
  // The mean speed over the states k..k+n, by the controller's cycle counter, mm/s.
  const auto speed = [&after](std::size_t k, std::size_t n) {
    const double cycles = static_cast<double>(after[k + n].cycle - after[k].cycle);
    return cycles <= 0 ? 0.0 : (after[k + n].p_mm - after[k].p_mm).norm() / (cycles * kCycleMs * 1e-3);
  };
  double v_max = 0, v_first = -1;
  for (std::size_t k = 0; k + kSpeedWindowCycles < after.size(); ++k) v_max = std::max(v_max, speed(k, kSpeedWindowCycles));
  for (std::size_t k = 0; k + 3 < after.size() && v_first < 0; ++k) {
    // The first window in which the arm moves at all.
    if ((after[k + 1].p_mm - after[k].p_mm).norm() > 0.05) v_first = speed(k, 3);
  }
  std::printf("link loss: arm after the outage: max speed %.1f mm/s over %d cycles, %.1f mm/s in its first 3 cycles "
              "of motion\n",
              v_max, kSpeedWindowCycles, v_first);
  EXPECT_LE(v_max, kSpeedLimitMmS);
  ASSERT_GE(v_first, 0.0) << "the arm never moved after the outage";
  EXPECT_LE(v_first, kRampBoundMmS);
}

TEST(LinkLossSystemTest, AKilledAdapterEndsTheSessionWithTheLinkLostCodeAndThePathSaved) {
  // A domain of its own, wiped first: the kill may spoil its shared-memory ports (env.h).
  LiveSession s(200.0, testing::ReservedDomainId(testing::ReservedDomain::kLinkLossKill));
  ASSERT_TRUE(s.Start());
  ASSERT_TRUE(WaitUntil([&] { return s.watch().points() >= 6; }, std::chrono::seconds(90))) << s.Logs();
  const TimeNs t_kill = MonotonicNowNs();
  s.adapter().Signal(SIGKILL);
  // The session's link_lost_timeout_s is 5 s (the default): the client ends within that and a
  // margin for the path to be saved on a loaded machine.
  const auto r = s.client().Wait(std::chrono::seconds(5 + 10));
  ASSERT_FALSE(r.timed_out) << "the client did not end within 5 s + 10 s of the adapter's death\n" << s.Logs();
  const double waited_s = NsToSeconds(MonotonicNowNs() - t_kill);
  const std::string log = s.Log("client");
  EXPECT_EQ(r.exit_code, 9) << s.Logs();
  EXPECT_NE(log.find("link lost for good"), std::string::npos) << log;
  EXPECT_GT(DetectionMs(log), 0.0) << log;
  EXPECT_LE(DetectionMs(log), kDetectBoundMs) << log;
  // The path up to the break is saved, and ends in it.
  auto path = path_store::ReadPathCsv(s.out() / "taught_path.csv");
  ASSERT_TRUE(path) << path.error().ToString() << "\n" << log;
  ASSERT_GE(path->points.size(), 6u);
  ASSERT_FALSE(path->breaks.empty());
  const auto& last = path->breaks.back();
  EXPECT_EQ(last.reason, path_store::BreakReason::kLinkLost);
  EXPECT_EQ(last.before_index, static_cast<int>(path->points.size()));
  EXPECT_LE(path->origin_ns + SecondsToNs(last.start_time_s), t_kill);
  EXPECT_GE(last.end_time_s - last.start_time_s, 5.0);
  EXPECT_EQ(path_store::SegmentCount(*path), 1);
  std::printf("link loss: adapter killed; client exit %d after %.2f s; %zu points saved, break %.3f s long\n", r.exit_code,
              waited_s, path->points.size(), last.end_time_s - last.start_time_s);
}

}  // namespace
}  // namespace hpt
