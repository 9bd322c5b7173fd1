#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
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
  // The old single-segment format (10 columns): its errors still name line, field and value.
  const std::string header = std::string(kCsvHeaderV1) + "\n";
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

// A path of three segments: a link_lost break before point 2, a reach_limit one before point 4,
// the end after point 4.
Path SegmentedPath() {
  Path p = SamplePath();
  p.origin_ns = 1234567890123;
  p.breaks.push_back({2, BreakReason::kLinkLost, 0.5, 2.75});
  p.breaks.push_back({4, BreakReason::kReachLimit, 2.9, 3.1});
  p.breaks.push_back({5, BreakReason::kEnd, 3.3, 3.3});
  AssignSegments(&p);
  return p;
}

void ExpectSameBreaks(const Path& a, const Path& b) {
  ASSERT_EQ(a.breaks.size(), b.breaks.size());
  for (std::size_t i = 0; i < a.breaks.size(); ++i) {
    EXPECT_EQ(a.breaks[i].before_index, b.breaks[i].before_index) << i;
    EXPECT_EQ(a.breaks[i].reason, b.breaks[i].reason) << i;
    EXPECT_NEAR(a.breaks[i].start_time_s, b.breaks[i].start_time_s, 5e-7) << i;
    EXPECT_NEAR(a.breaks[i].end_time_s, b.breaks[i].end_time_s, 5e-7) << i;
  }
  EXPECT_EQ(a.origin_ns, b.origin_ns);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) EXPECT_EQ(a.points[i].segment, b.points[i].segment) << i;
}

TEST(PathFileTest, BreaksAndSegmentsRoundTripThroughBothFormats) {
  const Path p = SegmentedPath();
  EXPECT_EQ(SegmentCount(p), 3);
  EXPECT_EQ(p.points[4].segment, 2);
  EXPECT_EQ(p.points[1].segment, 0);
  EXPECT_EQ(p.points[2].segment, 1);
  const auto dir = hpt::testing::MakeTempDir();
  ASSERT_TRUE(WritePathCsv(dir / "p.csv", p));
  ASSERT_TRUE(WritePathText(dir / "p.txt", p));
  auto csv = ReadPathCsv(dir / "p.csv");
  ASSERT_TRUE(csv) << csv.error().ToString();
  ExpectSameBreaks(p, *csv);
  auto txt = ReadPathText(dir / "p.txt");
  ASSERT_TRUE(txt) << txt.error().ToString();
  ExpectSameBreaks(p, *txt);
  // The break lies where it happened, as a comment row the paper's readers skip.
  const std::string text = FormatPathText(p);
  EXPECT_EQ(text.substr(0, text.find('\n')), "# origin_ns 1234567890123");
  EXPECT_NE(text.find("-5.035000\n# break link_lost 0.500000 2.750000\n167.746912"), std::string::npos) << text;
  EXPECT_NE(text.find("\n# break reach_limit 2.900000 3.100000\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\n# break end 3.300000 3.300000\n"), std::string::npos) << text;
  const std::string table = FormatPathCsv(p);
  // (the row of vector 1 ends with its segment and its unknown covariance, all zero)
  EXPECT_NE(table.find(",2,9,0,"), std::string::npos) << table;
  EXPECT_NE(table.find(",0\n#break,link_lost,0.500000,2.750000\n2,"), std::string::npos) << table;
  // Without breaks or origin the text file is the paper's plain list.
  EXPECT_EQ(FormatPathText(SamplePath()).find('#'), std::string::npos);
}

TEST(PathFileTest, OldSingleListFilesStillReadAsOneSegment) {
  // Files written before segments existed: the old CSV header and the plain text list.
  const auto dir = hpt::testing::MakeTempDir();
  {
    std::ofstream(dir / "old.csv") << "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used\n"
                                   << "0,0.126000,147.5,1378.5,448,-2.598,-0.883,-4.535,3,10\n"
                                   << "1,0.406000,157.6,1375.2,448,-1.598,-0.883,-5.035,3,10\n";
    std::ofstream(dir / "old.txt") << "147.5 1378.5 448 -2.598 -0.883 -4.535\n157.6 1375.2 448 -1.598 -0.883 -5.035\n";
  }
  auto csv = ReadPathCsv(dir / "old.csv");
  ASSERT_TRUE(csv) << csv.error().ToString();
  auto txt = ReadPathText(dir / "old.txt");
  ASSERT_TRUE(txt) << txt.error().ToString();
  for (const Path* p : {&*csv, &*txt}) {
    ASSERT_EQ(p->points.size(), 2u);
    EXPECT_TRUE(p->breaks.empty());
    EXPECT_EQ(p->origin_ns, 0);
    EXPECT_EQ(SegmentCount(*p), 1);
    EXPECT_EQ(p->points[1].segment, 0);
    EXPECT_NEAR(p->points[1].w.x_mm, 157.6, 1e-9);
  }
  EXPECT_EQ(csv->points[1].frames_used, 10);
}

TEST(PathFileTest, MalformedBreaksNameTheFileLineFieldAndValue) {
  const std::string header = std::string(kCsvHeaderV2) + "\n";
  const std::string good = "0,0.1,1,2,3,4,5,6,3,10,0\n";
  struct Case {
    std::string text;
    const char* needle;
  };
  const Case csv_cases[] = {
      {"#break,lunch,1,2\n", "b.csv:3: reason: 'lunch' is not one of link_lost, tob_lost, operator_stop, end, reach_limit"},
      {"#break,link_lost,2,1\n", "b.csv:3: end_time_s: '1' is before start_time_s '2'"},
      {"#break,link_lost,x,3\n", "b.csv:3: start_time_s: 'x' is not a number"},
      {"#break,link_lost,1\n", "b.csv:3: expected '#break,<reason>,<start_time_s>,<end_time_s>', got 3 fields"},
      {"#pause,1\n", "b.csv:3: row 'pause': expected '#break' or '#origin_ns'"},
      {"#origin_ns,-5\n", "b.csv:3: origin_ns: '-5' is not an integer >= 0"},
      {"1,0.2,1,2,3,4,5,6,3,10,1\n", "b.csv:3: segment: 1 differs from the 0 the '#break' rows above give"},
      {"1,0.2,1,2,3,4,5,6,3,10\n", "b.csv:3: expected 11 comma-separated fields, got 10"},
  };
  for (const Case& c : csv_cases) {
    auto r = ParsePathCsv(header + good + c.text, "b.csv");
    ASSERT_FALSE(r) << c.text;
    EXPECT_EQ(r.error().code, ErrorCode::kProtocolError);
    EXPECT_NE(r.error().message.find(c.needle), std::string::npos) << r.error().message;
  }
  auto txt = ParsePathText("1 2 3 4 5 6\n# break tob_lost 1.0\n", "b.txt");
  ASSERT_FALSE(txt);
  EXPECT_NE(txt.error().message.find("b.txt:2: expected '# break <reason> <start_time_s> <end_time_s>'"),
            std::string::npos)
      << txt.error().message;
  txt = ParsePathText("1 2 3 4 5 6\n# break stopped 1 2\n", "b.txt");
  ASSERT_FALSE(txt);
  EXPECT_NE(txt.error().message.find("b.txt:2: reason: 'stopped'"), std::string::npos) << txt.error().message;
  // Other comments are skipped.
  auto commented = ParsePathText("# taught on the bench\n1 2 3 4 5 6\n", "c.txt");
  ASSERT_TRUE(commented) << commented.error().ToString();
  EXPECT_EQ(commented->points.size(), 1u);
}

TEST(PathRecorderConfigTest, DefaultsAreValidAndInvalidValuesAreNamed) {
  EXPECT_TRUE(PathRecorderConfig{}.Validate());
  EXPECT_EQ(PathRecorderConfig{}.recording_delay_cycles, 10);
  PathRecorderConfig c;
  c.recording_delay_cycles = 0;
  c.outlier_sigma = -1;
  c.max_cycle_gap_ms = 0;
  c.tob_lost_break_cycles = 0;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("max_cycle_gap_ms: 0"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("tob_lost_break_cycles: 0"), std::string::npos) << s.error().message;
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

// The TOB moving along x at 25 mm/s (the demo's operator) from `origin`, seen at cycle time t.
std::optional<TobSample> MovingAt(TimeNs t, TimeNs origin = 0) {
  return SampleAt(t, MakePose(RotationFromEulerZYX(0.1, 0.2, 3.0), Eigen::Vector3d(25.0 * NsToSeconds(t - origin), 0, 0)));
}

// The largest distance between consecutive vectors of one segment, mm.
double MaxStepInASegment(const Path& p) {
  const std::vector<double> steps = StepsWithinSegments(p);
  return steps.empty() ? 0.0 : *std::max_element(steps.begin(), steps.end());
}

TEST(PathRecorderTest, AGapInTheStatesBreaksThePathWithItsTimesAndResumesInANewSegment) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  const TimeNs t0 = 5'000'000'000;  // the stamps' clock: any origin
  // 25 cycles, then nothing for 2 s (the link is down: no robot state, no image), then 40 cycles.
  for (int n = 0; n < 25; ++n) rec->AddCycle(t0 + n * kCycleNs, MovingAt(t0 + n * kCycleNs, t0));
  const TimeNs last_before = t0 + 24 * kCycleNs;
  const TimeNs first_after = last_before + 2 * kNsPerSecond;
  for (int n = 0; n < 40; ++n) rec->AddCycle(first_after + n * kCycleNs, MovingAt(first_after + n * kCycleNs, t0));
  const Path& p = rec->path();
  EXPECT_EQ(p.origin_ns, t0);
  ASSERT_EQ(p.breaks.size(), 1u);
  const PathBreak& b = p.breaks[0];
  EXPECT_EQ(b.reason, BreakReason::kLinkLost);
  EXPECT_NEAR(b.start_time_s, NsToSeconds(last_before - t0), 1e-9);
  EXPECT_NEAR(b.end_time_s, NsToSeconds(first_after - t0), 1e-9);
  // Cycles 0-19 made two vectors, the window of cycles 20-24 closed at the break a third; the
  // new segment starts a fresh window with the cycle after the gap: 4 vectors.
  ASSERT_EQ(p.points.size(), 7u);
  EXPECT_EQ(b.before_index, 3);
  EXPECT_EQ(p.points[2].frames_used, 5);
  EXPECT_EQ(p.points[2].segment, 0);
  EXPECT_EQ(p.points[3].segment, 1);
  EXPECT_EQ(p.points[6].segment, 1);
  EXPECT_GE(p.points[3].time_s, b.end_time_s);
  EXPECT_LE(p.points[2].time_s, b.start_time_s);
  EXPECT_EQ(SegmentCount(p), 2);
  // No hole inside a segment: 10 cycles at 25 mm/s are 7 mm (the partial window's vector is closer).
  EXPECT_LE(MaxStepInASegment(p), 7.0 + 1e-6);
  // Without the break, the hole would have been 2 s of the operator's motion: 57 mm.
  EXPECT_GT(std::hypot(p.points[3].w.x_mm - p.points[2].w.x_mm, p.points[3].w.y_mm - p.points[2].w.y_mm), 50.0);
}

TEST(PathRecorderTest, ABreakHeldByTheSessionEndsOnlyWhenItSaysAndKeepsItsReason) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  for (int n = 0; n < 20; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  rec->BeginBreak(BreakReason::kLinkLost);
  EXPECT_TRUE(rec->in_break());
  // Cycles while the break is held (the servo re-acquiring) are not recorded, gap or not.
  for (int n = 20; n < 60; ++n) rec->AddCycle(n * kCycleNs + (n >= 30 ? 3 * kNsPerSecond : 0), MovingAt(n * kCycleNs));
  EXPECT_EQ(rec->path().points.size(), 2u);
  rec->EndBreak();
  const TimeNs resume = 60 * kCycleNs + 3 * kNsPerSecond;
  for (int n = 0; n < 20; ++n) rec->AddCycle(resume + n * kCycleNs, MovingAt(resume + n * kCycleNs));
  const Path& p = rec->path();
  ASSERT_EQ(p.breaks.size(), 1u) << "one gap, one break";
  EXPECT_EQ(p.breaks[0].reason, BreakReason::kLinkLost);
  EXPECT_NEAR(p.breaks[0].start_time_s, 19 * 0.028, 1e-9);
  EXPECT_NEAR(p.breaks[0].end_time_s, NsToSeconds(resume), 1e-9);
  ASSERT_EQ(p.points.size(), 4u);
  EXPECT_EQ(p.points[2].segment, 1);
  // The session ends: a last break (end) after the last vector; its end is how long it waited.
  rec->Finish(BreakReason::kEnd, 0.5);
  ASSERT_EQ(p.breaks.size(), 2u);
  EXPECT_EQ(p.breaks[1].reason, BreakReason::kEnd);
  EXPECT_EQ(p.breaks[1].before_index, 4);
  EXPECT_NEAR(p.breaks[1].end_time_s - p.breaks[1].start_time_s, 0.5, 1e-12);
  EXPECT_EQ(SegmentCount(p), 2);
}

TEST(PathRecorderTest, ALinkLostForGoodEndsThePathInThatBreak) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  for (int n = 0; n < 30; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  rec->BeginBreak(BreakReason::kLinkLost);
  rec->Finish(BreakReason::kEnd, 5.0);  // the session waited 5 s, then ended
  const Path& p = rec->path();
  ASSERT_EQ(p.breaks.size(), 1u);
  EXPECT_EQ(p.breaks[0].reason, BreakReason::kLinkLost);
  EXPECT_EQ(p.breaks[0].before_index, 3);
  EXPECT_NEAR(p.breaks[0].end_time_s, 29 * 0.028 + 5.0, 1e-9);
}

TEST(PathRecorderTest, ALostTobBreaksThePathUntilItIsSeenAgain) {
  PathRecorderConfig cfg;
  cfg.tob_lost_break_cycles = 5;
  auto rec = std::move(PathRecorder::Create(cfg)).value();
  for (int n = 0; n < 23; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  // Unseen for 12 cycles (the states keep coming: no link gap), then seen again.
  for (int n = 23; n < 35; ++n) rec->AddCycle(n * kCycleNs, std::nullopt);
  for (int n = 35; n < 55; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  const Path& p = rec->path();
  ASSERT_EQ(p.breaks.size(), 1u);
  EXPECT_EQ(p.breaks[0].reason, BreakReason::kTobLost);
  EXPECT_NEAR(p.breaks[0].start_time_s, 22 * 0.028, 1e-9);  // the last cycle with a frame
  EXPECT_NEAR(p.breaks[0].end_time_s, 35 * 0.028, 1e-9);    // the first one again
  // 0-19: 2 vectors; 20-22 closed at the break: 1; 35-54: 2.
  ASSERT_EQ(p.points.size(), 5u);
  EXPECT_EQ(p.breaks[0].before_index, 3);
  EXPECT_EQ(p.points[3].segment, 1);
  EXPECT_LE(MaxStepInASegment(p), 7.0 + 1e-6);
  // A short loss (fewer cycles than the threshold) is no break.
  auto rec2 = std::move(PathRecorder::Create(cfg)).value();
  for (int n = 0; n < 40; ++n) rec2->AddCycle(n * kCycleNs, n % 10 < 4 ? std::nullopt : MovingAt(n * kCycleNs));
  EXPECT_TRUE(rec2->path().breaks.empty());
}

TEST(PathRecorderTest, TheOperatorsStopBreaksThePathUntilRecordingIsOnAgain) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  for (int n = 0; n < 25; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  rec->BeginBreak(BreakReason::kOperatorStop);  // "Save Robot Path Positions" off
  for (int n = 25; n < 60; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  EXPECT_EQ(rec->path().points.size(), 3u) << "nothing recorded while stopped";
  rec->EndBreak(BreakReason::kOperatorStop);
  for (int n = 60; n < 80; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  const Path& p = rec->path();
  ASSERT_EQ(p.breaks.size(), 1u);
  EXPECT_EQ(p.breaks[0].reason, BreakReason::kOperatorStop);
  EXPECT_EQ(p.breaks[0].before_index, 3);
  EXPECT_NEAR(p.breaks[0].start_time_s, 24 * 0.028, 1e-9);
  EXPECT_NEAR(p.breaks[0].end_time_s, 60 * 0.028, 1e-9);
  ASSERT_EQ(p.points.size(), 5u);
  EXPECT_EQ(p.points[3].segment, 1);
  EXPECT_EQ(rec->open_break(), -1);
}

TEST(PathRecorderTest, TheArmAtItsLimitForSeveralCyclesBreaksThePathWithReachLimit) {
  PathRecorderConfig cfg;
  cfg.reach_limit_break_cycles = 5;
  auto rec = std::move(PathRecorder::Create(cfg)).value();
  int n = 0;
  const auto cycle = [&](bool limit) {
    rec->RobotLimit(limit);
    rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
    ++n;
  };
  for (int k = 0; k < 20; ++k) cycle(false);
  // Four clamped cycles in a row are no break.
  for (int k = 0; k < 4; ++k) cycle(true);
  cycle(false);
  EXPECT_TRUE(rec->path().breaks.empty());
  // Twelve are: the break opens at the fifth, and the first cycle without the flag ends it.
  for (int k = 0; k < 12; ++k) cycle(true);  // cycles 25-36; the fifth is cycle 29
  EXPECT_TRUE(rec->in_break());
  EXPECT_EQ(rec->open_break(), 0);
  for (int k = 0; k < 30; ++k) cycle(false);  // cycles 37-66: cycle 37 resumes
  const Path& p = rec->path();
  ASSERT_EQ(p.breaks.size(), 1u);
  EXPECT_EQ(p.breaks[0].reason, BreakReason::kReachLimit);
  EXPECT_NEAR(p.breaks[0].start_time_s, 28 * 0.028, 1e-9);  // the last cycle recorded before it
  EXPECT_NEAR(p.breaks[0].end_time_s, 37 * 0.028, 1e-9);
  // 0-19: 2 vectors, 20-28 closed at the break: 1; 37-66: 3.
  ASSERT_EQ(p.points.size(), 6u);
  EXPECT_EQ(p.breaks[0].before_index, 3);
  EXPECT_EQ(p.points[3].segment, 1);
  EXPECT_EQ(BreakReasonName(BreakReason::kReachLimit), "reach_limit");
}

TEST(PathRecorderTest, ABreakHeldForTwoReasonsResumesOnlyWhenBothHaveEnded) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  for (int n = 0; n < 20; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  rec->BeginBreak(BreakReason::kLinkLost);
  rec->BeginBreak(BreakReason::kOperatorStop);  // the operator stops while the link is down
  for (int n = 20; n < 30; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  rec->EndBreak(BreakReason::kLinkLost);  // the link is back, the operator has not resumed
  for (int n = 30; n < 40; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  EXPECT_TRUE(rec->in_break());
  EXPECT_EQ(rec->path().points.size(), 2u);
  rec->EndBreak(BreakReason::kOperatorStop);
  for (int n = 40; n < 60; ++n) rec->AddCycle(n * kCycleNs, MovingAt(n * kCycleNs));
  const Path& p = rec->path();
  ASSERT_EQ(p.breaks.size(), 1u) << "one gap, one break";
  EXPECT_EQ(p.breaks[0].reason, BreakReason::kLinkLost) << "the reason it opened with";
  EXPECT_NEAR(p.breaks[0].end_time_s, 40 * 0.028, 1e-9);
  EXPECT_EQ(p.points.size(), 4u);
  // A finished path has no open break.
  rec->Finish(BreakReason::kEnd);
  EXPECT_EQ(rec->open_break(), -1);
  EXPECT_EQ(p.breaks.back().reason, BreakReason::kEnd);
}

TEST(PathRecorderTest, NoBreakIsRecordedBeforeTheFirstVector) {
  auto rec = std::move(PathRecorder::Create(PathRecorderConfig{})).value();
  for (int n = 0; n < 30; ++n) rec->AddCycle(n * kCycleNs, std::nullopt);  // not seen yet
  rec->AddCycle(30 * kCycleNs + kNsPerSecond, std::nullopt);                    // and a gap
  for (int n = 0; n < 10; ++n) rec->AddCycle(2 * kNsPerSecond + n * kCycleNs, MovingAt(2 * kNsPerSecond + n * kCycleNs));
  EXPECT_TRUE(rec->path().breaks.empty());
  ASSERT_EQ(rec->path().points.size(), 1u);
  EXPECT_EQ(rec->path().points[0].segment, 0);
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

// A weld job's times (follow_path_times): each point is due at its time from the segment's
// first point, rounded to a cycle; where the limits need longer, the next move catches up.
TEST(PathPlayerTest, FollowingThePathsTimesKeepsThemWhereTheLimitsAllow) {
  Path p;
  PathPoint a, b, c, d;
  b.w = {10.0, 0, 0, 0, 0, 0};  // 10 mm: 0.2 s at 50 mm/s, 8 cycles (7.1 rounded up)
  c.w = {20.0, 0, 0, 0, 0, 0};
  d.w = {30.0, 0, 0, 0, 0, 0};
  a.time_s = 0.0;
  b.time_s = 1.0;   // due at cycle 36 (35.7): slower than the limits, the path's time wins
  c.time_s = 1.05;  // due at 38: the limits need 8 cycles, so 44
  d.time_s = 2.0;   // due at 71 (71.4): caught up
  p.points = {a, b, c, d};
  PlaybackConfig cfg;
  cfg.tool_xyz_mm = Eigen::Vector3d::Zero();
  EXPECT_EQ(std::move(PathPlayer::Create(p, cfg)).value()->total_cycles(), 1 + 8 + 8 + 8) << "the limits alone";
  cfg.follow_path_times = true;
  auto sps = PlanPlayback(p, cfg);
  ASSERT_TRUE(sps) << sps.error().ToString();
  std::vector<int> at;
  for (const SetPoint& s : *sps) {
    if (s.at_point) at.push_back(s.cycle);
  }
  EXPECT_EQ(at, (std::vector<int>{0, 36, 44, 71}));
}

TEST(PathPlayerTest, MovesBetweenSegmentsAreTransitsWithHoldsAndNeverWelds) {
  // Two segments along x (points 0-2 and 3-4), a break between them 100 mm away.
  Path p;
  for (int i = 0; i < 5; ++i) {
    PathPoint q;
    q.index = i;
    q.w = {i < 3 ? 14.0 * i : 100.0 + 14.0 * i, 0, 0, 0, 0, 0};
    p.points.push_back(q);
  }
  p.breaks.push_back({3, BreakReason::kTobLost, 1.0, 2.0});
  p.breaks.push_back({5, BreakReason::kEnd, 3.0, 3.0});
  AssignSegments(&p);
  PlaybackConfig cfg;
  cfg.tool_xyz_mm = Eigen::Vector3d::Zero();
  cfg.hold_cycles = 4;
  const Pose start = MakeTranslation(0, 50, 0);  // 50 mm from the first point
  auto player = std::move(PathPlayer::Create(p, cfg, start)).value();
  // 14 mm at 50 mm/s: 10 cycles per weld step; the transit from point 2 to 3: 114 mm, 82 cycles;
  // the approach: 50 mm, 36 cycles.
  EXPECT_EQ(player->total_cycles(), 1 + 36 + 2 * 10 + 4 + 82 + 4 + 10);
  EXPECT_EQ(player->transit_cycles(), 1 + 36 + 82);
  EXPECT_EQ(player->hold_cycles(), 8);
  std::vector<SetPoint> sps;
  while (auto sp = player->Next()) sps.push_back(*sp);
  ASSERT_EQ(static_cast<int>(sps.size()), player->total_cycles());
  int welds = 0, transits = 0, holds = 0, at = 0;
  for (std::size_t i = 0; i < sps.size(); ++i) {
    const SetPoint& s = sps[i];
    welds += s.move == Move::kWeld;
    transits += s.move == Move::kTransit;
    holds += s.move == Move::kHold;
    at += s.at_point;
    // No weld ever leaves one segment for another: a weld move's both ends are in its segment.
    if (s.move == Move::kWeld && i > 0) {
      EXPECT_EQ(sps[i - 1].segment, s.segment) << "cycle " << i;
      // Only the approach from the start pose welds on at once; a transit between segments ends in a hold.
      if (s.segment > 0) {
        EXPECT_NE(sps[i - 1].move, Move::kTransit) << "cycle " << i << ": a transit ends in a hold first";
      }
    }
    // Holds rest exactly at a point.
    if (s.move == Move::kHold) {
      EXPECT_EIGEN_NEAR(s.X_W_T.matrix(), ToPose(p.points[static_cast<std::size_t>(s.index)].w).matrix(), 1e-12);
    }
    // The set points of the gap between points 2 and 3 (x in (28, 142)) are transits only.
    const double x = s.X_W_T.translation().x();
    if (x > 28.0 + 1e-9 && x < 142.0 - 1e-9) {
      EXPECT_EQ(s.move, Move::kTransit) << "cycle " << i << " x " << x;
    }
  }
  EXPECT_EQ(welds, 30);
  EXPECT_EQ(transits, 1 + 36 + 82);
  EXPECT_EQ(holds, 8);
  EXPECT_EQ(at, 5) << "every point reached once";
  EXPECT_EQ(sps.front().move, Move::kTransit);  // the start pose
  // The sequence: approach, weld segment 0, hold at point 2, transit, hold at point 3, weld.
  std::vector<std::pair<Move, int>> runs;
  for (const SetPoint& s : sps) {
    if (runs.empty() || runs.back() != std::make_pair(s.move, s.segment)) runs.emplace_back(s.move, s.segment);
  }
  const std::vector<std::pair<Move, int>> want = {{Move::kTransit, 0}, {Move::kWeld, 0}, {Move::kHold, 0},
                                                  {Move::kTransit, 1}, {Move::kHold, 1}, {Move::kWeld, 1}};
  EXPECT_EQ(runs, want);
  EXPECT_EQ(sps[1 + 36 + 20].index, 2);          // the first hold at the segment's end
  EXPECT_EQ(sps[1 + 36 + 20 + 4 + 82].index, 3);  // the hold at the next segment's start
  // Without holds the transit is all that separates the segments.
  cfg.hold_cycles = 0;
  auto bare = std::move(PathPlayer::Create(p, cfg)).value();
  EXPECT_EQ(bare->total_cycles(), 1 + 2 * 10 + 82 + 10);
  EXPECT_EQ(bare->hold_cycles(), 0);
  EXPECT_EQ(bare->transit_cycles(), 82);
  // The TOB seen again where it was lost: the next segment's first point is still reached as a
  // set point of its own.
  Path same = p;
  same.points[3].w = same.points[2].w;
  auto again = std::move(PathPlayer::Create(same, cfg)).value();
  int reached = 0;
  while (auto sp = again->Next()) reached += sp->at_point;
  EXPECT_EQ(reached, 5);
  EXPECT_EQ(again->transit_cycles(), 1);
  cfg.hold_cycles = -1;
  EXPECT_FALSE(cfg.Validate());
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
