// Two PCs with two clocks. hpt_demo --two-pc --server-clock-offset-s N runs the server PC's part
// (the emulated robot, the ALTER adapter and its clock server) in a time namespace whose
// CLOCK_MONOTONIC runs N s ahead of the client PC's, and the camera twin on the client PC stamps
// its images with its own clock. The client measures the offset before it tracks and puts the
// robot states' stamps on its clock and its screws' image stamps on the server's: the short
// split session three hours apart teaches within the one-host accuracy targets, and the client
// prints the offset it measured. With the mapping switched off (clock_sync.map_stamps false)
// the same session fails: no robot state lies near any image's capture time, so the client
// never tracks. Without any clock server the client refuses to run (exit 10), naming the bound,
// the uncertainty reached and the replies counted; an offset without --two-pc is refused. Root,
// `ip netns` and `unshare --time` are needed for the split runs; without them those tests say
// why and skip.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "hpt/testing/env.h"
#include "hpt/testing/netns.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using std::chrono::seconds;
using testing::AppPath;
using testing::RunProcess;

// Three hours: the server PC's clock ahead of the client PC's.
constexpr int kServerAheadS = 10800;
// The accuracy of the one-host run, the paper's targets (per axis).
constexpr double kTargetMaeMm = 0.1;
constexpr double kTargetMaxEMm = 0.5;
// The client's default bound on the offset's uncertainty, ms.
constexpr double kBoundMs = 1.0;
// The client's exit code when it cannot measure the robot host's clock.
constexpr int kClockRefusedExit = 10;

// Why this machine cannot run a split session with two clocks (empty: it can).
std::string CannotSplitClocks() {
  if (std::string why = testing::CannotMakeNamespaces("network namespaces, a veth pair, a time namespace"); !why.empty()) {
    return why;
  }
  const std::string unshare = testing::FindExecutable({"/usr/bin/unshare", "/bin/unshare"});
  if (unshare.empty()) return "needs util-linux's unshare";
  if (const auto r = RunProcess({unshare, "--time", "--fork", "--monotonic", "1", "true"}, seconds(10)); r.exit_code != 0) {
    return "`unshare --time` is unavailable here (CLONE_NEWTIME): " + r.output;
  }
  return {};
}

// The shipped demo session with `extra` YAML appended (top-level keys the file does not hold).
std::string SessionWith(const std::filesystem::path& dir, const std::string& extra) {
  std::ifstream in(testing::SourceDir() / "config/deploy/teach_demo_session.yaml");
  std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto path = dir / "session.yaml";
  std::ofstream(path) << body << "\n" << extra;
  return path.string();
}

struct DemoRun {
  testing::ProcessResult result;
  std::map<std::string, double> metrics;
  pid_t pid = -1;
};

DemoRun RunSplitDemo(const std::filesystem::path& out, const std::vector<std::string>& extra) {
  std::filesystem::create_directories(out);
  std::vector<std::string> argv{AppPath("demo"), "--two-pc", "--out", out.string(), "--length-mm", "40",
                                "--timeout-s", "120", "--server-clock-offset-s", std::to_string(kServerAheadS)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto p = testing::Process::Start(argv);
  DemoRun r;
  r.pid = p.pid();
  r.result = p.Wait(seconds(180));
  if (std::filesystem::exists(out / "metrics.txt")) r.metrics = testing::ReadMetrics(out / "metrics.txt");
  return r;
}

// The demo's namespaces are gone.
void ExpectNoNamespaceLeft(pid_t demo) {
  for (const char* pc : {"client", "server"}) {
    const std::string ns = "hpt-demo-" + std::to_string(demo) + "-" + pc;
    EXPECT_FALSE(std::filesystem::exists("/run/netns/" + ns)) << ns << " was not deleted";
  }
}

// The output's first line holding `what` (empty: none).
std::string LineWith(const std::string& output, const std::string& what) {
  const auto at = output.find(what);
  if (at == std::string::npos) return {};
  const auto begin = output.rfind('\n', at);
  const auto end = output.find('\n', at);
  return output.substr(begin == std::string::npos ? 0 : begin + 1, end == std::string::npos ? std::string::npos : end - begin - 1);
}

// The offset the client printed: "the robot host's clock: offset +S s +- U ms".
struct Measured {
  double offset_s = 0;
  double uncertainty_ms = 0;
};
std::optional<Measured> ClientOffset(const std::string& output) {
  static const std::regex re(R"(the robot host's clock: offset ([-+][0-9.]+) s \+- ([0-9.]+) ms)");
  std::smatch m;
  if (!std::regex_search(output, m, re)) return std::nullopt;
  return Measured{std::stod(m[1].str()), std::stod(m[2].str())};
}

TEST(TwoPcTimeTest, WithoutAClockServerTheClientRefusesToRunNamingTheBoundAndTheReplies) {
  const auto dir = testing::MakeTempDir();
  const std::string session = SessionWith(dir, "clock_sync:\n  timeout_s: 1.5\n");
  const std::string participant = (dir / "participant.yaml").string();
  std::ofstream(participant) << "domain_id: " << testing::UniqueDomainId() << "\ntransport: shm\n";
  // No adapter on this domain: nothing answers the clock requests.
  const auto r = RunProcess({AppPath("client"), "--config", session, "--participant", participant, "--out",
                             (dir / "out").string()},
                            seconds(60));
  ASSERT_FALSE(r.timed_out) << r.output;
  EXPECT_EQ(r.exit_code, kClockRefusedExit) << r.output;
  EXPECT_NE(r.output.find("client: refusing to track: clock sync: no offset within +- 1.000 ms after 1.5 s (best +- "
                          "none, 0 replies, 0 refused)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("clock_sync.max_uncertainty_ms 1.000"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("teaching"), std::string::npos) << "it must not start: " << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "taught_path.csv"));
}

TEST(TwoPcTimeTest, ABadClockBoundIsRefusedNamingTheField) {
  const auto dir = testing::MakeTempDir();
  const std::string session = SessionWith(dir, "clock_sync:\n  max_uncertainty_ms: 0\n  period_ms: 5\n");
  const auto r = RunProcess({AppPath("client"), "--config", session}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("clock_sync.max_uncertainty_ms: 0 is outside (0, 1000]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("clock_sync.period_ms: 5 is outside [10, 60000]"), std::string::npos) << r.output;
}

TEST(TwoPcTimeTest, AServerClockOffsetWithoutTwoPcsIsRefused) {
  const auto r = RunProcess({AppPath("demo"), "--server-clock-offset-s", "5"}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("demo: --server-clock-offset-s 5: only with --two-pc"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("launch: started"), std::string::npos) << r.output;
}

TEST(TwoPcTimeTest, AServerPcHoursAheadTeachesAsOnOneHostWithTheMappingAndFailsWithout) {
  if (const std::string why = CannotSplitClocks(); !why.empty()) GTEST_SKIP() << "two clocks: " << why;

  const auto dir = testing::MakeTempDir();
  const DemoRun mapped = RunSplitDemo(dir / "mapped", {});
  ExpectNoNamespaceLeft(mapped.pid);
  ASSERT_FALSE(mapped.result.timed_out) << mapped.result.output;
  ASSERT_EQ(mapped.result.exit_code, 0) << mapped.result.output;
  EXPECT_NE(mapped.result.output.find("the server PC's CLOCK_MONOTONIC runs 10800 s ahead"), std::string::npos);
  const auto o = ClientOffset(mapped.result.output);
  ASSERT_TRUE(o.has_value()) << mapped.result.output;
  // The time namespace's offset is exact: the measured one lies within its uncertainty of it.
  EXPECT_LE(o->uncertainty_ms, kBoundMs);
  EXPECT_LE(std::abs(o->offset_s - kServerAheadS) * 1e3, o->uncertainty_ms + 1e-3) << o->offset_s;
  // The demo's monitor on the client PC measured the same offset (its report puts the robot
  // side's stamps on the client's clock with it).
  ASSERT_EQ(mapped.metrics.count("robot_clock_offset_s"), 1u) << mapped.result.output;
  EXPECT_LE(std::abs(mapped.metrics.at("robot_clock_offset_s") - kServerAheadS) * 1e3,
            mapped.metrics.at("robot_clock_uncertainty_ms") + 1e-3);
  ASSERT_GE(mapped.metrics.at("taught_points"), 5.0) << mapped.result.output;
  EXPECT_EQ(mapped.metrics.at("points_with_three_sources"), mapped.metrics.at("taught_points"));
  ASSERT_EQ(mapped.metrics.at("have_truth"), 1.0) << mapped.result.output;
  for (const char* axis : {"x", "y", "z"}) {
    const std::string a(axis);
    EXPECT_LE(mapped.metrics.at("taught_" + a + "_mae"), kTargetMaeMm) << a;
    EXPECT_LE(mapped.metrics.at("taught_" + a + "_maxe"), kTargetMaxEMm) << a;
  }
  // The adapter took the images' screws (their stamps on its clock) and the path was played back.
  EXPECT_GT(mapped.metrics.at("screw_corrections"), 0.0);
  ASSERT_EQ(mapped.metrics.at("have_playback"), 1.0) << mapped.result.output;
  EXPECT_LE(mapped.metrics.at("played_rms_deviation_mm"), 0.1);
  std::printf("server PC %d s ahead: measured %+.6f s +- %.3f ms; taught x/y/z MAE %.4f/%.4f/%.4f mm, MaxE "
              "%.4f/%.4f/%.4f mm; %g of %g images answered in their own cycle; capture -> CORRECTION p50 %.2f ms "
              "p99 %.2f ms\n",
              kServerAheadS, o->offset_s, o->uncertainty_ms, mapped.metrics.at("taught_x_mae"),
              mapped.metrics.at("taught_y_mae"), mapped.metrics.at("taught_z_mae"), mapped.metrics.at("taught_x_maxe"),
              mapped.metrics.at("taught_y_maxe"), mapped.metrics.at("taught_z_maxe"),
              mapped.metrics.at("same_cycle_corrections"),
              mapped.metrics.at("screw_corrections"), mapped.metrics.at("latency_correction_p50_ms"),
              mapped.metrics.at("latency_correction_p99_ms"));

  // The same session with the offset measured but not applied.
  const std::string unmapped_session = SessionWith(dir, "clock_sync:\n  map_stamps: false\n");
  const DemoRun unmapped = RunSplitDemo(dir / "unmapped", {"--session", unmapped_session});
  ExpectNoNamespaceLeft(unmapped.pid);
  ASSERT_FALSE(unmapped.result.timed_out) << unmapped.result.output;
  EXPECT_NE(unmapped.result.exit_code, 0) << unmapped.result.output;
  EXPECT_NE(unmapped.result.output.find("stamps NOT mapped (clock_sync.map_stamps false)"), std::string::npos)
      << unmapped.result.output;
  EXPECT_NE(unmapped.result.output.find("no robot state lies within tracker.max_flange_extrapolation_ms of the images' "
                                        "capture times"),
            std::string::npos)
      << unmapped.result.output;
  EXPECT_EQ(unmapped.result.output.find("client: saved"), std::string::npos) << "no path may be taught unmapped";
  std::printf("unmapped (exit %d):\n%s\n%s\n%s\n", unmapped.result.exit_code,
              LineWith(unmapped.result.output, "stamps NOT mapped").c_str(),
              LineWith(unmapped.result.output, "refused a screw").c_str(),
              LineWith(unmapped.result.output, "the TOB was never seen").c_str());
}

}  // namespace
}  // namespace hpt
