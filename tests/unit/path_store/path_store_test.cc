#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "hpt/core/config.h"
#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_errors.h"
#include "hpt/path_store/path_player.h"
#include "hpt/path_store/path_recorder.h"
#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"

namespace hpt::path_store {
namespace {

constexpr TimeNs kCycleNs = 28 * kNsPerMs;

Path SamplePath() {
  Path p;
  p.of = PathOf::kP;
  for (int i = 0; i < 5; ++i) {
    PathPoint q;
    q.index = i;
    q.time_s = 0.28 * i + 0.126;
    q.w = {147.5 + 10.123456 * i, 1378.5 - 3.25 * i, 448.0 + 0.000001 * i, -2.598 + i, -0.883, -4.535 - 0.5 * i};
    q.sources_seen = 3 - (i % 2);
    q.frames_used = 10 - i;
    p.points.push_back(q);
  }
  return p;
}

void ExpectSameVector(const StateVector& a, const StateVector& b, double tol) {
  const auto x = a.ToArray(), y = b.ToArray();
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(x[i], y[i], tol) << "component " << i;
}

TEST(PathFileTest, CsvRoundTripsThroughAnAtomicFile) {
  const Path p = SamplePath();
  const auto file = hpt::testing::MakeTempDir() / "path.csv";
  ASSERT_TRUE(WritePathCsv(file, p));
  auto back = ReadPathCsv(file);
  ASSERT_TRUE(back) << back.error().ToString();
  ASSERT_EQ(back->points.size(), p.points.size());
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    EXPECT_EQ(back->points[i].index, p.points[i].index);
    EXPECT_NEAR(back->points[i].time_s, p.points[i].time_s, 5e-7);
    ExpectSameVector(back->points[i].w, p.points[i].w, 5e-7);
    EXPECT_EQ(back->points[i].sources_seen, p.points[i].sources_seen);
    EXPECT_EQ(back->points[i].frames_used, p.points[i].frames_used);
  }
  // The file starts with the documented header.
  const auto text = ReadTextFile(file);
  ASSERT_TRUE(text);
  EXPECT_EQ(text->substr(0, kCsvHeader.size()), kCsvHeader);
}

TEST(PathFileTest, PaperTextFormatRoundTripsAndIsSixNumbersPerLine) {
  const Path p = SamplePath();
  const std::string text = FormatPathText(p);
  EXPECT_EQ(text.substr(0, text.find('\n')), "147.500000 1378.500000 448.000000 -2.598000 -0.883000 -4.535000");
  const auto file = hpt::testing::MakeTempDir() / "TeachingBS.txt";
  ASSERT_TRUE(WritePathText(file, p));
  auto back = ReadPathText(file);
  ASSERT_TRUE(back) << back.error().ToString();
  ASSERT_EQ(back->points.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(back->points[i].index, static_cast<int>(i));
    ExpectSameVector(back->points[i].w, p.points[i].w, 5e-7);
  }
  // Tabs, runs of spaces, CRLF and blank lines are accepted on reading.
  auto loose = ParsePathText("1 2  3\t4 5 6\r\n\n7 8 9 10 11 12\n", "loose.txt");
  ASSERT_TRUE(loose) << loose.error().ToString();
  ASSERT_EQ(loose->points.size(), 2u);
  EXPECT_EQ(loose->points[1].w.roll_deg, 12.0);
}

TEST(PathFileTest, MalformedRowsNameTheFileLineFieldAndValue) {
  struct Case {
    const char* text;
    const char* needle;
  };
  const std::string header = std::string(kCsvHeader) + "\n";
  const std::string good = "0,0.1,1,2,3,4,5,6,3,10\n";
  const Case csv_cases[] = {
      {"0,0.1,1,2,1.2.3,4,5,6,3,10\n", "bad.csv:3: z_mm: '1.2.3' is not a number"},
      {"0,0.1,1,2,3,4,5,6,3\n", "bad.csv:3: expected 10 comma-separated fields, got 9"},
      {"0,0.1,1,2,3,4,5,6,7,10\n", "bad.csv:3: sources_seen: 7 is outside [0, 3]"},
      {"x,0.1,1,2,3,4,5,6,3,10\n", "bad.csv:3: index: 'x' is not an integer"},
      {"0,0.1,1,2,3,nan,5,6,3,10\n", "bad.csv:3: yaw_deg: 'nan' is not finite"},
  };
  for (const Case& c : csv_cases) {
    auto r = ParsePathCsv(header + good + c.text, "bad.csv");
    ASSERT_FALSE(r) << c.text;
    EXPECT_EQ(r.error().code, ErrorCode::kProtocolError);
    EXPECT_NE(r.error().message.find(c.needle), std::string::npos) << r.error().message;
  }
  auto bad_header = ParsePathCsv("index,time\n", "h.csv");
  ASSERT_FALSE(bad_header);
  EXPECT_NE(bad_header.error().message.find("h.csv:1: header 'index,time'"), std::string::npos)
      << bad_header.error().message;
  auto txt = ParsePathText("1 2 3 4 5 6\n1 2 3 4 5\n", "t.txt");
  ASSERT_FALSE(txt);
  EXPECT_NE(txt.error().message.find("t.txt:2: expected 6 numbers (x y z yaw pitch roll), got 5"), std::string::npos)
      << txt.error().message;
  txt = ParsePathText("1 2 3 4 5 6\n\n1 2 3 4 pitch 6\n", "t.txt");
  ASSERT_FALSE(txt);
  EXPECT_NE(txt.error().message.find("t.txt:3: pitch_deg: 'pitch' is not a number"), std::string::npos)
      << txt.error().message;
  auto missing = ReadPathCsv("/nonexistent/folder/path.csv");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("/nonexistent/folder/path.csv"), std::string::npos);
}

TEST(PathRecorderConfigTest, DefaultsAreValidAndInvalidValuesAreNamed) {
  EXPECT_TRUE(PathRecorderConfig{}.Validate());
  EXPECT_EQ(PathRecorderConfig{}.recording_delay_cycles, 10);
  PathRecorderConfig c;
  c.recording_delay_cycles = 0;
  c.outlier_sigma = -1;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("recording_delay_cycles: 0"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("outlier_sigma: -1"), std::string::npos) << s.error().message;
  c = PathRecorderConfig{};
  c.record_of = PathOf::kP;
  c.filter = PathFilter::kLastSample;
  auto back = LoadConfigFromString<PathRecorderConfig>(ConfigToString(c));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->record_of, PathOf::kP);
  EXPECT_EQ(back->filter, PathFilter::kLastSample);
}

TobSample SampleAt(TimeNs t, const Pose& X_W_G) {
  TobSample s;
  s.stamp_ns = t;
  s.X_W_G = X_W_G;
  s.X_W_P = X_W_G * MakeTranslation(0, 0, -120);
  return s;
}

TEST(PathRecorderTest, KeepsOneVectorEveryNCyclesWithTimeSourcesAndFrames) {
  PathRecorderConfig cfg;
  cfg.recording_delay_cycles = 10;
  cfg.record_of = PathOf::kP;
  auto rec = std::move(PathRecorder::Create(cfg)).value();
  // The TOB moves at 50 mm/s along x: the window mean sits at the window's mean time.
  int recorded = 0;
  for (int n = 0; n < 95; ++n) {
    const TimeNs t = n * kCycleNs;
    const Pose X_W_G = MakePose(RotationFromEulerZYX(0.1, 0.2, 3.0), Eigen::Vector3d(50.0 * NsToSeconds(t), 0, 0));
    auto p = rec->AddCycle(t, SampleAt(t, X_W_G));
    if ((n + 1) % 10 == 0) {
      ASSERT_TRUE(p) << n;
      EXPECT_EQ(p->index, recorded);
      EXPECT_EQ(p->frames_used, 10);
      EXPECT_EQ(p->sources_seen, 3);
      const double t_mean = (n - 4.5) * 0.028;  // the mean of the window's 10 cycle times
      EXPECT_NEAR(p->time_s, t_mean, 1e-6);
      // The tip, 120 mm below G along -w, at the window's mean position.
      const Pose X_W_P = MakePose(RotationFromEulerZYX(0.1, 0.2, 3.0), Eigen::Vector3d(50.0 * p->time_s, 0, 0)) *
                         MakeTranslation(0, 0, -120);
      ExpectSameVector(p->w, ToStateVector(X_W_P), 1e-6);
      ++recorded;
    } else {
      EXPECT_FALSE(p) << n;
    }
  }
  EXPECT_EQ(rec->path().points.size(), 9u);
  EXPECT_EQ(rec->path().of, PathOf::kP);
}

TEST(PathRecorderTest, UnseenAndPositionOnlyCyclesAreLeftOut) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  const Pose X = MakeTranslation(1, 2, 3);
  for (int n = 0; n < 10; ++n) {
    std::optional<TobSample> s;
    if (n % 3 == 0) s = SampleAt(n * kCycleNs, X);
    if (n == 3) s->position_only = true;
    rec->AddCycle(n * kCycleNs, s);
  }
  ASSERT_EQ(rec->path().points.size(), 1u);
  EXPECT_EQ(rec->path().points[0].frames_used, 3);  // n = 0, 6, 9
  // A window with nothing usable records nothing.
  for (int n = 10; n < 20; ++n) rec->AddCycle(n * kCycleNs, std::nullopt);
  EXPECT_EQ(rec->path().points.size(), 1u);
}

// Noise of about one frame at the default rig: 0.15 mm per axis, 0.1 deg; plus 5 % gross outliers
// (a mispaired blob) of 5 mm and 3 deg.
Pose Noisy(const Pose& X, std::mt19937& rng, bool outliers) {
  std::normal_distribution<double> pos(0.0, 0.15), ang(0.0, DegToRad(0.1));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Vector3d dp(pos(rng), pos(rng), pos(rng));
  Eigen::Vector3d dr(ang(rng), ang(rng), ang(rng));
  if (outliers && u(rng) < 0.05) {
    dp += Eigen::Vector3d(5.0, -5.0, 5.0);
    dr += Eigen::Vector3d(DegToRad(3.0), 0, 0);
  }
  return MakePose(RotationExp(dr) * X.rotation(), X.translation() + dp);
}

struct Rms {
  double pos_mm = 0.0;
  double ang_deg = 0.0;
};

Rms RecordStill(PathFilter filter, bool outliers, std::uint32_t seed) {
  PathRecorderConfig cfg;
  cfg.filter = filter;
  auto rec = std::move(PathRecorder::Create(cfg)).value();
  std::mt19937 rng(seed);
  const Pose truth = MakePose(RotationFromEulerZYX(DegToRad(-2.598), DegToRad(-0.883), DegToRad(-4.535)),
                              Eigen::Vector3d(236.132, 1248.772, 85.284));
  for (int n = 0; n < 2000; ++n) rec->AddCycle(n * kCycleNs, SampleAt(n * kCycleNs, Noisy(truth, rng, outliers)));
  Rms r;
  for (const PathPoint& p : rec->path().points) {
    const Pose X = ToPose(p.w);
    r.pos_mm += (X.translation() - truth.translation()).squaredNorm();
    r.ang_deg += std::pow(RadToDeg(RotationAngleBetween(X.rotation(), truth.rotation())), 2);
  }
  const double n = static_cast<double>(rec->path().points.size());
  return {std::sqrt(r.pos_mm / n), std::sqrt(r.ang_deg / n)};
}

TEST(PathRecorderTest, WindowFilterReducesNoiseAgainstPlainSamplingOnAStillPose) {
  const Rms sampled = RecordStill(PathFilter::kLastSample, false, 11);
  const Rms mean = RecordStill(PathFilter::kMean, false, 11);
  const Rms robust = RecordStill(PathFilter::kRobustMean, false, 11);
  std::printf("still TOB, Gaussian noise: sampled %.4f mm %.4f deg; mean %.4f mm %.4f deg; robust %.4f mm %.4f deg\n",
              sampled.pos_mm, sampled.ang_deg, mean.pos_mm, mean.ang_deg, robust.pos_mm, robust.ang_deg);
  // Averaging 10 frames divides the noise by about sqrt(10) = 3.2.
  EXPECT_LT(mean.pos_mm, sampled.pos_mm / 2.5);
  EXPECT_LT(mean.ang_deg, sampled.ang_deg / 2.5);
  EXPECT_LT(robust.pos_mm, sampled.pos_mm / 2.3);
  EXPECT_LT(robust.ang_deg, sampled.ang_deg / 2.3);
}

TEST(PathRecorderTest, RobustMeanRejectsGrossOutliersThatThePlainMeanKeeps) {
  const Rms mean = RecordStill(PathFilter::kMean, true, 12);
  const Rms robust = RecordStill(PathFilter::kRobustMean, true, 12);
  std::printf("still TOB with 5%% outliers: mean %.4f mm %.4f deg; robust %.4f mm %.4f deg\n", mean.pos_mm,
              mean.ang_deg, robust.pos_mm, robust.ang_deg);
  EXPECT_LT(robust.pos_mm, 0.5 * mean.pos_mm);
  EXPECT_LT(robust.ang_deg, 0.5 * mean.ang_deg);
  EXPECT_LT(robust.pos_mm, 0.1);
}

TEST(PathRecorderTest, ChordalMeanOfRotationsIsTheirCentre) {
  // Rotations spread symmetrically about R0: their chordal mean is R0.
  const Eigen::Matrix3d R0 = RotationFromEulerZYX(0.3, -0.2, 2.9);
  std::vector<Pose> poses;
  for (const Eigen::Vector3d axis : {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()}) {
    poses.push_back(MakePose(R0 * RotationExp(axis * 0.05), Eigen::Vector3d(1, 0, 0)));
    poses.push_back(MakePose(R0 * RotationExp(-axis * 0.05), Eigen::Vector3d(-1, 0, 0)));
  }
  PathRecorderConfig cfg;
  cfg.filter = PathFilter::kMean;
  std::vector<int> kept;
  const Pose m = CombinePoses(poses, cfg, &kept);
  EXPECT_EQ(kept.size(), 6u);
  EXPECT_LT(RotationAngleBetween(m.rotation(), R0), 1e-12);
  EXPECT_EIGEN_NEAR(m.translation(), Eigen::Vector3d::Zero(), 1e-12);
}

TEST(PlaybackConfigTest, DefaultsAreValidAndInvalidValuesAreNamed) {
  EXPECT_TRUE(PlaybackConfig{}.Validate());
  PlaybackConfig c;
  c.speed_fraction = 1.5;
  c.cycle_ms = 0;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("speed_fraction: 1.5"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("cycle_ms: 0"), std::string::npos) << s.error().message;
  EXPECT_FALSE(PathPlayer::Create(Path{}, PlaybackConfig{}));  // empty path
}

// The trapezium of section 6 (b1 = 451, b2 = 361, h = 45 mm) with turns at the corners.
Path Trapezium() {
  Path p;
  p.of = PathOf::kP;
  const double b1 = 451, b2 = 361, h = 45;
  const Eigen::Vector3d o(100, 1300, 200);
  const std::vector<Eigen::Vector3d> corners = {o, o + Eigen::Vector3d(b1, 0, 0),
                                                o + Eigen::Vector3d(b1 - (b1 - b2) / 2, h, 0),
                                                o + Eigen::Vector3d((b1 - b2) / 2, h, 0), o};
  int idx = 0;
  for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d x = corners[c] + (corners[c + 1] - corners[c]) * (k / 20.0);
      PathPoint q;
      q.index = idx++;
      q.w = {x.x(), x.y(), x.z(), 15.0 * static_cast<double>(c), -0.9, 180.0 - 2.0 * k};
      p.points.push_back(q);
    }
  }
  return p;
}

TEST(PathPlayerTest, PlaybackPassesThroughEveryPointWithinTheLimits) {
  PlaybackConfig cfg;
  cfg.speed_fraction = 1.0;  // at the limits themselves
  cfg.tool_xyz_mm = {0, 30, 300};
  cfg.tool_ypr_deg = {0, 45, 0};
  const Path path = Trapezium();
  const Pose start = ToPose(path.points[0].w) * MakeTranslation(40, -20, 10);
  auto sps = PlanPlayback(path, cfg, start);
  ASSERT_TRUE(sps) << sps.error().ToString();
  const double dt = cfg.cycle_ms * 1e-3;
  const Pose X_F_T = cfg.X_F_T();
  std::size_t next_point = 0;
  EXPECT_EIGEN_NEAR((*sps)[0].X_W_T.matrix(), start.matrix(), 1e-12);
  for (std::size_t i = 0; i < sps->size(); ++i) {
    const SetPoint& s = (*sps)[i];
    EXPECT_EQ(s.cycle, static_cast<int>(i));
    EXPECT_EIGEN_NEAR((s.X_W_F * X_F_T).matrix(), s.X_W_T.matrix(), 1e-9);
    if (i > 0) {
      const SetPoint& a = (*sps)[i - 1];
      EXPECT_LE((s.X_W_T.translation() - a.X_W_T.translation()).norm() / dt, 100.0 + 1e-6) << i;
      EXPECT_LE((s.X_W_F.translation() - a.X_W_F.translation()).norm() / dt, 100.0 + 1e-6) << i;
      EXPECT_LE(RadToDeg(RotationAngleBetween(s.X_W_T.rotation(), a.X_W_T.rotation())) / dt, 60.0 + 1e-6) << i;
    }
    if (s.at_point) {
      ASSERT_LT(next_point, path.points.size());
      EXPECT_EQ(s.index, static_cast<int>(next_point));
      const Pose P = ToPose(path.points[next_point].w);
      EXPECT_EIGEN_NEAR(s.X_W_T.matrix(), P.matrix(), 1e-9) << "point " << next_point;
      ++next_point;
    }
  }
  EXPECT_EQ(next_point, path.points.size()) << "every path point is a set point";
  EXPECT_TRUE(sps->back().at_point);
  // The whole path: 2 x 451 + ... mm at <= 100 mm/s takes at least its length / 100 s.
  double length = 0.0;
  for (std::size_t i = 1; i < path.points.size(); ++i)
    length += (ToPose(path.points[i].w).translation() - ToPose(path.points[i - 1].w).translation()).norm();
  EXPECT_GE(sps->back().time_s, length / 100.0);
}

TEST(PathPlayerTest, SegmentsAreTimedByTheirLengthOrTheirTurn) {
  Path p;
  PathPoint a, b, c;
  b.w = {56.0, 0, 0, 0, 0, 0};     // 56 mm at 50 mm/s (half of 100): 1.12 s = 40 cycles
  c.w = {56.0, 0, 0, 30.0, 0, 0};  // 30 deg at 30 deg/s: 1 s -> 36 cycles (35.7 rounded up)
  p.points = {a, b, c};
  PlaybackConfig cfg;
  cfg.tool_xyz_mm = Eigen::Vector3d::Zero();
  auto player = std::move(PathPlayer::Create(p, cfg)).value();
  EXPECT_EQ(player->total_cycles(), 1 + 40 + 36);
  int n = 0, at = 0;
  while (auto sp = player->Next()) {
    ++n;
    at += sp->at_point ? 1 : 0;
  }
  EXPECT_EQ(n, player->total_cycles());
  EXPECT_EQ(at, 3);
}

TEST(PathErrorsTest, StatisticsOfAKnownSetMatchHandValues) {
  // x errors: +1, -1, +2, 0 -> ME 0.5, MAE 1, MaxE 2, SD sqrt(((0.5)^2+(1.5)^2+(1.5)^2+(0.5)^2)/3) = sqrt(5/3).
  // yaw errors across the +-180 seam: 179 vs -179 is -2 deg, not 358.
  std::vector<StateVector> truth(4), taught(4);
  const double ex[4] = {1, -1, 2, 0};
  for (int i = 0; i < 4; ++i) {
    truth[static_cast<std::size_t>(i)] = {10.0 * i, 5, 5, -179.0, 0, 0};
    taught[static_cast<std::size_t>(i)] = {10.0 * i + ex[i], 5, 5, 179.0, 0, 0};
  }
  auto t = ComputeErrors(taught, truth);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->count, 4);
  EXPECT_DOUBLE_EQ(t->axes[0].me, 0.5);
  EXPECT_DOUBLE_EQ(t->axes[0].mae, 1.0);
  EXPECT_DOUBLE_EQ(t->axes[0].max_e, 2.0);
  EXPECT_NEAR(t->axes[0].sd, std::sqrt(5.0 / 3.0), 1e-12);
  EXPECT_NEAR(t->axes[3].me, -2.0, 1e-12);
  EXPECT_NEAR(t->axes[3].max_e, 2.0, 1e-12);
  EXPECT_NEAR(t->axes[3].sd, 0.0, 1e-12);
  const std::string table = FormatErrorTable(*t, "TABLE 1: Errors (mm, deg)", "P");
  EXPECT_NE(table.find("TABLE 1: Errors (mm, deg)\n"), std::string::npos) << table;
  EXPECT_NE(table.find("x_WP"), std::string::npos) << table;
  EXPECT_NE(table.find("phi_WP"), std::string::npos) << table;
  EXPECT_NE(table.find("\nMaxE         2.0000"), std::string::npos) << table;
  EXPECT_NE(table.find("\nSD           1.2910"), std::string::npos) << table;
  auto bad = ComputeErrors(taught, {});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("taught has 4 vectors and truth 0"), std::string::npos) << bad.error().message;
}

}  // namespace
}  // namespace hpt::path_store
