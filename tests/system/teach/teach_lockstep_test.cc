// The paper's three experiments (section 6, Tables 1-3) run end to end in lockstep: the twin
// renders the true TOB seen from the true flange pose, and every stage's algorithm (blobs,
// triangulation, tracker with the tilted-disc bias correction, PBVS, the ALTER controller core on
// the PUMA 761 model, the path store's windowed filter and playback) runs on simulated time.
// Each test prints its table beside the paper's and asserts against the world's ground truth;
// the same run with the flange pose taken "latest" instead of time-aligned is reported beside.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "hpt/lockstep/lockstep.h"
#include "hpt/testing/env.h"

namespace hpt::lockstep {
namespace {

// Targets of issue 5.
constexpr double kArcPositionMaeMm = 0.03;
constexpr double kArcPositionMaxMm = 0.15;
constexpr double kArcAngleMaeDeg = 0.1;
constexpr double kArcAngleMaxDeg = 0.5;
constexpr double kTipMaeMm = 0.1;
constexpr double kTipMaxMm = 0.5;
// The played-back torch tip reaches each taught point to the ALTER wire resolution.
constexpr double kPlaybackMaxMm = 0.02;
constexpr double kPlaybackMaxDeg = 0.01;
// The honest band of the RMS of error / sigma pooled over EachVectorsSigmaIsHonest...'s runs.
constexpr double kErrorOverSigmaLo = 0.75;
constexpr double kErrorOverSigmaHi = 1.35;

struct Runs {
  LockstepConfig aligned_config, latest_config;
  LockstepResult aligned, latest;
};

Runs RunBoth(const std::string& name) {
  Runs r;
  auto c = ExperimentConfig(name);
  EXPECT_TRUE(c.has_value());
  r.aligned_config = *c;
  r.latest_config = *c;
  r.latest_config.tracker.flange_mode = tob_tracker::FlangeMode::kLatest;
  r.latest_config.play_back = false;
  auto a = RunLockstep(r.aligned_config);
  auto l = RunLockstep(r.latest_config);
  EXPECT_TRUE(a.has_value()) << (a ? "" : a.error().message);
  EXPECT_TRUE(l.has_value()) << (l ? "" : l.error().message);
  if (a) r.aligned = *a;
  if (l) r.latest = *l;
  std::cout << FormatReport(r.aligned_config, r.aligned) << "Same run, flange pose \"latest\":\n"
            << FormatReport(r.latest_config, r.latest);
  return r;
}

double WorstMae(const path_store::ErrorTable& t, int from, int to) {
  double m = 0.0;
  for (int i = from; i < to; ++i) m = std::max(m, t.axes[static_cast<std::size_t>(i)].mae);
  return m;
}

void ExpectPlaybackFollowsTheTaughtPath(const LockstepResult& r) {
  ASSERT_TRUE(r.played_errors.has_value()) << "playback did not reach every path point: " << r.stop_reason;
  for (int i = 0; i < 3; ++i) EXPECT_LE(r.played_errors->axes[static_cast<std::size_t>(i)].max_e, kPlaybackMaxMm) << i;
  for (int i = 3; i < 6; ++i) EXPECT_LE(r.played_errors->axes[static_cast<std::size_t>(i)].max_e, kPlaybackMaxDeg) << i;
}

void ExpectEveryVectorHasASigma(const LockstepResult& r, const std::string& what) {
  ASSERT_TRUE(r.taught_error_over_sigma.has_value()) << what;
  EXPECT_EQ(r.taught_error_over_sigma->count, static_cast<int>(r.path.points.size())) << what;
}

TEST(TeachLockstepTest, ArcIsTaughtWithinTheAccuracyTargetsAndTimeAlignmentMatters) {
  const Runs r = RunBoth("arc");
  ASSERT_TRUE(r.aligned.completed) << r.aligned.stop_reason;
  ASSERT_TRUE(r.aligned.taught_errors.has_value());
  const auto& t = *r.aligned.taught_errors;
  EXPECT_GE(t.count, 50);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].mae, kArcPositionMaeMm) << "axis " << i;
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].max_e, kArcPositionMaxMm) << "axis " << i;
  }
  for (int i = 3; i < 6; ++i) {
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].mae, kArcAngleMaeDeg) << "axis " << i;
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].max_e, kArcAngleMaxDeg) << "axis " << i;
  }
  EXPECT_EQ(r.aligned.frames_full, r.aligned.frames);
  ExpectEveryVectorHasASigma(r.aligned, "arc, G");
  // The flange moves about 25 mm/s; the latest pose is 14 ms newer than the capture.
  ASSERT_TRUE(r.latest.taught_errors.has_value());
  EXPECT_GT(WorstMae(*r.latest.taught_errors, 0, 3), 3.0 * WorstMae(t, 0, 3));
  ExpectPlaybackFollowsTheTaughtPath(r.aligned);
}

TEST(TeachLockstepTest, TrapeziumTipIsTaughtWithinTheTargetsWithTheTobInViewThroughout) {
  const Runs r = RunBoth("trapezium");
  ASSERT_TRUE(r.aligned.completed) << r.aligned.stop_reason;
  ASSERT_TRUE(r.aligned.taught_errors.has_value());
  EXPECT_EQ(r.aligned.path.of, path_store::PathOf::kP);
  const auto& t = *r.aligned.taught_errors;
  EXPECT_GE(t.count, 100);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].mae, kTipMaeMm) << "axis " << i;
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].max_e, kTipMaxMm) << "axis " << i;
  }
  // Control: all three sources seen in every frame of the trapezium.
  std::cout << "Trapezium: " << r.aligned.frames_full << " of " << r.aligned.frames
            << " frames with three sources; largest PBVS position error while moving "
            << r.aligned.max_tracking_error_mm << " mm\n";
  EXPECT_GT(r.aligned.frames, 1000);
  EXPECT_EQ(r.aligned.frames_full, r.aligned.frames);
  ExpectEveryVectorHasASigma(r.aligned, "trapezium, tip P");
  ASSERT_TRUE(r.latest.taught_errors.has_value());
  EXPECT_GT(WorstMae(*r.latest.taught_errors, 0, 3), 3.0 * WorstMae(t, 0, 3));
  ExpectPlaybackFollowsTheTaughtPath(r.aligned);
  // The output folder holds the files of the session.
  const auto dir = testing::MakeTempDir() / "trapezium";
  ASSERT_TRUE(WriteOutputs(r.aligned_config, r.aligned, dir).has_value());
  for (const char* f : {"taught.txt", "taught.csv", "truth.csv", "played.csv", "errors.txt", "xy.png", "zy.png",
                        "angles.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir / f), 100u) << f;
  }
  auto back = path_store::ReadPathCsv(dir / "taught.csv");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->points.size(), r.aligned.path.points.size());
}

// The camera as it really is (docs/architecture.md, "Camera timing"): exposure with motion
// blur, transfer, stamp error, the STATUS line time before a robot state reaches the tracker.
// The targets hold at 50 mm/s, triggered and free-running; at 100 mm/s the time alignment (the
// flange pose at the mid-exposure stamp) beats the zero-order hold of the newest robot state.
TEST(TeachLockstepTest, TrapeziumTipTargetsHoldAt50MmPerSecondAndAlignmentPaysAt100) {
  const auto run = [](double speed_mm_s, psvs_grabber::CameraTrigger trigger, bool aligned) {
    LockstepConfig c = *ExperimentConfig("trapezium");
    c.world.speed.speed_mm_s = speed_mm_s;
    c.camera_timing.trigger = trigger;
    if (!aligned) c.tracker.flange_mode = tob_tracker::FlangeMode::kLatest;
    c.play_back = false;
    auto r = RunLockstep(c);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
    if (r) std::cout << FormatReport(c, *r);
    return r ? *r : LockstepResult{};
  };
  using psvs_grabber::CameraTrigger;
  for (const CameraTrigger trigger : {CameraTrigger::kStatus, CameraTrigger::kFreeRun}) {
    const LockstepResult r = run(50.0, trigger, true);
    ASSERT_TRUE(r.completed && r.taught_errors) << r.stop_reason;
    EXPECT_EQ(r.frames_full, r.frames);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(r.taught_errors->axes[static_cast<std::size_t>(i)].mae, kTipMaeMm) << "axis " << i;
      EXPECT_LE(r.taught_errors->axes[static_cast<std::size_t>(i)].max_e, kTipMaxMm) << "axis " << i;
    }
  }
  const LockstepResult on = run(100.0, CameraTrigger::kStatus, true);
  const LockstepResult off = run(100.0, CameraTrigger::kStatus, false);
  ASSERT_TRUE(on.taught_errors && off.taught_errors);
  EXPECT_GT(WorstMae(*off.taught_errors, 0, 3), 3.0 * WorstMae(*on.taught_errors, 0, 3));
}

TEST(TeachLockstepTest, StationaryTobPrecisionAndAccuracyAreReported) {
  const Runs r = RunBoth("stationary");
  ASSERT_TRUE(r.aligned.completed) << r.aligned.stop_reason;
  ASSERT_TRUE(r.aligned.taught_errors.has_value());
  const auto& t = *r.aligned.taught_errors;
  EXPECT_EQ(t.count, 106);  // the paper's 106 vectors
  // Accuracy (MAE against the true state) and precision (SD) at least as good as Table 1's.
  const auto paper = *PaperTable("stationary");
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].mae, paper.axes[static_cast<std::size_t>(i)].mae + 0.01) << i;
    EXPECT_LE(t.axes[static_cast<std::size_t>(i)].sd, paper.axes[static_cast<std::size_t>(i)].sd + 0.01) << i;
  }
  for (int i = 3; i < 6; ++i) EXPECT_LE(t.axes[static_cast<std::size_t>(i)].mae, 0.05) << i;
  ExpectEveryVectorHasASigma(r.aligned, "stationary, G");
  ExpectPlaybackFollowsTheTaughtPath(r.aligned);
}

// Each vector's reported covariance against its true error (path_store/uncertainty.h): the RMS
// of error / sigma per component, pooled over the three experiments with four seeds each. A run
// keeps the scene where it is in every frame, so one run is one draw of the flange pose's
// rounding and of the centroids' pixel-phase bias at the TOB's place in the image (DrawSeed
// moves both); 30 seeds each hold 0.8-1.25 (docs/validation.md), 12 runs are a rougher estimate.
// With 12 seeds each, frames taken as independent (static_correlation 0) gave up to 1.48 in z
// and 1.55 about W's z (stationary), half of each frame's error shared (0.5) down to 0.55.
TEST(TeachLockstepTest, EachVectorsSigmaIsHonestOverSeededPlacesOfTheScene) {
  std::array<double, 6> sum_sq{};
  int count = 0;
  for (const char* name : {"stationary", "arc", "trapezium"}) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      auto c = ExperimentConfig(name);
      ASSERT_TRUE(c.has_value());
      DrawSeed(seed, &*c);
      c->play_back = false;
      const auto r = RunLockstep(*c);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      ASSERT_TRUE(r->completed) << name << " seed " << seed << ": " << r->stop_reason;
      ASSERT_TRUE(r->taught_error_over_sigma.has_value()) << name << " seed " << seed;
      const auto& z = *r->taught_error_over_sigma;
      EXPECT_EQ(z.count, static_cast<int>(r->path.points.size())) << name << ": every vector has a covariance";
      std::cout << name << " seed " << seed << ": " << path_store::FormatErrorOverSigma(z) << "\n";
      for (std::size_t i = 0; i < 6; ++i) sum_sq[i] += z.count * z.rms[i] * z.rms[i];
      count += z.count;
    }
  }
  ASSERT_GT(count, 1000);
  for (std::size_t i = 0; i < 6; ++i) {
    const double pooled = std::sqrt(sum_sq[i] / count);
    std::cout << "pooled component " << i << ": " << pooled << "\n";
    EXPECT_GE(pooled, kErrorOverSigmaLo) << "component " << i << " too cautious";
    EXPECT_LE(pooled, kErrorOverSigmaHi) << "component " << i << " overconfident";
  }
}

TEST(TeachLockstepTest, WindowFilterHalvesTheErrorsAndBiasCorrectionRemovesTheDepthBias) {
  // The trapezium's tip (0.1 mm MAE) with plain sampling (the window's last frame) and with the
  // tracker's tilted-disc bias correction off, each beside the default.
  auto base = ExperimentConfig("trapezium", 0.5);
  ASSERT_TRUE(base.has_value());
  base->play_back = false;
  auto sampled = *base;
  sampled.recorder.filter = path_store::PathFilter::kLastSample;
  auto no_bias = *base;
  no_bias.tracker.bias_iterations = 0;
  auto d = RunLockstep(*base);
  auto s = RunLockstep(sampled);
  auto b = RunLockstep(no_bias);
  ASSERT_TRUE(d && s && b);
  ASSERT_TRUE(d->taught_errors && s->taught_errors && b->taught_errors);
  std::cout << "Trapezium at twice the speed, default (filtered, bias corrected):\n"
            << path_store::FormatErrorTable(*d->taught_errors, "", "P") << "Plain sampling (last frame):\n"
            << path_store::FormatErrorTable(*s->taught_errors, "", "P") << "Bias correction off:\n"
            << path_store::FormatErrorTable(*b->taught_errors, "", "P");
  EXPECT_GT(WorstMae(*s->taught_errors, 0, 3), 1.5 * WorstMae(*d->taught_errors, 0, 3));
  EXPECT_GT(WorstMae(*s->taught_errors, 3, 6), 1.5 * WorstMae(*d->taught_errors, 3, 6));
  // The discs face the camera within a few degrees here, so the bias is small; it shows in z.
  EXPECT_LT(std::abs(d->taught_errors->axes[2].me), 0.5 * std::abs(b->taught_errors->axes[2].me));
}

TEST(TeachLockstepTest, HandJitterIsFollowedAndTaughtAsTheTruthWithTheTobInView) {
  // A real hand: 0.3 mm and 0.2 deg RMS at up to 3 Hz on the trapezium. The taught path follows
  // the true (jittering) tip; the window mean smooths the jitter inside a window, which shows as
  // error against the instantaneous truth.
  auto c = ExperimentConfig("trapezium", 0.5);
  ASSERT_TRUE(c.has_value());
  c->play_back = false;
  c->world.jitter.position_sigma_mm = 0.3;
  c->world.jitter.angle_sigma_deg = 0.2;
  c->world.jitter.seed = 11;
  auto r = RunLockstep(*c);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_TRUE(r->completed) << r->stop_reason;
  ASSERT_TRUE(r->taught_errors.has_value());
  std::cout << path_store::FormatErrorTable(*r->taught_errors, "Trapezium with hand jitter (0.3 mm, 0.2 deg)", "P");
  EXPECT_EQ(r->frames_full, r->frames);
  for (int i = 0; i < 3; ++i) EXPECT_LE(r->taught_errors->axes[static_cast<std::size_t>(i)].mae, 0.25) << i;
}

TEST(TeachLockstepTest, OperatorPathLeavingTheReachStopsTheSessionSafelyAndSaysSo) {
  // The operator walks the TOB away from the robot at 60 mm/s, 1.6 m in +y.
  const auto dir = testing::MakeTempDir();
  const auto file = dir / "walk_away.csv";
  {
    std::ofstream out(file);
    out << "time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n";
    for (int i = 0; i <= 270; ++i) {
      const double t = i * 0.1;
      out << t << ",236.132," << 1248.772 + 60.0 * t << ",85.284,-2.598,-0.883,-4.535\n";
    }
  }
  auto c = ExperimentConfig("csv", 1.0, file.string());
  ASSERT_TRUE(c.has_value());
  auto r = RunLockstep(*c);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  std::cout << r->stop_reason << "\n";
  EXPECT_FALSE(r->completed);
  EXPECT_TRUE(r->stopped_safely);
  EXPECT_NE(r->stop_reason.find("reach"), std::string::npos) << r->stop_reason;
  EXPECT_NE(r->stop_reason.find("holds"), std::string::npos) << r->stop_reason;
  EXPECT_TRUE(r->played.empty());  // nothing is played back after a stopped session
  // What was taught up to there is kept, and the path says why it ends.
  ASSERT_FALSE(r->path.points.empty());
  ASSERT_FALSE(r->path.breaks.empty());
  EXPECT_EQ(r->path.breaks.back().reason, path_store::BreakReason::kReachLimit);
  EXPECT_EQ(r->path.breaks.back().before_index, static_cast<int>(r->path.points.size()));
}

TEST(TeachLockstepTest, TheTobHiddenMidPathBreaksItWithTobLostAndPlaybackCrossesTheGapAsATransit) {
  // The operator's hand covers the TOB for 0.6 s on the trapezium's long side: the PBVS holds,
  // the TOB moves on (about 27 mm at the operator's speed), and the servo re-acquires it.
  auto c = ExperimentConfig("trapezium", 0.5);
  ASSERT_TRUE(c.has_value());
  const double from = 4.0, to = 4.6;
  c->tob_hidden_s = {Eigen::Vector2d(from, to)};
  auto r = RunLockstep(*c);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_TRUE(r->completed) << r->stop_reason;
  const path_store::Path& p = r->path;
  for (const auto& b : p.breaks) {
    std::printf("break before vector %d: %s from %.3f s to %.3f s\n", b.before_index,
                std::string(path_store::BreakReasonName(b.reason)).c_str(), b.start_time_s, b.end_time_s);
  }
  ASSERT_EQ(p.breaks.size(), 2u);
  EXPECT_EQ(p.breaks[0].reason, path_store::BreakReason::kTobLost);
  EXPECT_EQ(p.breaks[1].reason, path_store::BreakReason::kEnd);
  EXPECT_EQ(path_store::SegmentCount(p), 2);
  // The break spans the hidden window, on the session's clock (the path's origin is the first
  // cycle recorded): from the cycle of the last frame seen before it (an image is processed in
  // the cycle after its capture) to the cycle of the first one after it.
  const double origin_s = NsToSeconds(p.origin_ns);
  const double cycle_s = c->robot.profile.cycle_ms * 1e-3;
  const double start_s = origin_s + p.breaks[0].start_time_s, end_s = origin_s + p.breaks[0].end_time_s;
  EXPECT_GE(start_s, from - cycle_s);
  EXPECT_LE(start_s, from + cycle_s);
  EXPECT_GE(end_s, to);
  EXPECT_LE(end_s, to + 4 * cycle_s);
  // No hole inside a segment: the steps within segments stay a few mm, the gap is the hold.
  const auto steps = path_store::StepsWithinSegments(p);
  ASSERT_FALSE(steps.empty());
  const double longest = *std::max_element(steps.begin(), steps.end());
  const auto k = static_cast<std::size_t>(p.breaks[0].before_index);
  ASSERT_GT(k, 0u);
  ASSERT_LT(k, p.points.size());
  const double gap = (ToPose(p.points[k].w).translation() - ToPose(p.points[k - 1].w).translation()).norm();
  std::printf("longest step within a segment %.2f mm; the gap %.2f mm; %d transit cycles in playback\n", longest, gap,
              r->playback_transit_cycles);
  EXPECT_GT(gap, 2.0 * longest);
  // The taught points are as good as without the hand: the trapezium's targets.
  ASSERT_TRUE(r->taught_errors.has_value());
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(r->taught_errors->axes[static_cast<std::size_t>(i)].mae, kTipMaeMm) << i;
    EXPECT_LE(r->taught_errors->axes[static_cast<std::size_t>(i)].max_e, kTipMaxMm) << i;
  }
  // Playback reaches every point and crosses the gap as a transit (plus the approach).
  ASSERT_TRUE(r->played_errors.has_value());
  EXPECT_EQ(r->played.size(), p.points.size());
  EXPECT_GT(r->playback_transit_cycles, 0);
  for (int i = 0; i < 3; ++i) EXPECT_LE(r->played_errors->axes[static_cast<std::size_t>(i)].max_e, kPlaybackMaxMm) << i;
}

TEST(TeachLockstepTest, OperatorStartOutOfReachIsAnErrorNamingThePose) {
  auto c = ExperimentConfig("stationary", 0.1);
  ASSERT_TRUE(c.has_value());
  c->world.stationary_mm = Eigen::Vector3d(3000.0, 3000.0, 0.0);
  auto r = RunLockstep(*c);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kOutOfRange);
  EXPECT_NE(r.error().message.find("out of the robot's reach"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace hpt::lockstep
