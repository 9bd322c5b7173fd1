// The live demo, short: hpt_demo runs the emulated robot on a pseudo-terminal, the ALTER adapter,
// the simulated world and the client as separate processes over DDS shared memory, teaches the
// first 60 mm of the trapezium and plays it back. The test reads the demo's output folder
// (metrics.txt, the path files) and checks them against the truth the world published.
// A session recording the TOB frame G compares it with the true G and says so. Bad input: a bad
// command line (exit 2, naming the option), a path file with a malformed row (the client names
// the line) and an operator path beyond the robot's reach (the session stops safely and says so).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <regex>
#include <thread>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/participant.h"
#include "hpt/sim_world/sim_world.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/path_store/path.h"
#include "hpt/seam/weld_job_file.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using testing::AppPath;
using testing::ReadMetrics;
using testing::RunProcess;

std::string Session() { return testing::SourceDir().string() + "/config/deploy/teach_demo_session.yaml"; }

// Loose live bounds for the taught tip against the truth, per position axis (mm). The lockstep
// tests hold the vision chain to MAE <= 0.1 mm / MaxE <= 0.5 mm on the trapezium with exact
// timing; live, the flange pose of an image is the STATUS pose of its cycle and images are best
// effort, so a dropped frame widens a window; the operator moves 25 mm/s, so a window misaligned
// by one 28 ms cycle against its truth would show 0.7 mm: the bound of 0.5 mm MAE / 1.5 mm MaxE
// catches a misaligned or biased chain and leaves room for a loaded machine.
constexpr double kLiveMaeMm = 0.5;
constexpr double kLiveMaxEMm = 1.5;

TEST(DemoSystemTest, AShortLiveSessionTeachesTheSegmentAndPlaysItBackOnTheRobot) {
  const std::string out = testing::MakeTempDir().string();
  const auto r = RunProcess({AppPath("demo"), "--out", out, "--length-mm", "60", "--timeout-s", "150"},
                            std::chrono::seconds(200));
  ASSERT_FALSE(r.timed_out) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"taught_path.txt", "taught_path.csv", "errors.txt", "latency.txt", "plot_y_vs_x.png",
                        "plot_z_vs_y.png", "plot_angles.png", "plot_errors.png", "played_path.csv", "summary.txt",
                        "metrics.txt", "weld_job.json"}) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / f)) << f;
  }
  // The weld job next to the taught path: valid to the path tool (its checksums match the
  // taught path and the session file), and to an independent validator of its JSON Schema
  // (Ajv, npm; exit 77 when the test tools are not installed).
  const std::string job = out + "/weld_job.json";
  const auto check = RunProcess({AppPath("path_tool"), "check", job}, std::chrono::seconds(30));
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("is a valid weld job"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("teach_demo_session.yaml: SHA-256 matches"), std::string::npos) << check.output;
  const std::string js = testing::SourceDir().string() + "/tests/system/weld_job_js";
  const auto ajv = RunProcess({"/usr/bin/env", "node", js + "/check_weld_job.mjs",
                               testing::SourceDir().string() + "/schema/weld_job.schema.json", job},
                              std::chrono::seconds(60));
  if (ajv.exit_code == 77) {
    std::cout << "Ajv not installed: " << ajv.output;
  } else {
    EXPECT_EQ(ajv.exit_code, 0) << ajv.output;
    EXPECT_NE(ajv.output.find("passed, 0 failed"), std::string::npos) << ajv.output;
  }
  const auto m = ReadMetrics(std::filesystem::path(out) / "metrics.txt");
  // 60 mm at 25 mm/s with stops, plus the holds: about 5 s of teaching, 10 cycles per vector.
  ASSERT_GE(m.at("taught_points"), 10.0) << r.output;
  EXPECT_EQ(m.at("points_with_three_sources"), m.at("taught_points")) << "the TOB left the view";
  ASSERT_EQ(m.at("have_truth"), 1.0);
  EXPECT_EQ(m.at("path_of_g"), 0.0);
  EXPECT_NE(ReadTextFile(std::filesystem::path(out) / "errors.txt").value_or("").find("Taught driver tip P against the true P"),
            std::string::npos);
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_LE(m.at(std::string("taught_") + axis + "_mae"), kLiveMaeMm) << axis << "\n" << r.output;
    EXPECT_LE(m.at(std::string("taught_") + axis + "_maxe"), kLiveMaxEMm) << axis;
  }
  // The adapter reported the CORRECTIONs that carried the images' screws, and (an 8 ms wait for
  // a loop of a few ms) answered images in their own ALTER cycle.
  EXPECT_GT(m.at("screw_corrections"), 0.0) << r.output;
  EXPECT_GT(m.at("same_cycle_corrections"), 0.0) << r.output;
  EXPECT_LE(m.at("same_cycle_corrections"), m.at("screw_corrections"));
  // The playback passes through every taught point (path_player.h): the played tool path (the
  // polyline through the robot states) passes each within the wire resolution (measured 0.006-0.064
  // mm RMS). A STATUS that lags one CORRECTION made incremental set points hold a cycle and
  // double-step the next (0.41-0.50 mm RMS over whole trapezium runs); the set points are
  // cumulative for that reason (alter_adapter.h; tests/unit/puma_alter covers it
  // deterministically). The maximum allows a missed cycle.
  ASSERT_EQ(m.at("have_playback"), 1.0) << r.output;
  EXPECT_LE(m.at("played_rms_deviation_mm"), 0.1) << r.output;
  EXPECT_LE(m.at("played_max_deviation_mm"), 0.5) << r.output;
  EXPECT_EQ(m.at("limit_cycles"), 0.0) << r.output;
  // The saved files agree with each other.
  auto txt = path_store::ReadPathText(std::filesystem::path(out) / "taught_path.txt");
  auto csv = path_store::ReadPathCsv(std::filesystem::path(out) / "taught_path.csv");
  ASSERT_TRUE(txt && csv);
  ASSERT_EQ(txt->points.size(), csv->points.size());
  std::cout << ReadTextFile(std::filesystem::path(out) / "summary.txt").value_or("") << std::endl;
}

// The tool pose of a session file's playback (path_store.playback.tool_xyz_mm / tool_ypr_deg):
// "x y z" of the line that names `key`.
std::vector<std::string> ToolValues(const std::string& session_text, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(session_text, m, std::regex(key + ":\\s*\\[([^\\]]*)\\]"))) return {};
  std::vector<std::string> v;
  std::stringstream ss(m[1].str());
  for (std::string item; std::getline(ss, item, ',');) v.push_back(std::to_string(std::stod(item)));
  return v;
}

// The demo's weld job welded on the robot: the emulator on a pty and the ALTER adapter as the
// demo ran them (its adapter and participant files), `hpt_path_tool play weld_job.json` sending
// the set points over DDS, and the test's reader of the robot states. Each job point against
// the torch's path (the polyline through the robot states' X_W_F * X_F_T, the nearest point on
// it): the job is welded within 0.05 mm RMS.
TEST(DemoSystemTest, TheDemosWeldJobIsWeldedOnTheRobotWithin0p05MmRms) {
  const std::filesystem::path out = testing::MakeTempDir();
  const int domain = testing::UniqueDomainId();
  // Another draw of the run (--seed): the session file it wrote has D where the seed put it.
  const auto demo = RunProcess({AppPath("demo"), "--out", out.string(), "--length-mm", "60", "--no-playback",
                                "--domain", std::to_string(domain), "--timeout-s", "150", "--seed", "3"},
                               std::chrono::seconds(200));
  ASSERT_EQ(demo.exit_code, 0) << demo.output;
  const auto job = seam::ReadWeldJob(out / "weld_job.json");
  ASSERT_TRUE(job.has_value()) << job.error().ToString();
  const std::string session = ReadTextFile(out / "session.yaml").value_or("");
  const auto desired = ToolValues(session, "\\n  offset_mm");
  ASSERT_EQ(desired.size(), 3u) << session;
  const Eigen::Vector3d drawn = sim_world::DrawScenePlacement(3).desired_mm;
  for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(std::stod(desired[static_cast<std::size_t>(axis)]), drawn[axis], 1e-6);
  EXPECT_GT(drawn.norm(), 0.1);
  const auto tool_xyz = ToolValues(session, "tool_xyz_mm"), tool_ypr = ToolValues(session, "tool_ypr_deg");
  ASSERT_EQ(tool_xyz.size(), 3u) << session;
  ASSERT_EQ(tool_ypr.size(), 3u) << session;
  const Pose X_F_T = ToPose(StateVector{std::stod(tool_xyz[0]), std::stod(tool_xyz[1]), std::stod(tool_xyz[2]),
                                        std::stod(tool_ypr[0]), std::stod(tool_ypr[1]), std::stod(tool_ypr[2])});

  // The robot states, from the test's own participant on the demo's domain.
  framework::ParticipantConfig pc;
  pc.domain_id = domain;
  pc.name = "job_playback_test";
  auto participant = framework::Participant::Create(pc);
  ASSERT_TRUE(participant.has_value()) << participant.error().ToString();
  std::mutex mutex;
  std::vector<Pose> tool_path;
  std::atomic<bool> playing{false};
  std::atomic<int> states{0};
  framework::EndpointOpener open(**participant);
  std::unique_ptr<framework::Subscriber<msg::RobotState>> sub;
  const Status opened = open.Reader<msg::RobotState>(framework::topics::kRobotState, &sub,
                                           [&](const msg::RobotState& s, const framework::SampleMeta&) {
                                             ++states;
                                             if (!playing) return;
                                             const auto& f = s.w_f();
                                             const Pose X_W_F = ToPose(StateVector{f.x_mm(), f.y_mm(), f.z_mm(), f.yaw_deg(),
                                                                                   f.pitch_deg(), f.roll_deg()});
                                             std::lock_guard<std::mutex> lock(mutex);
                                             tool_path.push_back(X_W_F * X_F_T);
                                           });
  ASSERT_TRUE(opened) << opened.error().ToString();
  const std::string pty = (out / "job.pty").string();
  auto robot = testing::Process::Start({AppPath("puma_sim"), "--link", pty});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!std::filesystem::exists(pty) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(std::filesystem::exists(pty)) << "the emulator made no pty";
  auto adapter = testing::Process::Start({AppPath("alter_adapter"), "--device", pty, "--config",
                                          (out / "adapter.yaml").string(), "--participant",
                                          (out / "participant.yaml").string()});
  while (states < 10 && std::chrono::steady_clock::now() < deadline + std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(states.load(), 10) << "no robot states from the adapter";
  playing = true;
  const auto play = RunProcess({AppPath("path_tool"), "play", (out / "weld_job.json").string(), "--participant",
                                (out / "participant.yaml").string(), "--tool-xyz-mm", tool_xyz[0], tool_xyz[1],
                                tool_xyz[2], "--tool-ypr-deg", tool_ypr[0], tool_ypr[1], tool_ypr[2]},
                               std::chrono::seconds(120));
  playing = false;
  ASSERT_EQ(play.exit_code, 0) << play.output;
  EXPECT_NE(play.output.find("welds at the job's speeds"), std::string::npos) << play.output;

  std::vector<Pose> path;
  {
    std::lock_guard<std::mutex> lock(mutex);
    path = tool_path;
  }
  ASSERT_GE(path.size(), 100u);
  double sum2 = 0.0, worst = 0.0;
  int n = 0;
  for (const auto& segment : job->segments) {
    for (const auto& q : segment.job.points) {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i + 1 < path.size(); ++i) {
        const Eigen::Vector3d a = path[i].translation(), b = path[i + 1].translation();
        const double len2 = (b - a).squaredNorm();
        const double u = len2 > 0 ? std::clamp((q.position_mm - a).dot(b - a) / len2, 0.0, 1.0) : 0.0;
        best = std::min(best, (a + u * (b - a) - q.position_mm).norm());
      }
      sum2 += best * best, worst = std::max(worst, best), ++n;
    }
  }
  ASSERT_GT(n, 10);
  const double rms = std::sqrt(sum2 / n);
  std::cout << "weld job of " << n << " points welded on the robot: deviation RMS " << rms << " mm, max " << worst
            << " mm (" << path.size() << " robot states)\n";
  EXPECT_LE(rms, 0.05);
}

TEST(DemoSystemTest, ASessionRecordingGComparesTheTaughtGWithTheTrueG) {
  // The TOB frame G lies 120 mm from the tip P: compared with the truth of P, a path of G misses
  // by that; compared with its own, it is as good as the tip's.
  const std::string out = testing::MakeTempDir().string();
  const std::string session = testing::SourceDir().string() + "/config/deploy/teach_demo_session_g.yaml";
  const auto r = RunProcess({AppPath("demo"), "--session", session, "--out", out, "--length-mm", "30", "--timeout-s", "150"},
                            std::chrono::seconds(200));
  ASSERT_FALSE(r.timed_out) << r.output;
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string errors = ReadTextFile(std::filesystem::path(out) / "errors.txt").value_or("");
  EXPECT_NE(errors.find("Taught TOB frame G against the true G"), std::string::npos) << errors;
  EXPECT_EQ(errors.find("driver tip P"), std::string::npos) << errors;
  const auto m = ReadMetrics(std::filesystem::path(out) / "metrics.txt");
  ASSERT_EQ(m.count("path_of_g"), 1u) << "metrics.txt does not say what the path records\n" << r.output;
  ASSERT_EQ(m.at("path_of_g"), 1.0) << r.output;
  ASSERT_GE(m.at("taught_points"), 5.0) << r.output;
  ASSERT_EQ(m.at("have_truth"), 1.0) << r.output;
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_LE(m.at(std::string("taught_") + axis + "_mae"), kLiveMaeMm) << axis << "\n" << r.output;
    EXPECT_LE(m.at(std::string("taught_") + axis + "_maxe"), kLiveMaxEMm) << axis;
  }
  // The playback tool of the session is G's place on the flange: the arm retraces the path.
  ASSERT_EQ(m.at("have_playback"), 1.0) << r.output;
  EXPECT_LE(m.at("played_rms_deviation_mm"), 0.1) << r.output;
}

TEST(DemoSystemTest, ABadCommandLineExitsTwoNamingTheOption) {
  struct Case {
    std::vector<std::string> args;
    std::string named;
  };
  for (const Case& c : {Case{{"--no-such-option"}, "--no-such-option"}, Case{{"--length-mm", "sixty"}, "sixty"},
                        Case{{"--out"}, "--out"}, Case{{"--path", "circle"}, "circle"}}) {
    std::vector<std::string> argv{AppPath("demo")};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const auto r = RunProcess(argv, std::chrono::seconds(30));
    EXPECT_EQ(r.exit_code, 2) << c.args.front() << "\n" << r.output;
    EXPECT_NE(r.output.find(c.named), std::string::npos) << r.output;
  }
  const auto help = RunProcess({AppPath("demo"), "--help"}, std::chrono::seconds(30));
  EXPECT_EQ(help.exit_code, 0) << help.output;
  EXPECT_NE(help.output.find("--length-mm"), std::string::npos) << help.output;
}

TEST(DemoSystemTest, APathFileWithAMalformedRowIsRefusedNamingTheLine) {
  const std::filesystem::path dir = testing::MakeTempDir();
  const auto file = dir / "bad.csv";
  std::ofstream(file) << "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used\n"
                      << "0,0.0,1,2,3,0,0,0,3,10\n"
                      << "1,0.28,1,2,3.3.3,0,0,0,3,10\n";
  const auto r = RunProcess({AppPath("client"), "--config", Session(), "--play", file.string()}, std::chrono::seconds(30));
  EXPECT_EQ(r.exit_code, 7) << r.output;
  EXPECT_NE(r.output.find("bad.csv:3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("z_mm"), std::string::npos) << r.output;
}

TEST(DemoSystemTest, ThePathToolRefusesAMalformedRowNamingTheLine) {
  const std::filesystem::path dir = testing::MakeTempDir();
  const auto file = dir / "bad.txt";
  std::ofstream(file) << "1.0 2.0 3.0 0.0 0.0 0.0\n"
                      << "1.0 2.0 3.0 0.0 0.0 0.0\n"
                      << "1.0 2.0 3.0 0.0 zero 0.0\n";
  const auto r = RunProcess({AppPath("path_tool"), "export", file.string(), (dir / "out.csv").string()},
                            std::chrono::seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.txt:3"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
}

TEST(DemoSystemTest, AnOperatorPathBeyondTheRobotsReachStopsTheSessionSafely) {
  const std::string out = testing::MakeTempDir().string();
  // A 3 m line: the arm cannot follow the TOB that far.
  const auto r = RunProcess({AppPath("demo"), "--out", out, "--path", "line", "--scale", "10", "--speed-mm-s", "60",
                             "--no-playback", "--timeout-s", "150"},
                            std::chrono::seconds(200));
  ASSERT_FALSE(r.timed_out) << r.output;
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("stopped safely"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("reach"), std::string::npos) << r.output;
}

TEST(DemoSystemTest, ADeploymentNamingAMissingAppIsRefusedBeforeAnythingStarts) {
  const std::filesystem::path dir = testing::MakeTempDir();
  const auto file = dir / "d.yaml";
  std::ofstream(file) << "name: broken\nprocesses:\n  - name: robot\n    app: puma_sim\n  - name: nothing\n"
                         "    app: no_such_app\n    wait: true\n";
  const auto r = RunProcess({AppPath("launch"), file.string()}, std::chrono::seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no_such_app"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hpt
