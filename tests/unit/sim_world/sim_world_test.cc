// Unit tests of the simulated world: speed profile, script shapes, jitter, CSV paths, config.
#include "hpt/sim_world/sim_world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "hpt/core/state_vector.h"
#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"

namespace hpt::sim_world {
namespace {

constexpr double kTightMm = 1e-9;

TEST(TrapezoidalProfileTest, ReachesTheLengthAtTheEndAndCruisesAtTheSetSpeed) {
  const TrapezoidalProfile p(100.0, 20.0, 40.0);
  // Ramps of 0.5 s (5 mm each), cruise 90 mm at 20 mm/s = 4.5 s.
  EXPECT_NEAR(p.duration_s(), 5.5, 1e-12);
  EXPECT_NEAR(p.DistanceAt(p.duration_s()), 100.0, kTightMm);
  EXPECT_NEAR(p.DistanceAt(0.5), 5.0, kTightMm);
  EXPECT_NEAR(p.SpeedAt(2.0), 20.0, 1e-12);
  EXPECT_NEAR(p.SpeedAt(0.25), 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(p.SpeedAt(-1.0), 0.0);
}

TEST(TrapezoidalProfileTest, ShortSegmentBecomesATriangleBelowTheCruiseSpeed) {
  const TrapezoidalProfile p(4.0, 20.0, 40.0);
  // v_peak = sqrt(L a) = sqrt(160) < 20.
  const double v_peak = std::sqrt(160.0);
  EXPECT_NEAR(p.duration_s(), 2.0 * v_peak / 40.0, 1e-12);
  EXPECT_NEAR(p.DistanceAt(p.duration_s() / 2.0), 2.0, kTightMm);
  EXPECT_NEAR(p.DistanceAt(10.0), 4.0, kTightMm);
}

TEST(SimWorldTest, StationaryScriptHoldsThePapersTobState) {
  SimWorldConfig c;
  c.script = Script::kStationary;
  auto w = SimWorld::Create(c);
  ASSERT_TRUE(w.has_value()) << w.error().message;
  for (double t : {0.0, 1.0, 2.5, 100.0}) {
    const StateVector s = ToStateVector(w->At(SecondsToNs(t)).X_W_G);
    EXPECT_NEAR(s.x_mm, 236.132, kTightMm);
    EXPECT_NEAR(s.y_mm, 1248.772, kTightMm);
    EXPECT_NEAR(s.z_mm, 85.284, kTightMm);
    EXPECT_NEAR(s.yaw_deg, -2.598, 1e-9);
    EXPECT_NEAR(s.pitch_deg, -0.883, 1e-9);
    EXPECT_NEAR(s.roll_deg, -4.535, 1e-9);
  }
  EXPECT_FALSE(w->At(SecondsToNs(0.5)).moving);
  EXPECT_TRUE(w->At(SecondsToNs(1.5)).moving);
  EXPECT_TRUE(w->At(SecondsToNs(100.0)).done);
}

TEST(SimWorldTest, ArcStaysOnTheCircleAndSweepsFromPlusToMinusFiftyDegrees) {
  SimWorldConfig c;
  c.script = Script::kArc;
  auto w = SimWorld::Create(c);
  ASSERT_TRUE(w.has_value()) << w.error().message;
  const Eigen::Vector3d centre(147.5, 1378.5, 448.0);
  const Eigen::Matrix3d R0 = w->At(0).X_W_G.linear();
  for (double t = 0.0; t <= w->duration_s(); t += 0.37) {
    const Pose X = w->At(SecondsToNs(t)).X_W_G;
    EXPECT_NEAR((X.translation() - centre).norm(), 246.0, 1e-9) << "t = " << t;
    EXPECT_NEAR(X.translation().z(), 448.0, 1e-9);
    EXPECT_NEAR(RotationAngleBetween(X.linear(), R0), 0.0, 1e-12);  // the TOB keeps its orientation
  }
  auto angle = [&](double t) {
    const Eigen::Vector3d d = w->At(SecondsToNs(t)).X_W_G.translation() - centre;
    return RadToDeg(std::atan2(d.x(), -d.y()));
  };
  EXPECT_NEAR(angle(0.0), 50.0, 1e-9);
  EXPECT_NEAR(angle(w->duration_s()), -50.0, 1e-9);
  EXPECT_NEAR(w->path_length_mm(), 246.0 * DegToRad(100.0), 1e-9);
}

TEST(SimWorldTest, TrapeziumIsTracedByTheTipWithThePapersDimensions) {
  SimWorldConfig c;
  c.script = Script::kTrapezium;
  c.speed.vertex_dwell_s = 0.5;
  auto w = SimWorld::Create(c);
  ASSERT_TRUE(w.has_value()) << w.error().message;
  // Vertices are where the dwell segments sit: the start and three corners.
  std::vector<Eigen::Vector3d> vertices;
  for (const auto& s : w->segments()) {
    if (s.kind == SimWorld::Segment::Kind::kLine) vertices.push_back(s.a);
  }
  ASSERT_EQ(vertices.size(), 4u);
  const double b1 = (vertices[1] - vertices[0]).norm();
  const double b2 = (vertices[3] - vertices[2]).norm();
  const double h = std::abs(vertices[2].y() - vertices[1].y());
  EXPECT_NEAR(b1, 451.0, 1e-9);
  EXPECT_NEAR(b2, 361.0, 1e-9);
  EXPECT_NEAR(h, 45.0, 1e-9);
  EXPECT_NEAR(w->path_length_mm(), 451.0 + 361.0 + 2.0 * std::hypot(45.0, 45.0), 1e-9);
  // The tip drives: P is on the trapezium, G sits 120 mm above it along the TOB's -tip direction.
  const TruthSample s = w->At(SecondsToNs(7.0));
  EXPECT_NEAR(s.X_W_P.translation().z(), c.trapezium_centre_mm.z(), 1e-9);
  EXPECT_EIGEN_NEAR((s.X_W_G * MakeTranslation(0, 0, -120.0)).matrix(), s.X_W_P.matrix(), 1e-9);
  // Closed path: the end is the start.
  EXPECT_EIGEN_NEAR(w->At(SecondsToNs(w->duration_s())).X_W_P.translation(), vertices[0], 1e-9);
}

TEST(SimWorldTest, JitterHasTheConfiguredRmsAndIsRepeatableBySeed) {
  SimWorldConfig c;
  c.script = Script::kStationary;
  c.stationary_duration_s = 200.0;
  c.jitter.position_sigma_mm = 0.3;
  c.jitter.angle_sigma_deg = 0.2;
  c.jitter.seed = 7;
  auto w = SimWorld::Create(c);
  auto w2 = SimWorld::Create(c);
  ASSERT_TRUE(w.has_value() && w2.has_value());
  double sum_p = 0, sum_p2 = 0, sum_a2 = 0;
  int n = 0;
  const Eigen::Vector3d p0 = c.stationary_mm;
  const Eigen::Matrix3d R0 = RotationFromEulerZYX(DegToRad(-2.598), DegToRad(-0.883), DegToRad(-4.535));
  for (double t = 0.0; t < 200.0; t += 0.05, ++n) {
    const Pose X = w->At(SecondsToNs(t)).X_W_G;
    const Eigen::Vector3d d = X.translation() - p0;
    sum_p += d.x();
    sum_p2 += d.squaredNorm() / 3.0;
    const double a_deg = RadToDeg(RotationLog(X.linear() * R0.transpose()).norm());
    sum_a2 += a_deg * a_deg / 3.0;
    ASSERT_EIGEN_NEAR(X.matrix(), w2->At(SecondsToNs(t)).X_W_G.matrix(), 0.0);
  }
  EXPECT_NEAR(std::sqrt(sum_p2 / n), 0.3, 0.06);
  EXPECT_NEAR(std::sqrt(sum_a2 / n), 0.2, 0.04);
  EXPECT_NEAR(sum_p / n, 0.0, 0.05);
  c.jitter.seed = 8;
  auto w3 = SimWorld::Create(c);
  EXPECT_GT((w3->At(SecondsToNs(3.0)).X_W_G.translation() - w->At(SecondsToNs(3.0)).X_W_G.translation()).norm(), 1e-6);
}

TEST(SimWorldTest, CsvPathIsInterpolatedBetweenRows) {
  const auto dir = testing::MakeTempDir();
  const auto file = dir / "path.csv";
  std::ofstream(file) << "time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n"
                         "0,100,200,300,0,0,0\n"
                         "2,120,200,300,10,0,0\n";
  SimWorldConfig c;
  c.script = Script::kCsv;
  c.csv_file = file.string();
  c.start_dwell_s = 1.0;
  auto w = SimWorld::Create(c);
  ASSERT_TRUE(w.has_value()) << w.error().message;
  const StateVector s = ToStateVector(w->At(SecondsToNs(2.0)).X_W_G);  // 1 s into the file
  EXPECT_NEAR(s.x_mm, 110.0, 1e-9);
  EXPECT_NEAR(s.yaw_deg, 5.0, 1e-9);
  EXPECT_NEAR(w->duration_s(), 1.0 + 2.0 + c.end_dwell_s, 1e-12);
}

TEST(SimWorldTest, CsvRowWithABadNumberNamesTheLineAndColumn) {
  auto r = ParsePoseCsv("time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n0,1,2,3,4,5,6\n1,1,2,abc,4,5,6\n", "ops.csv");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kProtocolError);
  EXPECT_NE(r.error().message.find("ops.csv:3"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("z_mm"), std::string::npos) << r.error().message;
  auto back = ParsePoseCsv("h\n1,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n", "t.csv");
  ASSERT_FALSE(back.has_value());
  EXPECT_NE(back.error().message.find("t.csv:3: time_s"), std::string::npos) << back.error().message;
}

TEST(SimWorldTest, InvalidConfigNamesEveryBadField) {
  SimWorldConfig c;
  c.arc_radius_mm = -1.0;
  c.speed.speed_mm_s = 0.0;
  c.trapezium_b2_mm = 500.0;
  auto w = SimWorld::Create(c);
  ASSERT_FALSE(w.has_value());
  EXPECT_EQ(w.error().code, ErrorCode::kInvalidConfig);
  for (const char* field : {"arc_radius_mm", "speed.speed_mm_s", "trapezium_b2_mm"}) {
    EXPECT_NE(w.error().message.find(field), std::string::npos) << field << " in " << w.error().message;
  }
}

}  // namespace
}  // namespace hpt::sim_world
