// hpt_calibrate_pivot: the TOB driver endpoint from pivoting stations (see pivot_tool.h).
#include <cstdio>
#include <string>

#include "hpt/calib/pivot_tool.h"
#include "hpt/cli/command_line.h"

int main(int argc, char** argv) {
  hpt::cli::App app{"Driver endpoint (pivot) calibration: least squares and the paper's averaging"};
  std::string poses, pattern, out = "pivot.yaml", plot = "pivot_residuals.png", synth;
  int stations = 100;
  hpt::calib::PivotToolOptions opt;
  app.add_option("--poses", poses, "station CSV (x,y,z,rx,ry,rz[,A,B,C source centres])");
  app.add_option("--pattern", pattern, "pattern-centre samples CSV for the paper's averaging (x,y,z)");
  app.add_option("--out", out, "pivot YAML to write");
  app.add_option("--plot", plot, "residual plot PNG to write");
  app.add_option("--min-spread-deg", opt.solver.min_orientation_spread_deg, "orientation spread gate, deg");
  app.add_option("--max-scatter-mm", opt.solver.max_tip_scatter_mm, "tip scatter gate, mm");
  app.add_option("--synthesize", synth, "write a synthetic data set into this folder and exit");
  app.add_option("--stations", stations, "stations to synthesize");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (!synth.empty()) {
    const auto n = hpt::calib::SynthesizePivotDataset(synth, stations, 1);
    if (!n) {
      std::fprintf(stderr, "error: %s\n", n.error().ToString().c_str());
      return 1;
    }
    std::printf("wrote %d stations (poses.csv, pattern.csv, truth.yaml) to %s\n", *n, synth.c_str());
    return 0;
  }
  if (poses.empty()) {
    std::fprintf(stderr, "error: --poses (or --synthesize) is required\n");
    return 2;
  }
  opt.poses_csv = poses;
  opt.pattern_csv = pattern;
  opt.out_yaml = out;
  opt.out_plot = plot;
  const auto r = hpt::calib::RunPivotCalibration(opt);
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.error().ToString().c_str());
    return 1;
  }
  std::fputs(r->text.c_str(), stdout);
  return 0;
}
