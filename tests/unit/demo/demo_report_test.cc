// The demo's report on a synthetic session: the taught vectors are compared with the truth of the
// frame the session records (G or P) and the table says which; the plots fit their axes to the
// data (a path's shape kept at one scale unless it would be a sliver); the files are written.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <string>

#include "hpt/core/config.h"
#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/msg/vision.h"
#include "hpt/path_store/path_recorder.h"
#include "hpt/testing/env.h"
#include "plot.h"
#include "report.h"

namespace hpt::demo {
namespace {

constexpr int kWindow = 10;              // recording delay N, frames per vector
constexpr int kVectors = 12;
constexpr TimeNs kCycleNs = 28'000'000;  // one truth sample (camera frame) per robot cycle
constexpr double kTipMm = -120.0;        // X_G_P: the driver tip 120 mm along -z of G
constexpr double kBiasXMm = 0.02;        // what the synthetic "vision" adds to x

// The TOB moves 1 mm a cycle along W's y, turned half a turn about x (facing the camera), with a
// small wobble of its angles; P follows through X_G_P. The camera's frames come `frame_phase`
// of a cycle after the world's samples (0: triggered with them; 0.5: free-running between them),
// all full poses. Each vector is the mean of its window's frames' truth of `of`, plus kBiasXMm
// on x.
struct Synthetic {
  MonitorData data;
  path_store::Path path;
};

// The pose at `u` cycles of the synthetic motion (u real: between the world's samples).
TruthSample SyntheticTruth(double u) {
  const Pose X_G_P = MakeTranslation(0, 0, kTipMm);
  const double wobble = 0.5 * std::sin(0.3 * u);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(wobble * M_PI / 180, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  TruthSample t;
  t.stamp_ns = static_cast<TimeNs>(std::llround((u + 1) * static_cast<double>(kCycleNs)));
  t.X_W_G = MakePose(R, {300.0, 1000.0 + u, 80.0});
  t.X_W_P = t.X_W_G * X_G_P;
  return t;
}

Synthetic MakeSession(path_store::PathOf of, double frame_phase = 0.0) {
  Synthetic s;
  std::vector<TruthSample> frames;  // the truth at each frame
  for (int k = 0; k < kWindow * kVectors; ++k) {
    s.data.truth.push_back(SyntheticTruth(k));
    frames.push_back(SyntheticTruth(k + frame_phase));
    s.data.tob.push_back({frames.back().stamp_ns, frames.back().stamp_ns, msg::kTobFull, 3});
  }
  path_store::PathRecorderConfig mean;
  mean.filter = path_store::PathFilter::kMean;
  s.path.of = of;
  for (int m = 0; m < kVectors; ++m) {
    std::vector<Pose> window;
    for (int k = m * kWindow; k < (m + 1) * kWindow; ++k) {
      const auto& t = frames[static_cast<std::size_t>(k)];
      window.push_back(of == path_store::PathOf::kG ? t.X_W_G : t.X_W_P);
    }
    path_store::PathPoint p;
    p.index = m;
    p.w = ToStateVector(path_store::CombinePoses(window, mean));
    p.w.x_mm += kBiasXMm;
    p.sources_seen = 3;
    p.frames_used = kWindow;
    s.path.points.push_back(p);
    PathPointSample msg;
    msg.index = static_cast<std::uint32_t>(m);
    msg.stamp_ns = frames[static_cast<std::size_t>((m + 1) * kWindow - 1)].stamp_ns;
    msg.sources = 3;
    msg.frames = kWindow;
    s.data.points.push_back(msg);
  }
  return s;
}

TEST(DemoReportTest, APathOfGIsComparedWithTheTrueGAndTheTableSaysSo) {
  const Synthetic s = MakeSession(path_store::PathOf::kG);
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_TRUE(r.have_truth);
  EXPECT_EQ(r.taught_vs_truth.count, kVectors);
  EXPECT_NEAR(r.taught_vs_truth.axes[0].mae, kBiasXMm, 1e-6);
  for (std::size_t i = 1; i < 6; ++i) EXPECT_LT(r.taught_vs_truth.axes[i].mae, 1e-6) << "axis " << i;
  const std::string tables = FormatErrorTables(r);
  EXPECT_NE(tables.find("Taught TOB frame G against the true G"), std::string::npos) << tables;
  EXPECT_EQ(tables.find("driver tip P"), std::string::npos) << tables;
}

// A free-running camera's frames fall between the world's samples (half a cycle here, 0.5 mm of
// motion): the truth is taken at the frames' capture times, not from the samples around them.
TEST(DemoReportTest, FramesBetweenTheWorldsSamplesAreComparedWithTheTruthAtTheirCaptureTimes) {
  const Synthetic s = MakeSession(path_store::PathOf::kG, /*frame_phase=*/0.5);
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_TRUE(r.have_truth);
  EXPECT_EQ(r.taught_vs_truth.count, kVectors - 1) << "the last frame follows the world's last sample";
  EXPECT_NEAR(r.taught_vs_truth.axes[0].mae, kBiasXMm, 1e-6);
  EXPECT_LT(r.taught_vs_truth.axes[1].mae, 1e-6) << "y: the motion between two samples";
  EXPECT_LT(r.taught_vs_truth.axes[2].mae, 1e-6);
  // The angles' wobble is not linear between samples: slerp between them is off by its curvature.
  for (std::size_t i = 3; i < 6; ++i) EXPECT_LT(r.taught_vs_truth.axes[i].mae, 0.01) << "axis " << i;
}

TEST(DemoReportTest, APathOfPIsComparedWithTheTruePAndTheTableSaysSo) {
  const Synthetic s = MakeSession(path_store::PathOf::kP);
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_TRUE(r.have_truth);
  EXPECT_NEAR(r.taught_vs_truth.axes[0].mae, kBiasXMm, 1e-6);
  for (std::size_t i = 1; i < 6; ++i) EXPECT_LT(r.taught_vs_truth.axes[i].mae, 1e-6) << "axis " << i;
  const std::string tables = FormatErrorTables(r);
  EXPECT_NE(tables.find("Taught driver tip P against the true P"), std::string::npos) << tables;
}

TEST(DemoReportTest, ThePathMustSayWhatItRecordsOrTheComparisonMissesByTheTipOffset) {
  // The vectors of G read as a path of P: every one lies the tip's 120 mm (along W's z, G being
  // turned half a turn about x) from its "truth". The report cannot tell; the path's `of` must.
  Synthetic s = MakeSession(path_store::PathOf::kG);
  s.path.of = path_store::PathOf::kP;
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_TRUE(r.have_truth);
  EXPECT_GT(r.taught_vs_truth.axes[2].mae, 119.0);
}

TEST(DemoReportTest, ArcLengthRunsAlongTheTaughtPath) {
  const Synthetic s = MakeSession(path_store::PathOf::kG);
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_EQ(r.taught_arc_mm.size(), static_cast<std::size_t>(kVectors));
  ASSERT_EQ(r.truth_arc_mm.size(), static_cast<std::size_t>(kVectors));
  EXPECT_DOUBLE_EQ(r.taught_arc_mm.front(), 0.0);
  // The windows' means lie kWindow frames of 1 mm apart.
  EXPECT_NEAR(r.taught_arc_mm.back(), kWindow * (kVectors - 1), 1e-6);
}

// Robot states are stamped at the controller's sampling instant, robot_stamp_lead_ns before the
// adapter had the STATUS that triggers the camera: the loop's latencies are measured from that
// reception, and an image is matched to its trigger only with the lead added.
TEST(DemoReportTest, LatenciesRunFromTheStatusReceptionNotTheSamplingStamp) {
  Synthetic s = MakeSession(path_store::PathOf::kP);
  constexpr TimeNs kLead = 17'145'833;  // 16.15 ms of STATUS line time + 1 ms sampling lead
  for (int k = 1; k <= 40; ++k) {
    const TimeNs rx = k * kCycleNs;  // the STATUS reception
    RobotSample r;
    r.stamp_ns = rx - kLead;
    r.cycle = static_cast<std::uint32_t>(k);
    s.data.robot.push_back(r);
    CorrectionSample c;
    c.status_ns = r.stamp_ns;
    c.command_stamp_ns = rx + 1'000'000;  // the image, exposed 1 ms after the trigger arrived
    c.sent_ns = rx + 3'000'000;
    c.kind = msg::kCorrectionScrew;
    c.same_cycle = true;
    s.data.corrections.push_back(c);
  }
  s.data.screws.push_back({45 * kCycleNs, 45 * kCycleNs});  // teaching ends after the corrections
  s.data.robot_stamp_lead_ns = kLead;
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  EXPECT_EQ(r.screw_corrections, 40u);
  EXPECT_EQ(r.same_cycle_corrections, 40u);
  EXPECT_NEAR(r.capture_to_correction.p50, 3.0, 1e-6);
  EXPECT_NEAR(r.robot_cycle.p50, 28.0, 1e-6);
  // Without the lead no image finds its trigger (it follows the stamp by more than a delivery).
  s.data.robot_stamp_lead_ns = 0;
  EXPECT_EQ(Analyse(s.data, s.path, Pose::Identity()).screw_corrections, 0u);
}

TEST(DemoReportTest, TheReportWritesItsTablesPlotsAndMetrics) {
  const Synthetic s = MakeSession(path_store::PathOf::kG);
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  const std::filesystem::path out = testing::MakeTempDir();
  auto summary = WriteReport(out, r, "headline");
  ASSERT_TRUE(summary) << summary.error().ToString();
  EXPECT_NE(summary->find("taught G vs true G"), std::string::npos) << *summary;
  for (const char* f : {"errors.txt", "latency.txt", "plot_y_vs_x.png", "plot_z_vs_y.png", "plot_angles.png",
                        "plot_errors.png", "metrics.txt", "summary.txt"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  const auto m = ReadTextFile(out / "metrics.txt");
  ASSERT_TRUE(m);
  EXPECT_NE(m->find("path_of_g 1\n"), std::string::npos) << *m;
}

// A monitor that matched the client late saw no TOB state of the first vectors: the world's
// truth samples (one per exposure, kept for late readers) stand for their frames.
TEST(DemoReportTest, VectorsWhoseTobStatesTheMonitorMissedAreComparedAtTheTruthsSamples) {
  Synthetic s = MakeSession(path_store::PathOf::kP);
  s.data.tob.erase(s.data.tob.begin(), s.data.tob.begin() + 3 * kWindow);
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_TRUE(r.have_truth);
  EXPECT_EQ(r.vectors_with_truth, static_cast<std::size_t>(kVectors));
  EXPECT_NEAR(r.taught_vs_truth.axes[0].mae, kBiasXMm, 1e-6);
  for (std::size_t i = 1; i < 3; ++i) EXPECT_LT(r.taught_vs_truth.axes[i].mae, 1e-6) << "axis " << i;
}

// Each compared vector's sigmas go to the error plot's +-2 sigma envelope; a vector of unknown
// covariance has none (a gap in the envelope).
TEST(DemoReportTest, TheErrorPlotGetsEachVectorsSigmas) {
  Synthetic s = MakeSession(path_store::PathOf::kP);
  for (std::size_t m = 0; m < s.path.points.size(); ++m) {
    if (m == 1) continue;  // unknown
    s.path.points[m].cov.diagonal() << 4e-4, 9e-4, 1e-4, 1e-8, 1e-8, 1e-8;
  }
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  ASSERT_TRUE(r.have_truth);
  ASSERT_EQ(r.sigma_with_truth_mm.size(), r.taught_with_truth.size());
  EXPECT_NEAR(r.sigma_with_truth_mm[0][0], 0.02, 1e-12);
  EXPECT_NEAR(r.sigma_with_truth_mm[0][1], 0.03, 1e-12);
  EXPECT_NEAR(r.sigma_with_truth_mm[0][2], 0.01, 1e-12);
  EXPECT_EQ(r.sigma_with_truth_mm[1], Eigen::Vector3d::Zero());
  ASSERT_TRUE(WriteReport(testing::MakeTempDir(), r, "headline"));
}

// The robot's limit and error flags are counted, and each run of them is told with its cycles
// and the CORRECTION that came before it, so that a flagged start is told from a flagged weld.
TEST(DemoReportTest, FlaggedRobotCyclesAreToldAsRunsWithTheCorrectionBeforeThem) {
  Synthetic s = MakeSession(path_store::PathOf::kP);
  for (int k = 1; k <= 40; ++k) {
    RobotSample r;
    r.stamp_ns = k * kCycleNs;
    r.cycle = static_cast<std::uint32_t>(100 + k);
    if (k >= 10 && k <= 12) r.flags = msg::kRobotError;
    if (k == 30) r.flags = msg::kRobotLimitHit;
    s.data.robot.push_back(r);
    CorrectionSample c;
    c.status_ns = r.stamp_ns;
    c.sent_ns = r.stamp_ns + 3'000'000;
    c.kind = k < 20 ? msg::kCorrectionZero : msg::kCorrectionSetPoint;
    s.data.corrections.push_back(c);
  }
  const DemoReport r = Analyse(s.data, s.path, Pose::Identity());
  EXPECT_EQ(r.limit_cycles, 4u);
  ASSERT_EQ(r.limit_episodes.size(), 2u);
  EXPECT_EQ(r.limit_episodes[0].first_cycle, 110u);
  EXPECT_EQ(r.limit_episodes[0].last_cycle, 112u);
  EXPECT_TRUE(r.limit_episodes[0].error);
  EXPECT_FALSE(r.limit_episodes[0].limit);
  EXPECT_NEAR(r.limit_episodes[0].start_s, 9 * NsToSeconds(kCycleNs), 1e-9);
  EXPECT_EQ(r.limit_episodes[1].first_cycle, 130u);
  EXPECT_EQ(r.limit_episodes[1].correction_kind, msg::kCorrectionSetPoint);
  auto summary = WriteReport(testing::MakeTempDir(), r, "headline");
  ASSERT_TRUE(summary) << summary.error().ToString();
  EXPECT_NE(summary->find("robot: error in cycles 110-112 (0.25-0.31 s after the first state), after a CORRECTION of no command"),
            std::string::npos)
      << *summary;
  EXPECT_NE(summary->find("robot: limit in cycles 130-130"), std::string::npos) << *summary;
  EXPECT_NE(summary->find("after a CORRECTION of a set point"), std::string::npos) << *summary;
}

Panel Points(double x_extent, double y_extent) {
  Panel p;
  p.equal_scale = true;
  Series s;
  s.x = {0.0, x_extent};
  s.y = {0.0, y_extent};
  p.series.push_back(s);
  return p;
}

TEST(PlotTest, ASpatialPlotKeepsOneScaleWhenTheShapeFits) {
  // 450 x 300 mm in a 700 x 400 px area: the narrow extent keeps most of its axis.
  const AxesFit f = FitAxes(Points(450, 300), 700, 400);
  EXPECT_TRUE(f.equal_scale);
  EXPECT_NEAR((f.x1 - f.x0) / 700, (f.y1 - f.y0) / 400, 1e-9);
  EXPECT_LE(f.x0, 0.0);
  EXPECT_GE(f.x1, 450.0);
  EXPECT_LE(f.y0, 0.0);
  EXPECT_GE(f.y1, 300.0);
}

TEST(PlotTest, ASliverGetsItsOwnScaleAndTheStretchIsReported) {
  // The trapezium's 45 mm height against its 451 mm bases, height along y: at one scale it
  // would fill 6 % of the axis.
  const AxesFit f = FitAxes(Points(451, 45), 700, 400);
  EXPECT_FALSE(f.equal_scale);
  // Each axis fitted to its data with the 5 % margin.
  EXPECT_NEAR(f.y1 - f.y0, 45 * 1.1, 1e-9);
  EXPECT_NEAR(f.x1 - f.x0, 451 * 1.1, 1e-9);
  EXPECT_NEAR(f.y_stretch, (451.0 / 700) / (45.0 / 400), 1e-9);
  // And the other way round (height along x): x is the stretched one.
  EXPECT_LT(FitAxes(Points(45, 451), 700, 400).y_stretch, 1.0);
}

TEST(PlotTest, AnErrorPlotIsSymmetricAndShowsTheBandsItFits) {
  Panel p;
  p.y_symmetric = true;
  Series s;
  s.x = {0, 100, 200};
  s.y = {0.01, -0.03, 0.02};
  p.series.push_back(s);
  p.bands.push_back({"mae", -0.1, 0.1, 0, 0, 0, true, true});
  p.bands.push_back({"maxe", -0.5, 0.5, 0, 0, 0, false, false});
  const AxesFit f = FitAxes(p, 700, 300);
  EXPECT_NEAR(f.y0, -f.y1, 1e-12);
  EXPECT_GE(f.y1, 0.1);   // the fitted band is in view
  EXPECT_LT(f.y1, 0.5);   // the other is not allowed to flatten the data
  EXPECT_LE(f.x0, 0.0);
  EXPECT_GE(f.x1, 200.0);
}

}  // namespace
}  // namespace hpt::demo
