// hpt_path_tool: taught path files (the paper's plain text and the CSV of path.h).
//
//   hpt_path_tool export taught_path.txt taught_path.csv      (text <-> CSV, by the extensions)
//   hpt_path_tool compare taught_path.csv truth.csv [--frame P] (error table, paper's format)
//   hpt_path_tool plot a.csv b.txt --out plots/               (y vs x, z vs y, angles vs sample)
//   hpt_path_tool fit taught_path.csv [--tolerance-mm 0.3]      (lines, arcs, corners, sigmas; per segment)
//   hpt_path_tool play taught_path.csv [--participant p.yaml] [--speed-fraction 0.5]
//        (publishes set points on hpt/robot/set_point, one per robot state, through the path
//         store's player; the tool X_F_T is given by --tool-xyz-mm / --tool-ypr-deg)
//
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
#include "hpt/seam/seam.h"
#include "plot.h"

namespace {

using hpt::path_store::Path;

hpt::Expected<Path> Load(const std::filesystem::path& f) {
  return f.extension() == ".csv" ? hpt::path_store::ReadPathCsv(f) : hpt::path_store::ReadPathText(f);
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
  for (const auto& c : seam.corners) {
    const std::size_t after = (static_cast<std::size_t>(c.before) + 1) % seam.primitives.size();
    std::printf("  corner %d-%zu at %s +- (%.3f, %.3f, %.3f) mm, turning %.1f deg\n", c.before + 1, after + 1,
                Xyz(c.position_mm).c_str(), std::sqrt(c.position_cov_mm2(0, 0)), std::sqrt(c.position_cov_mm2(1, 1)),
                std::sqrt(c.position_cov_mm2(2, 2)), c.turn_deg);
  }
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"HumanPT path files: export, compare, plot, fit, play back"};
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
      hpt::demo::Series sxy{std::filesystem::path(files[k]).filename().string(), {}, {}, c[0], c[1], c[2], 1};
      hpt::demo::Series szy = sxy, sa[3] = {sxy, sxy, sxy};
      for (std::size_t i = 0; i < p->points.size(); ++i) {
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
                  name.c_str(), xyz.size(), seam->closed ? "closed" : "open", seam->primitives.size(),
                  seam->primitives.size() == 1 ? "" : "s", seam_cfg.tolerance_mm, seam->point_sigma_mm,
                  seam_cfg.point_sigma_mm > 0 ? ", given" : ", from the residuals");
      PrintSeam(*seam);
    }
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
  if (auto s = cfg.Validate(); !s) return Fail(s.error());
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
