// A weld job played on the robot: the twin's operator teaches a trapezium in front of the arm
// (hand jitter 0.05 mm up to 4.5 Hz, taught noise 0.03 mm), the job is made from it, its points
// become the path the path store's player reads (the torch pose R_W_T at each point), and the
// player's set points drive the ALTER controller core (PUMA 761 inverse kinematics, per-cycle
// limits, the corrections quantised as on the wire). The torch reached at every job point is
// within 0.05 mm RMS of the job, and closer to the true seam than the taught points.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_player.h"
#include "hpt/puma_alter/alter.h"
#include "hpt/puma_alter/alter_controller.h"
#include "hpt/seam/seam.h"
#include "hpt/seam/weld_job.h"
#include "hpt/sim_world/sim_world.h"

namespace hpt::seam {
namespace {

using Eigen::Vector3d;

TEST(WeldJobPlaybackTest, TheRobotPlaysAJobWithinFiveHundredthsOfAMillimetre) {
  puma_alter::ControllerConfig rc;
  rc.start_in_alter = true;
  auto robot = puma_alter::AlterController::Create(rc);
  ASSERT_TRUE(robot.has_value()) << robot.error().message;
  path_store::PlaybackConfig play;
  play.tool_xyz_mm = {0.0, 0.0, 250.0};
  play.tool_ypr_deg = {0.0, 0.0, 180.0};  // the torch axis u (T's z) points back up the tool
  // The job's travel speed and acceleration, within the full limits (100 mm/s, 60 deg/s).
  play.speed_fraction = 1.0;
  play.follow_path_times = true;
  const Pose X_F_T = play.X_F_T();
  // Robot frame: the controller's world is the robot base.
  const Pose X_B_T0 = robot->X_W_F() * X_F_T;

  // The operator's trapezium, a third of the paper's, placed so that the tip starts at the torch
  // and the TOB faces it (the script's plane square to the torch axis).
  sim_world::SimWorldConfig c;
  c.script = sim_world::Script::kTrapezium;
  c.scale = 1.0 / 3.0;
  c.tob_ypr_deg = {0.0, 0.0, 0.0};
  c.start_dwell_s = 0.5;
  c.end_dwell_s = 0.0;
  c.speed.speed_mm_s = 25.0;
  c.speed.accel_mm_s2 = 60.0;
  c.jitter.position_sigma_mm = 0.05;
  c.jitter.angle_sigma_deg = 0.02;
  c.jitter.band_hz = 4.5;
  c.jitter.seed = 3;
  auto world = sim_world::SimWorld::Create(c);
  ASSERT_TRUE(world.has_value()) << world.error().message;
  world->Place(X_B_T0 * world->X_G_P().inverse());
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.03);
  std::vector<TaughtPose> taught;
  std::vector<Vector3d> xyz;
  for (double t = world->motion_start_s(); t <= world->motion_end_s() + 1e-9; t += 0.28) {
    const Pose X = world->At(SecondsToNs(t)).X_W_P;
    taught.push_back({X.translation() + Vector3d(noise(rng), noise(rng), noise(rng)), X.rotation(), t});
    xyz.push_back(taught.back().position_mm);
  }
  auto seam = FitSeam(xyz);
  ASSERT_TRUE(seam.has_value());
  auto job = BuildWeldJob(taught, *seam, WeldJobConfig{});
  ASSERT_TRUE(job.has_value()) << job.error().message;
  EXPECT_EQ(job->seam.primitives.size(), 4u);

  // The job's points as the path the player reads (as hpt_path_tool job --path-out writes it).
  path_store::Path path;
  path.of = path_store::PathOf::kP;
  for (const WeldPoint& w : job->points) {
    path_store::PathPoint q;
    q.index = static_cast<int>(path.points.size());
    q.time_s = w.time_s;
    q.w = ToStateVector(MakePose(w.R_W_T, w.position_mm));
    path.points.push_back(q);
  }
  auto player = path_store::PathPlayer::Create(path, play, X_B_T0);
  ASSERT_TRUE(player.has_value()) << player.error().message;
  // The true seam: the same operator without jitter, densely.
  sim_world::SimWorldConfig steady = c;
  steady.jitter = {};
  auto truth_world = sim_world::SimWorld::Create(steady);
  ASSERT_TRUE(truth_world.has_value());
  truth_world->Place(X_B_T0 * world->X_G_P().inverse());
  std::vector<Vector3d> truth;
  for (double t = world->motion_start_s(); t <= world->motion_end_s() + 1e-9; t += 0.005) {
    truth.push_back(truth_world->At(SecondsToNs(t)).X_W_P.translation());
  }
  const auto distance_to_truth = [&](const Vector3d& q) {
    double best = 1e9;
    for (std::size_t i = 0; i + 1 < truth.size(); ++i) {
      const Vector3d d = truth[i + 1] - truth[i];
      const double l2 = d.squaredNorm();
      const double u = l2 > 0.0 ? std::clamp((q - truth[i]).dot(d) / l2, 0.0, 1.0) : 0.0;
      best = std::min(best, (q - (truth[i] + u * d)).norm());
    }
    return best;
  };
  double taught2 = 0.0;
  for (const Vector3d& q : xyz) taught2 += std::pow(distance_to_truth(q), 2);
  const double taught_rms = std::sqrt(taught2 / static_cast<double>(xyz.size()));

  std::vector<double> error_mm(path.points.size(), -1.0);
  std::vector<double> reached_s(path.points.size(), -1.0);
  double truth2 = 0.0;
  double worst_turn_deg = 0.0;
  while (auto sp = (*player)->Next()) {
    const puma_alter::AlterCorrection cmd =
        puma_alter::QuantizeCorrection(puma_alter::CorrectionBetween(robot->X_W_F(), sp->X_W_F, false));
    const puma_alter::CycleReport rep = robot->EndCycle(cmd);
    ASSERT_FALSE(rep.refused) << "cycle " << sp->cycle << ": " << rep.refusal;
    ASSERT_FALSE(rep.held);
    if (sp->at_point) {
      const Pose X_B_T = robot->X_W_F() * X_F_T;
      const auto i = static_cast<std::size_t>(sp->index);
      error_mm[i] = (X_B_T.translation() - job->points[i].position_mm).norm();
      reached_s[i] = sp->time_s;
      truth2 += std::pow(distance_to_truth(X_B_T.translation()), 2);
      worst_turn_deg = std::max(worst_turn_deg, RotationAngleBetween(X_B_T.rotation(), job->points[i].R_W_T) * 180.0 / 3.14159265358979);
    }
  }
  double sum2 = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < error_mm.size(); ++i) {
    ASSERT_GE(error_mm[i], 0.0) << "job point " << i << " was never reached";
    sum2 += error_mm[i] * error_mm[i];
    worst = std::max(worst, error_mm[i]);
  }
  const double rms = std::sqrt(sum2 / static_cast<double>(error_mm.size()));
  std::printf("played %zu job points: torch position error %.4f mm RMS, %.4f mm max; orientation %.4f deg max\n",
              error_mm.size(), rms, worst, worst_turn_deg);
  const double truth_rms = std::sqrt(truth2 / static_cast<double>(error_mm.size()));
  std::printf("distance to the true seam: taught %.4f mm RMS, played job %.4f mm RMS\n", taught_rms, truth_rms);
  EXPECT_LT(rms, 0.05);
  EXPECT_LT(worst_turn_deg, 0.05);
  // The torch keeps the job's times (its travel speed, 10 mm/s, with its acceleration limit)
  // after the approach: each point within half a cycle of its time, or one more where it follows
  // the point before by less than a cycle (at a corner's stop; the next move catches up).
  const double T = play.cycle_ms * 1e-3;
  const double approach = reached_s[0] - job->points[0].time_s;
  double worst_lag = 0.0;
  for (std::size_t i = 0; i < reached_s.size(); ++i) {
    worst_lag = std::max(worst_lag, std::abs(reached_s[i] - approach - job->points[i].time_s));
  }
  std::printf("job times kept within %.4f s (a cycle is %.3f s); the job took %.2f s\n", worst_lag, T,
              reached_s.back() - reached_s.front());
  EXPECT_LE(worst_lag, 1.5 * T + 1e-9);
  EXPECT_NEAR(reached_s.back() - reached_s.front(), job->points.back().time_s - job->points.front().time_s, 0.5 * T + 1e-9);
  // The played torch follows the true seam more closely than the taught points lie on it.
  EXPECT_LT(truth_rms, taught_rms);
}

}  // namespace
}  // namespace hpt::seam
