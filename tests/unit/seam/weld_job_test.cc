// The weld job of a taught segment: travel and work angles on seams whose angles are known from
// an independent construction (rotations about the seam's axes), the resampling's spacing and
// corners, the speed profile within its limits, the point covariances against a seeded Monte
// Carlo, and bad input named by its field.
#include "hpt/seam/weld_job.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "hpt/core/pose.h"
#include "hpt/seam/seam.h"

namespace hpt::seam {
namespace {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kDeg = std::numbers::pi / 180.0;

// A torch built by turning a vertical one: twist about its own axis, travel angle about the
// seam's lateral axis y (toward +x, the travel), work angle about the seam's axis x (toward +y).
Matrix3d TiltedTorch(double travel_deg, double work_deg, double twist_deg) {
  return (AngleAxisd(-work_deg * kDeg, Vector3d::UnitX()) * AngleAxisd(travel_deg * kDeg, Vector3d::UnitY()) *
          AngleAxisd(twist_deg * kDeg, Vector3d::UnitZ()))
      .toRotationMatrix();
}

TEST(WeldJobTest, AnglesOfATorchTiltedAgainstAStraightSeam) {
  const Vector3d t = Vector3d::UnitX(), n = Vector3d::UnitZ();
  const TorchAngles a = TorchAnglesOf(TiltedTorch(12.0, -20.0, 35.0), t, n);
  EXPECT_NEAR(a.travel_deg, 12.0, 1e-9);
  EXPECT_NEAR(a.work_deg, -20.0, 1e-9);
  // With no work angle the twist is the turn about the torch axis itself.
  EXPECT_NEAR(TorchAnglesOf(TiltedTorch(12.0, 0.0, 35.0), t, n).twist_deg, 35.0, 1e-9);
  // A torch leaning back against the travel pushes: a negative travel angle.
  EXPECT_NEAR(TorchAnglesOf(TiltedTorch(-8.0, 0.0, 0.0), t, n).travel_deg, -8.0, 1e-9);
  // Travelling the other way turns the sign of both angles.
  const TorchAngles back = TorchAnglesOf(TiltedTorch(12.0, -20.0, 35.0), -t, n);
  EXPECT_NEAR(back.travel_deg, -12.0, 1e-9);
  EXPECT_NEAR(back.work_deg, 20.0, 1e-9);
}

TEST(WeldJobTest, TorchRotationRebuildsTheAngles) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-60.0, 60.0), twist(-179.0, 179.0);
  for (int i = 0; i < 200; ++i) {
    const Vector3d t = Vector3d::Random().normalized();
    const Vector3d n = (Vector3d::Random().cross(t)).normalized();
    const TorchAngles a{angle(rng), angle(rng), twist(rng)};
    const Matrix3d R = TorchRotation(a, t, n);
    EXPECT_NEAR((R.transpose() * R - Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    const TorchAngles b = TorchAnglesOf(R, t, n);
    EXPECT_NEAR(b.travel_deg, a.travel_deg, 1e-9);
    EXPECT_NEAR(b.work_deg, a.work_deg, 1e-9);
    EXPECT_NEAR(b.twist_deg, a.twist_deg, 1e-9);
  }
}

// Taught poses on a circle of radius r in z = 0 (counter-clockwise seen from +z), every 3 mm,
// the torch fixed in W tilted by beta toward +x, with noise on the positions.
std::vector<TaughtPose> Circle(double r, double sweep_deg, double beta_deg, double noise_mm, std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, noise_mm);
  std::vector<TaughtPose> p;
  const int n = static_cast<int>(std::ceil(r * sweep_deg * kDeg / 3.0));
  for (int i = 0; i <= n; ++i) {
    const double phi = sweep_deg * kDeg * i / n;
    TaughtPose q;
    q.position_mm = Vector3d(r * std::cos(phi), r * std::sin(phi), 0.0) + Vector3d(noise(*rng), noise(*rng), noise(*rng));
    q.R_W = AngleAxisd(beta_deg * kDeg, Vector3d::UnitY()).toRotationMatrix();
    q.time_s = 0.1 * i;
    p.push_back(q);
  }
  return p;
}

std::vector<Vector3d> Positions(const std::vector<TaughtPose>& p) {
  std::vector<Vector3d> x;
  for (const auto& q : p) x.push_back(q.position_mm);
  return x;
}

TEST(WeldJobTest, AnglesAlongAnArcFollowTheTurningTangent) {
  // At base angle phi the tangent is (-sin phi, cos phi, 0) and b = n x t = (-cos phi, -sin phi, 0):
  // a torch tilted by beta toward +x has travel asin(-sin beta sin phi) and work
  // atan2(-sin beta cos phi, cos beta).
  std::mt19937 rng(3);
  const double beta = 15.0;
  const auto taught = Circle(100.0, 120.0, beta, 0.02, &rng);
  auto seam = FitSeam(Positions(taught));
  ASSERT_TRUE(seam.has_value());
  ASSERT_EQ(seam->primitives.size(), 1u);
  WeldJobConfig cfg;
  auto job = BuildWeldJob(taught, *seam, cfg);
  ASSERT_TRUE(job.has_value()) << job.error().message;
  EXPECT_NEAR(job->surface_normal.z(), 1.0, 1e-4);
  double worst_travel = 0.0, worst_work = 0.0;
  for (const WeldPoint& w : job->points) {
    const double phi = std::atan2(w.position_mm.y(), w.position_mm.x());
    const double travel = std::asin(-std::sin(beta * kDeg) * std::sin(phi)) / kDeg;
    const double work = std::atan2(-std::sin(beta * kDeg) * std::cos(phi), std::cos(beta * kDeg)) / kDeg;
    worst_travel = std::max(worst_travel, std::abs(w.angles.travel_deg - travel));
    worst_work = std::max(worst_work, std::abs(w.angles.work_deg - work));
    // The rebuilt torch is the taught one.
    EXPECT_LT(RotationAngleBetween(w.R_W_T, taught.front().R_W) / kDeg, 0.1);
  }
  EXPECT_LT(worst_travel, 0.1);
  EXPECT_LT(worst_work, 0.1);
}

// A trapezium in z = 0 with the torch tilted 10 deg about x, three samples of dwell at each vertex.
std::vector<TaughtPose> Trapezium(std::vector<Vector3d>* corners, double noise_mm, std::mt19937* rng) {
  *corners = {{-225.5, 0, 0}, {225.5, 0, 0}, {180.5, 45, 0}, {-180.5, 45, 0}};
  std::normal_distribution<double> noise(0.0, noise_mm);
  std::vector<TaughtPose> p;
  const Matrix3d R = AngleAxisd(10.0 * kDeg, Vector3d::UnitX()).toRotationMatrix();
  const auto add = [&](const Vector3d& x) {
    p.push_back({x + Vector3d(noise(*rng), noise(*rng), noise(*rng)), R, 0.28 * static_cast<double>(p.size())});
  };
  for (int i = 0; i < 4; ++i) {
    const Vector3d a = (*corners)[static_cast<std::size_t>(i)], b = (*corners)[static_cast<std::size_t>((i + 1) % 4)];
    for (int k = 0; k < 3; ++k) add(a);
    const int n = static_cast<int>(std::ceil((b - a).norm() / 7.0));
    for (int k = 0; k < n; ++k) add(a + (b - a) * (static_cast<double>(k) / n));
  }
  for (int k = 0; k < 3; ++k) add(corners->front());
  return p;
}

TEST(WeldJobTest, ResamplingIsConstantPerPrimitiveAndHitsEveryCorner) {
  std::mt19937 rng(9);
  std::vector<Vector3d> corners;
  const auto taught = Trapezium(&corners, 0.03, &rng);
  auto seam = FitSeam(Positions(taught));
  ASSERT_TRUE(seam.has_value());
  ASSERT_EQ(seam->primitives.size(), 4u);
  WeldJobConfig cfg;
  cfg.spacing_mm = 2.5;
  auto job = BuildWeldJob(taught, *seam, cfg);
  ASSERT_TRUE(job.has_value()) << job.error().message;
  const auto& pts = job->points;
  for (std::size_t k = 0; k < 4; ++k) {
    std::vector<double> steps;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      if (pts[i].primitive == static_cast<int>(k) && pts[i - 1].primitive == static_cast<int>(k)) {
        steps.push_back(pts[i].s_mm - pts[i - 1].s_mm);
        // On a line the chord is the arc length.
        EXPECT_NEAR((pts[i].position_mm - pts[i - 1].position_mm).norm(), steps.back(), 1e-6);
      }
    }
    ASSERT_FALSE(steps.empty());
    const auto [lo, hi] = std::minmax_element(steps.begin(), steps.end());
    EXPECT_NEAR(*lo, *hi, 1e-9) << "primitive " << k;
    EXPECT_LE(*hi, cfg.spacing_mm + 1e-12);
    EXPECT_GT(*hi, cfg.spacing_mm * 0.9);  // not needlessly fine on sides of 45-451 mm
  }
  // Every true vertex is a job point (within the fit's accuracy), and the turning corners are
  // each there twice (the torch turns on the spot).
  for (const Vector3d& c : corners) {
    double best = 1e9;
    int at = 0;
    for (const WeldPoint& w : pts) {
      const double d = (w.position_mm - c).norm();
      if (d < 0.3) ++at;
      best = std::min(best, d);
    }
    EXPECT_LT(best, 0.3);
    EXPECT_GE(at, 2);
  }
  EXPECT_NEAR(job->length_mm, 451 + 361 + 2 * std::hypot(45.0, 45.0), 0.5);
  // The torch's 10 deg tilt about the seam's axis is a work angle on the bases (of opposite signs
  // as the travel reverses) and shows in the travel angle on the slanted sides.
  EXPECT_NEAR(pts[pts.size() / 4].angles.work_deg, pts[pts.size() / 4].primitive == 0 ? -10.0 : 10.0, 0.2);
}

TEST(WeldJobTest, TheSpeedProfileKeepsItsLimitsAndStopsAtCorners) {
  std::mt19937 rng(10);
  std::vector<Vector3d> corners;
  const auto taught = Trapezium(&corners, 0.03, &rng);
  auto seam = FitSeam(Positions(taught));
  ASSERT_TRUE(seam.has_value());
  WeldJobConfig cfg;
  cfg.travel_speed_mm_s = 12.0;
  cfg.accel_mm_s2 = 20.0;
  auto job = BuildWeldJob(taught, *seam, cfg);
  ASSERT_TRUE(job.has_value());
  const auto& p = job->points;
  EXPECT_EQ(p.front().speed_mm_s, 0.0);
  EXPECT_EQ(p.back().speed_mm_s, 0.0);
  double top = 0.0;
  int stops = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_LE(p[i].speed_mm_s, cfg.travel_speed_mm_s + 1e-12);
    top = std::max(top, p[i].speed_mm_s);
    if (i == 0) continue;
    const double ds = p[i].s_mm - p[i - 1].s_mm, dt = p[i].time_s - p[i - 1].time_s;
    if (ds <= 1e-12) {
      // The torch turns on the spot by the angle between its two orientations (here it keeps
      // its orientation in W, so the turn is only the fits' difference).
      EXPECT_NEAR(dt, RotationAngleBetween(p[i - 1].R_W_T, p[i].R_W_T) / kDeg / cfg.turn_speed_deg_s, 1e-12);
      EXPECT_LT(dt, 0.1);
      ++stops;
      EXPECT_EQ(p[i].speed_mm_s, 0.0);
      EXPECT_EQ(p[i - 1].speed_mm_s, 0.0);
      continue;
    }
    EXPECT_GT(dt, 0.0) << "point " << i;
    // Constant acceleration between points: a = (v1^2 - v0^2) / (2 ds), and the mean speed.
    const double accel = (p[i].speed_mm_s * p[i].speed_mm_s - p[i - 1].speed_mm_s * p[i - 1].speed_mm_s) / (2 * ds);
    EXPECT_LE(std::abs(accel), cfg.accel_mm_s2 * (1 + 1e-9)) << "point " << i;
    EXPECT_LE(ds / dt, cfg.travel_speed_mm_s + 1e-9);
  }
  EXPECT_EQ(stops, 3);  // the three corners inside the closed path; its start and end are at rest
  EXPECT_NEAR(top, cfg.travel_speed_mm_s, 1e-12);
  // The long base alone: 451 mm at 12 mm/s plus the time lost speeding up and slowing down
  // (v / a each), so the job is longer than the length over the speed.
  EXPECT_GT(job->duration_s, job->length_mm / cfg.travel_speed_mm_s);
}

TEST(WeldJobTest, PointCovariancesMatchTheMonteCarloSpreadAcrossTheSeam) {
  // A straight seam along x: the job point at the middle of the seam, across the seam (y and
  // z), over seeded noise; independent only, then with an offset all its points share.
  const int trials = 300;
  const double sigma = 0.05;
  for (const double shared : {0.0, 0.03}) {
    SCOPED_TRACE("shared offset " + std::to_string(shared) + " mm");
    std::mt19937 rng(77);
    std::normal_distribution<double> noise(0.0, sigma), offset(0.0, 1.0);
    std::vector<double> ys, zs;
    Matrix3d cov = Matrix3d::Zero();
    for (int trial = 0; trial < trials; ++trial) {
      const Vector3d o = shared * Vector3d(offset(rng), offset(rng), offset(rng));
      std::vector<TaughtPose> taught;
      for (int i = 0; i <= 40; ++i) {
        taught.push_back({Vector3d(5.0 * i + noise(rng), noise(rng), noise(rng)) + o, Matrix3d::Identity(), 0.1 * i});
      }
      SeamConfig sc;
      sc.point_sigma_mm = sigma;
      sc.shared_sigma_mm = shared;
      auto seam = FitSeam(Positions(taught), sc);
      ASSERT_TRUE(seam.has_value());
      ASSERT_EQ(seam->primitives.size(), 1u);
      WeldJobConfig cfg;
      cfg.surface_normal = Vector3d::UnitZ();
      auto job = BuildWeldJob(taught, *seam, cfg);
      ASSERT_TRUE(job.has_value());
      const WeldPoint& mid = job->points[job->points.size() / 2];
      ys.push_back(mid.position_mm.y()), zs.push_back(mid.position_mm.z());
      cov = mid.position_cov_mm2;
    }
    const auto spread = [](const std::vector<double>& v) {
      double m = 0, s = 0;
      for (double x : v) m += x;
      m /= static_cast<double>(v.size());
      for (double x : v) s += (x - m) * (x - m);
      return std::sqrt(s / static_cast<double>(v.size() - 1));
    };
    // sigma / sqrt(41) at the middle of a line fitted to 41 points, and the shared offset.
    const double expected = std::hypot(sigma / std::sqrt(41.0), shared);
    EXPECT_NEAR(std::sqrt(cov(1, 1)), expected, 0.1 * expected);
    EXPECT_NEAR(spread(ys) / std::sqrt(cov(1, 1)), 1.0, 0.15);
    EXPECT_NEAR(spread(zs) / std::sqrt(cov(2, 2)), 1.0, 0.15);
  }
}

TEST(WeldJobTest, BadInputIsRefusedNamingTheFieldOrPose) {
  WeldJobConfig cfg;
  cfg.spacing_mm = 0.0;
  cfg.accel_mm_s2 = -1.0;
  cfg.smooth.keep_window_mm = -2.0;
  auto s = cfg.Validate();
  ASSERT_FALSE(s.has_value());
  for (const char* field : {"spacing_mm", "accel_mm_s2", "keep_window_mm"}) {
    EXPECT_NE(s.error().message.find(field), std::string::npos) << s.error().message;
  }
  std::mt19937 rng(1);
  auto taught = Circle(50.0, 90.0, 0.0, 0.0, &rng);
  auto seam = FitSeam(Positions(taught));
  ASSERT_TRUE(seam.has_value());
  taught[4].R_W(0, 0) = std::nan("");
  auto job = BuildWeldJob(taught, *seam, WeldJobConfig{});
  ASSERT_FALSE(job.has_value());
  EXPECT_NE(job.error().message.find("taught pose 4"), std::string::npos) << job.error().message;
  auto one = BuildWeldJob(std::span<const TaughtPose>(taught).first(1), *seam, WeldJobConfig{});
  ASSERT_FALSE(one.has_value());
}

}  // namespace
}  // namespace hpt::seam
