// hpt_path_tool: taught path files (the paper's plain text and the CSV of path.h).
//
//   hpt_path_tool export taught_path.txt taught_path.csv      (text <-> CSV, by the extensions)
//   hpt_path_tool compare taught_path.csv truth.csv [--frame P] (error table, paper's format)
//   hpt_path_tool plot a.csv b.txt --out plots/               (y vs x, z vs y, angles vs sample;
//        each segment a series of its own, a ring at both ends of each break)
//   hpt_path_tool fit taught_path.csv [--tolerance-mm 0.3]      (lines, arcs, corners, sigmas; per segment)
//   hpt_path_tool smooth taught_path.csv smoothed.csv [--keep-window-mm 0]
//        (each segment smoothed on its lines and arcs, the corners put in; components/seam smooth.h)
//   hpt_path_tool job taught_path.csv job.json [--calibration rig.yaml ...] [--path-out job_path.csv]
//        (the weld job of every segment, or --segment N: resampled points, torch angles, speeds;
//         --path-out writes its points as a path file that play and plot read)
//   hpt_path_tool check job.json   (validates a weld job file and the checksums of its files; prints it)
//   hpt_path_tool check taught_path.csv   (reads a path file; prints its segments and breaks, and
//        warns of a step within a segment far longer than the median: a hole without a break)
//   hpt_path_tool play taught_path.csv [--participant p.yaml] [--speed-fraction 0.5]
//        (publishes set points on hpt/robot/set_point, one per robot state, through the path
//         store's player; the tool X_F_T is given by --tool-xyz-mm / --tool-ypr-deg)
//
// export, compare, plot, fit and play also read a weld job (.json) as the path of its points.
// Errors name the file and, for a malformed row, its line, field and value. Exit codes: 0 done,
// 2 bad command line or file, 3 no robot state (play), 4 DDS set-up failed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "hpt/cli/command_line.h"
#include "hpt/framework/participant.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_errors.h"
#include "hpt/path_store/path_store_component.h"
#include "hpt/core/state_vector.h"
#include "hpt/seam/seam.h"
#include "hpt/seam/smooth.h"
#include "hpt/seam/weld_job.h"
#include "hpt/seam/weld_job_file.h"
#include "path_job.h"
#include "plot.h"

namespace {

using hpt::path_store::Path;

// The path of a weld job's points: each job segment a path segment, the torch poses R_W_T at
// the job's points, the times of the job (segment after segment), the job's breaks between them.
Path PathOfJob(const hpt::seam::WeldJobFile& job) {
  Path p;
  p.of = job.of == "G" ? hpt::path_store::PathOf::kG : hpt::path_store::PathOf::kP;
  double t0 = 0.0;
  for (std::size_t s = 0; s < job.segments.size(); ++s) {
    const auto& seg = job.segments[s].job;
    if (s > 0) {
      hpt::path_store::PathBreak b;
      b.before_index = static_cast<int>(p.points.size());
      b.start_time_s = p.points.back().time_s;
      b.end_time_s = b.start_time_s;
      for (const auto& jb : job.breaks) {
        if (jb.after_segment != static_cast<int>(s) - 1) continue;
        for (const auto& e : hpt::path_store::EnumNames(hpt::path_store::BreakReason{})) {
          if (e.name == jb.reason) b.reason = e.value;
        }
      }
      p.breaks.push_back(b);
      t0 = b.end_time_s;
    }
    for (const auto& w : seg.points) {
      hpt::path_store::PathPoint q;
      q.index = static_cast<int>(p.points.size());
      q.time_s = t0 + w.time_s;
      q.w = hpt::ToStateVector(hpt::MakePose(w.R_W_T, w.position_mm));
      q.segment = static_cast<int>(s);
      p.points.push_back(q);
    }
  }
  if (!p.points.empty()) {
    hpt::path_store::PathBreak end;
    end.before_index = static_cast<int>(p.points.size());
    end.start_time_s = end.end_time_s = p.points.back().time_s;
    p.breaks.push_back(end);
  }
  return p;
}

hpt::Expected<Path> Load(const std::filesystem::path& f) {
  if (f.extension() == ".json") {
    auto job = hpt::seam::ReadWeldJob(f);
    if (!job) return job.error();
    return PathOfJob(*job);
  }
  return f.extension() == ".csv" ? hpt::path_store::ReadPathCsv(f) : hpt::path_store::ReadPathText(f);
}

hpt::Status Save(const std::filesystem::path& f, const Path& p) {
  return f.extension() == ".csv" ? hpt::path_store::WritePathCsv(f, p) : hpt::path_store::WritePathText(f, p);
}

// The taught positions and poses of segment `seg`.
std::vector<Eigen::Vector3d> Positions(const Path& p, int seg) {
  std::vector<Eigen::Vector3d> xyz;
  for (const auto& q : p.points) {
    if (q.segment == seg) xyz.emplace_back(q.w.x_mm, q.w.y_mm, q.w.z_mm);
  }
  return xyz;
}

int Fail(const hpt::Error& e) {
  std::fprintf(stderr, "path_tool: %s\n", e.ToString().c_str());
  return 2;
}

std::string Xyz(const Eigen::Vector3d& v) {
  // Rounded to the printed micrometre first, so that a residue of -1e-12 prints as 0.000.
  const auto um = [](double x) { return std::round(x * 1000.0) / 1000.0 + 0.0; };
  char b[96];
  std::snprintf(b, sizeof b, "(%.3f, %.3f, %.3f)", um(v.x()), um(v.y()), um(v.z()));
  return b;
}

// The seam's primitives and corners, one line each.
void PrintSeam(const hpt::seam::Seam& seam) {
  using Kind = hpt::seam::Primitive::Kind;
  for (std::size_t i = 0; i < seam.primitives.size(); ++i) {
    const auto& p = seam.primitives[i];
    if (p.kind == Kind::kLine) {
      std::printf("  %zu line from %s to %s mm: length %.3f +- %.3f mm", i + 1, Xyz(p.line.start_mm).c_str(),
                  Xyz(p.line.end_mm).c_str(), p.length_mm, p.length_sigma_mm);
    } else {
      std::printf("  %zu arc centre %s mm, radius %.3f +- %.3f mm, sweep %.2f deg: length %.3f +- %.3f mm", i + 1,
                  Xyz(p.arc.centre_mm).c_str(), p.arc.radius_mm, p.radius_sigma_mm, p.arc.sweep_deg, p.length_mm,
                  p.length_sigma_mm);
    }
    std::printf("; points %d-%d deviate %.3f RMS, %.3f max mm\n", p.first_point, p.last_point, p.rms_deviation_mm,
                p.max_deviation_mm);
  }
  if (seam.closes_inside_line) {
    std::printf("  %zu and 1 are one line, the side the seam closes inside: length %.3f +- %.3f mm\n",
                seam.primitives.size(), seam.closing_line_length_mm, seam.closing_line_length_sigma_mm);
  }
  for (const auto& c : seam.corners) {
    const std::size_t after = (static_cast<std::size_t>(c.before) + 1) % seam.primitives.size();
    std::printf("  corner %d-%zu at %s +- (%.3f, %.3f, %.3f) mm, turning %.1f deg\n", c.before + 1, after + 1,
                Xyz(c.position_mm).c_str(), std::sqrt(c.position_cov_mm2(0, 0)), std::sqrt(c.position_cov_mm2(1, 1)),
                std::sqrt(c.position_cov_mm2(2, 2)), c.turn_deg);
  }
}

// A step within one segment longer than this many times the median step is reported as a hole
// without a break (a path recorded before breaks existed, or edited).
constexpr double kHoleFactor = 5.0;

// `hpt_path_tool check` of a path file: its segments and breaks, and any hole without a break.
int CheckPath(const std::string& file) {
  auto p = Load(file);
  if (!p) return Fail(p.error());
  const Path& path = *p;
  const int segments = hpt::path_store::SegmentCount(path);
  std::string reasons;
  for (const auto& e : hpt::path_store::EnumNames(hpt::path_store::BreakReason{})) {
    const auto n = std::count_if(path.breaks.begin(), path.breaks.end(), [&](const auto& b) { return b.reason == e.value; });
    if (n > 0) reasons += (reasons.empty() ? " (" : ", ") + std::string(e.name) + " " + std::to_string(n);
  }
  if (!reasons.empty()) reasons += ")";
  std::printf("path_tool: %s: %zu point%s in %d segment%s, %zu break%s%s\n", file.c_str(), path.points.size(),
              path.points.size() == 1 ? "" : "s", segments, segments == 1 ? "" : "s", path.breaks.size(),
              path.breaks.size() == 1 ? "" : "s", reasons.c_str());
  std::vector<double> steps = hpt::path_store::StepsWithinSegments(path);
  double median = 0.0;
  if (!steps.empty()) {
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    median = sorted[sorted.size() / 2];
  }
  std::size_t b = 0;
  int holes = 0;
  for (int seg = 0; seg < segments; ++seg) {
    std::size_t first = path.points.size(), last = 0;
    for (std::size_t i = 0; i < path.points.size(); ++i) {
      if (path.points[i].segment == seg) first = std::min(first, i), last = std::max(last, i);
    }
    for (; b < path.breaks.size() && static_cast<std::size_t>(path.breaks[b].before_index) <= first; ++b) {
      const auto& k = path.breaks[b];
      double gap = 0.0;
      if (k.before_index > 0 && static_cast<std::size_t>(k.before_index) < path.points.size()) {
        const auto& a = path.points[static_cast<std::size_t>(k.before_index - 1)].w;
        const auto& c = path.points[static_cast<std::size_t>(k.before_index)].w;
        gap = std::hypot(c.x_mm - a.x_mm, c.y_mm - a.y_mm, c.z_mm - a.z_mm);
      }
      std::printf("path_tool: break before point %d: %s from %.3f s to %.3f s (%.3f s), gap %.2f mm\n", k.before_index,
                  std::string(hpt::path_store::BreakReasonName(k.reason)).c_str(), k.start_time_s, k.end_time_s,
                  k.end_time_s - k.start_time_s, gap);
    }
    if (first > last) continue;
    double length = 0.0, longest = 0.0;
    for (std::size_t i = first + 1; i <= last; ++i) {
      const auto& a = path.points[i - 1].w;
      const auto& c = path.points[i].w;
      const double d = std::hypot(c.x_mm - a.x_mm, c.y_mm - a.y_mm, c.z_mm - a.z_mm);
      length += d;
      longest = std::max(longest, d);
      if (median > 0.0 && d > kHoleFactor * median) {
        std::printf("path_tool: warning: segment %d: points %zu-%zu are %.2f mm apart, %.1f times the median step, "
                    "with no break between them\n", seg + 1, i - 1, i, d, d / median);
        ++holes;
      }
    }
    std::printf("path_tool: segment %d: points %zu-%zu (%zu), %.3f-%.3f s, %.3f mm long, longest step %.3f mm\n", seg + 1,
                first, last, last - first + 1, path.points[first].time_s, path.points[last].time_s, length, longest);
  }
  for (; b < path.breaks.size(); ++b) {
    const auto& k = path.breaks[b];
    std::printf("path_tool: break after the last point: %s from %.3f s to %.3f s (%.3f s)\n",
                std::string(hpt::path_store::BreakReasonName(k.reason)).c_str(), k.start_time_s, k.end_time_s,
                k.end_time_s - k.start_time_s);
  }
  if (path.breaks.empty() || path.breaks.back().before_index < static_cast<int>(path.points.size())) {
    std::printf("path_tool: no break ends the path: a file of the paper's single list, or a session that did not finish\n");
  }
  std::printf("path_tool: %s is a valid path file; median step %.3f mm, %d hole%s without a break\n", file.c_str(), median,
              holes, holes == 1 ? "" : "s");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"HumanPT path files: export, compare, plot, fit, smooth, weld jobs, play back"};
  app.require_subcommand(1);
  std::string in, out, taught, truth, frame = "P", out_dir = ".", participant_path;
  std::vector<std::string> files;
  std::vector<double> tool_xyz{0, 0, 250}, tool_ypr{0, 0, 180};
  double speed_fraction = 0.5;
  auto* ex = app.add_subcommand("export", "convert a path file between the paper's text and CSV");
  ex->add_option("input", in)->required();
  ex->add_option("output", out)->required();
  auto* cmp = app.add_subcommand("compare", "error table of a path against a truth path (pairwise)");
  cmp->add_option("path", taught)->required();
  cmp->add_option("truth", truth)->required();
  cmp->add_option("--frame", frame, "frame letter of the table header (G, P, T)");
  auto* plot = app.add_subcommand("plot", "PNG plots of one or more paths");
  plot->add_option("paths", files)->required();
  plot->add_option("--out", out_dir, "folder for plot_y_vs_x.png, plot_z_vs_y.png, plot_angles.png");
  auto* fit = app.add_subcommand("fit", "the seam's lines, arcs and corners with their sigmas");
  hpt::seam::SeamConfig seam_cfg;
  fit->add_option("path", in)->required();
  fit->add_option("--tolerance-mm", seam_cfg.tolerance_mm, "largest deviation of a point from its primitive, mm")
      ->check(hpt::cli::PositiveNumber());
  fit->add_option("--point-sigma-mm", seam_cfg.point_sigma_mm,
                  "the points' standard deviation per axis, mm (0: from the residuals)")
      ->check(hpt::cli::NonNegative());
  fit->add_option("--shared-sigma-mm", seam_cfg.shared_sigma_mm,
                  "the part of the points' error all points of one line or arc share, per axis, mm (default 0.025, "
                  "the twin's; 0: none)")
      ->check(hpt::cli::NonNegative());
  auto* smooth = app.add_subcommand("smooth", "smooth each segment on its lines and arcs, keeping the corners");
  std::string smooth_out;
  hpt::seam::SmoothConfig smooth_cfg;
  smooth->add_option("path", in)->required();
  smooth->add_option("output", smooth_out, "the smoothed path file (.csv or text)")->required();
  smooth->add_option("--tolerance-mm", seam_cfg.tolerance_mm, "the seam fit's tolerance, mm")->check(hpt::cli::PositiveNumber());
  smooth->add_option("--keep-window-mm", smooth_cfg.keep_window_mm,
                     "keep deviations from the primitive that persist over this arc length, mm (0: project)")
      ->check(hpt::cli::Range(0.0, 10000.0));
  auto* job = app.add_subcommand("job", "the weld job of a taught path (JSON, schema/weld_job.schema.json)");
  std::string job_out, job_path_out;
  std::vector<std::string> calibration;
  int job_segment = 0;  // 1, 2, ... as fit and smooth number them; 0: every segment
  hpt::seam::WeldJobConfig job_cfg;
  job->add_option("path", in)->required();
  job->add_option("output", job_out, "the weld job file (.json)")->required();
  job->add_option("--calibration", calibration, "calibration files the job depends on (their SHA-256 is recorded)");
  job->add_option("--segment", job_segment, "only this taught segment (1, 2, ... as fit numbers them); default: every segment")
      ->check(hpt::cli::Positive());
  job->add_option("--tolerance-mm", seam_cfg.tolerance_mm, "the seam fit's tolerance, mm")->check(hpt::cli::PositiveNumber());
  job->add_option("--spacing-mm", job_cfg.spacing_mm, "largest step between job points, mm (0, 100]")
      ->check(hpt::cli::Range(1e-6, 100.0));
  job->add_option("--travel-speed-mm-s", job_cfg.travel_speed_mm_s, "travel speed, mm/s (0, 100]")
      ->check(hpt::cli::Range(1e-6, 100.0));
  job->add_option("--accel-mm-s2", job_cfg.accel_mm_s2, "acceleration limit, mm/s^2 (0, 10000]")
      ->check(hpt::cli::Range(1e-6, 10000.0));
  job->add_option("--angle-window-mm", job_cfg.angle_window_mm, "arc length of the angles' smoothing, mm")
      ->check(hpt::cli::Range(0.0, 10000.0));
  job->add_option("--keep-window-mm", job_cfg.smooth.keep_window_mm, "as for smooth, mm")->check(hpt::cli::Range(0.0, 10000.0));
  job->add_option("--path-out", job_path_out, "also write the job's points as a path file for play and plot");
  std::string job_of = "P";
  job->add_option("--of", job_of, "the frame the path file taught: P (the tip) or G (the TOB)")
      ->check(hpt::cli::IsMember({"G", "P"}));
  auto* check = app.add_subcommand("check", "validate a weld job file (checksums too) or a path file; print its segments and breaks");
  check->add_option("file", in, "a weld job (.json) or a path file (.csv or text)")->required();
  auto* play = app.add_subcommand("play", "play a path back on the robot (set points over DDS)");
  play->add_option("path", in)->required();
  play->add_option("--participant", participant_path, "DDS participant config (YAML)");
  play->add_option("--tool-xyz-mm", tool_xyz, "X_F_T position, mm")->expected(3);
  play->add_option("--tool-ypr-deg", tool_ypr, "X_F_T yaw pitch roll, deg")->expected(3);
  play->add_option("--speed-fraction", speed_fraction, "fraction of 100 mm/s and 60 deg/s, (0, 1]");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  if (*ex) {
    auto p = Load(in);
    if (!p) return Fail(p.error());
    const auto s = std::filesystem::path(out).extension() == ".csv" ? hpt::path_store::WritePathCsv(out, *p)
                                                                    : hpt::path_store::WritePathText(out, *p);
    if (!s) return Fail(s.error());
    std::printf("path_tool: %zu points written to %s\n", p->points.size(), out.c_str());
    return 0;
  }
  if (*cmp) {
    auto a = Load(taught);
    if (!a) return Fail(a.error());
    auto b = Load(truth);
    if (!b) return Fail(b.error());
    std::vector<hpt::StateVector> va, vb;
    for (const auto& q : a->points) va.push_back(q.w);
    for (const auto& q : b->points) vb.push_back(q.w);
    auto t = hpt::path_store::ComputeErrors(va, vb);
    if (!t) return Fail(t.error());
    std::printf("%s", hpt::path_store::FormatErrorTable(*t, taught + " against " + truth, frame, 4).c_str());
    return 0;
  }
  if (*plot) {
    std::vector<hpt::demo::Panel> xy(1), zy(1), ang(3);
    xy[0] = {"y vs x", "x (mm)", "y (mm)", {}, true};
    zy[0] = {"z vs y", "y (mm)", "z (mm)", {}, false};
    const char* names[3] = {"yaw (deg)", "pitch (deg)", "roll (deg)"};
    for (int i = 0; i < 3; ++i) ang[static_cast<std::size_t>(i)] = {std::string(names[i]) + " vs sample", "sample", names[i], {}, false};
    const int colours[4][3] = {{200, 80, 20}, {60, 160, 60}, {30, 30, 220}, {120, 0, 160}};
    for (std::size_t k = 0; k < files.size(); ++k) {
      auto p = Load(files[k]);
      if (!p) return Fail(p.error());
      const auto* c = colours[k % 4];
      // One series per segment, so that no line is drawn across a break; segments after the
      // first dashed.
      const int segments = std::max(1, hpt::path_store::SegmentCount(*p));
      for (int seg = 0; seg < segments; ++seg) {
        std::string name = std::filesystem::path(files[k]).filename().string();
        if (segments > 1) name += " seg " + std::to_string(seg + 1);
        hpt::demo::Series sxy{name, {}, {}, c[0], c[1], c[2], 1};
        if (seg > 0) sxy.style = hpt::demo::LineStyle::kDashed;
        hpt::demo::Series szy = sxy, sa[3] = {sxy, sxy, sxy};
        for (std::size_t i = 0; i < p->points.size(); ++i) {
          if (p->points[i].segment != seg && segments > 1) continue;
          const auto& w = p->points[i].w;
          sxy.x.push_back(w.x_mm), sxy.y.push_back(w.y_mm);
          szy.x.push_back(w.y_mm), szy.y.push_back(w.z_mm);
          const double a[3] = {w.yaw_deg, w.pitch_deg, w.roll_deg};
          for (int j = 0; j < 3; ++j) sa[j].x.push_back(static_cast<double>(i)), sa[j].y.push_back(a[j]);
        }
        xy[0].series.push_back(sxy);
        zy[0].series.push_back(szy);
        for (int j = 0; j < 3; ++j) ang[static_cast<std::size_t>(j)].series.push_back(sa[j]);
      }
      // A ring at both ends of each gap, one series per reason.
      for (const auto& e : hpt::path_store::EnumNames(hpt::path_store::BreakReason{})) {
        // Coloured by reason (B, G, R): link_lost red, tob_lost orange, operator_stop blue, end
        // grey, reach_limit magenta.
        static constexpr int kReasonColour[5][3] = {{0, 0, 230}, {0, 140, 230}, {200, 0, 0}, {120, 120, 120}, {200, 0, 160}};
        const auto* rc = kReasonColour[std::min(static_cast<int>(e.value), 4)];
        const std::string who = files.size() > 1 ? std::filesystem::path(files[k]).filename().string() + " " : "";
        hpt::demo::Series mxy{who + "break " + std::string(e.name), {}, {}, rc[0], rc[1], rc[2], 1};
        mxy.style = hpt::demo::LineStyle::kNone;
        mxy.marker_radius_px = 5;
        hpt::demo::Series mzy = mxy, ma[3] = {mxy, mxy, mxy};
        for (const auto& b : p->breaks) {
          if (b.reason != e.value || b.before_index <= 0 || b.before_index >= static_cast<int>(p->points.size())) continue;
          for (int i : {b.before_index - 1, b.before_index}) {
            const auto& w = p->points[static_cast<std::size_t>(i)].w;
            mxy.x.push_back(w.x_mm), mxy.y.push_back(w.y_mm);
            mzy.x.push_back(w.y_mm), mzy.y.push_back(w.z_mm);
            const double a[3] = {w.yaw_deg, w.pitch_deg, w.roll_deg};
            for (int j = 0; j < 3; ++j) ma[j].x.push_back(static_cast<double>(i)), ma[j].y.push_back(a[j]);
          }
        }
        if (mxy.x.empty()) continue;
        xy[0].series.push_back(mxy);
        zy[0].series.push_back(mzy);
        for (int j = 0; j < 3; ++j) ang[static_cast<std::size_t>(j)].series.push_back(ma[j]);
      }
    }
    std::filesystem::create_directories(out_dir);
    for (auto s : {hpt::demo::WritePlotPng(std::filesystem::path(out_dir) / "plot_y_vs_x.png", xy),
                   hpt::demo::WritePlotPng(std::filesystem::path(out_dir) / "plot_z_vs_y.png", zy),
                   hpt::demo::WritePlotPng(std::filesystem::path(out_dir) / "plot_angles.png", ang, 1000, 300)}) {
      if (!s) return Fail(s.error());
    }
    std::printf("path_tool: plots written to %s\n", out_dir.c_str());
    return 0;
  }
  if (*fit) {
    auto p = Load(in);
    if (!p) return Fail(p.error());
    // Each segment is a seam of its own: a break is no corner.
    const int segments = std::max(1, hpt::path_store::SegmentCount(*p));
    for (int seg = 0; seg < segments; ++seg) {
      std::vector<Eigen::Vector3d> xyz;
      for (const auto& q : p->points) {
        if (q.segment == seg) xyz.emplace_back(q.w.x_mm, q.w.y_mm, q.w.z_mm);
      }
      const std::string name = segments == 1 ? in : in + " segment " + std::to_string(seg + 1);
      if (xyz.size() < 2 && segments > 1) {
        std::printf("path_tool: %s: %zu point, no seam\n", name.c_str(), xyz.size());
        continue;
      }
      auto seam = hpt::seam::FitSeam(xyz, seam_cfg);
      if (!seam) return Fail(hpt::MakeError(seam.error().code, name + ": " + seam.error().message));
      std::printf("path_tool: %s: %zu points, %s, %zu primitive%s within %.3f mm (point sigma %.4f mm%s)\n",
                  name.c_str(), xyz.size(), seam->closed ? (seam->closes_inside_line ? "closed inside a line" : "closed") : "open",
                  seam->primitives.size(),
                  seam->primitives.size() == 1 ? "" : "s", seam_cfg.tolerance_mm, seam->point_sigma_mm,
                  seam_cfg.point_sigma_mm > 0 ? ", given" : ", from the residuals");
      PrintSeam(*seam);
    }
    return 0;
  }
  if (*smooth) {
    auto p = Load(in);
    if (!p) return Fail(p.error());
    Path smoothed = *p;
    smoothed.points.clear();
    smoothed.breaks.clear();
    const int segments = std::max(1, hpt::path_store::SegmentCount(*p));
    std::size_t next = 0;  // the next seg_points point to copy
    for (int seg = 0; seg < segments; ++seg) {
      const auto xyz = Positions(*p, seg);
      const std::string name = in + " segment " + std::to_string(seg + 1);
      // The breaks before this segment's first point, renumbered.
      for (const auto& b : p->breaks) {
        if (b.before_index == static_cast<int>(next) && (seg > 0 || next > 0)) {
          smoothed.breaks.push_back(b), smoothed.breaks.back().before_index = static_cast<int>(smoothed.points.size());
        }
      }
      std::vector<hpt::path_store::PathPoint> seg_points(p->points.begin() + static_cast<long>(next),
                                                     p->points.begin() + static_cast<long>(next + xyz.size()));
      next += xyz.size();
      const auto copy = [&](const hpt::path_store::PathPoint& q, const Eigen::Vector3d& x) {
        smoothed.points.push_back(q);
        smoothed.points.back().index = static_cast<int>(smoothed.points.size()) - 1;
        smoothed.points.back().w.x_mm = x.x(), smoothed.points.back().w.y_mm = x.y(), smoothed.points.back().w.z_mm = x.z();
      };
      if (xyz.size() < 2) {
        for (const auto& q : seg_points) copy(q, Eigen::Vector3d(q.w.x_mm, q.w.y_mm, q.w.z_mm));
        std::printf("path_tool: %s: %zu point, kept as it is\n", name.c_str(), xyz.size());
        continue;
      }
      auto seam = hpt::seam::FitSeam(xyz, seam_cfg);
      if (!seam) return Fail(hpt::MakeError(seam.error().code, name + ": " + seam.error().message));
      auto sm = hpt::seam::SmoothOnSeam(xyz, *seam, smooth_cfg, seam_cfg.tolerance_mm);
      if (!sm) return Fail(hpt::MakeError(sm.error().code, name + ": " + sm.error().message));
      // The corners are path points of their own (no frame seg_points them: 0 sources, 0 frames),
      // timed and turned as the seg_points point after them.
      std::size_t c = 0;
      for (std::size_t i = 0; i <= seg_points.size(); ++i) {
        while (c < sm->corners.size() && sm->corners[c].before_point == static_cast<int>(i)) {
          hpt::path_store::PathPoint corner = seg_points[std::min(i, seg_points.size() - 1)];
          corner.sources_seen = 0, corner.frames_used = 0;
          copy(corner, sm->corners[c++].position_mm);
        }
        if (i < seg_points.size()) copy(seg_points[i], sm->points[i].position_mm);
      }
      std::printf("path_tool: %s: %zu points on %zu primitive%s, %zu corner%s put in; moved %.4f RMS, %.4f max mm\n",
                  name.c_str(), xyz.size(), seam->primitives.size(), seam->primitives.size() == 1 ? "" : "s",
                  sm->corners.size(), sm->corners.size() == 1 ? "" : "s", sm->rms_moved_mm, sm->max_moved_mm);
    }
    for (const auto& b : p->breaks) {
      if (b.before_index >= static_cast<int>(p->points.size())) {
        smoothed.breaks.push_back(b), smoothed.breaks.back().before_index = static_cast<int>(smoothed.points.size());
      }
    }
    if (auto s = Save(smooth_out, smoothed); !s) return Fail(s.error());
    std::printf("path_tool: %zu points written to %s\n", smoothed.points.size(), smooth_out.c_str());
    return 0;
  }
  if (*job) {
    if (std::filesystem::path(job_out).extension() != ".json") {
      std::fprintf(stderr, "path_tool: job: output %s: the weld job file's name must end in .json\n", job_out.c_str());
      return 2;
    }
    auto p = Load(in);
    if (!p) return Fail(p.error());
    hpt::apps::PathJobRequest request;
    request.path_file = in;
    request.of = job_of;
    request.calibration = calibration;
    request.seam = seam_cfg;
    request.job = job_cfg;
    request.segment = job_segment;
    std::vector<std::string> lines;
    auto made = hpt::apps::MakePathJob(*p, request, &lines);
    for (const auto& l : lines) std::printf("path_tool: %s\n", l.c_str());
    if (!made) {
      std::fprintf(stderr, "path_tool: job: %s\n", made.error().message.c_str());
      return 2;
    }
    const hpt::seam::WeldJobFile& file = *made;
    // What was written is what a reader gets: parse the text before writing it.
    const std::string text = hpt::seam::FormatWeldJob(file);
    if (auto back = hpt::seam::ParseWeldJob(text, job_out); !back) return Fail(back.error());
    if (auto s = hpt::WriteFileAtomically(job_out, text); !s) return Fail(s.error());
    std::printf("path_tool: weld job of %zu segment%s written to %s\n", file.segments.size(),
                file.segments.size() == 1 ? "" : "s", job_out.c_str());
    if (!job_path_out.empty()) {
      if (auto s = Save(job_path_out, PathOfJob(file)); !s) return Fail(s.error());
      std::printf("path_tool: its points written as a path to %s\n", job_path_out.c_str());
    }
    return 0;
  }
  if (*check && std::filesystem::path(in).extension() != ".json") return CheckPath(in);
  if (*check) {
    auto j = hpt::seam::ReadWeldJob(in);
    if (!j) return Fail(j.error());
    int bad = 0;
    std::vector<hpt::seam::JobFile> checked{j->source};
    checked.insert(checked.end(), j->calibration.begin(), j->calibration.end());
    for (const auto& f : checked) {
      auto h = hpt::seam::Sha256OfFile(f.file);
      if (!h) {
        std::printf("path_tool: %s: not found here, checksum not verified\n", f.file.c_str());
      } else if (*h != f.sha256) {
        std::fprintf(stderr, "path_tool: %s: %s: SHA-256 %s, the job recorded %s\n", in.c_str(), f.file.c_str(), h->c_str(),
                     f.sha256.c_str());
        ++bad;
      } else {
        std::printf("path_tool: %s: SHA-256 matches\n", f.file.c_str());
      }
    }
    for (const auto& s : j->segments) {
      const auto& w = s.job;
      double top = 0.0, tr[2] = {1e9, -1e9}, wk[2] = {1e9, -1e9};
      for (const auto& q : w.points) {
        top = std::max(top, q.speed_mm_s);
        tr[0] = std::min(tr[0], q.angles.travel_deg), tr[1] = std::max(tr[1], q.angles.travel_deg);
        wk[0] = std::min(wk[0], q.angles.work_deg), wk[1] = std::max(wk[1], q.angles.work_deg);
      }
      std::printf("path_tool: segment %d: %s seam, %zu primitive%s, %zu corner%s, %zu points, %.3f mm in %.2f s, top speed %.2f mm/s, "
                  "travel %.2f..%.2f deg, work %.2f..%.2f deg\n",
                  s.segment + 1, w.seam.closed ? (w.seam.closes_inside_line ? "closed (inside a line)" : "closed") : "open",
                  w.seam.primitives.size(), w.seam.primitives.size() == 1 ? "" : "s",
                  w.seam.corners.size(), w.seam.corners.size() == 1 ? "" : "s", w.points.size(), w.length_mm, w.duration_s, top,
                  tr[0], tr[1], wk[0], wk[1]);
      PrintSeam(w.seam);
    }
    for (const auto& b : j->breaks) {
      std::printf("path_tool: break %s after segment %d (%.3f-%.3f s)\n", b.reason.c_str(),
                  j->segments[static_cast<std::size_t>(b.after_segment)].segment + 1, b.start_time_s, b.end_time_s);
    }
    std::printf("path_tool: %zu segment%s, %zu break%s\n", j->segments.size(), j->segments.size() == 1 ? "" : "s",
                j->breaks.size(), j->breaks.size() == 1 ? "" : "s");
    if (bad > 0) return 2;
    std::printf("path_tool: %s is a valid weld job (format hpt_weld_job 1)\n", in.c_str());
    return 0;
  }
  // play
  auto p = Load(in);
  if (!p) return Fail(p.error());
  if (p->points.empty()) {
    std::fprintf(stderr, "path_tool: %s holds no path point\n", in.c_str());
    return 2;
  }
  hpt::path_store::PathStoreComponentConfig cfg;
  cfg.playback.tool_xyz_mm = {tool_xyz[0], tool_xyz[1], tool_xyz[2]};
  cfg.playback.tool_ypr_deg = {tool_ypr[0], tool_ypr[1], tool_ypr[2]};
  cfg.playback.speed_fraction = speed_fraction;
  // A weld job is played at its own speeds (its times); a taught path within the limits.
  const bool job_file = std::filesystem::path(in).extension() == ".json";
  cfg.playback.follow_path_times = job_file;
  if (auto s = cfg.Validate(); !s) return Fail(s.error());
  if (auto plan = hpt::path_store::PathPlayer::Create(*p, cfg.playback)) {
    // Between segments the player makes transit moves (no welding) with holds at both ends.
    const int segments = std::max(1, hpt::path_store::SegmentCount(*p));
    std::printf("path_tool: %d segment%s: %d cycles, of them %d of transit and %d of hold between segments "
                "(plus the approach from where the tool is)%s\n",
                segments, segments == 1 ? "" : "s", (*plan)->total_cycles(), (*plan)->transit_cycles(),
                (*plan)->hold_cycles(), job_file ? "; welds at the job's speeds" : "");
  }
  hpt::framework::ParticipantConfig pcfg;
  if (!participant_path.empty()) {
    auto pc = hpt::LoadConfig<hpt::framework::ParticipantConfig>(participant_path);
    if (!pc) return Fail(pc.error());
    pcfg = *pc;
  }
  pcfg.name = "path_tool";
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "path_tool: %s\n", participant.error().ToString().c_str());
    return 4;
  }
  auto store = hpt::path_store::PathStoreComponent::Create(cfg, *participant);
  if (!store) return Fail(store.error());
  if (auto s = (*store)->Configure(); !s) return Fail(s.error());
  if (auto s = (*store)->Activate(); !s) return Fail(s.error());
  if (auto s = (*store)->StartPlayback(*p); !s) return Fail(s.error());
  const auto start = std::chrono::steady_clock::now();
  while (!(*store)->playing()) {
    if (std::chrono::steady_clock::now() - start > std::chrono::seconds(10)) {
      std::fprintf(stderr, "path_tool: no robot state in 10 s: is the ALTER adapter running on this domain?\n");
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  while ((*store)->playing()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::printf("path_tool: played back %zu points in %.1f s\n", p->points.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  (void)(*store)->Deactivate();
  (*store)->Shutdown();
  return 0;
}
