// The `lan` profile on one host (127.0.0.1 as its interface and peer, so nothing leaves the
// machine): two participants find each other by UDP unicast discovery, their endpoints announce
// shared-memory data locators beside the UDP ones, each keeps only the shared-memory ones of a
// participant on its own host (so the processes of one PC exchange their data over shared
// memory, and UDP serves the other PC), metatraffic is UDP on the listed interface only, nothing
// is multicast; and a sample is delivered. Needs no root.
#include <gtest/gtest.h>

#include "hpt/testing/dds.h"

namespace hpt {
namespace {

std::shared_ptr<framework::Participant> MakeLanParticipant(const std::string& name) {
  framework::ParticipantConfig c;
  c.domain_id = testing::UniqueDomainId();
  c.name = name;
  c.transport = framework::TransportProfile::kLan;
  c.intraprocess = false;
  c.lan.interfaces = {"127.0.0.1"};
  c.lan.peers = {"127.0.0.1"};
  auto p = framework::Participant::Create(c);
  if (!p) {
    ADD_FAILURE() << p.error().ToString();
    return nullptr;
  }
  return *p;
}

TEST(LanProfileTest, ParticipantsOfOneHostAnnounceSharedMemoryAndDiscoverOverUnicastUdp) {
  auto a = MakeLanParticipant("lan_a");
  auto b = MakeLanParticipant("lan_b");
  ASSERT_TRUE(a && b);
  ASSERT_NO_FATAL_FAILURE(testing::ExpectOneSampleDelivered(*a, *b, "the lan profile"));

  for (const auto& participant : {a, b}) {
    bool endpoint_shm = false, endpoint_udp = false, participant_shm = false, participant_udp = false,
         udp_metatraffic = false;
    std::string all;
    for (const auto& l : participant->DiscoveredLocators()) {
      all += l + "\n";
      EXPECT_EQ(l.find("multicast"), std::string::npos) << "multicast locator announced: " << l;
      const bool shm = l.find("SHM:") != std::string::npos, udp_local = l.find("UDPv4:[127.0.0.1]") != std::string::npos;
      EXPECT_TRUE(shm || udp_local) << "announced outside the listed interface and shared memory: " << l;
      if (l.rfind("metatraffic", 0) == 0) {
        EXPECT_FALSE(shm) << "discovery is UDP unicast on the listed interfaces: " << l;
        udp_metatraffic = udp_metatraffic || udp_local;
      } else if (l.rfind("default unicast", 0) == 0) {
        participant_shm = participant_shm || shm;
        participant_udp = participant_udp || udp_local;
      } else {
        endpoint_shm = endpoint_shm || shm;
        endpoint_udp = endpoint_udp || udp_local;
      }
    }
    // The endpoints announce both: shared memory for this host, UDP for the other PC.
    EXPECT_TRUE(endpoint_shm) << "no shared-memory data locator: the processes of one PC would talk over UDP\n" << all;
    EXPECT_TRUE(endpoint_udp) << "no UDP data locator on the listed interface: the other PC could not be reached\n" << all;
    // A participant of this host keeps only the other's shared-memory locators (Fast DDS drops
    // the UDP ones of a peer on the same host): the data of one PC goes over shared memory.
    EXPECT_TRUE(participant_shm) << all;
    EXPECT_FALSE(participant_udp) << "a participant of this host is reached over UDP\n" << all;
    EXPECT_TRUE(udp_metatraffic) << "no UDP metatraffic locator on the listed interface\n" << all;
  }
}

}  // namespace
}  // namespace hpt
