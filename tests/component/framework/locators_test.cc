// The default profiles never announce a locator outside 127.0.0.0/8 or shared memory, for
// metatraffic or user data, unicast or multicast.
#include <gtest/gtest.h>

#include "hpt/testing/dds.h"

namespace hpt {
namespace {

// True for "SHM:..." and "UDPv4:[127.x.y.z]:port" (the role prefix is stripped first).
bool IsLocal(const std::string& entry) {
  const std::string loc = entry.substr(entry.rfind(' ') + 1);
  return loc.rfind("SHM:", 0) == 0 || loc.rfind("UDPv4:[127.", 0) == 0;
}

void ExpectOnlyLocalLocators(framework::TransportProfile profile, const char* expected_kind) {
  auto a = testing::MakeTestParticipant("loc_a", profile);
  auto b = testing::MakeTestParticipant("loc_b", profile);
  ASSERT_TRUE(a && b);
  ASSERT_NO_FATAL_FAILURE(testing::ExpectOneSampleDelivered(*a, *b, "this profile"));

  for (const auto& participant : {a, b}) {
    const auto locators = participant->DiscoveredLocators();
    ASSERT_FALSE(locators.empty()) << "nothing was announced: the check would be vacuous";
    bool saw_expected_kind = false;
    for (const auto& l : locators) {
      EXPECT_TRUE(IsLocal(l)) << "announced outside loopback/shared memory: " << l;
      EXPECT_EQ(l.find("multicast"), std::string::npos) << "multicast locator announced: " << l;
      saw_expected_kind = saw_expected_kind || l.find(expected_kind) != std::string::npos;
    }
    EXPECT_TRUE(saw_expected_kind) << "no " << expected_kind << " locator announced";
  }
}

TEST(LocatorTest, ShmProfileAnnouncesOnlySharedMemory) {
  ExpectOnlyLocalLocators(framework::TransportProfile::kShm, "SHM:");
}

TEST(LocatorTest, LoopbackProfileAnnouncesOnly127) {
  ExpectOnlyLocalLocators(framework::TransportProfile::kLoopback, "UDPv4:[127.0.0.1]");
}

}  // namespace
}  // namespace hpt
