// The launcher: a missing app is refused before anything starts; the first failure stops all.
#include <gtest/gtest.h>

#include <fstream>

#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using std::chrono::seconds;

std::string WriteDeployment(const std::string& body) {
  const auto path = testing::MakeTempDir() / "deploy.yaml";
  std::ofstream(path) << body;
  return path.string();
}

TEST(LaunchTest, DeploymentNamingAMissingAppIsRefused) {
  const auto file = WriteDeployment("name: t\nprocesses:\n  - {name: ghost, app: no_such_app, wait: true}\n");
  const auto r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("process 'ghost' names app 'no_such_app'"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("started"), std::string::npos) << "nothing may start: " << r.output;
}

TEST(LaunchTest, FirstFailureStopsEveryOtherProcess) {
  const std::string domain = std::to_string(testing::UniqueDomainId());
  const auto file = WriteDeployment(
      "name: t\nstop_grace_ms: 5000\nprocesses:\n"
      "  - {name: waiter, app: frame_check, args: [--role, check, --frames, '100000', --domain, '" + domain + "'], wait: true}\n"
      "  - {name: broken, app: frame_check, args: [--transport, multicast], start_delay_ms: 300}\n");
  const auto r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(60));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("[broken] hpt_frame_check: invalid_config"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("launch: broken failed with exit code 2: stopping every process"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("killed"), std::string::npos) << "the waiter must stop on SIGINT: " << r.output;
}

TEST(LaunchTest, InvalidDeploymentNamesTheField) {
  const auto file = WriteDeployment("name: t\nprocesses:\n  - {name: a, app: frame_check}\n  - {name: a, app: frame_check, wait: true}\n");
  const auto r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("processes[1].name: 'a' is used twice"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hpt
