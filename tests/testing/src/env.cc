#include "hpt/testing/env.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "hpt/framework/domain_lease.h"

namespace hpt::testing {

namespace {
std::filesystem::path FromEnv(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return std::filesystem::path(v != nullptr && *v != '\0' ? v : fallback);
}
}  // namespace

std::filesystem::path SourceDir() { return FromEnv("HPT_SOURCE_DIR", HPT_TESTING_SOURCE_DIR); }
std::filesystem::path BinaryDir() { return FromEnv("HPT_BINARY_DIR", HPT_TESTING_BINARY_DIR); }
std::filesystem::path FixtureDir() { return SourceDir() / "tests" / "data"; }

bool FullMonteCarlo() {
  const char* v = std::getenv("HPT_FULL_MONTE_CARLO");
  return v != nullptr && std::string(v) == "1";
}

int MonteCarloCount(int quick, int full) { return FullMonteCarlo() ? full : quick; }

std::filesystem::path MakeTempDir() {
  std::string name = "test";
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    name = std::string(info->test_suite_name()) + "." + info->name();
  }
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const auto dir = BinaryDir() / "test_output" / (name + "." + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

int UniqueDomainId() {
  static const int domain =
      framework::LeaseDomainOrPreferred({10, 200, 10 + static_cast<int>(getpid() % 200)}, "UniqueDomainId");
  return domain;
}

int ReservedDomainId(ReservedDomain which) {
  const int domain = 220 + static_cast<int>(which);
  const int first = 7400 + 250 * domain;  // Fast DDS's PB + DG * domain: the domain's 250 ports
  std::error_code ec;
  for (int port = first; port < first + 250; ++port) {
    const std::string name = "fastrtps_port" + std::to_string(port);
    for (const std::string& f : {name, name + "_el", "sem." + name + "_mutex"}) {
      std::filesystem::remove(std::filesystem::path("/dev/shm") / f, ec);
    }
  }
  return domain;
}

std::string UniqueTopicSuffix() { return "_p" + std::to_string(getpid()); }

}  // namespace hpt::testing
