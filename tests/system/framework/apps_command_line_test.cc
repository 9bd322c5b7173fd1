// Every app's command line, run as the real binaries: a bad command line (an unknown option, an
// out-of-range value) exits 2 with a message naming the option; --help exits 0. And the checks
// of input that apps make before they run: hpt_path_tool's angle bounds, hpt_vision_offline's
// bad image files and position-only rows.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

namespace fs = std::filesystem;
using std::chrono::seconds;

struct BadLine {
  std::string app;                 // hpt_<app>
  std::vector<std::string> base;   // the rest of a command line that parses
  std::vector<std::string> bad;    // appended: what must make it exit 2
  std::string named;               // what the message must name
};

// One row per app (hpt_demo's own test holds it to the same).
std::vector<BadLine> BadLines() {
  const std::vector<std::string> vision{"--input", "in", "--calibration", "cal.yaml", "--output", "out.csv"};
  return {
      {"alter_adapter", {"--no-dds"}, {"--command-wait-ms", "-5"}, "--command-wait-ms"},
      {"alter_adapter", {"--no-dds"}, {"--duration-s", "-1"}, "--duration-s"},
      {"alter_adapter", {"--no-dds"}, {"--rt-priority", "-3"}, "--rt-priority"},
      {"alter_adapter", {"--no-dds"}, {"--no-such-option"}, "--no-such-option"},
      {"puma_sim", {"--no-dds"}, {"--duration-s", "-1"}, "--duration-s"},
      {"puma_sim", {"--no-dds"}, {"--cpu", "-7"}, "--cpu"},
      {"puma_sim", {"--no-dds"}, {"--no-such-option"}, "--no-such-option"},
      {"path_tool", {"compare", "a.csv", "b.csv"}, {"--no-such-option"}, "--no-such-option"},
      {"path_tool", {"play", "a.csv"}, {"--speed-fraction"}, "--speed-fraction"},
      {"path_tool", {"fit", "a.csv"}, {"--tolerance-mm", "-1"}, "--tolerance-mm"},
      {"mcap_tool", {"info", "x.mcap"}, {"--no-such-option"}, "--no-such-option"},
      {"mcap_tool", {"info", "x.mcap"}, {"extra.mcap"}, "extra.mcap"},
      {"record", {}, {"--status-period-s", "-5"}, "--status-period-s"},
      {"record", {}, {"--rotate-s", "-1"}, "--rotate-s"},
      {"record", {}, {"--no-such-option"}, "--no-such-option"},
      {"replay", {"x.mcap"}, {"--wait-s", "-5"}, "--wait-s"},
      {"replay", {"x.mcap"}, {"--rate", "-2"}, "--rate"},
      {"replay", {"x.mcap"}, {"--wait-for-readers", "-1"}, "--wait-for-readers"},
      {"replay", {"x.mcap"}, {"--no-such-option"}, "--no-such-option"},
      {"world", {"--config", "x.yaml"}, {"--rt-priority", "100"}, "--rt-priority"},
      {"world", {"--config", "x.yaml"}, {"--no-such-option"}, "--no-such-option"},
      {"client", {"--config", "x.yaml"}, {"--rt-priority", "100"}, "--rt-priority"},
      {"client", {"--config", "x.yaml"}, {"--no-such-option"}, "--no-such-option"},
      {"launch", {"x.yaml"}, {"--no-such-option"}, "--no-such-option"},
      {"frame_check", {}, {"--rate", "0"}, "--rate"},
      {"frame_check", {}, {"--domain", "-4"}, "--domain"},
      {"frame_check", {}, {"--no-such-option"}, "--no-such-option"},
      {"vision_offline", vision, {"--rate-hz", "-1"}, "--rate-hz"},
      {"vision_offline", vision, {"--no-such-option"}, "--no-such-option"},
      {"lockstep", {"--recording", "x.mcap"}, {"--no-such-option"}, "--no-such-option"},
      {"lockstep", {"stationary"}, {"--no-such-option"}, "--no-such-option"},
      {"calibrate_camera", {}, {"--no-such-option"}, "--no-such-option"},
      {"calibrate_hand_eye", {}, {"--no-such-option"}, "--no-such-option"},
      {"calibrate_pivot", {}, {"--no-such-option"}, "--no-such-option"},
      {"calibrate_psvs", {}, {"--no-such-option"}, "--no-such-option"},
  };
}

testing::ProcessResult RunApp(const std::string& app, const std::vector<std::string>& args) {
  std::vector<std::string> argv{testing::AppPath(app)};
  argv.insert(argv.end(), args.begin(), args.end());
  return testing::RunProcess(argv, seconds(60));
}

std::string Joined(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += " " + a;
  return s;
}

TEST(AppsCommandLineTest, EveryAppExitsTwoOnABadCommandLineNamingTheOption) {
  for (const BadLine& b : BadLines()) {
    std::vector<std::string> args = b.base;
    args.insert(args.end(), b.bad.begin(), b.bad.end());
    const auto r = RunApp(b.app, args);
    const std::string what = "hpt_" + b.app + Joined(args) + ":\n" + r.output;
    EXPECT_EQ(r.exit_code, 2) << what;
    EXPECT_NE(r.output.find(b.named), std::string::npos) << "the message names " << b.named << ": " << what;
    if (b.bad.size() == 2) {
      EXPECT_NE(r.output.find(b.bad[1]), std::string::npos) << "the message names the value: " << what;
    }
  }
}

TEST(AppsCommandLineTest, HelpExitsZeroInEveryApp) {
  for (const std::string app : {"alter_adapter", "puma_sim", "path_tool", "mcap_tool", "record", "replay", "world", "client",
                                "launch", "frame_check", "vision_offline", "lockstep", "calibrate_camera",
                                "calibrate_hand_eye", "calibrate_pivot", "calibrate_psvs"}) {
    const auto r = RunApp(app, {"--help"});
    EXPECT_EQ(r.exit_code, 0) << "hpt_" << app << " --help:\n" << r.output;
    EXPECT_NE(r.output.find("--"), std::string::npos) << "hpt_" << app << " --help lists options:\n" << r.output;
  }
}

// A CSV path file of one row (path.h's format).
void WriteCsvRow(const fs::path& file, const std::string& angles) {
  std::ofstream(file) << "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used\n"
                      << "0,0.000000,1.000000,2.000000,3.000000," << angles << ",3,1\n";
}

TEST(PathToolTest, AnglesOutsidePlusMinus360AreRejectedWithTheLineAndField) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path truth = dir / "truth.csv";
  WriteCsvRow(truth, "30.000000,0.000000,0.000000");
  // 7200 and 1e300 are 0 modulo 360 from the truth: compared, they would pass for no error.
  std::ofstream(dir / "yaw.txt") << "1 2 3 30 0 0\n1 2 3 7200 0 0\n";
  WriteCsvRow(dir / "roll.csv", "30.000000,0.000000,1e300");
  std::ofstream(dir / "ok.txt") << "1 2 3 360 -360 0\n";

  auto r = RunApp("path_tool", {"compare", (dir / "yaw.txt").string(), truth.string()});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("yaw.txt:2: yaw_deg: '7200' is outside [-360, 360] deg"), std::string::npos) << r.output;

  r = RunApp("path_tool", {"compare", (dir / "roll.csv").string(), truth.string()});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("roll.csv:2: roll_deg: '1e300' is outside [-360, 360] deg"), std::string::npos) << r.output;

  r = RunApp("path_tool", {"export", (dir / "ok.txt").string(), (dir / "ok.csv").string()});
  EXPECT_EQ(r.exit_code, 0) << "+-360 itself is a valid angle: " << r.output;
}

TEST(PathToolTest, FitFindsTheTrapeziumsFourSidesAndCornersInAPlainTextPath) {
  const fs::path dir = testing::MakeTempDir();
  // The paper's trapezium (b1 451, b2 361, h 45 mm), a vector every 5 mm, as the plain text file.
  const double v[5][2] = {{0, 0}, {451, 0}, {406, 45}, {45, 45}, {0, 0}};
  {
    std::ofstream out(dir / "trapezium.txt");
    for (int side = 0; side < 4; ++side) {
      const double dx = v[side + 1][0] - v[side][0], dy = v[side + 1][1] - v[side][1];
      const int n = static_cast<int>(std::ceil(std::hypot(dx, dy) / 5.0));
      for (int i = 0; i < n; ++i) out << v[side][0] + dx * i / n << " " << v[side][1] + dy * i / n << " 100 0 0 0\n";
    }
    out << "0 0 100 0 0 0\n";
  }
  auto r = RunApp("path_tool", {"fit", (dir / "trapezium.txt").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("closed, 4 primitives within 0.300 mm"), std::string::npos) << r.output;
  for (const char* side : {"length 451.000", "length 63.640", "length 361.000"}) {
    EXPECT_NE(r.output.find(side), std::string::npos) << side << " in\n" << r.output;
  }
  EXPECT_NE(r.output.find("corner 1-2 at (451.000, 0.000, 100.000)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("corner 4-1 at (0.000, 0.000, 100.000)"), std::string::npos) << r.output;

  // One point is no seam: the error names the file.
  std::ofstream(dir / "one.txt") << "1 2 3 0 0 0\n";
  r = RunApp("path_tool", {"fit", (dir / "one.txt").string()});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("one.txt: seam: a seam needs at least 2 points, got 1"), std::string::npos) << r.output;
}

TEST(PathToolTest, CheckReportsTheSegmentsAndBreaksOfAPathAndAHoleWithoutOne) {
  const fs::path dir = testing::MakeTempDir();
  // A path of three segments (a vector every 7 mm): link_lost and reach_limit breaks, the end.
  {
    std::ofstream out(dir / "taught.csv");
    out << "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used,segment\n#origin_ns,5000000000\n";
    for (int i = 0; i < 16; ++i) {
      if (i == 6) out << "#break,link_lost,1.400000,3.700000\n";
      if (i == 12) out << "#break,reach_limit,5.300000,5.700000\n";
      const int seg = i < 6 ? 0 : i < 12 ? 1 : 2;
      out << i << "," << 0.28 * i + 2.3 * (seg > 0) + 0.4 * (seg > 1) << "," << 7.0 * i + 50.0 * seg
          << ",1300,200,0,0,180,3,10," << seg << "\n";
    }
    out << "#break,end,8.000000,8.000000\n";
  }
  auto r = RunApp("path_tool", {"check", (dir / "taught.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* line : {"taught.csv: 16 points in 3 segments, 3 breaks (link_lost 1, end 1, reach_limit 1)",
                           "segment 1: points 0-5 (6)", "break before point 6: link_lost from 1.400 s to 3.700 s (2.300 s), gap 57.00 mm",
                           "segment 2: points 6-11 (6)", "break before point 12: reach_limit from 5.300 s to 5.700 s",
                           "segment 3: points 12-15 (4)", "break after the last point: end", "0 holes without a break"}) {
    EXPECT_NE(r.output.find(line), std::string::npos) << line << " in\n" << r.output;
  }
  // The old single list with the same 57 mm jump: one segment, the hole reported.
  {
    std::ofstream out(dir / "old.txt");
    for (int i = 0; i < 12; ++i) out << 7.0 * i + 50.0 * (i >= 6) << " 1300 200 0 0 180\n";
  }
  r = RunApp("path_tool", {"check", (dir / "old.txt").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("old.txt: 12 points in 1 segment, 0 breaks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: segment 1: points 5-6 are 57.00 mm apart"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 hole without a break"), std::string::npos) << r.output;
  // A bad break line names the file, the line and the field.
  std::ofstream(dir / "bad.txt") << "1 2 3 0 0 0\n# break lunch 1 2\n4 5 6 0 0 0\n";
  r = RunApp("path_tool", {"check", (dir / "bad.txt").string()});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.txt:2: reason: 'lunch' is not one of"), std::string::npos) << r.output;
}

// The rows of a CSV file as fields (header included).
std::vector<std::vector<std::string>> ReadCsv(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.push_back("");
    rows.push_back(f);
  }
  return rows;
}

// Blacks out source A (the first of truth.csv's pixel columns) in both views of a fixture frame,
// so that the chain sees two sources: G's position, no orientation.
void WriteWithoutSourceA(const fs::path& from, const fs::path& to, double u_r, double v_r, double u_l, double v_l) {
  cv::Mat img = cv::imread(from.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(img.empty()) << from;
  cv::circle(img, cv::Point(static_cast<int>(u_r), static_cast<int>(v_r)), 14, cv::Scalar(0), cv::FILLED);
  cv::circle(img, cv::Point(static_cast<int>(u_l), static_cast<int>(v_l)), 14, cv::Scalar(0), cv::FILLED);
  ASSERT_TRUE(cv::imwrite(to.string(), img)) << to;
}

TEST(VisionOfflineTest, ABadImageIsSkippedNamedAndCountedAndPositionOnlyRowsHaveNoAnglesOrTip) {
  const fs::path frames = testing::FixtureDir() / "psvs_frames";
  const fs::path dir = testing::MakeTempDir();
  const fs::path in = dir / "images";
  fs::create_directories(in);
  for (const char* f : {"frame_00000.png", "frame_00002.png", "frame_00004.png"}) fs::copy_file(frames / f, in / f);
  // frame_00001.png: not an image at all.
  std::ofstream(in / "frame_00001.png") << "this is not a PNG file\n";
  // frame_00003.png: frame 3 without source A.
  const auto truth = ReadCsv(frames / "truth.csv");
  ASSERT_GT(truth.size(), 4u);
  const auto& t3 = truth[4];  // header, then frames 0..
  ASSERT_EQ(t3[1], "frame_00003.png");
  const auto col = [&](const std::string& name) {
    for (size_t i = 0; i < truth[0].size(); ++i) {
      if (truth[0][i] == name) return std::stod(t3[i]);
    }
    ADD_FAILURE() << "truth.csv has no column " << name;
    return 0.0;
  };
  WriteWithoutSourceA(frames / "frame_00003.png", in / "frame_00003.png", col("uR0"), col("vR0"), col("uL0"),
                      col("vL0"));

  const fs::path out = dir / "chain.csv";
  const fs::path calibration = testing::SourceDir() / "components/models/vision/data/psvs_default_rig.yaml";
  const auto r = RunApp("vision_offline",
                     {"--input", in.string(), "--calibration", calibration.string(), "--output", out.string()});
  EXPECT_EQ(r.exit_code, 5) << "the CSV is written, the skipped file fails the run at the end:\n" << r.output;
  EXPECT_NE(r.output.find("warning: skipped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find((in / "frame_00001.png").string()), std::string::npos) << "names the file:\n" << r.output;
  EXPECT_NE(r.output.find("1 image file skipped"), std::string::npos) << r.output;

  const auto rows = ReadCsv(out);
  ASSERT_EQ(rows.size(), 5u) << "a header and the four good files";
  const auto& header = rows[0];
  ASSERT_EQ(header.size(), 31u);
  std::vector<std::string> statuses;
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), header.size()) << "row " << i;
    statuses.push_back(rows[i][2]);
  }
  EXPECT_EQ(statuses, (std::vector<std::string>{"full", "full", "position_only", "full"}));
  const auto field = [&](const std::vector<std::string>& row, const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return row[i];
    }
    ADD_FAILURE() << "no column " << name;
    return std::string("?");
  };
  const auto& po = rows[3];
  EXPECT_EQ(field(po, "frame"), "3") << "frames keep their index in the folder";
  EXPECT_EQ(field(po, "sources_seen"), "2");
  for (const char* filled : {"c_g_x_mm", "c_g_y_mm", "c_g_z_mm", "sigma_x_mm"}) {
    EXPECT_FALSE(field(po, filled).empty()) << filled;
  }
  for (const std::string frame : {"c_g", "c_p"}) {
    for (const std::string f : {"yaw_deg", "pitch_deg", "roll_deg"}) {
      EXPECT_EQ(field(po, frame + "_" + f), "") << frame + "_" + f << " of a position_only row";
    }
  }
  for (const std::string f : {"x_mm", "y_mm", "z_mm"}) EXPECT_EQ(field(po, "c_p_" + f), "") << "c_p_" + f;
  const auto& full = rows[1];
  for (const char* f : {"c_g_yaw_deg", "c_p_x_mm", "c_p_roll_deg"}) EXPECT_FALSE(field(full, f).empty()) << f;
}

}  // namespace
}  // namespace hpt
