// The launcher: a missing app is refused before anything starts; the first failure stops all.
// Deployments on hosts: --host runs one host's part and hands its apps the host's participant
// file; hosts without --host, an unknown host, a command not on PATH are refused naming them.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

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

TEST(LaunchTest, ACommandRunsFromThePathAndAMissingOneIsRefused) {
  auto file = WriteDeployment("name: t\nprocesses:\n  - {name: say, command: sh, args: [-c, 'echo from sh'], wait: true}\n");
  auto r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("launch: started say"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[say] from sh"), std::string::npos) << r.output;

  file = WriteDeployment("name: t\nprocesses:\n  - {name: ds, command: no_such_command_hpt, wait: true}\n");
  r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("process 'ds' runs command 'no_such_command_hpt', which is not an executable on PATH"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("started"), std::string::npos) << r.output;

  file = WriteDeployment("name: t\nprocesses:\n  - {name: both, app: frame_check, command: sh, wait: true}\n");
  r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("processes[0].command: 'sh' and app 'frame_check' are both given"), std::string::npos) << r.output;
}

TEST(LaunchTest, HostRunsOnlyThatHostsProcessesWithItsParticipantFile) {
  const auto dir = testing::MakeTempDir();
  // The "b" host's participant file is invalid: its app fails naming the file's problem, which
  // shows that the launcher handed it over; the "a" host's process is not started.
  std::ofstream(dir / "b.yaml") << "transport: lan\nlan: {interfaces: [], peers: [127.0.0.1]}\n";
  std::ofstream(dir / "a.yaml") << "transport: shm\n";
  const std::string body = "name: t\nhosts:\n  - {name: a, participant: " + (dir / "a.yaml").string() +
                           "}\n  - {name: b, participant: " + (dir / "b.yaml").string() +
                           "}\nprocesses:\n  - {name: on_a, host: a, command: sh, args: [-c, 'echo on a'], wait: true}\n"
                           "  - {name: on_b, host: b, app: frame_check, args: [--role, check], wait: true}\n";
  const std::string file = (dir / "deploy.yaml").string();
  std::ofstream(file) << body;
  auto r = testing::RunProcess({testing::AppPath("launch"), "--host", "b", file}, seconds(30));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("lan.interfaces"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("on_a"), std::string::npos) << r.output;

  r = testing::RunProcess({testing::AppPath("launch"), "--host", "a", file}, seconds(30));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[on_a] on a"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("on_b"), std::string::npos) << r.output;

  r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("runs on the hosts a, b: choose the part of this machine with --host NAME"), std::string::npos)
      << r.output;
  r = testing::RunProcess({testing::AppPath("launch"), "--host", "c", file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--host 'c' is not a host of deployment t (its hosts: a, b)"), std::string::npos) << r.output;
}

TEST(LaunchTest, HostsAreValidatedByName) {
  auto file = WriteDeployment(
      "name: t\nhosts:\n  - {name: a, participant: p.yaml}\n  - {name: a}\n"
      "processes:\n  - {name: x, host: z, app: frame_check, wait: true}\n  - {name: y, app: frame_check}\n");
  auto r = testing::RunProcess({testing::AppPath("launch"), "--host", "a", file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("hosts[1].name: 'a' is used twice"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("hosts[1].participant: host 'a' needs a participant file"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("processes[0].host: 'z' is not one of the deployment's hosts (a, a)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("processes[1].host: '' is not one of the deployment's hosts"), std::string::npos) << r.output;

  file = WriteDeployment("name: t\nprocesses:\n  - {name: x, host: a, app: frame_check, wait: true}\n");
  r = testing::RunProcess({testing::AppPath("launch"), file}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("processes[0].host: 'a' names a host, but the deployment lists no hosts"), std::string::npos)
      << r.output;
}

TEST(LaunchTest, AHostPartWithoutAWaitProcessRunsUntilStopped) {
  const auto dir = testing::MakeTempDir();
  std::ofstream(dir / "a.yaml") << "transport: shm\n";
  // The process marks that it runs, and again a while later: a launcher that ended the part at
  // once would have stopped it before the second mark.
  const auto marker = dir / "still_running";
  const std::string file = (dir / "deploy.yaml").string();
  std::ofstream(file) << "name: t\nhosts:\n  - {name: robot_pc, participant: " << (dir / "a.yaml").string()
                      << "}\nprocesses:\n  - {name: arm, host: robot_pc, command: sh, args: [-c, 'sleep 0.5; touch " << marker.string()
                      << "; exec sleep 60']}\n";
  auto launch = testing::Process::Start({testing::AppPath("launch"), "--host", "robot_pc", file});
  const auto deadline = std::chrono::steady_clock::now() + seconds(20);
  while (!std::filesystem::exists(marker) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(std::filesystem::exists(marker)) << "the process was stopped (or never ran)";
  launch.Signal(SIGINT);
  const auto r = launch.Wait(seconds(30));
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("launch: signal 2: stopping every process"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("finished"), std::string::npos) << "it must not end by itself: " << r.output;
}

}  // namespace
}  // namespace hpt
