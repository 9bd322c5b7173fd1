#include <gtest/gtest.h>

#include <atomic>

#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"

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
