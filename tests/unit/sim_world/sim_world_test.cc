// Unit tests of the simulated world: speed profile, script shapes (the paper's fixed world
// coordinates and the live session's placement in front of the camera), scale and cut, jitter,
// CSV paths, config.
#include "hpt/sim_world/sim_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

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
  // Cut after 5 of its 20 mm: the rows end at the cut, a quarter of the way (0.5 s, yaw 2.5 deg).
  c.length_mm = 5.0;
  auto cut = SimWorld::Create(c);
  ASSERT_TRUE(cut.has_value()) << cut.error().message;
  EXPECT_NEAR(cut->path_length_mm(), 5.0, 1e-9);
  EXPECT_NEAR(cut->motion_end_s() - cut->motion_start_s(), 0.5, 1e-9);
  const StateVector e = ToStateVector(cut->At(SecondsToNs(cut->duration_s())).X_W_G);
  EXPECT_NEAR(e.x_mm, 105.0, 1e-9);
  EXPECT_NEAR(e.yaw_deg, 2.5, 1e-9);
  // Scaled by 3 about the first row, placed anywhere: the rows keep their times.
  c.length_mm = 0.0;
  c.scale = 3.0;
  auto scaled = SimWorld::Create(c);
  ASSERT_TRUE(scaled.has_value()) << scaled.error().message;
  EXPECT_NEAR(scaled->path_length_mm(), 60.0, 1e-9);
  EXPECT_NEAR(ToStateVector(scaled->At(SecondsToNs(2.0)).X_W_G).x_mm, 130.0, 1e-9);
  const Pose X_start = MakePose(RotationFromEulerZYX(1.0, 0.2, -0.1), Eigen::Vector3d(5.0, 6.0, 7.0));
  scaled->Place(X_start);
  EXPECT_EIGEN_NEAR(scaled->At(0).X_W_G.matrix(), X_start.matrix(), 1e-9);
  EXPECT_EIGEN_NEAR(scaled->At(SecondsToNs(3.0)).X_W_G.translation(),
                    X_start * Eigen::Vector3d(60.0, 0.0, 0.0), 1e-9);  // the file's yaw is 0 at its start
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
  c.scale = 0.0;
  c.length_mm = -5.0;
  c.line_length_mm = 0.0;
  c.line_direction = Eigen::Vector3d::Zero();
  auto w = SimWorld::Create(c);
  ASSERT_FALSE(w.has_value());
  EXPECT_EQ(w.error().code, ErrorCode::kInvalidConfig);
  for (const char* field : {"arc_radius_mm", "speed.speed_mm_s", "trapezium_b2_mm", "scale", "length_mm",
                            "line_length_mm", "line_direction"}) {
    EXPECT_NE(w.error().message.find(field), std::string::npos) << field << " in " << w.error().message;
  }
}

// The trapezium of the live session: from the midpoint of the long base, round, and back.
SimWorldConfig LiveTrapezium() {
  SimWorldConfig c;
  c.script = Script::kTrapezium;
  c.trapezium_start = TrapeziumStart::kBaseMidpoint;
  c.tob_ypr_deg = Eigen::Vector3d(90.0, 0.0, 0.0);
  c.speed.speed_mm_s = 25.0;
  c.speed.accel_mm_s2 = 60.0;
  c.speed.vertex_dwell_s = 0.0;
  c.start_dwell_s = 1.5;
  c.end_dwell_s = 1.0;
  return c;
}

SimWorld MakeWorld(const SimWorldConfig& c) {
  auto w = SimWorld::Create(c);
  EXPECT_TRUE(w.has_value()) << w.error().message;
  return std::move(*w);
}

std::vector<Eigen::Vector3d> LineStarts(const SimWorld& w) {
  std::vector<Eigen::Vector3d> v;
  for (const auto& s : w.segments()) {
    if (s.kind == SimWorld::Segment::Kind::kLine) v.push_back(s.a);
  }
  return v;
}

TEST(SimWorldTest, TrapeziumFromTheBaseMidpointHasThePapersSidesAndEndsWhereItStarted) {
  const SimWorld w = MakeWorld(LiveTrapezium());
  // 451 + 361 + two legs of sqrt(45^2 + 45^2) (the legs run in by (451 - 361) / 2 = 45 mm).
  EXPECT_NEAR(w.path_length_mm(), 451.0 + 361.0 + 2.0 * std::hypot(45.0, 45.0), 1e-9);
  const std::vector<Eigen::Vector3d> v = LineStarts(w);
  ASSERT_EQ(v.size(), 5u);  // half base, leg, short base, leg, half base
  EXPECT_EIGEN_NEAR(v[1] - v[0], Eigen::Vector3d(225.5, 0.0, 0.0), 1e-9);
  EXPECT_EIGEN_NEAR(v[2] - v[0], Eigen::Vector3d(180.5, 45.0, 0.0), 1e-9);
  EXPECT_EIGEN_NEAR(v[4] - v[0], Eigen::Vector3d(-225.5, 0.0, 0.0), 1e-9);
  const TruthSample end = w.At(SecondsToNs(w.duration_s() + 0.1));
  EXPECT_TRUE(end.done);
  EXPECT_FALSE(w.At(SecondsToNs(w.duration_s() - 0.1)).done);
  EXPECT_EIGEN_NEAR(end.X_W_P.translation(), w.At(0).X_W_P.translation(), 1e-9);
}

TEST(SimWorldTest, TheTipNeverExceedsTheCruiseSpeedAndStopsAtEveryVertex) {
  const SimWorld w = MakeWorld(LiveTrapezium());
  const double dt = 0.002;
  auto tip = [&](double t) -> Eigen::Vector3d { return w.At(SecondsToNs(t)).X_W_P.translation(); };
  double max_v = 0;
  for (double t = 0; t < w.duration_s(); t += dt) max_v = std::max(max_v, (tip(t + dt) - tip(t)).norm() / dt);
  EXPECT_LE(max_v, 25.0 + 1e-6);
  EXPECT_GT(max_v, 24.9);
  // At the first vertex (b1 / 2 along the base) the tip comes to rest: the profile's speed is
  // zero there and within one 2 ms sample it stays below a * dt = 0.12 mm/s.
  const Eigen::Vector3d vertex = LineStarts(w)[1];
  double t_vertex = -1;
  for (double t = 0; t < w.duration_s(); t += dt) {
    if ((tip(t) - vertex).norm() < 1e-3) {
      t_vertex = t;
      break;
    }
  }
  ASSERT_GT(t_vertex, 0);
  EXPECT_LT((tip(t_vertex + dt) - tip(t_vertex)).norm() / dt, 1.0);
}

TEST(SimWorldTest, ACutPathStopsAfterItsLengthAndTheTobKeepsItsOrientation) {
  SimWorldConfig c = LiveTrapezium();
  c.length_mm = 60.0;
  const SimWorld w = MakeWorld(c);
  EXPECT_NEAR(w.path_length_mm(), 60.0, 1e-9);
  const Eigen::Vector3d p0 = w.At(0).X_W_P.translation();
  const TruthSample s = w.At(SecondsToNs(w.duration_s()));
  EXPECT_TRUE(s.done);
  EXPECT_EIGEN_NEAR(s.X_W_P.translation() - p0, Eigen::Vector3d(60.0, 0.0, 0.0), 1e-9);
  const Eigen::Matrix3d R = RotationFromEulerZYX(DegToRad(90.0), 0.0, 0.0);
  EXPECT_EIGEN_NEAR(s.X_W_G.linear(), R, 1e-12);
  // G sits 120 mm from the tip along G's -z (X_G_P = (0, 0, -120)).
  EXPECT_EIGEN_NEAR(s.X_W_G.translation(), s.X_W_P.translation() + R * Eigen::Vector3d(0, 0, 120.0), 1e-9);
  // A cut past the first vertex ends on the leg (45 sqrt(2) = 63.6 mm long), 250 - 225.5 mm along it.
  c.length_mm = 250.0;
  const SimWorld w2 = MakeWorld(c);
  EXPECT_NEAR(w2.path_length_mm(), 250.0, 1e-9);
  const Eigen::Vector3d leg = Eigen::Vector3d(-45.0, 45.0, 0.0).normalized();
  EXPECT_EIGEN_NEAR(w2.At(SecondsToNs(w2.duration_s())).X_W_P.translation() - p0,
                    Eigen::Vector3d(225.5, 0, 0) + 24.5 * leg, 1e-9);
  // The cut operator decelerates into the cut like into a vertex.
  EXPECT_NEAR(w2.motion_end_s() - w2.motion_start_s(),
              TrapezoidalProfile(225.5, 25.0, 60.0).duration_s() + TrapezoidalProfile(24.5, 25.0, 60.0).duration_s(),
              1e-9);
}

TEST(SimWorldTest, ACutArcStaysOnTheCircleAndEndsAtTheCutAngle) {
  SimWorldConfig c;
  c.script = Script::kArc;
  c.length_mm = 100.0;
  const SimWorld w = MakeWorld(c);
  EXPECT_NEAR(w.path_length_mm(), 100.0, 1e-9);
  const Eigen::Vector3d centre(147.5, 1378.5, 448.0);
  const Eigen::Vector3d d = w.At(SecondsToNs(w.duration_s())).X_W_G.translation() - centre;
  EXPECT_NEAR(d.norm(), 246.0, 1e-9);
  EXPECT_NEAR(RadToDeg(std::atan2(d.x(), -d.y())), 50.0 - RadToDeg(100.0 / 246.0), 1e-9);
}

TEST(SimWorldTest, ScaleMultipliesTheGeometryAboutTheStartPoint) {
  SimWorldConfig c;
  c.script = Script::kTrapezium;
  const SimWorld w1 = MakeWorld(c);
  c.scale = 2.0;
  const SimWorld w2 = MakeWorld(c);
  EXPECT_NEAR(w2.path_length_mm(), 2.0 * w1.path_length_mm(), 1e-9);
  const auto v1 = LineStarts(w1), v2 = LineStarts(w2);
  ASSERT_EQ(v1.size(), v2.size());
  for (std::size_t i = 0; i < v1.size(); ++i) EXPECT_EIGEN_NEAR(v2[i] - v2[0], 2.0 * (v1[i] - v1[0]), 1e-9);
  EXPECT_EIGEN_NEAR(w2.At(0).X_W_P.matrix(), w1.At(0).X_W_P.matrix(), 1e-12);  // the start stays
  // The arc at half scale: radius 123 about the centre pulled halfway toward the start.
  SimWorldConfig a;
  a.script = Script::kArc;
  a.scale = 0.5;
  const SimWorld wa = MakeWorld(a);
  const Eigen::Vector3d p0 = wa.At(0).X_W_G.translation();
  const Eigen::Vector3d centre = p0 + 0.5 * (Eigen::Vector3d(147.5, 1378.5, 448.0) - p0);
  for (double t = 0.0; t <= wa.duration_s(); t += 0.41) {
    EXPECT_NEAR((wa.At(SecondsToNs(t)).X_W_G.translation() - centre).norm(), 123.0, 1e-9) << "t = " << t;
  }
  EXPECT_NEAR(wa.path_length_mm(), 123.0 * DegToRad(100.0), 1e-9);
}

TEST(SimWorldTest, LineDrivesTheTipAlongItsDirectionAndScales) {
  SimWorldConfig c;
  c.script = Script::kLine;
  c.line_direction = Eigen::Vector3d(0.0, 2.0, 0.0);  // normalised
  c.line_length_mm = 300.0;
  const SimWorld w = MakeWorld(c);
  EXPECT_NEAR(w.path_length_mm(), 300.0, 1e-9);
  const TruthSample end = w.At(SecondsToNs(w.duration_s()));
  EXPECT_EIGEN_NEAR(end.X_W_P.translation(), c.line_start_mm + Eigen::Vector3d(0, 300.0, 0), 1e-9);
  EXPECT_EIGEN_NEAR((end.X_W_G * MakeTranslation(0, 0, -120.0)).matrix(), end.X_W_P.matrix(), 1e-9);
  c.scale = 10.0;
  EXPECT_NEAR(MakeWorld(c).path_length_mm(), 3000.0, 1e-9);
}

TEST(SimWorldTest, PlacementMovesTheWholeScriptRigidlyOntoTheTobsStartPose) {
  const Pose X_start = MakePose(RotationFromEulerZYX(0.3, -0.2, 2.9), Eigen::Vector3d(-400.0, 900.0, 310.0));
  for (Script script : {Script::kArc, Script::kTrapezium, Script::kStationary, Script::kLine}) {
    SimWorldConfig c;
    c.script = script;
    const SimWorld script_world = MakeWorld(c);
    SimWorld placed = MakeWorld(c);
    placed.Place(X_start);
    EXPECT_EIGEN_NEAR(placed.StartPose().matrix(), X_start.matrix(), 1e-9);
    EXPECT_EIGEN_NEAR(placed.At(0).X_W_G.matrix(), X_start.matrix(), 1e-9);
    // Seen from the TOB's start frame, the placed path is the script's.
    const Pose X_G0_W = script_world.StartPose().inverse();
    for (double t = 0.0; t <= placed.duration_s(); t += 0.53) {
      const TruthSample a = script_world.At(SecondsToNs(t)), b = placed.At(SecondsToNs(t));
      EXPECT_EIGEN_NEAR((X_start.inverse() * b.X_W_G).matrix(), (X_G0_W * a.X_W_G).matrix(), 1e-9) << "t = " << t;
      EXPECT_EIGEN_NEAR((X_start.inverse() * b.X_W_P).matrix(), (X_G0_W * a.X_W_P).matrix(), 1e-9) << "t = " << t;
      EXPECT_EQ(a.segment, b.segment);
    }
    // A second placement replaces the first.
    placed.Place(Pose::Identity());
    EXPECT_EIGEN_NEAR(placed.StartPose().matrix(), Pose::Identity().matrix(), 1e-9);
  }
}

TEST(SimWorldTest, TheLiveSessionsTrapeziumLiesSquareToTheCameraWithItsBasesAlongTheCamerasY) {
  // The live world places the TOB at the desired point D, 600 mm along the camera's z, facing
  // the camera (R_C_D = diag(1, -1, -1)).
  const Pose X_W_C = MakePose(RotationFromEulerZYX(0.4, 0.1, -2.8), Eigen::Vector3d(300.0, 700.0, 900.0));
  const Pose X_C_D =
      MakePose(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal().toDenseMatrix(), Eigen::Vector3d(0, 0, 600.0));
  SimWorld w = MakeWorld(LiveTrapezium());
  w.Place(X_W_C * X_C_D);
  const Eigen::Matrix3d R_C = X_W_C.linear();
  const Eigen::Vector3d p0 = w.At(0).X_W_P.translation();
  // The tip starts 120 mm beyond D from the camera.
  EXPECT_EIGEN_NEAR(p0, (X_W_C * MakeTranslation(0, 0, 720.0)).translation(), 1e-9);
  auto in_camera = [&](double t) -> Eigen::Vector3d {
    return R_C.transpose() * (w.At(SecondsToNs(t)).X_W_P.translation() - p0);
  };
  for (double t = 0.0; t <= w.duration_s(); t += 0.29) EXPECT_NEAR(in_camera(t).z(), 0.0, 1e-9) << "t = " << t;
  // First the base toward +y_C, then the leg toward +x_C.
  const SimWorld script_world = MakeWorld(LiveTrapezium());
  const double t_v1 = script_world.segments()[2].t0_s, t_v2 = script_world.segments()[3].t0_s;
  EXPECT_EIGEN_NEAR(in_camera(t_v1), Eigen::Vector3d(0.0, 225.5, 0.0), 1e-9);
  EXPECT_EIGEN_NEAR(in_camera(t_v2), Eigen::Vector3d(45.0, 180.5, 0.0), 1e-9);
  // The TOB keeps facing the camera.
  EXPECT_EIGEN_NEAR(w.At(SecondsToNs(t_v2)).X_W_G.linear(), (X_W_C * X_C_D).linear(), 1e-12);
}

TEST(SimWorldTest, ASeedPlacesTheSceneWithinItsBoundsTheSameEachTimeAndAnotherSeedElsewhere) {
  const ScenePlacement a = DrawScenePlacement(3), again = DrawScenePlacement(3), b = DrawScenePlacement(4);
  EXPECT_EIGEN_NEAR(a.desired_mm, again.desired_mm, 0.0);
  EXPECT_EIGEN_NEAR(a.base_deg, again.base_deg, 0.0);
  EXPECT_GT((a.desired_mm - b.desired_mm).norm(), 1e-3);
  // Over many seeds each draw stays inside its box and fills it.
  Eigen::Array<double, 12, 1> largest = Eigen::Array<double, 12, 1>::Zero();
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    const ScenePlacement p = DrawScenePlacement(seed);
    Eigen::Array<double, 12, 1> v;
    v << p.base_mm / 0.5, p.base_deg / 0.05, p.desired_mm / 1.0, p.desired_deg / 0.5;
    largest = largest.max(v.abs());
  }
  EXPECT_LE(largest.maxCoeff(), 1.0);
  EXPECT_GT(largest.minCoeff(), 0.95) << largest.transpose();
}

}  // namespace
}  // namespace hpt::sim_world
