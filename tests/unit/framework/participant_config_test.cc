#include <gtest/gtest.h>

#include <atomic>

#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/participant_options.h"
#include "hpt/msg/robot.h"
#include "hpt/testing/dds.h"

namespace hpt::framework {
namespace {

TEST(ParticipantConfigTest, DefaultsAreValidAndUseSharedMemory) {
  const ParticipantConfig c;
  EXPECT_TRUE(c.Validate());
  EXPECT_EQ(c.transport, TransportProfile::kShm);
}

TEST(ParticipantConfigTest, UnknownTransportProfileIsNamed) {
  auto c = LoadConfigFromString<ParticipantConfig>("transport: udp_multicast\n", "p.yaml");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("transport: 'udp_multicast' is not one of {shm, loopback, lan}"), std::string::npos)
      << c.error().message;
}

TEST(ParticipantConfigTest, EachInvalidValueNamesItsField) {
  auto c = LoadConfigFromString<ParticipantConfig>("domain_id: 300\nshm_segment_mib: 0\nname: ''\n");
  ASSERT_FALSE(c);
  for (const char* field : {"domain_id: 300", "shm_segment_mib: 0", "name: must not be empty"}) {
    EXPECT_NE(c.error().message.find(field), std::string::npos) << field << " in\n" << c.error().message;
  }
}

TEST(ParticipantConfigTest, LanNeedsInterfacesAndPeersAndRejectsBadAddresses) {
  auto c = LoadConfigFromString<ParticipantConfig>("transport: lan\nlan: {interfaces: [10.77.0.300], peers: []}\n");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("lan.interfaces[0]: '10.77.0.300' is not an IPv4 address"), std::string::npos)
      << c.error().message;
  EXPECT_NE(c.error().message.find("lan.peers"), std::string::npos) << c.error().message;
}

TEST(ParticipantConfigTest, SaveThenLoadRoundTrips) {
  ParticipantConfig c;
  c.domain_id = 17;
  c.transport = TransportProfile::kLan;
  c.lan.interfaces = {"10.77.0.1"};
  c.lan.peers = {"10.77.0.2"};
  c.lan.discovery_server = "10.77.0.1:11811";
  auto back = LoadConfigFromString<ParticipantConfig>(ConfigToString(c));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->domain_id, 17);
  EXPECT_EQ(back->transport, TransportProfile::kLan);
  EXPECT_EQ(back->lan.peers, c.lan.peers);
  EXPECT_EQ(back->lan.discovery_server, c.lan.discovery_server);
}

TEST(ParticipantOptionsTest, CommandLineOverridesTheProfileAndNamesABadTransport) {
  auto plain = ParticipantFromOptions({}, "hpt_x");
  ASSERT_TRUE(plain) << plain.error().ToString();
  EXPECT_EQ(plain->name, "hpt_x");
  EXPECT_EQ(plain->domain_id, 0);
  EXPECT_EQ(plain->transport, TransportProfile::kShm);

  auto over = ParticipantFromOptions({"", 42, "loopback"}, "hpt_x");
  ASSERT_TRUE(over) << over.error().ToString();
  EXPECT_EQ(over->domain_id, 42);
  EXPECT_EQ(over->transport, TransportProfile::kLoopback);

  auto bad = ParticipantFromOptions({"", -1, "udp"}, "hpt_x");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("--transport 'udp'"), std::string::npos) << bad.error().message;

  auto missing = ParticipantFromOptions({"/nonexistent/participant.yaml", -1, ""}, "hpt_x");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/participant.yaml"), std::string::npos)
      << missing.error().message;
}

// The RTPS port mapping (PB 7400, DG 250, PG 2, d0 0, d1 10, d2 1, d3 11): the highest port a
// participant uses, and the domains whose ports do not fit in 16 bits.
TEST(ParticipantConfigTest, HighestPortFollowsTheRtpsPortMapping) {
  ParticipantConfig c;
  c.domain_id = 232;
  EXPECT_EQ(HighestRtpsPort(c), 7400 + 250 * 232 + 0);  // shm: the discovery multicast port
  c.transport = TransportProfile::kLoopback;
  c.max_participants_per_host = 32;
  EXPECT_EQ(HighestRtpsPort(c), 7400 + 250 * 232 + 11 + 2 * 31);  // user unicast of id 31
  c.transport = TransportProfile::kLan;
  c.max_participants_per_host = 100;
  c.domain_id = 0;
  EXPECT_EQ(HighestRtpsPort(c), 7400 + 11 + 2 * 99);
}

TEST(ParticipantConfigTest, UdpDomainWhosePortsPass65535IsRefusedNamingPortAndBound) {
  auto c = LoadConfigFromString<ParticipantConfig>("transport: loopback\ndomain_id: 233\n", "p.yaml");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("domain_id: 233 makes the 'loopback' profile use RTPS port 65723 "
                                   "(7400 + 250 x 233 + 11 + 2 x 31"),
            std::string::npos)
      << c.error().message;
  EXPECT_NE(c.error().message.find("above 65535; the highest domain id here is 232"), std::string::npos)
      << c.error().message;
  // 232 fits 63 participants per host (highest port 65535), not 64 (65537).
  ParticipantConfig lan;
  lan.transport = TransportProfile::kLan;
  lan.lan.interfaces = {"10.77.0.1"};
  lan.lan.peers = {"10.77.0.2"};
  lan.domain_id = 232;
  lan.max_participants_per_host = 63;
  EXPECT_TRUE(lan.Validate());
  lan.max_participants_per_host = 64;
  const Status s = lan.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("domain_id: 232 makes the 'lan' profile use RTPS port 65537"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("the highest domain id here is 231"), std::string::npos) << s.error().message;
}

TEST(ParticipantConfigTest, SharedMemoryKeepsTheDomainsFastDdsAccepts) {
  ParticipantConfig c;
  c.max_participants_per_host = 100;  // not used by shm
  c.domain_id = 232;
  EXPECT_TRUE(c.Validate());
  c.domain_id = 233;  // Fast DDS computes 65650 for its discovery multicast port and exits
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("domain_id: 233 makes the 'shm' profile use RTPS port 65650"), std::string::npos)
      << s.error().message;
  c.domain_id = -1;
  EXPECT_FALSE(c.Validate());
}

// Fast DDS ends the process for a port above 65535; Create must refuse first and return.
TEST(ParticipantConfigTest, CreateRefusesAnOversizedUdpDomainInsteadOfExiting) {
  ParticipantConfig c;
  c.transport = TransportProfile::kLoopback;
  c.domain_id = 232;
  c.max_participants_per_host = 64;
  auto p = Participant::Create(c);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, ErrorCode::kInvalidConfig);
  EXPECT_NE(p.error().message.find("RTPS port 65537"), std::string::npos) << p.error().message;
  // The bound is exact: 63 participants per host on domain 232 reach port 65535 and work.
  c.max_participants_per_host = 63;
  c.intraprocess = false;
  auto ok = Participant::Create(c);
  ASSERT_TRUE(ok) << ok.error().ToString();
}

// Over real shared memory: each sample names its writer, and a reader hears when a writer goes.
TEST(SampleMetaTest, SamplesNameTheirWriterAndAReaderHearsAWriterLeave) {
  auto participant = testing::MakeTestParticipant("writer_identity");
  ASSERT_TRUE(participant);
  const Topic topic = testing::TestTopic(topics::kFlangeScrew).WithSuffix("_identity");
  std::mutex mu;
  std::condition_variable cv;
  std::vector<WriterGuid> senders, lost;
  EndpointOptions options;
  options.on_writer_lost = [&](const WriterGuid& g) {
    std::lock_guard<std::mutex> lock(mu);
    lost.push_back(g);
    cv.notify_all();
  };
  auto reader = participant->CreateSubscriber<msg::FlangeScrew>(
      topic,
      [&](const msg::FlangeScrew&, const SampleMeta& meta) {
        std::lock_guard<std::mutex> lock(mu);
        senders.push_back(meta.writer_guid);
        cv.notify_all();
      },
      options);
  ASSERT_TRUE(reader);
  auto a = participant->CreatePublisher<msg::FlangeScrew>(topic);
  auto b = participant->CreatePublisher<msg::FlangeScrew>(topic);
  ASSERT_TRUE(a && b);
  ASSERT_TRUE((*reader)->WaitForMatch(2, testing::kMatchTimeoutNs));
  ASSERT_TRUE((*a)->Publish(msg::FlangeScrew{}));
  const auto wait = [&](auto pred) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(10), pred);
  };
  ASSERT_TRUE(wait([&] { return senders.size() == 1; }));
  ASSERT_TRUE((*b)->Publish(msg::FlangeScrew{}));
  ASSERT_TRUE(wait([&] { return senders.size() == 2; }));
  const WriterGuid guid_a = senders[0], guid_b = senders[1];
  EXPECT_NE(guid_a, WriterGuid{});
  EXPECT_NE(guid_a, guid_b);
  // One participant: the same 12-byte prefix, different entity ids.
  EXPECT_TRUE(std::equal(guid_a.begin(), guid_a.begin() + 12, guid_b.begin()));
  a->reset();
  ASSERT_TRUE(wait([&] { return !lost.empty(); }));
  EXPECT_EQ(lost.front(), guid_a);
}

// A component that records its life-cycle calls.
class Recording final : public Component {
 public:
  Recording(std::string name, std::vector<std::string>* log, bool fail_activate = false, int ticks_until_done = 3)
      : name_(std::move(name)), log_(log), fail_activate_(fail_activate), ticks_left_(ticks_until_done) {}
  std::string name() const override { return name_; }
  Status Configure() override { log_->push_back(name_ + ".configure"); return Ok(); }
  Status Activate() override {
    log_->push_back(name_ + ".activate");
    if (fail_activate_) return MakeError(ErrorCode::kNotFound, "device /dev/none does not exist");
    return Ok();
  }
  Status Deactivate() override { log_->push_back(name_ + ".deactivate"); return Ok(); }
  void Shutdown() override { log_->push_back(name_ + ".shutdown"); }
  Status Tick(TimeNs) override { --ticks_left_; return Ok(); }
  TimeNs period_ns() const override { return kNsPerMs; }
  bool done() const override { return ticks_left_ <= 0; }

 private:
  std::string name_;
  std::vector<std::string>* log_;
  bool fail_activate_;
  int ticks_left_;
};

TEST(ExecutorTest, StartsInOrderAndStopsInReverse) {
  std::vector<std::string> log;
  Executor ex;
  ex.Add(std::make_unique<Recording>("a", &log));
  ex.Add(std::make_unique<Recording>("b", &log));
  ASSERT_TRUE(ex.Start());
  std::atomic<bool> stop{false};
  ASSERT_TRUE(ex.Spin(stop));  // returns when both are done
  ex.Stop();
  EXPECT_EQ(log, (std::vector<std::string>{"a.configure", "b.configure", "a.activate", "b.activate", "b.deactivate",
                                           "b.shutdown", "a.deactivate", "a.shutdown"}));
}

TEST(ExecutorTest, FailedActivationShutsDownWhatStartedAndNamesTheComponent) {
  std::vector<std::string> log;
  Executor ex;
  ex.Add(std::make_unique<Recording>("camera_ok", &log));
  ex.Add(std::make_unique<Recording>("camera_bad", &log, /*fail_activate=*/true));
  Status s = ex.Start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("camera_bad: device /dev/none does not exist"), std::string::npos) << s.error().message;
  EXPECT_EQ(log.back(), "camera_ok.shutdown");
  EXPECT_NE(std::find(log.begin(), log.end(), "camera_bad.shutdown"), log.end());
}

}  // namespace
}  // namespace hpt::framework
