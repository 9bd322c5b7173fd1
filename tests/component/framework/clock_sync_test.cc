// Clock exchanges over DDS: a client and a server in one process agree on a zero offset (and the
// client's mapping follows it), a client without a server times out naming what it reached, and a
// server process in a time namespace whose CLOCK_MONOTONIC runs an hour ahead is measured an hour
// ahead over UDP on 127.0.0.1.
#include "hpt/framework/clock_sync.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "hpt/testing/dds.h"
#include "hpt/testing/process.h"

namespace hpt::framework {
namespace {

constexpr TimeNs kHourNs = 3600 * kNsPerSecond;

TimeNs Abs(TimeNs v) { return v < 0 ? -v : v; }

ClockSyncClientConfig EveryMs(int period_ms) {
  ClockSyncClientConfig c;
  c.period_ms = period_ms;
  return c;
}

TEST(ClockSyncTest, AClientAndAServerOnOneHostMeasureAZeroOffsetWithinItsUncertainty) {
  auto server_p = testing::MakeTestParticipant("clock_server");
  auto client_p = testing::MakeTestParticipant("clock_client");
  ASSERT_TRUE(server_p && client_p);
  const std::string suffix = testing::UniqueTopicSuffix();
  auto server = ClockSyncServer::Create(server_p, 3, suffix);
  ASSERT_TRUE(server.has_value()) << server.error().message;
  auto client = ClockSyncClient::Create(client_p, EveryMs(20), suffix);
  ASSERT_TRUE(client.has_value()) << client.error().message;
  auto o = (*client)->WaitForEstimate(5 * kNsPerMs, 20 * kNsPerSecond);
  ASSERT_TRUE(o.has_value()) << o.error().message;
  EXPECT_LE(Abs(o->offset_ns), o->uncertainty_ns);
  EXPECT_EQ((*client)->server_id(), 3u);
  EXPECT_GE((*server)->answered(), 1u);
}

TEST(ClockSyncTest, WithNoServerTheWaitTimesOutNamingTheBoundTheBestReachedAndTheReplies) {
  auto client_p = testing::MakeTestParticipant("clock_alone");
  ASSERT_TRUE(client_p);
  auto client = ClockSyncClient::Create(client_p, EveryMs(20), testing::UniqueTopicSuffix());
  ASSERT_TRUE(client.has_value()) << client.error().message;
  auto o = (*client)->WaitForEstimate(kNsPerMs, 300 * kNsPerMs);
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().code, ErrorCode::kTimeout);
  EXPECT_NE(o.error().message.find("no offset within +- 1.000 ms after 0.3 s (best +- none, 0 replies, 0 refused)"),
            std::string::npos)
      << o.error().message;
  EXPECT_FALSE((*client)->Estimate().has_value());
  // Nothing measured: the mapping stays the identity.
  EXPECT_EQ((*client)->mapping()->offset_ns(), 0);
}

TEST(ClockSyncTest, TheClientsMappingFollowsItsEstimate) {
  auto server_p = testing::MakeTestParticipant("clock_server_m");
  auto client_p = testing::MakeTestParticipant("clock_client_m");
  ASSERT_TRUE(server_p && client_p);
  const std::string suffix = testing::UniqueTopicSuffix();
  auto server = ClockSyncServer::Create(server_p, kAdapterClockServerId, suffix);
  ASSERT_TRUE(server.has_value()) << server.error().message;
  ClockSyncClientConfig cc = EveryMs(20);
  cc.server_id = kAdapterClockServerId;
  auto client = ClockSyncClient::Create(client_p, cc, suffix);
  ASSERT_TRUE(client.has_value()) << client.error().message;
  auto o = (*client)->WaitForEstimate(5 * kNsPerMs, 20 * kNsPerSecond);
  ASSERT_TRUE(o.has_value()) << o.error().message;
  const auto m = (*client)->mapping();
  // Updated at every reply with the estimate of that moment: within the uncertainty of the one now.
  EXPECT_LE(Abs(m->offset_ns() - o->offset_ns), 2 * o->uncertainty_ns);
  constexpr TimeNs kStamp = 123 * kNsPerSecond;
  EXPECT_EQ(m->LocalToRemote(m->RemoteToLocal(kStamp)), kStamp);
  const ClockMapping fixed(kHourNs);
  EXPECT_EQ(fixed.RemoteToLocal(kStamp + kHourNs), kStamp);
  EXPECT_EQ(fixed.LocalToRemote(kStamp), kStamp + kHourNs);
}

TEST(ClockSyncTest, BadSettingsAndAZeroServerIdAreRefusedNamingTheField) {
  auto p = testing::MakeTestParticipant("clock_bad");
  ASSERT_TRUE(p);
  auto c = ClockSyncClient::Create(p, EveryMs(5));
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(c.error().message.find("period_ms must be in [10, 60000], got 5"), std::string::npos) << c.error().message;
  auto s = ClockSyncServer::Create(p, 0);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("server_id must be > 0"), std::string::npos);
}

TEST(ClockSyncTest, AServerInATimeNamespaceAnHourAheadIsMeasuredAnHourAheadOverUdp) {
  if (::geteuid() != 0) GTEST_SKIP() << "time namespaces need root (CLONE_NEWTIME)";
  const auto probe = testing::RunProcess({"/usr/bin/unshare", "--time", "--fork", "--monotonic", "1", "/bin/true"},
                                         std::chrono::seconds(10));
  if (probe.exit_code != 0) GTEST_SKIP() << "unshare --time is unavailable here: " << probe.output;

  ParticipantConfig pc;
  pc.domain_id = testing::UniqueDomainId();
  pc.name = "clock_client";
  pc.transport = TransportProfile::kLoopback;
  pc.intraprocess = false;
  auto participant = Participant::Create(pc);
  ASSERT_TRUE(participant.has_value()) << participant.error().message;
  const std::string suffix = testing::UniqueTopicSuffix() + "_ns";
  auto server = testing::Process::Start({"/usr/bin/unshare", "--time", "--fork", "--monotonic", "3600",
                                         HPT_CLOCK_SYNC_SERVER_PATH, std::to_string(pc.domain_id), suffix, "8"});
  auto client = ClockSyncClient::Create(*participant, EveryMs(20), suffix);
  ASSERT_TRUE(client.has_value()) << client.error().message;
  auto o = (*client)->WaitForEstimate(2 * kNsPerMs, 30 * kNsPerSecond);
  ASSERT_TRUE(o.has_value()) << o.error().message;
  // The namespace's clock runs exactly an hour ahead of this one.
  EXPECT_LE(Abs(o->offset_ns - kHourNs), o->uncertainty_ns) << "offset " << o->offset_ns << " ns";
  EXPECT_EQ((*client)->server_id(), 7u);
  // A server stamp put on this host's clock lands where this host's clock is.
  EXPECT_LE(Abs(o->RemoteToLocal(MonotonicNowNs() + kHourNs) - MonotonicNowNs()), o->uncertainty_ns + kNsPerMs);
  std::printf("over DDS (UDP, 127.0.0.1): time namespace +3600 s measured %.6f s +- %.1f us after %llu replies\n",
              NsToSeconds(o->offset_ns), static_cast<double>(o->uncertainty_ns) / 1e3,
              static_cast<unsigned long long>((*client)->replies()));
  client->reset();
  const auto ended = server.Wait(std::chrono::seconds(20));
  EXPECT_EQ(ended.exit_code, 0) << ended.output;
}

}  // namespace
}  // namespace hpt::framework
