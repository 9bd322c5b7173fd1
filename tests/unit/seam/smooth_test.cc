// Smoothing on the seam, on the twin's operator: the trapezium and the arc of the paper's
// section 6 traced by the virtual operator (hpt::sim_world, the live demo's speed profile and
// hand jitter: 0.05 mm RMS per axis up to 4.5 Hz) and sampled as the path store keeps them (a
// vector every 10 cycles of 28 ms) with the taught tip's noise. The truth is the same script
// without jitter. Seeded Monte Carlo over the jitter's and the noise's seeds: the smoothed path's
// distance to the true path is lower than the raw path's, and it passes within 0.2 mm of every
// true corner; a plain moving average of the same points rounds the corners and fails that.
#include "hpt/seam/smooth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "hpt/seam/seam.h"
#include "hpt/sim_world/sim_world.h"
#include "hpt/testing/env.h"

namespace hpt::seam {
namespace {

using Eigen::Vector3d;

constexpr double kNoiseMm = 0.03;  // the taught tip's noise per axis (seam_test.cc)
constexpr double kRecordPeriodS = 0.28;

sim_world::SimWorldConfig Operator(sim_world::Script script, std::uint64_t jitter_seed, bool jitter, double dwell_s) {
  sim_world::SimWorldConfig c;
  c.script = script;
  c.start_dwell_s = 0.5;
  c.end_dwell_s = 0.0;
  c.speed.speed_mm_s = 25.0;
  c.speed.accel_mm_s2 = 60.0;
  c.speed.vertex_dwell_s = dwell_s;
  if (jitter) {
    c.jitter.position_sigma_mm = 0.05;
    c.jitter.angle_sigma_deg = 0.02;
    c.jitter.band_hz = 4.5;
    c.jitter.seed = jitter_seed;
  }
  return c;
}

struct Taught {
  std::vector<Vector3d> taught;  // what the path store would keep
  std::vector<Vector3d> truth;   // the jitter-free path, densely (every 5 ms)
};

// `dwell_s`: the operator's rest at each vertex (0 in the live demo: the operator only slows down
// to rest there, so no taught vector need lie at a vertex; the script's default is 0.4 s).
Taught Teach(sim_world::Script script, std::uint64_t seed, double dwell_s = 0.0) {
  auto jittered = sim_world::SimWorld::Create(Operator(script, seed, true, dwell_s));
  auto nominal = sim_world::SimWorld::Create(Operator(script, seed, false, dwell_s));
  EXPECT_TRUE(jittered.has_value() && nominal.has_value());
  Taught r;
  std::mt19937 rng(static_cast<std::uint32_t>(seed * 7919 + 1));
  std::normal_distribution<double> noise(0.0, kNoiseMm);
  const double t0 = jittered->motion_start_s(), t1 = jittered->motion_end_s();
  for (double t = t0; t <= t1 + 1e-9; t += kRecordPeriodS) {
    const Vector3d p = jittered->At(SecondsToNs(t)).X_W_P.translation();
    r.taught.push_back(p + Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  for (double t = t0; t <= t1 + 1e-9; t += 0.005) r.truth.push_back(nominal->At(SecondsToNs(t)).X_W_P.translation());
  return r;
}

// Distance from q to the polyline.
double DistanceToPolyline(const Vector3d& q, const std::vector<Vector3d>& line) {
  double best = (q - line.front()).norm();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vector3d d = line[i + 1] - line[i];
    const double l2 = d.squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((q - line[i]).dot(d) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, (q - (line[i] + t * d)).norm());
  }
  return best;
}

double RmsDistance(const std::vector<Vector3d>& points, const std::vector<Vector3d>& truth) {
  double sum2 = 0.0;
  for (const Vector3d& q : points) sum2 += std::pow(DistanceToPolyline(q, truth), 2);
  return std::sqrt(sum2 / static_cast<double>(points.size()));
}

// The trapezium's true vertices (sim_world.h: the tip's trapezium about trapezium_centre_mm,
// the long base b1 at -y).
std::vector<Vector3d> TrapeziumCorners() {
  const sim_world::SimWorldConfig c;
  const Vector3d m = c.trapezium_centre_mm;
  const double h2 = c.trapezium_h_mm / 2, b1 = c.trapezium_b1_mm / 2, b2 = c.trapezium_b2_mm / 2;
  return {m + Vector3d(-b1, -h2, 0), m + Vector3d(b1, -h2, 0), m + Vector3d(b2, h2, 0), m + Vector3d(-b2, h2, 0)};
}

std::vector<Vector3d> Positions(const SmoothedSegment& s) { return SmoothedPolyline(s); }

// A centred moving average over `half` neighbours on either side: the smoother that rounds.
std::vector<Vector3d> MovingAverage(const std::vector<Vector3d>& p, int half) {
  std::vector<Vector3d> out;
  const int n = static_cast<int>(p.size());
  for (int i = 0; i < n; ++i) {
    Vector3d sum = Vector3d::Zero();
    int m = 0;
    for (int j = std::max(0, i - half); j <= std::min(n - 1, i + half); ++j) sum += p[static_cast<std::size_t>(j)], ++m;
    out.push_back(sum / m);
  }
  return out;
}

struct Figures {
  double raw_rms = 0, smoothed_rms = 0, worst_ratio = 0, worst_corner = 0, max_moved = 0;
  std::vector<double> corners;  // every true corner's distance to the smoothed path, mm
  std::vector<double> raw_corners;  // and to the taught path
};

Figures MonteCarlo(sim_world::Script script, const SmoothConfig& smooth, int trials, bool check_corners,
                   double dwell_s = 0.0) {
  Figures f;
  for (int trial = 0; trial < trials; ++trial) {
    const Taught r = Teach(script, static_cast<std::uint64_t>(100 + trial), dwell_s);
    auto seam = FitSeam(r.taught);
    EXPECT_TRUE(seam.has_value());
    if (!seam) return f;
    auto s = SmoothOnSeam(r.taught, *seam, smooth);
    EXPECT_TRUE(s.has_value()) << s.error().message;
    if (!s) return f;
    const auto smoothed = Positions(*s);
    const double raw = RmsDistance(r.taught, r.truth), sm = RmsDistance(smoothed, r.truth);
    f.raw_rms += raw * raw, f.smoothed_rms += sm * sm;
    f.worst_ratio = std::max(f.worst_ratio, sm / raw);
    f.max_moved = std::max(f.max_moved, s->max_moved_mm);
    if (check_corners) {
      for (const Vector3d& c : TrapeziumCorners()) {
        f.corners.push_back(DistanceToPolyline(c, smoothed));
        f.raw_corners.push_back(DistanceToPolyline(c, r.taught));
        f.worst_corner = std::max(f.worst_corner, f.corners.back());
      }
    }
  }
  f.raw_rms = std::sqrt(f.raw_rms / trials), f.smoothed_rms = std::sqrt(f.smoothed_rms / trials);
  return f;
}

TEST(SmoothTest, TheTwinsTrapeziumIsSmoothedBelowTheRawErrorWithItsCornersKept) {
  const int trials = testing::MonteCarloCount(12, 100);
  for (const auto& [dwell, window] : {std::pair{0.0, 0.0}, std::pair{0.0, 40.0}, std::pair{0.4, 0.0}}) {
    SmoothConfig cfg;
    cfg.keep_window_mm = window;
    Figures f = MonteCarlo(sim_world::Script::kTrapezium, cfg, trials, true, dwell);
    std::sort(f.corners.begin(), f.corners.end());
    std::sort(f.raw_corners.begin(), f.raw_corners.end());
    const auto at = [](const std::vector<double>& v, double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
    std::printf("trapezium, vertex dwell %.1f s, keep_window_mm %.0f, %d trials: distance to the truth RMS raw %.4f mm, smoothed %.4f mm "
                "(worst trial ratio %.3f); true corner to the smoothed path median %.4f, 95%% %.4f, max %.4f mm "
                "(to the taught path median %.4f, 95%% %.4f, max %.4f mm); largest move %.4f mm\n",
                dwell, window, trials, f.raw_rms, f.smoothed_rms, f.worst_ratio, at(f.corners, 0.5), at(f.corners, 0.95),
                f.worst_corner, at(f.raw_corners, 0.5), at(f.raw_corners, 0.95), f.raw_corners.back(), f.max_moved);
    EXPECT_LT(f.worst_ratio, 1.0) << "dwell " << dwell << " window " << window;  // every trial's smoothed path is closer
    EXPECT_LT(f.worst_corner, 0.2) << "dwell " << dwell << " window " << window;
    EXPECT_LE(f.max_moved, 2 * 0.3 + 1e-9) << "dwell " << dwell << " window " << window;
  }
}

TEST(SmoothTest, TheTwinsArcIsSmoothedBelowTheRawError) {
  const int trials = testing::MonteCarloCount(12, 100);
  SmoothConfig cfg;
  const Figures f = MonteCarlo(sim_world::Script::kArc, cfg, trials, false);
  std::printf("arc, %d trials: distance to the truth RMS raw %.4f mm, smoothed %.4f mm (worst trial ratio %.3f)\n", trials,
              f.raw_rms, f.smoothed_rms, f.worst_ratio);
  EXPECT_LT(f.worst_ratio, 1.0);
}

TEST(SmoothTest, AMovingAverageRoundsTheCornersWhereTheSeamSmoothingDoesNot) {
  // The corner criterion is one a smoother can fail: the same points averaged over +-3
  // neighbours (about the seam smoothing's reach) cut the trapezium's corners.
  const Taught r = Teach(sim_world::Script::kTrapezium, 7, 0.4);
  const auto averaged = MovingAverage(r.taught, 3);
  double worst = 0.0;
  for (const Vector3d& c : TrapeziumCorners()) worst = std::max(worst, DistanceToPolyline(c, averaged));
  EXPECT_GT(worst, 0.2);
}

TEST(SmoothTest, ArcLengthParametrisationRoundTripsOnLinesAndArcs) {
  Primitive line;
  line.line.start_mm = {0, 0, 0};
  line.line.end_mm = {30, 40, 0};
  EXPECT_NEAR(PrimitiveLength(line), 50.0, 1e-12);
  EXPECT_NEAR((PointAt(line, 25.0) - Vector3d(15, 20, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(ArcLengthOf(line, {15, 20, 3}), 25.0, 1e-12);
  EXPECT_NEAR(ArcLengthOf(line, {-5, 0, 0}), 0.0, 1e-12);  // clamped at the start
  Primitive arc;
  arc.kind = Primitive::Kind::kArc;
  arc.arc.centre_mm = {0, 0, 0};
  arc.arc.normal = {0, 0, 1};
  arc.arc.radius_mm = 10.0;
  arc.arc.start_mm = {10, 0, 0};
  arc.arc.sweep_deg = -90.0;  // clockwise about +z: from +x toward -y
  EXPECT_NEAR(PrimitiveLength(arc), 10.0 * std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR((PointAt(arc, PrimitiveLength(arc)) - Vector3d(0, -10, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((TangentAt(arc, 0.0) - Vector3d(0, -1, 0)).norm(), 0.0, 1e-12);
  const double s = 3.0;
  EXPECT_NEAR(ArcLengthOf(arc, PointAt(arc, s) * 1.1), s, 1e-9);
}

TEST(SmoothTest, BadInputIsRefusedNamingTheField) {
  SmoothConfig cfg;
  cfg.keep_window_mm = -1.0;
  auto s = cfg.Validate();
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("keep_window_mm"), std::string::npos);
  std::vector<Vector3d> p{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  auto seam = FitSeam(p);
  ASSERT_TRUE(seam.has_value());
  auto short_points = SmoothOnSeam(std::span<const Vector3d>(p).first(2), *seam);
  ASSERT_FALSE(short_points.has_value());
  EXPECT_NE(short_points.error().message.find("primitive 1"), std::string::npos) << short_points.error().message;
}

}  // namespace
}  // namespace hpt::seam
