// The live teaching session on two PCs: hpt_demo --two-pc creates two network namespaces joined by
// a veth pair (client PC 10.77.0.1, server PC 10.77.0.2), runs the server PC's part (the emulated
// robot on a pty, the ALTER adapter) and the client PC's part (the world, the client) in them with
// hpt_launch --host, and its own monitor on the client PC. The plain split session (--insecure;
// the secured one, the default: two_pc_security_test.cc), with unicast peers and through a Fast
// DDS discovery server, teaches a short path as well as the one-host session does; a deployment naming an unknown host and --host naming no host are refused; Ctrl-C mid
// session stops it; and every namespace the demo created is gone afterwards (`ip netns list`).
// Root and `ip netns` are needed; without them the tests say why and skip (a non-root run still
// checks that --two-pc is refused with a clear message).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/testing/env.h"
#include "hpt/testing/netns.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using std::chrono::seconds;
using testing::AppPath;
using testing::FindIp;
using testing::ReadMetrics;
using testing::RunProcess;

// The targets of the paper's accuracy (the lockstep tests hold the chain to them): a split run
// is held to 10 % above the one-host run's figure, or to these where that figure is below them.
constexpr double kTargetMaeMm = 0.1;
constexpr double kTargetMaxEMm = 0.5;
// A short session: the first 40 mm of the trapezium (about 10 vectors), played back.
constexpr const char* kLengthMm = "40";

// Why this machine cannot run the split session (empty: it can).
std::string CannotSplit() { return testing::CannotMakeNamespaces("network namespaces, a veth pair"); }

#define HPT_SPLIT_OR_SKIP()                                                       \
  if (const std::string why = CannotSplit(); !why.empty()) {                      \
    GTEST_SKIP() << "two-PC tests: " << why;                                      \
  }

std::vector<std::string> Namespaces(pid_t demo) {
  return {"hpt-demo-" + std::to_string(demo) + "-client", "hpt-demo-" + std::to_string(demo) + "-server"};
}

void ExpectNamespacesDeleted(pid_t demo) { testing::ExpectDemoNamespacesDeleted(demo); }

struct DemoRun {
  testing::ProcessResult result;
  std::map<std::string, double> metrics;
  pid_t pid = -1;
};

DemoRun RunDemo(const std::vector<std::string>& extra) {
  const std::string out = testing::MakeTempDir().string();
  std::vector<std::string> argv{AppPath("demo"), "--out", out, "--length-mm", kLengthMm, "--timeout-s", "120"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto p = testing::Process::Start(argv);
  DemoRun r;
  r.pid = p.pid();
  r.result = p.Wait(seconds(180));
  r.metrics = ReadMetrics(std::filesystem::path(out) / "metrics.txt");
  return r;
}

// The split run's taught path against the one-host run's, axis by axis.
void ExpectAsAccurateAs(const DemoRun& split, const DemoRun& one_host, const std::string& what) {
  ASSERT_FALSE(split.result.timed_out) << what << "\n" << split.result.output;
  ASSERT_EQ(split.result.exit_code, 0) << what << "\n" << split.result.output;
  ASSERT_GE(split.metrics.at("taught_points"), 5.0) << what << "\n" << split.result.output;
  EXPECT_EQ(split.metrics.at("points_with_three_sources"), split.metrics.at("taught_points")) << what;
  ASSERT_EQ(split.metrics.at("have_truth"), 1.0) << what;
  for (const char* axis : {"x", "y", "z"}) {
    for (const auto& [key, target] : {std::pair{std::string("taught_") + axis + "_mae", kTargetMaeMm},
                                      std::pair{std::string("taught_") + axis + "_maxe", kTargetMaxEMm}}) {
      const double bound = std::max(1.1 * one_host.metrics.at(key), target);
      EXPECT_LE(split.metrics.at(key), bound)
          << what << ": " << key << " " << split.metrics.at(key) << " mm, one host " << one_host.metrics.at(key) << " mm";
    }
  }
  // The robot took the images' screws over the veth and played the path back through it.
  EXPECT_GT(split.metrics.at("screw_corrections"), 0.0) << what;
  ASSERT_EQ(split.metrics.at("have_playback"), 1.0) << what << "\n" << split.result.output;
  EXPECT_LE(split.metrics.at("played_rms_deviation_mm"), 0.1) << what;
  std::printf("%s: taught x/y/z MAE %.4f/%.4f/%.4f mm (one host %.4f/%.4f/%.4f), capture -> CORRECTION p50 %.2f ms "
              "p99 %.2f ms (one host %.2f, %.2f)\n",
              what.c_str(), split.metrics.at("taught_x_mae"), split.metrics.at("taught_y_mae"),
              split.metrics.at("taught_z_mae"), one_host.metrics.at("taught_x_mae"), one_host.metrics.at("taught_y_mae"),
              one_host.metrics.at("taught_z_mae"), split.metrics.at("latency_correction_p50_ms"),
              split.metrics.at("latency_correction_p99_ms"), one_host.metrics.at("latency_correction_p50_ms"),
              one_host.metrics.at("latency_correction_p99_ms"));
}

TEST(TwoPcSystemTest, TheSplitSessionTeachesAsWellAsOnOneHostWithPeersAndWithADiscoveryServer) {
  if (geteuid() != 0) {
    const auto r = RunProcess({AppPath("demo"), "--two-pc"}, seconds(30));
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--two-pc needs root"), std::string::npos) << r.output;
  }
  HPT_SPLIT_OR_SKIP();
  const DemoRun one_host = RunDemo({});
  ASSERT_EQ(one_host.result.exit_code, 0) << one_host.result.output;
  ASSERT_GE(one_host.metrics.at("taught_points"), 5.0) << one_host.result.output;

  const DemoRun peers = RunDemo({"--two-pc", "--insecure"});
  EXPECT_NE(peers.result.output.find("discovery by unicast peers"), std::string::npos) << peers.result.output;
  EXPECT_NE(peers.result.output.find("DDS Security off (--insecure)"), std::string::npos) << peers.result.output;
  ExpectAsAccurateAs(peers, one_host, "two PCs, unicast peers");
  ExpectNamespacesDeleted(peers.pid);

  const DemoRun server = RunDemo({"--two-pc", "--insecure", "--discovery", "server"});
  EXPECT_NE(server.result.output.find("[server PC] launch: started discovery"), std::string::npos) << server.result.output;
  ExpectAsAccurateAs(server, one_host, "two PCs, discovery server");
  ExpectNamespacesDeleted(server.pid);
}

TEST(TwoPcSystemTest, CtrlCMidSessionStopsBothPcsAndDeletesTheNamespaces) {
  HPT_SPLIT_OR_SKIP();
  const std::string out = testing::MakeTempDir().string();
  auto demo = testing::Process::Start({AppPath("demo"), "--two-pc", "--out", out, "--timeout-s", "120"});
  // Wait until the server PC's processes run inside their namespace.
  const std::string server_ns = Namespaces(demo.pid())[1];
  bool running = false;
  for (auto deadline = std::chrono::steady_clock::now() + seconds(30); !running && std::chrono::steady_clock::now() < deadline;) {
    if (std::filesystem::exists("/run/netns/" + server_ns)) {
      const auto pids = RunProcess({FindIp(), "netns", "pids", server_ns}, seconds(10));
      running = pids.exit_code == 0 && std::count(pids.output.begin(), pids.output.end(), '\n') >= 2;
    }
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(running) << "the server PC's processes never ran in " << server_ns;
  demo.Signal(SIGINT);
  const auto r = demo.Wait(seconds(60));
  ASSERT_FALSE(r.timed_out) << r.output;
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("deleted the network namespaces"), std::string::npos) << r.output;
  ExpectNamespacesDeleted(demo.pid());
}

std::string WriteFile(const std::filesystem::path& dir, const std::string& name, const std::string& body) {
  std::ofstream(dir / name) << body;
  return (dir / name).string();
}

TEST(TwoPcSystemTest, ADeploymentNamingAnUnknownHostOrAHostItLacksIsRefused) {
  const auto dir = testing::MakeTempDir();
  const std::string hosts =
      "hosts:\n  - {name: client, participant: config/two_pc/client.yaml}\n"
      "  - {name: server, participant: config/two_pc/server.yaml}\n";
  const auto unknown = WriteFile(dir, "unknown.yaml",
                                 "name: t\n" + hosts + "processes:\n  - {name: robot, host: robot_pc, app: puma_sim}\n"
                                 "  - {name: client, host: client, app: client, wait: true}\n");
  auto r = RunProcess({AppPath("launch"), "--host", "client", unknown}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("processes[0].host: 'robot_pc' is not one of the deployment's hosts (client, server)"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("started"), std::string::npos) << r.output;

  // The shipped deployment itself: --host naming none of its hosts, and no --host at all.
  const std::string teach = testing::SourceDir().string() + "/config/two_pc/teach.yaml";
  r = RunProcess({AppPath("launch"), "--host", "vision_pc", teach}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--host 'vision_pc' is not a host of deployment teach two PCs (its hosts: client, server)"),
            std::string::npos)
      << r.output;
  r = RunProcess({AppPath("launch"), teach}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("choose the part of this machine with --host NAME"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("started"), std::string::npos) << r.output;
  const std::string teach_ds = testing::SourceDir().string() + "/config/two_pc/teach_discovery_server.yaml";
  r = RunProcess({AppPath("launch"), "--host", "robot", teach_ds}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--host 'robot' is not a host of deployment teach two PCs, discovery server (its hosts: client, "
                          "server)"),
            std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace hpt
