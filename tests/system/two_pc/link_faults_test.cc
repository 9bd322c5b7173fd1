// The teaching session split over two PCs through a faulty wire: hpt_demo --two-pc --link-fault
// puts the client PC (10.77.0.1) and the server PC (10.77.0.2) in two network namespaces joined
// through a third, where hpt_link_fault forwards every frame between them. With 5 % of the frames
// lost in each direction, and with 2 ms of delay each way, the short session still teaches the
// path to the paper's targets (MAE <= 0.1 mm, MaxE <= 0.5 mm per axis), opens no link-lost
// break, and the screws reach the ALTER cycle of their own image: counted from the adapter's
// reports (each CORRECTION says whether it carried the screw of its own cycle's image), of the
// images that reached a CORRECTION (99 % with loss, 98 % with delay) and of every teaching
// cycle (95 %, 93 %: a screw lost for good or later than the wait counts there too). The
// injector is seeded, so its verdicts repeat; the frames it sees vary a little with timing.
// Root and `ip netns` are needed; without them the tests say why and skip. Every namespace the
// demo made is gone afterwards.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "hpt/testing/env.h"
#include "hpt/testing/netns.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using std::chrono::seconds;
using testing::AppPath;
using testing::ReadMetrics;
using testing::RunProcess;

constexpr double kTargetMaeMm = 0.1;
constexpr double kTargetMaxEMm = 0.5;
// The shares of the screws that must reach the ALTER cycle of their own image: of the images
// that reached a CORRECTION, and of every teaching cycle. The second is lower: besides a screw
// lost for good, a cycle also goes without when the machine stalls the loop past the 8 ms the
// adapter waits. With 2 ms each way 4 ms of those 8 are on the wire and the loop's p50 is
// 6.1-6.3 ms, so on a busy two-core machine running other real-time sessions 98.5-99.6 % and
// 95-97 % were measured (99.9 % and 100 % on one host). Before the repair within the cycle, 5 %
// loss gave 96-99 % and 84-86 %; 2 ms each way 97.3 % and 90.3 %.
struct OwnCycleBounds {
  double of_answered_images;
  double of_all_cycles;
};
constexpr OwnCycleBounds kLossBounds{0.99, 0.95};
constexpr OwnCycleBounds kDelayBounds{0.98, 0.93};
// A short session: the first 120 mm of the trapezium (about 17 vectors, 250 cycles of screws).
constexpr const char* kLengthMm = "120";

// Why this machine cannot run the split session (empty: it can).
std::string CannotSplit() {
  return testing::CannotMakeNamespaces("network namespaces, veth pairs, raw packet sockets");
}

#define HPT_SPLIT_OR_SKIP()                                                  \
  if (const std::string why = CannotSplit(); !why.empty()) {                 \
    GTEST_SKIP() << "two-PC link fault tests: " << why;                      \
  }

std::map<std::string, double> ParseFlatJson(const std::string& text) {
  std::map<std::string, double> out;
  static const std::regex kField("\"([a-z_.]+)\": (-?[0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kField); it != std::sregex_iterator(); ++it) {
    out[(*it)[1].str()] = std::stod((*it)[2].str());
  }
  return out;
}

// The adapter's counters from its last once-a-second line in the demo's output.
struct AdapterCounts {
  double statuses = -1, same_cycle = -1, waits_expired = -1, late = -1, wait_ms = -1;
};

AdapterCounts LastAdapterLine(const std::string& output) {
  static const std::regex kLine(
      "alter_adapter: link up alter in statuses ([0-9]+) commands [0-9]+ \\(same cycle ([0-9]+)\\).* waits expired "
      "([0-9]+) late ([0-9]+) wait ([0-9.]+) ms");
  AdapterCounts c;
  for (auto it = std::sregex_iterator(output.begin(), output.end(), kLine); it != std::sregex_iterator(); ++it) {
    c = {std::stod((*it)[1].str()), std::stod((*it)[2].str()), std::stod((*it)[3].str()), std::stod((*it)[4].str()),
         std::stod((*it)[5].str())};
  }
  return c;
}

struct FaultRun {
  testing::ProcessResult result;
  std::map<std::string, double> metrics;
  std::map<std::string, double> wire;  // hpt_link_fault's final counters
  pid_t pid = -1;
};

// `faults` for hpt_link_fault; `session_extra`: YAML appended to the shipped session (empty:
// the shipped one).
FaultRun RunThroughFaults(const std::string& faults, const std::string& session_extra = "",
                          const std::string& session_settings = "") {
  const std::filesystem::path out = testing::MakeTempDir();
  // Plain DDS (--insecure): the bounds here are the plain deployment's (the secured one, the
  // default, adds its encryption's latency: two_pc_security_test.cc).
  std::vector<std::string> argv{AppPath("demo"), "--two-pc", "--insecure", "--link-fault", faults, "--out", out.string(),
                                "--length-mm", kLengthMm, "--no-playback", "--timeout-s", "90"};
  if (!session_extra.empty() || !session_settings.empty()) {
    std::ifstream shipped(testing::SourceDir() / "config/deploy/teach_demo_session.yaml");
    std::stringstream text;
    text << shipped.rdbuf();
    std::string session = text.str();
    // `session_settings`: one line of the shipped file's `session:` section.
    if (!session_settings.empty()) {
      const auto at = session.find("\nsession:\n");
      if (at == std::string::npos) ADD_FAILURE() << "the shipped session file has no session: section";
      else session.insert(at + 10, "  " + session_settings + "\n");
    }
    std::ofstream(out / "session.in.yaml") << session << "\n" << session_extra << "\n";
    argv.insert(argv.end(), {"--session", (out / "session.in.yaml").string()});
  }
  auto p = testing::Process::Start(argv);
  FaultRun r;
  r.pid = p.pid();
  r.result = p.Wait(seconds(150));
  r.metrics = ReadMetrics(out / "metrics.txt");
  std::ifstream in(out / "link_fault_stats.json");
  std::stringstream text;
  text << in.rdbuf();
  r.wire = ParseFlatJson(text.str());
  return r;
}

void ExpectNamespacesDeleted(pid_t demo) { testing::ExpectDemoNamespacesDeleted(demo); }

// The metric `name`, or -1 when the demo wrote none.
double Metric(const FaultRun& r, const std::string& name) {
  const auto it = r.metrics.find(name);
  return it == r.metrics.end() ? -1.0 : it->second;
}

// The last `n` lines of `text`.
std::string Tail(const std::string& text, int n) {
  std::size_t at = text.size();
  for (; n > 0 && at > 0; --n) {
    const std::size_t newline = text.rfind('\n', at - 1);
    at = newline == std::string::npos ? 0 : newline;
  }
  return text.substr(at);
}

// What the run measured, on one line.
std::string Summary(const FaultRun& r, const std::string& what) {
  const AdapterCounts a = LastAdapterLine(r.result.output);
  char line[1024];
  std::snprintf(line, sizeof line,
                "%s: exit %d; %.0f vectors, %.0f link-lost breaks; taught x/y/z MAE %.4f/%.4f/%.4f mm MaxE "
                "%.4f/%.4f/%.4f mm; %.0f of %.0f screws in their own cycle, %.0f of %.0f cycles; adapter: %.0f own, "
                "%.0f waits expired, %.0f late, wait %.2f ms; capture -> CORRECTION p50 %.2f p99 %.2f ms",
                what.c_str(), r.result.exit_code, Metric(r, "taught_points"), Metric(r, "link_lost_breaks"),
                Metric(r, "taught_x_mae"), Metric(r, "taught_y_mae"), Metric(r, "taught_z_mae"),
                Metric(r, "taught_x_maxe"), Metric(r, "taught_y_maxe"), Metric(r, "taught_z_maxe"),
                Metric(r, "same_cycle_corrections"), Metric(r, "screw_corrections"),
                Metric(r, "teach_cycles_own_screw"), Metric(r, "teach_cycles"), a.same_cycle, a.waits_expired, a.late,
                a.wait_ms, Metric(r, "latency_correction_p50_ms"), Metric(r, "latency_correction_p99_ms"));
  return line;
}

// The taught path meets the targets, nothing broke the link, and the screws made their cycles.
void ExpectTaughtThroughFaults(const FaultRun& r, const std::string& what, const OwnCycleBounds& bounds) {
  const std::string summary = Summary(r, what);
  std::printf("%s\n", summary.c_str());
  ASSERT_FALSE(r.result.timed_out) << summary;
  ASSERT_EQ(r.result.exit_code, 0) << summary << "\nthe demo's last lines:" << Tail(r.result.output, 8);
  ASSERT_NE(r.result.output.find("joined through hpt_link_fault"), std::string::npos) << summary;
  ASSERT_GE(Metric(r, "taught_points"), 10.0) << summary;
  ASSERT_EQ(Metric(r, "have_truth"), 1.0) << summary;
  EXPECT_EQ(Metric(r, "link_lost_breaks"), 0.0) << summary;
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_LE(Metric(r, std::string("taught_") + axis + "_mae"), kTargetMaeMm) << what << ": " << axis;
    EXPECT_LE(Metric(r, std::string("taught_") + axis + "_maxe"), kTargetMaxEMm) << what << ": " << axis;
  }
  // The adapter's reports: of the images whose screw reached a CORRECTION, the share that reached
  // their own cycle's.
  const double screws = Metric(r, "screw_corrections"), own = Metric(r, "same_cycle_corrections");
  ASSERT_GT(screws, 200.0) << what;
  EXPECT_GE(own, bounds.of_answered_images * screws)
      << what << ": " << own << " of " << screws << " in their own cycle";
  // Every cycle from the first to the last image screw: one whose screw came too late or never
  // (the count above cannot see it, the image reached no CORRECTION) counts against.
  const double cycles = Metric(r, "teach_cycles"), cycles_own = Metric(r, "teach_cycles_own_screw");
  ASSERT_GE(cycles, screws) << what;
  EXPECT_GE(cycles_own, bounds.of_all_cycles * cycles)
      << what << ": " << cycles_own << " of " << cycles << " cycles carried the screw of their own image";
  // The adapter's own counters, for the record (they include the cycles before and after teaching).
  EXPECT_GE(LastAdapterLine(r.result.output).same_cycle, 0.0) << what << ": no adapter line with the counters";
}

// The demo's whole output, once, after a failure.
void PrintOutputOnFailure(const FaultRun& r) {
  if (::testing::Test::HasFailure()) std::printf("the demo printed:\n%s\n", r.result.output.c_str());
}

TEST(LinkFaultsTest, FivePercentLossEachWayStillTeachesToTheTargetsInTheScrewsOwnCycles) {
  HPT_SPLIT_OR_SKIP();
  // The robot-state watchdog at 5 cycles, not the shipped 3: through 5 % loss each way a robot
  // state was once 105 ms (3.7 cycles) late in 3 of 7 CI runs, a link_lost break. The reliable
  // state topic repairs a loss within a few ms; likely the veth's softirq work, at normal
  // priority behind the chain's SCHED_FIFO threads on two cores, held the repair
  // (docs/two-pc.md). A lossy link's cell sets the watchdog so.
  const FaultRun r = RunThroughFaults("--loss 0.05 --seed 7", "", "robot_state_timeout_ms: 140");
  ExpectTaughtThroughFaults(r, "5 % loss each way", kLossBounds);
  // The wire really lost frames, in both directions, and no more than it was asked to.
  ASSERT_EQ(r.wire.count("final"), 1u) << "no final counters from hpt_link_fault";
  for (const char* dir : {"a_to_b", "b_to_a"}) {
    const double in = r.wire.at(std::string(dir) + ".frames_in"), lost = r.wire.at(std::string(dir) + ".dropped_loss");
    EXPECT_GT(lost, 0.03 * in) << dir;
    EXPECT_LT(lost, 0.07 * in) << dir;
  }
  PrintOutputOnFailure(r);
  ExpectNamespacesDeleted(r.pid);
}

TEST(LinkFaultsTest, TwoMillisecondsEachWayStillTeachesToTheTargetsInTheScrewsOwnCycles) {
  HPT_SPLIT_OR_SKIP();
  // The offset to the robot host is known within half the round trip, 2 ms with 2 ms each way:
  // above the shipped 1 ms bound. The camera is the instantaneous one (an image at each STATUS
  // arrival): with the rig's camera (4.1 ms from the trigger to the host) the loop needs 2 + 4.1
  // + 0.9 + 2 = 9 ms, beyond the 9.10 ms the 38 400 bps line leaves less its guard, and every
  // screw lands one cycle late (docs/architecture.md section 10, "The loop's budget").
  const FaultRun r =
      RunThroughFaults("--delay-ms 2 --seed 7", "clock_sync: {max_uncertainty_ms: 3.0}\ncamera_timing_enabled: false");
  ExpectTaughtThroughFaults(r, "2 ms each way", kDelayBounds);
  ASSERT_EQ(r.wire.count("final"), 1u) << "no final counters from hpt_link_fault";
  for (const char* dir : {"a_to_b", "b_to_a"}) {
    EXPECT_EQ(r.wire.at(std::string(dir) + ".dropped_loss"), 0.0) << dir;
    EXPECT_GT(r.wire.at(std::string(dir) + ".forwarded"), 1000.0) << dir;
  }
  // Each screw crossed the wire twice (the robot state out, the screw back): capture ->
  // CORRECTION cannot be shorter than the two delays.
  EXPECT_GE(Metric(r, "latency_correction_p50_ms"), 4.0);
  PrintOutputOnFailure(r);
  ExpectNamespacesDeleted(r.pid);
}

}  // namespace
}  // namespace hpt
