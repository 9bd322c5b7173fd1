// The clock offset estimator on synthetic exchanges (asymmetric, jittered delays between two
// clocks an hour apart), and against a real second clock: a process in a time namespace whose
// CLOCK_MONOTONIC is offset by an hour, answering over UDP on 127.0.0.1.
#include "hpt/core/clock_offset.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "hpt/testing/process.h"

namespace hpt {
namespace {

constexpr TimeNs kHourNs = 3600 * kNsPerSecond;

// One exchange between a local clock and a remote one `offset_ns` ahead: the request takes
// `up_ns`, the remote host holds it `hold_ns`, the reply takes `down_ns`.
ClockExchange Exchange(TimeNs t1, TimeNs offset_ns, TimeNs up_ns, TimeNs hold_ns, TimeNs down_ns) {
  ClockExchange e;
  e.t1_local_ns = t1;
  e.t2_remote_ns = t1 + up_ns + offset_ns;
  e.t3_remote_ns = e.t2_remote_ns + hold_ns;
  e.t4_local_ns = t1 + up_ns + hold_ns + down_ns;
  return e;
}

TEST(ClockOffsetTest, EveryEstimateHoldsTheTrueOffsetWithinItsUncertaintyWhateverTheDelaysSplit) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<TimeNs> delay(20'000, 4 * kNsPerMs);  // 20 us .. 4 ms one way
  std::uniform_int_distribution<TimeNs> hold(1'000, 200'000);
  const TimeNs offset = kHourNs + 123'456'789;
  ClockOffsetEstimator est(ClockOffsetConfig{.window = 16, .max_drift_ppm = 0.0});
  TimeNs t = 5 * kNsPerSecond;
  int checked = 0;
  TimeNs tightest = kHourNs;
  for (int i = 0; i < 400; ++i) {
    const ClockExchange e = Exchange(t, offset, delay(rng), hold(rng), delay(rng));
    ASSERT_TRUE(est.Add(e).has_value());
    const auto o = est.Estimate(e.t4_local_ns);
    ASSERT_TRUE(o.has_value());
    const TimeNs error = o->offset_ns - offset;
    EXPECT_LE(error < 0 ? -error : error, o->uncertainty_ns) << "exchange " << i;
    EXPECT_EQ(o->RemoteToLocal(o->LocalToRemote(t)), t);
    tightest = std::min(tightest, o->uncertainty_ns);
    ++checked;
    t += 100 * kNsPerMs;
  }
  EXPECT_EQ(checked, 400);
  EXPECT_EQ(est.size(), 16u);
  // With 16 exchanges to choose from, the best of them has a short round trip.
  EXPECT_LT(tightest, 1 * kNsPerMs);
}

TEST(ClockOffsetTest, ASymmetricExchangeGivesTheExactOffsetAndHalfItsDelayAsUncertainty) {
  ClockOffsetEstimator est;
  const TimeNs offset = -7 * kHourNs;  // the remote clock may also be behind
  ASSERT_TRUE(est.Add(Exchange(kNsPerSecond, offset, 300'000, 50'000, 300'000)).has_value());
  const auto o = est.Estimate(kNsPerSecond + 650'000);
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(o->offset_ns, offset);
  EXPECT_EQ(o->delay_ns, 600'000);
  EXPECT_EQ(o->uncertainty_ns, 300'000);
}

TEST(ClockOffsetTest, TheUncertaintyGrowsWithTheDriftBoundAndAFresherExchangeTakesOver) {
  ClockOffsetEstimator est(ClockOffsetConfig{.window = 8, .max_drift_ppm = 100.0});
  ASSERT_TRUE(est.Add(Exchange(0, kHourNs, 100'000, 0, 100'000)).has_value());  // d = 200 us
  // 10 s later: 100 us + 100 ppm x 10 s = 1.1 ms.
  const auto old = est.Estimate(200'000 + 10 * kNsPerSecond);
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(old->uncertainty_ns, 100'000 + 1'000'000);
  // A fresh exchange with a longer round trip (d = 1 ms, +-500 us) is now the better one.
  const TimeNs t1 = 10 * kNsPerSecond;
  ASSERT_TRUE(est.Add(Exchange(t1, kHourNs, 500'000, 0, 500'000)).has_value());
  const auto fresh = est.Estimate(t1 + kNsPerMs);
  ASSERT_TRUE(fresh.has_value());
  EXPECT_EQ(fresh->delay_ns, kNsPerMs);
  EXPECT_EQ(fresh->uncertainty_ns, 500'000);
}

TEST(ClockOffsetTest, ImpossibleOrLateExchangesAreRefusedNamingTheirTimes) {
  ClockOffsetEstimator est(ClockOffsetConfig{.window = 4, .max_drift_ppm = 0.0, .max_delay_ns = 10 * kNsPerMs});
  ClockExchange back{100, 5000, 6000, 50};  // t4 < t1
  auto s = est.Add(back);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("reply arrived before the request left"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("t4 50"), std::string::npos) << s.error().message;
  s = est.Add(ClockExchange{100, 6000, 5000, 200});  // t3 < t2
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("reply left before the request arrived"), std::string::npos);
  s = est.Add(ClockExchange{100, 1000, 2000, 150});  // held 1000 ns inside a 50 ns round trip
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("longer than the round trip"), std::string::npos);
  s = est.Add(Exchange(0, kHourNs, 6 * kNsPerMs, 0, 6 * kNsPerMs));
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("exceeds max_delay_ns 10000000"), std::string::npos) << s.error().message;
  EXPECT_EQ(est.size(), 0u);
  EXPECT_FALSE(est.Estimate(0).has_value());
}

TEST(ClockOffsetTest, BadSettingsNameTheField) {
  auto s = ClockOffsetConfig{.window = 0}.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("window"), std::string::npos);
  s = ClockOffsetConfig{.max_drift_ppm = -1.0}.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("max_drift_ppm"), std::string::npos);
  s = ClockOffsetConfig{.max_delay_ns = 0}.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("max_delay_ns"), std::string::npos);
}

// A UDP socket on 127.0.0.1 with a receive timeout.
class LoopbackSocket {
 public:
  LoopbackSocket() : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t len = sizeof a;
    ok_ = ok_ && ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0;
    port_ = ntohs(a.sin_port);
  }
  ~LoopbackSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return ok_; }
  int port() const { return port_; }
  // Receives up to `size` bytes within `timeout_ms`; the sender's address into `from`.
  ssize_t Receive(void* data, std::size_t size, int timeout_ms, sockaddr_in* from) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return -1;
    socklen_t len = sizeof *from;
    return ::recvfrom(fd_, data, size, 0, reinterpret_cast<sockaddr*>(from), &len);
  }
  void Send(const void* data, std::size_t size, const sockaddr_in& to) {
    (void)::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }

 private:
  int fd_;
  bool ok_ = false;
  int port_ = 0;
};

TEST(ClockOffsetTest, AProcessInATimeNamespaceAnHourAheadIsMeasuredAnHourAhead) {
  if (::geteuid() != 0) GTEST_SKIP() << "time namespaces need root (CLONE_NEWTIME)";
  const auto probe = testing::RunProcess({"/usr/bin/unshare", "--time", "--fork", "--monotonic", "1", "/bin/true"},
                                         std::chrono::seconds(10));
  if (probe.exit_code != 0) GTEST_SKIP() << "unshare --time is unavailable here: " << probe.output;

  LoopbackSocket sock;
  ASSERT_TRUE(sock.ok());
  const std::string echo = HPT_CLOCK_ECHO_PATH;
  auto remote = testing::Process::Start(
      {"/usr/bin/unshare", "--time", "--fork", "--monotonic", "3600", echo, std::to_string(sock.port())});
  char hello = 0;
  sockaddr_in echo_addr{};
  ASSERT_EQ(sock.Receive(&hello, 1, 10'000, &echo_addr), 1) << "no hello from " << echo;

  ClockOffsetEstimator est(ClockOffsetConfig{.window = 32, .max_drift_ppm = 100.0, .max_delay_ns = 50 * kNsPerMs});
  int answered = 0;
  for (int i = 0; i < 40; ++i) {
    const std::int64_t t1 = MonotonicNowNs();
    sock.Send(&t1, sizeof t1, echo_addr);
    std::int64_t reply[2] = {0, 0};
    sockaddr_in from{};
    if (sock.Receive(reply, sizeof reply, 2'000, &from) != static_cast<ssize_t>(sizeof reply)) continue;
    const TimeNs t4 = MonotonicNowNs();
    if (est.Add(ClockExchange{t1, reply[0], reply[1], t4}).has_value()) ++answered;
  }
  const std::int64_t bye = 0;
  sock.Send(&bye, sizeof bye, echo_addr);
  const auto ended = remote.Wait(std::chrono::seconds(10));
  EXPECT_EQ(ended.exit_code, 0) << ended.output;

  ASSERT_GE(answered, 20) << "of 40 requests";
  const auto o = est.Estimate(MonotonicNowNs());
  ASSERT_TRUE(o.has_value());
  // The namespace's clock runs exactly an hour ahead: the estimate must contain it, and the
  // best of the loopback round trips pins it far below a millisecond.
  const TimeNs error = o->offset_ns - kHourNs;
  EXPECT_LE(error < 0 ? -error : error, o->uncertainty_ns) << "offset " << o->offset_ns << " ns";
  EXPECT_LT(o->uncertainty_ns, 5 * kNsPerMs);
  std::printf("time namespace +3600 s: measured %.6f s +- %.1f us over %d exchanges (least round trip %.1f us)\n",
              NsToSeconds(o->offset_ns), static_cast<double>(o->uncertainty_ns) / 1e3, answered,
              static_cast<double>(o->delay_ns) / 1e3);
}

}  // namespace
}  // namespace hpt
