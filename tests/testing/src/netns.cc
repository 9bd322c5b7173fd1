#include "hpt/testing/netns.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "hpt/testing/process.h"

namespace hpt::testing {

std::string FindExecutable(std::initializer_list<const char*> candidates) {
  for (const char* p : candidates) {
    if (access(p, X_OK) == 0) return p;
  }
  return {};
}

std::string FindIp() { return FindExecutable({"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}); }

std::string CannotMakeNamespaces(const std::string& needs) {
  if (geteuid() != 0) return "needs root (" + needs + ")";
  const std::string ip = FindIp();
  if (ip.empty()) return "needs iproute2's ip";
  const auto r = RunProcess({ip, "netns", "list"}, std::chrono::seconds(10));
  if (r.exit_code != 0) return "`ip netns` is unavailable here: " + r.output;
  return {};
}

void ExpectDemoNamespacesDeleted(pid_t demo) {
  const auto list = RunProcess({FindIp(), "netns", "list"}, std::chrono::seconds(10));
  for (const char* part : {"client", "server", "wire"}) {
    const std::string ns = "hpt-demo-" + std::to_string(demo) + "-" + part;
    EXPECT_FALSE(std::filesystem::exists("/run/netns/" + ns)) << ns;
    EXPECT_EQ(list.output.find(ns), std::string::npos) << ns << " is still listed:\n" << list.output;
  }
}

}  // namespace hpt::testing
