// The weld job file: a job written and read back keeps its values; bad files are refused naming
// the line and the field's path (edits of a real written file, one fault each); SHA-256 against
// the FIPS 180-2 test vectors.
#include "hpt/seam/weld_job_file.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "hpt/testing/env.h"

namespace hpt::seam {
namespace {

using Eigen::Vector3d;

// A job of an L-shaped seam (two lines, one corner) with a tilted torch, and its file.
WeldJobFile MakeJobFile() {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<TaughtPose> taught;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Vector3d::UnitY()).toRotationMatrix();
  for (int i = 0; i <= 20; ++i) taught.push_back({Vector3d(5.0 * i, 0, 0), R, 0.28 * i});
  for (int i = 1; i <= 12; ++i) taught.push_back({Vector3d(100, 5.0 * i, 0), R, 0.28 * (20 + i)});
  for (auto& t : taught) t.position_mm += Vector3d(noise(rng), noise(rng), noise(rng));
  std::vector<Vector3d> xyz;
  for (const auto& t : taught) xyz.push_back(t.position_mm);
  auto seam = FitSeam(xyz);
  EXPECT_TRUE(seam.has_value());
  WeldJobFile f;
  f.source = {"taught_path.csv", std::string(64, 'a')};
  f.calibration = {{"psvs_rig.yaml", std::string(64, 'b')}, {"hand_eye.yaml", std::string(64, 'c')}};
  auto job = BuildWeldJob(taught, *seam, f.config);
  EXPECT_TRUE(job.has_value());
  f.segments.push_back({0, *job});
  f.segments.push_back({2, *job});
  // Taught segment 1 (too short for a job) lay between two breaks: both follow job segment 0.
  f.breaks.push_back({0, "tob_lost", 9.24, 11.5});
  f.breaks.push_back({0, "reach_limit", 11.9, 12.4});
  f.breaks.push_back({1, "end", 20.0, 20.0});
  return f;
}

TEST(WeldJobFileTest, AWrittenJobReadsBackWithItsValues) {
  const WeldJobFile f = MakeJobFile();
  const std::string text = FormatWeldJob(f);
  auto g = ParseWeldJob(text, "job.json");
  ASSERT_TRUE(g.has_value()) << g.error().message;
  EXPECT_EQ(g->source.file, "taught_path.csv");
  ASSERT_EQ(g->calibration.size(), 2u);
  EXPECT_EQ(g->calibration[1].file, "hand_eye.yaml");
  ASSERT_EQ(g->segments.size(), 2u);
  EXPECT_EQ(g->segments[1].segment, 2);
  ASSERT_EQ(g->breaks.size(), 3u);
  EXPECT_EQ(g->breaks[0].reason, "tob_lost");
  EXPECT_EQ(g->breaks[1].reason, "reach_limit");
  EXPECT_EQ(g->breaks[1].after_segment, 0);
  EXPECT_DOUBLE_EQ(g->breaks[1].end_time_s, 12.4);
  const WeldJob& a = f.segments[0].job;
  const WeldJob& b = g->segments[0].job;
  ASSERT_EQ(a.points.size(), b.points.size());
  ASSERT_EQ(b.seam.primitives.size(), 2u);
  ASSERT_EQ(b.seam.corners.size(), 1u);
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_LT((a.points[i].position_mm - b.points[i].position_mm).norm(), 1e-7);
    EXPECT_NEAR(a.points[i].angles.travel_deg, b.points[i].angles.travel_deg, 1e-7);
    EXPECT_NEAR(a.points[i].speed_mm_s, b.points[i].speed_mm_s, 1e-7);
    EXPECT_LT((a.points[i].R_W_T - b.points[i].R_W_T).norm(), 1e-7);
    EXPECT_LT((a.points[i].position_cov_mm2 - b.points[i].position_cov_mm2).norm(), 1e-12);
  }
  // Written again, the text is the same.
  EXPECT_EQ(FormatWeldJob(*g), text);
}

TEST(WeldJobFileTest, AClosedSeamTaughtFromMidSideReadsBackClosingInsideItsLine) {
  // A rectangle 120 x 60 mm from the middle of its first side, round and back.
  std::vector<TaughtPose> taught;
  const std::vector<Vector3d> c = {{60, 0, 0}, {120, 0, 0}, {120, 60, 0}, {0, 60, 0}, {0, 0, 0}, {57, 0, 0}};
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (std::size_t k = 0; k + 1 < c.size(); ++k) {
    const int n = static_cast<int>(std::ceil((c[k + 1] - c[k]).norm() / 5.0));
    for (int i = 0; i < n + (k + 2 == c.size() ? 1 : 0); ++i) {
      const Vector3d at = c[k] + (c[k + 1] - c[k]) * (static_cast<double>(i) / n);
      taught.push_back({at + Vector3d(noise(rng), noise(rng), noise(rng)), Eigen::Matrix3d::Identity(), 0.28 * static_cast<double>(taught.size())});
    }
  }
  std::vector<Vector3d> xyz;
  for (const auto& t : taught) xyz.push_back(t.position_mm);
  auto seam = FitSeam(xyz);
  ASSERT_TRUE(seam.has_value()) << seam.error().message;
  ASSERT_TRUE(seam->closes_inside_line);
  WeldJobFile f;
  f.source = {"taught_path.csv", std::string(64, 'a')};
  auto job = BuildWeldJob(taught, *seam, f.config);
  ASSERT_TRUE(job.has_value()) << job.error().message;
  f.segments.push_back({0, *job});
  const std::string text = FormatWeldJob(f);
  auto g = ParseWeldJob(text, "job.json");
  ASSERT_TRUE(g.has_value()) << g.error().message;
  EXPECT_TRUE(g->segments[0].job.seam.closes_inside_line);
  EXPECT_NEAR(g->segments[0].job.seam.closing_line_length_mm, seam->closing_line_length_mm, 1e-6);
  EXPECT_NEAR(g->segments[0].job.seam.closing_line_length_sigma_mm, seam->closing_line_length_sigma_mm, 1e-6);
  EXPECT_GT(seam->closing_line_length_mm, 119.0);  // the 120 mm side it started in
  EXPECT_EQ(g->segments[0].job.seam.primitives.size(), 5u);
  EXPECT_EQ(g->segments[0].job.seam.corners.size(), 4u);
  // A file written before the member existed (no closes_inside_line) is a seam that closes at a
  // corner, so these four corners are one too few for its five primitives.
  std::string old = text;
  old.erase(old.find(", \"closes_inside_line\": true"), std::string(", \"closes_inside_line\": true").size());
  auto h = ParseWeldJob(old, "old.json");
  ASSERT_FALSE(h.has_value());
  EXPECT_NE(h.error().message.find("segments[0].corners: 4 corners for 5 primitives of a closed seam, not 5"), std::string::npos)
      << h.error().message;
  // An open seam cannot close inside a line.
  std::string open = text;
  open.replace(open.find("\"closed\": true"), std::string("\"closed\": true").size(), "\"closed\": false");
  auto o = ParseWeldJob(open, "open.json");
  ASSERT_FALSE(o.has_value());
  EXPECT_NE(o.error().message.find("segments[0].closes_inside_line: true for a seam that is not closed"), std::string::npos)
      << o.error().message;
}

// The text with the n-th (0-based) occurrence of `key` given `value` instead, and its line.
std::string Edit(const std::string& text, const std::string& key, int n, const std::string& value, int* line) {
  std::size_t at = 0;
  for (int k = 0; k <= n; ++k) at = text.find("\"" + key + "\": ", k == 0 ? 0 : at + 1);
  EXPECT_NE(at, std::string::npos);
  const std::size_t from = at + key.size() + 4;
  std::size_t to = from;
  int depth = 0;
  while (to < text.size() && (depth > 0 || (text[to] != ',' && text[to] != '}'))) {
    if (text[to] == '[') ++depth;
    if (text[to] == ']') --depth;
    ++to;
  }
  *line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  return text.substr(0, from) + value + text.substr(to);
}

void ExpectRefused(const std::string& text, const std::string& expected) {
  auto g = ParseWeldJob(text, "job.json");
  ASSERT_FALSE(g.has_value()) << "accepted; expected: " << expected;
  EXPECT_NE(g.error().message.find(expected), std::string::npos) << g.error().message << "\nexpected: " << expected;
}

TEST(WeldJobFileTest, BadFilesAreRefusedNamingLineAndField) {
  const std::string text = FormatWeldJob(MakeJobFile());
  int line = 0;
  std::string bad = Edit(text, "speed_mm_s", 5, "99", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": segments[0].points[5].speed_mm_s: 99 is above the travel speed 10");
  // The profile against a lower acceleration limit: the first step from rest is too steep.
  bad = Edit(text, "accel_mm_s2", 0, "1", &line);
  ExpectRefused(bad, ": segments[0].points[1].speed_mm_s: from 0 to ");
  bad = Edit(text, "s_mm", 7, "1", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": segments[0].points[7].s_mm: 1 is before the previous point's");
  bad = Edit(text, "primitive", 2, "5", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": segments[0].points[2].primitive: 5 is not an integer in [0, 1]");
  bad = Edit(text, "position_mm", 4, "[1, 2]", &line);  // the corner's comes first
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": segments[0].points[3].position_mm: an array of 2 is not an array of 3 numbers");
  bad = Edit(text, "tangent", 1, "[1, 1, 0]", &line);
  ExpectRefused(bad, "segments[0].points[1].tangent: is not a unit vector");
  bad = Edit(text, "reason", 0, "\"lunch\"", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": breaks[0].reason: \"lunch\" is not one of");
  bad = Edit(text, "sha256", 0, "\"12ab\"", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": calibration[0].sha256: \"12ab\" is not 64 lowercase hex digits");
  bad = Edit(text, "travel_deg", 0, "\"steep\"", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": segments[0].points[0].travel_deg: \"steep\" is not a number");
  bad = Edit(text, "version", 0, "2", &line);
  ExpectRefused(bad, "job.json:3: version: 2 is not 1");
  bad = Edit(text, "corner", 0, "true, \"colour\": 3", &line);
  ExpectRefused(bad, "job.json:" + std::to_string(line) + ": segments[0].points[0].colour: unknown member");
  // Malformed JSON: line and column.
  std::string cut = text;
  cut.replace(cut.find("\"of\": "), 6, "\"of\" ");
  ExpectRefused(cut, "job.json:4:");
  ExpectRefused(cut, "expected ':' after \"of\"");
  ExpectRefused("{\"format\": \"hpt_weld_job\"", "job.json:1:26: expected ',' or '}' in an object");
  ExpectRefused("[1, 2, 3]", "job.json:1: (document): an array is not an object");
}

TEST(WeldJobFileTest, Sha256OfFilesMatchesTheStandardsTestVectors) {
  const auto dir = testing::MakeTempDir();
  const auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir / name, std::ios::binary) << bytes;
    return dir / name;
  };
  // FIPS 180-2, appendix B.1 and B.2, and the empty message.
  auto abc = Sha256OfFile(write("abc", "abc"));
  ASSERT_TRUE(abc.has_value());
  EXPECT_EQ(*abc, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  auto two = Sha256OfFile(write("two", "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"));
  EXPECT_EQ(*two, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(*Sha256OfFile(write("empty", "")), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // A file larger than the read buffer: a million 'a' (FIPS 180-2 B.3).
  EXPECT_EQ(*Sha256OfFile(write("million", std::string(1000000, 'a'))),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  auto missing = Sha256OfFile(dir / "nope.yaml");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("nope.yaml"), std::string::npos);
}

}  // namespace
}  // namespace hpt::seam
