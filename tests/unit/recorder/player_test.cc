#include "hpt/recorder/player.h"

#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <linux/capability.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <thread>
#include <utility>
#include <vector>

#include "hpt/core/time.h"
#include "hpt/recorder/topic_filter.h"
#include "hpt/testing/env.h"
#include "recorder_test_util.h"

namespace hpt::recorder {
namespace {

constexpr int kPlayerMessages = 120;

struct Recording {
  std::string path;
  std::vector<test::Written> written;
};

Recording Make(uint32_t seed) {
  Recording r;
  r.path = (testing::MakeTempDir() / "play.mcap").string();
  McapWriterOptions o;
  o.chunk_size_bytes = 8192;
  r.written = test::WriteRandomFile(r.path, o, seed, kPlayerMessages);
  return r;
}

TEST(PlayerTest, StepModeSendsExactlyOneMessagePerStepInRecordedOrder) {
  const Recording rec = Make(31);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  ManualClock clock;
  std::mutex m;
  std::condition_variable cv;
  std::vector<test::Written> got;
  PlayerConfig cfg;
  cfg.step = true;
  auto player = Player::Create(reader->get(), cfg, clock, [&](const MessageView& v) {
    std::lock_guard lock(m);
    got.push_back(test::FromView(v));
    cv.notify_all();
    return Ok();
  });
  ASSERT_TRUE(player);
  Status result = Ok();
  std::thread t([&] { result = (*player)->Run(); });
  for (size_t k = 1; k <= 5; ++k) {
    (*player)->Step();
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return got.size() >= k; }));
    EXPECT_EQ(got.size(), k) << "one step, one message";
  }
  (*player)->Step(kPlayerMessages);
  t.join();
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_EQ(got, rec.written);
  EXPECT_EQ((*player)->stats().sent, static_cast<uint64_t>(kPlayerMessages));
}

TEST(PlayerTest, TopicFilterAndTimeWindowSelectTheMessages) {
  const Recording rec = Make(32);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  const uint64_t t_first = rec.written.front().log_time;
  PlayerConfig cfg;
  cfg.rate = 1000.0;  // as fast as allowed: the window is what is tested
  cfg.start_s = static_cast<double>(rec.written[30].log_time - t_first) * 1e-9;
  cfg.end_s = static_cast<double>(rec.written[90].log_time - t_first) * 1e-9;
  cfg.deny = {"hpt/robot/*"};
  std::vector<test::Written> got;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView& v) {
    got.push_back(test::FromView(v));
    return Ok();
  });
  ASSERT_TRUE(player);
  ASSERT_TRUE((*player)->Run());
  std::vector<test::Written> expected;
  const uint64_t lo = t_first + static_cast<uint64_t>(cfg.start_s * 1e9);
  const uint64_t hi = t_first + static_cast<uint64_t>(cfg.end_s * 1e9);
  for (const auto& w : rec.written) {
    if (w.log_time >= lo && w.log_time < hi && w.topic != "hpt/robot/state") expected.push_back(w);
  }
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(got, expected);
}

TEST(PlayerTest, LoopPlaysTheWindowAgainUntilStopped) {
  const Recording rec = Make(33);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.rate = 1000.0;
  cfg.loop = true;
  uint64_t sent = 0;
  Player* self = nullptr;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView&) {
    if (++sent == 3 * kPlayerMessages) self->Stop();
    return Ok();
  });
  ASSERT_TRUE(player);
  self = player->get();
  ASSERT_TRUE((*player)->Run());
  EXPECT_EQ(sent, 3u * kPlayerMessages);
  EXPECT_EQ((*player)->stats().loops, 3u) << "Stop() came with the last message of the third pass";
}

TEST(PlayerTest, SinkErrorEndsPlayingWithThatError) {
  const Recording rec = Make(34);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.rate = 1000.0;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView& v) -> Status {
    if (v.sequence == 3) return MakeError(ErrorCode::kInvalidArgument, "type mismatch on " + v.channel->topic);
    return Ok();
  });
  ASSERT_TRUE(player);
  const Status s = (*player)->Run();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("type mismatch"), std::string::npos);
}

TEST(PlayerTest, ReadAheadAndReadingInThePlayingThreadSendTheSameMessagesForEveryPacing) {
  const Recording rec = Make(35);
  for (const double read_ahead_mib : {0.0, 64.0, 0.001}) {  // 0.001 MiB: a queue of about one message
    for (const Pacing pacing : {Pacing::kSleep, Pacing::kSpin}) {
      auto reader = McapReader::Open(rec.path);
      ASSERT_TRUE(reader);
      PlayerConfig cfg;
      cfg.rate = 1000.0;
      cfg.read_ahead_mib = read_ahead_mib;
      cfg.pacing = pacing;
      cfg.loop = true;
      std::vector<test::Written> got;
      Player* self = nullptr;
      auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView& v) {
        got.push_back(test::FromView(v));
        if (got.size() == 2 * rec.written.size()) self->Stop();
        return Ok();
      });
      ASSERT_TRUE(player);
      self = player->get();
      ASSERT_TRUE((*player)->Run());
      std::vector<test::Written> twice = rec.written;
      twice.insert(twice.end(), rec.written.begin(), rec.written.end());
      EXPECT_EQ(got, twice) << "read_ahead_mib " << read_ahead_mib;
      const PlayerStats st = (*player)->stats();
      EXPECT_EQ(st.sent, twice.size());
      EXPECT_LE(st.lateness_p50_ns, st.lateness_p99_ns);
      EXPECT_LE(st.lateness_p99_ns, std::max<int64_t>(st.max_lateness_ns, 0) + 1000);
    }
  }
}

struct Window {
  TimeNs from_ns = 0;
  TimeNs until_ns = 0;
};

TEST(PlayerTest, WakeAheadAnnouncesAWindowAroundEachDueTimeBeforeItsMessageIsSent) {
  const Recording rec = Make(36);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.rate = 1000.0;
  cfg.wake_ahead_ms = 2.0;
  std::vector<Window> windows;
  std::vector<test::Written> got;
  // For each message: the windows announced before its send, and the send's monotonic time.
  std::vector<std::pair<size_t, TimeNs>> sends;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView& v) {
    sends.emplace_back(windows.size(), MonotonicNowNs());
    got.push_back(test::FromView(v));
    return Ok();
  });
  ASSERT_TRUE(player);
  (*player)->SetAwakeWindowHook([&](TimeNs from_ns, TimeNs until_ns) { windows.push_back({from_ns, until_ns}); });
  ASSERT_TRUE((*player)->Run());
  EXPECT_EQ(got, rec.written);
  ASSERT_EQ(windows.size(), rec.written.size()) << "one window per timed message";
  for (size_t i = 0; i < sends.size(); ++i) {
    EXPECT_EQ(sends[i].first, i + 1) << "message " << i << "'s window is announced before it is sent";
    const Window& w = windows[i];
    EXPECT_EQ(w.until_ns - w.from_ns, 3'000'000) << "2 ms ahead of the due time to 1 ms after it";
    EXPECT_GE(sends[i].second, w.from_ns + 2'000'000) << "message " << i << " is not sent before its due time";
    if (i > 0) {
      EXPECT_GE(w.from_ns, windows[i - 1].from_ns) << "windows in time order";
    }
  }
}

TEST(PlayerTest, NoWindowIsAnnouncedWithoutWakeAheadOrInStepMode) {
  const Recording rec = Make(38);
  for (const bool step : {false, true}) {
    auto reader = McapReader::Open(rec.path);
    ASSERT_TRUE(reader);
    PlayerConfig cfg;
    cfg.rate = 1000.0;
    cfg.step = step;
    cfg.wake_ahead_ms = step ? 2.0 : 0.0;
    int windows = 0;
    size_t sent = 0;
    auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView&) {
      ++sent;
      return Ok();
    });
    ASSERT_TRUE(player);
    (*player)->SetAwakeWindowHook([&](TimeNs, TimeNs) { ++windows; });
    if (step) (*player)->Step(rec.written.size());
    ASSERT_TRUE((*player)->Run());
    EXPECT_EQ(sent, rec.written.size());
    EXPECT_EQ(windows, 0) << (step ? "step mode has no due times" : "wake_ahead_ms 0");
  }
}

TEST(PlayerTest, StopEndsARunWhoseReadAheadIsWaitingOnAFullQueue) {
  const Recording rec = Make(36);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.step = true;
  cfg.read_ahead_mib = 0.001;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [](const MessageView&) { return Ok(); });
  ASSERT_TRUE(player);
  Status result = MakeError(ErrorCode::kInternal, "not run");
  std::thread t([&] { result = (*player)->Run(); });
  (*player)->Step(3);
  while ((*player)->stats().sent < 3) std::this_thread::yield();
  (*player)->Stop();
  t.join();
  EXPECT_TRUE(result);
  EXPECT_EQ((*player)->stats().sent, 3u);
}

TEST(PlayerTest, TimerSlackAndPriorityAreAppliedOrReportedAndTheThreadIsRestored) {
  const Recording rec = Make(37);
  auto reader = McapReader::Open(rec.path);
  ASSERT_TRUE(reader);
  PlayerConfig cfg;
  cfg.rate = 1000.0;
  cfg.timer_slack_ns = 1;
  cfg.realtime_priority = 10;
  int policy_inside = -1;
  long slack_inside = -1;
  auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView&) {
    sched_param p{};
    ::pthread_getschedparam(::pthread_self(), &policy_inside, &p);
    slack_inside = ::prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
    return Ok();
  });
  ASSERT_TRUE(player);
  const long slack_before = ::prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
  ASSERT_TRUE((*player)->Run());
  const PlayerStats st = (*player)->stats();
  if (st.realtime) {
    EXPECT_LE(slack_inside, 1) << "the kernel gives realtime threads no slack at all";
    EXPECT_EQ(policy_inside, SCHED_FIFO);
    EXPECT_TRUE(st.notes.empty()) << st.notes;
  } else {
    // Without CAP_SYS_NICE: refused, said so, and played at the normal priority.
    EXPECT_EQ(policy_inside, SCHED_OTHER);
    EXPECT_EQ(slack_inside, 1);
    EXPECT_NE(st.notes.find("SCHED_FIFO priority 10 refused"), std::string::npos) << st.notes;
  }
  EXPECT_EQ(st.sent, rec.written.size());
  sched_param p{};
  int policy_after = -1;
  ::pthread_getschedparam(::pthread_self(), &policy_after, &p);
  EXPECT_EQ(policy_after, SCHED_OTHER) << "Run() restores the thread's policy";
  EXPECT_EQ(::prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0), slack_before) << "and its timer slack";
}

// Removes CAP_SYS_NICE from this thread's effective and permitted sets and sets RLIMIT_RTPRIO to
// 0, so that SCHED_FIFO is refused even when the tests run as root.
bool DropRealtimeRights() {
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  if (::syscall(SYS_capget, &header, data) != 0) return false;
  const uint32_t bit = 1u << (CAP_SYS_NICE % 32);
  data[CAP_SYS_NICE / 32].effective &= ~bit;
  data[CAP_SYS_NICE / 32].permitted &= ~bit;
  data[CAP_SYS_NICE / 32].inheritable &= ~bit;
  if (::syscall(SYS_capset, &header, data) != 0) return false;
  const rlimit none{0, 0};
  return ::setrlimit(RLIMIT_RTPRIO, &none) == 0;
}

TEST(PlayerTest, ARefusedRealtimePriorityIsReportedAndPlayingGoesOnAtTheNormalPriority) {
  const Recording rec = Make(38);
  // In a child process: the rights dropped there do not reach the other tests.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (!DropRealtimeRights()) ::_exit(10);
    auto reader = McapReader::Open(rec.path);
    if (!reader) ::_exit(11);
    PlayerConfig cfg;
    cfg.rate = 1000.0;
    cfg.realtime_priority = 30;
    int policy_inside = -1;
    auto player = Player::Create(reader->get(), cfg, SteadyClock::Instance(), [&](const MessageView&) {
      sched_param p{};
      ::pthread_getschedparam(::pthread_self(), &policy_inside, &p);
      return Ok();
    });
    if (!player || !(*player)->Run()) ::_exit(12);
    const PlayerStats st = (*player)->stats();
    if (st.realtime) ::_exit(13);
    if (policy_inside != SCHED_OTHER) ::_exit(14);
    if (st.notes.find("SCHED_FIFO priority 30 refused") == std::string::npos) ::_exit(15);
    if (st.notes.find("CAP_SYS_NICE") == std::string::npos) ::_exit(16);
    if (st.sent != rec.written.size()) ::_exit(17);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  // 10 rights not dropped, 11-12 no play, 13-14 ran at SCHED_FIFO, 15-16 no note, 17 messages lost.
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(PlayerTest, InvalidConfigNamesItsFields) {
  PlayerConfig cfg;
  cfg.rate = 0.0;
  cfg.start_s = 5;
  cfg.end_s = 2;
  cfg.spin_ms = 80;
  cfg.timer_slack_ns = -1;
  cfg.realtime_priority = 120;
  cfg.read_ahead_mib = -2;
  cfg.wake_ahead_ms = 60;
  const Status s = cfg.Validate();
  ASSERT_FALSE(s);
  for (const char* field :
       {"rate", "end_s", "spin_ms", "timer_slack_ns", "realtime_priority", "read_ahead_mib", "wake_ahead_ms"}) {
    EXPECT_NE(s.error().message.find(field), std::string::npos) << field << " in " << s.error().message;
  }
  EXPECT_NE(s.error().message.find("120"), std::string::npos) << "the offending value";
}

TEST(TopicFilterTest, AllowAndDenyPatternsCombine) {
  const TopicFilter f{{"hpt/*"}, {"hpt/vision/complex_image*"}};
  EXPECT_TRUE(f.Accepts("hpt/vision/blobs"));
  EXPECT_TRUE(f.Accepts("hpt/robot/state"));
  EXPECT_FALSE(f.Accepts("hpt/vision/complex_image_vga"));
  EXPECT_FALSE(f.Accepts("rt/chatter"));
  EXPECT_TRUE(TopicFilter{}.Accepts("anything"));
}

TEST(QosDescriptionTest, TextFormRoundTripsAndBadTextIsNamed) {
  const QosDescription q{true, true, 100000};
  auto back = QosDescription::Parse(q.ToString());
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->reliable);
  EXPECT_TRUE(back->transient_local);
  EXPECT_EQ(back->depth, 100000);
  auto bad = QosDescription::Parse("reliability=sometimes");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("reliability=sometimes"), std::string::npos);
}

}  // namespace
}  // namespace hpt::recorder
